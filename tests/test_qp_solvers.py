"""``benchmarks/qp_solvers.py`` records the QPs the planner solved faithfully: solved again
from the record, each gives the planner's own plan, so the other solvers are timed on the
very same problems; the condensed QP, replayed from the recorded calls, gives the same
plans."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import qp_solvers  # noqa: E402


def test_recorded_instances_give_back_the_planners_plans():
    recorded, built = qp_solvers.record_instances(0.2)
    instances = [i for i in recorded if i["z"] is not None]
    assert len(instances) >= 10
    condensed = qp_solvers.condensed_solver(built)
    for inst in instances[:5]:
        np.testing.assert_allclose(qp_solvers.solve_osqp(inst), inst["z"], atol=1e-6)
        reference = qp_solvers._clarabel(inst, 1e-10)
        assert np.max(np.abs(reference - inst["z"])) < 1e-6
        z = qp_solvers.solve_condensed(inst, condensed)
        assert np.max(np.abs(z - inst["z"])) < 1e-6
        assert qp_solvers._violation(inst, z) < 1e-9
    pytest.importorskip("piqp")
    assert np.max(np.abs(qp_solvers.solve_piqp(instances[0]) - instances[0]["z"])) < 1e-6
