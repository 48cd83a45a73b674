"""docs/library.md's "Swapping the controller" runs as written (flights shortened to 0.5 s),
and names every field of the BuiltDiagram it documents."""

import dataclasses
import math
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"```python\n(.*?)```", re.S)
#: The flights of the section, and what the test flies instead.
WRITTEN, SHORT = "duration=8.0", "duration=0.5"


def section() -> str:
    text = (ROOT / "docs" / "library.md").read_text(encoding="utf-8")
    start = text.index("## Swapping the controller")
    end = text.find("\n## ", start + 1)
    return text[start:] if end < 0 else text[start:end]


def test_the_section_names_every_field_of_the_built_diagram_and_the_command_layout():
    from drake_mlmpc.diagrams import BuiltDiagram
    from drake_mlmpc.systems.attitude import ATTITUDE_COMMAND_SIZE
    text = section()
    for f in dataclasses.fields(BuiltDiagram):
        assert f"| `{f.name}` |" in text, f.name
    assert f"**`attitude_command` ({ATTITUDE_COMMAND_SIZE})**" in text
    for name in ('"plant"', '"disturbance"', '"planner"', "planner_state", "solver_stats"):
        assert name in text, name


def test_the_sections_code_runs(capsys):
    from drake_mlmpc.flight import configurations
    blocks = BLOCK.findall(section())
    assert len(blocks) == 2 and all(WRITTEN in b for b in blocks)
    namespace = {"__name__": "library_controller"}
    with configurations.REGISTRY.temporarily():
        for i, code in enumerate(blocks):
            exec(compile(code.replace(WRITTEN, SHORT), f"docs/library.md block {i}", "exec"),
                 namespace)
        assert {"my-pd", "pd-on-reference"} <= set(configurations.names())
    assert "my-pd" not in configurations.names()  # the registry as it was
    out = capsys.readouterr().out
    runs = {r.configuration: r for r in namespace["runs"]}
    assert set(runs) == {"nominal", "my-pd"} and "my-pd         figure8_wind12" in out
    for run in runs.values():
        assert run.scenario.duration == 0.5 and math.isfinite(run.metrics["rmse"])
        assert run.metrics["solves"] > 0 and run.result.counters["fallbacks"] == 0
    # The hand-written PD flies the plan about as the shipped one does.
    assert runs["my-pd"].metrics["rmse"] == pytest.approx(runs["nominal"].metrics["rmse"],
                                                          rel=0.2)
    assert "desired_state" in runs["my-pd"].result.signals
    # The stub: a flight with no solve, its solve times not a number.
    stub = namespace["run"]
    assert stub.metrics["solves"] == 0 and stub.metrics["fallbacks"] == 0
    assert math.isnan(stub.metrics["solve_time_median_ms"])
    assert stub.metrics["rmse"] < 0.5 and stub.result.disturbance_source
