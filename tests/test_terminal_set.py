"""The terminal set X_goal of eq. ocp_goal: a box around the reference's final knot,
honoured by both back ends, on by default only for the landings."""

import math

import numpy as np
import pytest

from drake_mlmpc.model.params import MpcParams, QuadrotorParams
from drake_mlmpc.planner.problem import MpcProblem
from drake_mlmpc.scenario.scenario import figure8, landing_on, obstacle_course
from drake_mlmpc.planner.sqp import SqpSolver


def _solvers(mpc):
    return (("ipopt", MpcProblem(QuadrotorParams(), mpc)),
            ("sqp", SqpSolver(MpcProblem(QuadrotorParams(), mpc), 10)))


def test_both_back_ends_keep_the_final_knot_in_the_box():
    """A reference moving off at 1.5 m/s: the free plan ends ~1.2 mm and ~2.3 mm/s off it;
    with a 0.5 mm (0.5 mm/s) box both back ends end inside, and off-box they do not."""
    x0 = np.zeros(9)
    x0[2] = 1.0
    tol = 5e-4
    for boxed in (False, True):
        mpc = MpcParams(terminal_position_tolerance=tol if boxed else math.inf,
                        terminal_velocity_tolerance=tol if boxed else math.inf)
        ref = np.tile(x0, (mpc.horizon + 1, 1))
        ref[:, 0] = np.linspace(0.0, 3.0, mpc.horizon + 1)
        ref[:, 3] = 1.5
        for name, solver in _solvers(mpc):
            X, U, info = solver.solve(x0, ref)
            assert info.success, (name, info.status)
            off = np.abs(X[-1, 0:6] - ref[-1, 0:6])
            if boxed:
                assert np.all(off <= tol + 1e-5), (name, off)
            else:
                assert off.max() > 2 * tol, (name, off)


def test_terminal_set_is_on_for_the_landings_only():
    for sc in (landing_on("ground"), landing_on("platform")):
        assert sc.mpc.terminal_position_tolerance == 0.05
        assert sc.mpc.terminal_velocity_tolerance == 0.1
    for sc in (figure8(12.0), obstacle_course(12.0)):
        assert math.isinf(sc.mpc.terminal_position_tolerance)
        assert math.isinf(sc.mpc.terminal_velocity_tolerance)


def test_bad_terminal_tolerance_names_the_field():
    with pytest.raises(ValueError, match="terminal_position_tolerance"):
        MpcParams(terminal_position_tolerance=0.0)
    with pytest.raises(ValueError, match="terminal_velocity_tolerance"):
        MpcParams(terminal_velocity_tolerance=-1.0)
    with pytest.raises(ValueError, match="tube must be"):
        MpcParams(tube="tight")
