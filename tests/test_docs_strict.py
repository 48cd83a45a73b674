"""`make docs` fails on a warning: the Makefile's own mkdocs command line, run on a tiny site
with one planted warning, exits non-zero (and on the same site without it, zero).

mkdocs 1.6 counts only the warnings it shows: with ``--quiet``, ``--strict`` passes them.
"""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def docs_build_command() -> str:
    """The mkdocs line of the Makefile's ``docs`` target, as written."""
    text = (ROOT / "Makefile").read_text(encoding="utf-8")
    target = re.search(r"^docs:[^\n]*\n((?:\t[^\n]*\n?)+)", text, re.M)
    assert target, "the Makefile has no docs target"
    lines = [line.strip() for line in target.group(1).splitlines()]
    builds = [line for line in lines if re.search(r"\bmkdocs\b", line)]
    assert len(builds) == 1, lines
    return builds[0]


def runnable(line: str) -> str:
    """``line`` with the Makefile's variables it uses replaced (the interpreter: this one)."""
    known = {"PY": sys.executable}

    def value(m):
        assert m.group(1) in known, f"the docs target uses $({m.group(1)}), unknown here"
        return shlex.quote(known[m.group(1)])
    return re.sub(r"\$\((\w+)\)", value, line)


def build(tmp_path: Path, page: str, plugins=()) -> subprocess.CompletedProcess:
    (tmp_path / "docs").mkdir(exist_ok=True)
    (tmp_path / "docs" / "index.md").write_text(page, encoding="utf-8")
    (tmp_path / "docs" / "other.md").write_text("# Other\n", encoding="utf-8")
    config = "site_name: check\nnav:\n  - index.md\n  - other.md\n"
    if plugins:
        config += "plugins:\n" + "".join(f"  - {p}\n" for p in plugins)
    (tmp_path / "mkdocs.yml").write_text(config, encoding="utf-8")
    return subprocess.run(runnable(docs_build_command()), shell=True, cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)


def test_the_docs_target_builds_strictly():
    line = docs_build_command()
    assert "--strict" in shlex.split(line) or "-s" in shlex.split(line), line


@pytest.mark.parametrize("page, plugins, warning", [
    ("# Home\n\nSee [the other page](missing.md).\n", (), "missing.md"),
    # An unresolved cross-reference, as a units bracket after an index renders:
    # "xyz[0..2] [rad/s]" is the reference link [0..2][rad/s].
    ("# Home\n\nThe rates xyz[0..2] [rad/s].\n", ("autorefs",), "rad/s"),
], ids=["broken-link", "unresolved-cross-reference"])
def test_a_warning_fails_the_docs_build(tmp_path, page, plugins, warning):
    good = build(tmp_path, "# Home\n\nSee [the other page](other.md).\n", plugins)
    assert good.returncode == 0, good.stdout + good.stderr
    bad = build(tmp_path, page, plugins)
    assert bad.returncode != 0, ("a warning did not fail the docs build:\n"
                                 + bad.stdout + bad.stderr)
    assert warning in bad.stdout + bad.stderr
