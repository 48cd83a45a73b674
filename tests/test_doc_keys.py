"""Every YAML snippet the documentation shows is read by the loader of its format, so that a
key the docs show but the loader refuses fails here.

The snippets are the fenced blocks of docs/*.md and README.md that are labelled ``yaml``
(or ``yml``), and unlabelled blocks with a ``preset:`` line; and the YAML examples of the
module docstrings the API page renders for these formats. A snippet is

* a campaign spec when its top level has ``scenarios``, ``configurations`` or ``tube``:
  read by :func:`drake_mlmpc.campaign.spec.expand_campaign` (and, with a ``tube`` block,
  :func:`drake_mlmpc.campaign.tube.tube_block`). A fragment without ``scenarios`` is
  completed with one scenario (``preset: figure8``), so that the keys it shows are read;
* else a scenario file (a mapping or a list of them): read by
  :func:`drake_mlmpc.scenario.files.scenario_from_dict`.

A YAML block that is neither is refused, unless the line before its fence is the marker
``<!-- not checked: REASON -->`` (invisible on the site).

A block whose first line is ``# file: NAME`` is, as the tutorial says, a file the reader
saves; the page's Python files are written to a folder on the path first, so that a truth
named by import path (``truth: {kind: "my_wind:gust"}``) resolves as it does for the reader.
"""

import importlib
import re
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from drake_mlmpc.scenario.files import ScenarioFileError, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]

#: A fenced block: its indentation, its language and its text.
FENCE = re.compile(r"^(?P<indent>[ \t]*)```(?P<lang>[^\s`]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```",
                   re.S | re.M)
#: The marker of a YAML block that is no scenario file and no campaign spec.
SKIP = re.compile(r"<!--\s*not checked:\s*\S.*?-->\s*$")
#: Top-level keys that make a snippet a campaign spec (none is a field of Scenario).
CAMPAIGN_KEYS = {"scenarios", "configurations", "tube"}
#: The modules whose docstrings show a scenario file, a campaign spec or a tube block.
DOCSTRING_MODULES = ("drake_mlmpc.scenario.files", "drake_mlmpc.campaign",
                     "drake_mlmpc.campaign.tube")


def pages():
    return sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]


def fenced_blocks(text):
    """(line number, language, body, marked) of each fenced block of a Markdown text."""
    for m in FENCE.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        before = text[:m.start()].rstrip("\n").rsplit("\n", 1)[-1]
        indent = m.group("indent")
        body = "\n".join(row[len(indent):] if row.startswith(indent) else row
                         for row in m.group("body").split("\n"))
        yield line, m.group("lang").lower(), body, bool(SKIP.search(before))


def is_yaml_snippet(lang, body):
    return lang in ("yaml", "yml") or (lang == "" and re.search(
        r"^\s*(-\s*)?\{?\s*preset:", body, re.M) is not None)


def doc_snippets():
    """(where, body, marked) of every YAML snippet of the pages."""
    for page in pages():
        for line, lang, body, marked in fenced_blocks(page.read_text(encoding="utf-8")):
            if is_yaml_snippet(lang, body):
                yield f"{page.relative_to(ROOT)}:{line}", body, marked


def docstring_snippets(module_name):
    """The YAML literal blocks (``::`` and an indented block) of a module's docstring."""
    doc = importlib.import_module(module_name).__doc__ or ""
    lines = doc.split("\n")
    for i, row in enumerate(lines):
        if not row.rstrip().endswith("::"):
            continue
        block = []
        for nxt in lines[i + 1:]:
            if nxt.strip() and not nxt.startswith((" ", "\t")):
                break
            block.append(nxt)
        body = textwrap.dedent("\n".join(block).strip("\n"))
        try:
            data = yaml.safe_load(body)
        except yaml.YAMLError:
            continue
        if isinstance(data, (dict, list)):
            yield f"{module_name} (docstring)", body


def page_files(page_text):
    """{file name: text} of a page's ``# file: NAME.py`` blocks."""
    files = {}
    for _, lang, body, _ in fenced_blocks(page_text):
        first = body.split("\n", 1)[0]
        if lang == "python" and first.startswith("# file: "):
            files[first[len("# file: "):].strip()] = body
    return files


def check_snippet(where, body):
    """Reads ``body`` with the loader of its format; raises what that loader raises."""
    data = yaml.safe_load(body)
    if isinstance(data, dict) and CAMPAIGN_KEYS & set(data):
        from drake_mlmpc.campaign.spec import expand_campaign
        from drake_mlmpc.campaign.tube import FIXED_POINT_KEYS, tube_block
        spec = dict(data)
        spec.setdefault("scenarios", [{"preset": "figure8"}])
        if "tube" in spec:
            block = tube_block(spec, where)
            unknown = set(block.get("fixed_point") or {}) - set(FIXED_POINT_KEYS)
            assert not unknown, f"{where}: tube.fixed_point: unknown keys {sorted(unknown)}"
        runs = expand_campaign(spec)
        assert runs, where
        return "campaign"
    if isinstance(data, list) and data:
        for i, item in enumerate(data):
            scenario_from_dict(item, f"{where}[{i}]")
        return "scenario"
    if isinstance(data, dict):
        scenario_from_dict(data, where)
        return "scenario"
    raise AssertionError(f"{where}: a YAML block that is neither a scenario file nor a "
                         f"campaign spec; mark it <!-- not checked: REASON --> on the line "
                         f"before its fence")


@pytest.fixture
def page_modules(tmp_path, monkeypatch):
    """Writes every page's ``# file: NAME.py`` blocks to a folder on sys.path; forgets the
    modules imported from it afterwards."""
    names = []
    for page in pages():
        for name, text in page_files(page.read_text(encoding="utf-8")).items():
            (tmp_path / name).write_text(text, encoding="utf-8")
            names.append(Path(name).stem)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for name in names:
        sys.modules.pop(name, None)


def test_the_docs_show_scenario_files_and_campaign_specs():
    """The recognition finds what the pages are known to show (so that a change of the
    pattern cannot make the check below vacuous)."""
    snippets = list(doc_snippets())
    wheres = " ".join(w for w, _, _ in snippets)
    assert "docs/library.md" in wheres and "docs/campaigns.md" in wheres
    assert "docs/tube.md" in wheres and "docs/tutorial.md" in wheres
    bodies = "\n".join(b for _, b, _ in snippets)
    for shown in ("preset: pillar", "obstacles:", "collision_radius", "configurations:"):
        assert shown in bodies, shown


def test_every_yaml_snippet_of_the_docs_loads(page_modules):
    kinds = []
    failures = []
    for where, body, marked in doc_snippets():
        if marked:
            continue
        try:
            kinds.append(check_snippet(where, body))
        except (ScenarioFileError, ValueError, TypeError, AssertionError) as err:
            failures.append(str(err) if str(err).startswith(where) else f"{where}: {err}")
    assert not failures, "\n".join(failures)
    assert "scenario" in kinds and "campaign" in kinds


@pytest.mark.parametrize("module_name", DOCSTRING_MODULES)
def test_the_yaml_examples_of_the_api_docstrings_load(module_name):
    snippets = list(docstring_snippets(module_name))
    assert snippets, f"{module_name}: no YAML example found in its docstring"
    for where, body in snippets:
        check_snippet(where, body)


def test_a_refused_key_fails_the_check():
    """The check fails on a key the loader refuses, in a scenario file and in a campaign."""
    with pytest.raises(ScenarioFileError, match="body_radius"):
        check_snippet("doc", "preset: pillar\nquadrotor: {body_radius: 0.25}\n")
    with pytest.raises(ValueError, match="sped"):
        check_snippet("doc", "configurations: [ml-mpc]\nscenarios:\n"
                             "  - {preset: figure8, wind: {sped: 3.0}}\n")
    with pytest.raises(AssertionError, match="not checked"):
        check_snippet("doc", "just text\n")


def test_the_skip_marker_and_unlabelled_blocks():
    text = ("Text.\n\n<!-- not checked: an mkdocs config -->\n```yaml\nsite_name: x\n```\n\n"
            "```\npreset: gap\n```\n\n```\nstep  margin\n```\n")
    blocks = list(fenced_blocks(text))
    assert [(lang, marked) for _, lang, _, marked in blocks] == [
        ("yaml", True), ("", False), ("", False)]
    assert [is_yaml_snippet(lang, body) for _, lang, body, _ in blocks] == [True, True, False]


# An obstacle's centre in either spelling: the docs show both.

def test_an_obstacle_centre_may_be_spelt_center():
    one = scenario_from_dict({"preset": "pillar",
                              "obstacles": [{"centre": [0.0, 0.05, 1.0], "radius": 0.2}]})
    other = scenario_from_dict({"preset": "pillar",
                                "obstacles": [{"center": [0.0, 0.05, 1.0], "radius": 0.2}]})
    assert one == other
    assert one.obstacles[0].centre == (0.0, 0.05, 1.0)


def test_both_spellings_of_the_centre_are_refused_naming_both():
    with pytest.raises(ScenarioFileError, match=r"obstacles\[1\].*'centre'.*'center'"):
        scenario_from_dict({"obstacles": [
            {"centre": [0.0, 0.0, 1.0], "radius": 0.2},
            {"centre": [1.0, 0.0, 1.0], "center": [1.0, 0.0, 1.0], "radius": 0.2}]})


def test_a_misspelt_obstacle_key_is_still_refused():
    with pytest.raises(ScenarioFileError, match="unknown key 'centr'"):
        scenario_from_dict({"obstacles": [{"centr": [0.0, 0.0, 1.0], "radius": 0.2}]})
