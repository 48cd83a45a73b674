"""The public API's promise: every name docs/api.md shows imports, and every name that moved
still imports from its old place with a DeprecationWarning naming the new one."""

import importlib
import re
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import pytest

from drake_mlmpc.core import moved

ROOT = Path(__file__).resolve().parents[1]
API = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
MODULES = re.findall(r"^::: (\S+)", API, re.M)
NAMES = re.findall(r"`(drake_mlmpc\.[A-Za-z0-9_.]+)`", API)


def resolve(dotted: str):
    module, _, attr = dotted.rpartition(".")
    try:
        return importlib.import_module(dotted)
    except ImportError:
        return getattr(importlib.import_module(module), attr)


@pytest.mark.parametrize("module", MODULES)
def test_every_documented_module_imports_and_has_a_docstring(module):
    assert (importlib.import_module(module).__doc__ or "").strip(), f"{module} has no docstring"


@pytest.mark.parametrize("name", NAMES)
def test_every_documented_name_imports(name):
    assert resolve(name) is not None


def test_every_wing_and_every_module_is_on_the_api_page():
    found = {".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
             for p in (ROOT / "drake_mlmpc").rglob("*.py")}
    missing = sorted(m for m in found - set(MODULES) if m not in ("drake_mlmpc",
                                                                  "drake_mlmpc.cli"))
    assert not missing, f"modules docs/api.md does not show: {missing}"


def _old_names():
    for old in sorted(set(moved.NAMES) | set(moved.REPLACED)):
        yield old
    for old_module in sorted(moved.MODULES):
        yield old_module


@pytest.mark.parametrize("old", list(_old_names()))
def test_every_old_name_warns_and_gives_the_new_object(old):
    full = f"drake_mlmpc.{old}"
    if old in moved.MODULES:  # a module moved whole: one of its names, through the alias
        new = importlib.import_module(f"drake_mlmpc.{moved.MODULES[old]}")
        name = next(n for n in sorted(vars(new)) if not n.startswith("_")
                    and getattr(getattr(new, n), "__module__", None) == new.__name__)
        module, attr, expected = full, name, getattr(new, name)
        place = f"{new.__name__}.{name}"
    else:
        module, _, attr = full.rpartition(".")
        new = moved.NAMES.get(old) or moved.REPLACED[old][0]
        place = f"drake_mlmpc.{new}"
        expected = resolve(place) if old in moved.NAMES else None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = getattr(importlib.import_module(module), attr)
    messages = [str(w.message) for w in caught if w.category is DeprecationWarning]
    assert any(place in m for m in messages), (old, messages)
    if expected is not None:
        assert value is expected
    else:
        assert value is not None


@pytest.mark.parametrize("old", sorted(moved.REMOVED))
def test_a_removed_name_says_what_to_use(old):
    module, _, attr = f"drake_mlmpc.{old}".rpartition(".")
    with pytest.raises(AttributeError, match="removed in"):
        getattr(importlib.import_module(module), attr)


def test_an_unknown_name_of_an_old_module_is_an_attribute_error():
    import drake_mlmpc.runner as runner
    with pytest.raises(AttributeError, match="no_such_name"):
        runner.no_such_name  # noqa: B018


def test_a_script_written_against_0_4_runs_with_warnings_naming_the_new_places(tmp_path):
    """0.4's runner.with_backend, runner.experiment_scenarios and runner.run_metrics."""
    script = tmp_path / "old_script.py"
    script.write_text(textwrap.dedent("""
        from drake_mlmpc import runner
        scenario = runner.experiment_scenarios("figure8", "rti", 0.5)[0]
        scenario = runner.with_backend(scenario, "ipopt", 0.3)
        print(scenario.mpc.backend, scenario.duration, runner.run_metrics.__name__)
    """))
    out = subprocess.run([sys.executable, "-W", "always::DeprecationWarning", str(script)],
                         capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["ipopt", "0.3", "run_metrics"]
    for old, new in (("runner.experiment_scenarios", "scenario.experiments.experiment_scenarios"),
                     ("runner.with_backend", "planner.backends.with_backend"),
                     ("runner.run_metrics", "flight.metrics.run_metrics")):
        assert (f"drake_mlmpc.{old} moved to drake_mlmpc.{new}" in out.stderr), out.stderr
