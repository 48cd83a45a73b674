"""``benchmarks/qp_solvers.py`` records the QPs the planner solved faithfully: solved again
from the record, each gives the planner's own plan, so the other solvers are timed on the
very same problems."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import qp_solvers  # noqa: E402


def test_recorded_instances_give_back_the_planners_plans():
    instances = [i for i in qp_solvers.record_instances(0.2) if i["z"] is not None]
    assert len(instances) >= 10
    for inst in instances[:5]:
        np.testing.assert_allclose(qp_solvers.solve_osqp(inst), inst["z"], atol=1e-6)
        reference = qp_solvers._clarabel(inst, 1e-10)
        assert np.max(np.abs(reference - inst["z"])) < 1e-6
    pytest.importorskip("piqp")
    assert np.max(np.abs(qp_solvers.solve_piqp(instances[0]) - instances[0]["z"])) < 1e-6
