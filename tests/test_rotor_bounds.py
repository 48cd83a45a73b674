"""The planner knows the rotors: the bounds the vehicle's torque sets on the plan's angular
motion (planner.problem.attitude_authority_bounds) by hand, in every formulation of
Problem 2, binding where they should, and the weak-actuator flight they keep."""

import math
from dataclasses import replace

import numpy as np
import pytest

from drake_mlmpc.flight.runner import fly
from drake_mlmpc.learning.basis import LearnedDisturbance
from drake_mlmpc.model.params import MpcParams, QuadrotorParams, VehicleModel
from drake_mlmpc.planner.problem import MpcProblem, attitude_authority_bounds
from drake_mlmpc.planner.sqp import SqpSolver
from drake_mlmpc.scenario.scenario import figure8

DEFAULT = QuadrotorParams()
#: tests/test_faults.py's saturation vehicle: 12 N of thrust, 0.05 N m of torque.
WEAK = QuadrotorParams(max_thrust=12.0, max_torque=(0.05, 0.05, 0.05))
#: Rotors of 3 N each and no torque clip: the torque is what their headroom gives.
WEAK_ROTORS = QuadrotorParams(max_thrust=12.0)
LEVER = 4 * 0.17 / math.sqrt(2)  # roll torque per newton of every rotor's shift [m]


def test_the_bounds_by_hand():
    # Torque-clipped: dt s tau / J = 0.1 0.5 0.05 / 0.0082 on roll +- pitch, / 0.0149 on
    # yaw; the collective leaves the 4 s tau / lever the plan's torque takes.
    collective, change = attitude_authority_bounds(WEAK, MpcParams())
    np.testing.assert_allclose(change, [0.0025 / 0.0082, 0.0025 / 0.0082, 0.0025 / 0.0149])
    assert collective == pytest.approx(12.0 - 4 * 0.5 * 0.05 / LEVER)
    # Rotor-limited: tau = lever (12 - m g) / 4.
    collective, change = attitude_authority_bounds(WEAK_ROTORS, MpcParams())
    tau = LEVER * (12.0 - 9.81) / 4
    np.testing.assert_allclose(change[0:2], 0.05 * tau / 0.0082)
    assert collective == pytest.approx(12.0 - 4 * 0.5 * tau / LEVER)
    # The default vehicle: 1 N m of its 1.1 the rotors give; 20.84 N of 25.
    collective, change = attitude_authority_bounds(DEFAULT, MpcParams())
    np.testing.assert_allclose(change, [0.05 / 0.0082, 0.05 / 0.0082, 0.01 / 0.0149])
    assert collective == pytest.approx(25.0 - 2.0 / LEVER)


def test_a_bound_the_rate_box_implies_has_no_rows():
    # |d roll_dot +- d pitch_dot| <= 4 max_euler_rate already: 6.1 >= 4 at 1 rad/s.
    _, change = attitude_authority_bounds(DEFAULT, MpcParams(max_euler_rate=1.0))
    assert np.all(np.isinf(change[0:2])) and np.isfinite(change[2])
    D, limit = MpcProblem(DEFAULT, MpcParams(max_euler_rate=1.0)).description.rate_change_rows()
    assert D.shape == (19, 80) and np.allclose(limit, change[2])
    collective, change = attitude_authority_bounds(WEAK, MpcParams(attitude_authority=None))
    assert collective == 12.0 and np.all(np.isinf(change))
    assert MpcProblem(WEAK, MpcParams(attitude_authority=None)).description.rate_change_rows() \
        is None


@pytest.mark.parametrize("share", [0.0, 1.5, -0.1, True, "half"])
def test_a_share_outside_0_1_is_refused(share):
    with pytest.raises(ValueError, match="attitude_authority"):
        MpcParams(attitude_authority=share)


def test_a_share_that_leaves_no_thrust_above_the_weight_is_refused():
    # All of the rotors' headroom for the torque: nothing left to climb with.
    with pytest.raises(ValueError, match="no thrust above the weight"):
        attitude_authority_bounds(WEAK_ROTORS, MpcParams(attitude_authority=1.0))


def _rows(problem, U):
    D, limit = problem.description.rate_change_rows()
    return np.abs(D @ U.ravel()) / limit


def test_every_formulation_keeps_the_rows_and_they_bind(basis):
    """A 2 m step with the torque-clipped vehicle: the plan's angular acceleration is what
    the bounds allow, in Ipopt's program and in the SQP's three QPs; Ipopt and the SQP
    converge to the same plan (measured: 1.2e-3 for OSQP, 1.5e-3 for the condensed QP)."""
    mpc = MpcParams(thrust_weight=0.05)
    problem = MpcProblem(WEAK, mpc, LearnedDisturbance(basis, np.array(basis.a_init),
                                                       np.zeros(6)))
    x0 = np.zeros(9)
    x0[2] = 1.0
    target = x0.copy()
    target[0] += 2.0
    reference = np.tile(target, (mpc.horizon + 1, 1))
    X, U, info = problem.solve(x0, reference)
    assert info.success, info.status
    assert _rows(problem, U).max() == pytest.approx(1.0, abs=1e-6)  # binding, and kept
    assert U[:, 0].max() <= problem.description.input_upper[0] + 1e-6
    for qp in ("osqp", "condensed", "drake"):
        Xs, Us, info_s = SqpSolver(problem, max_iterations=30, qp=qp).solve(x0, reference)
        assert Xs is not None, (qp, info_s.status)
        # OSQP polished and DAQP are exact; Drake's OsqpSolver stops at ADMM's tolerance
        # (rows 0.2 % over their bound, plans 0.24 apart after its 9 QPs, measured).
        exact = qp != "drake"
        assert _rows(problem, Us).max() <= 1.0 + (1e-6 if exact else 5e-3), qp
        assert _rows(problem, Us).max() > 0.99, qp
        if exact:
            np.testing.assert_allclose(Us, U, rtol=0, atol=5e-3)
    # Without the bounds the same plan asks 2.1 times what they allow.
    free = MpcProblem(WEAK, replace(mpc, attitude_authority=None), problem.disturbance)
    _, U_free, _ = free.solve(x0, reference)
    assert _rows(problem, U_free).max() > 2.0


@pytest.mark.slow
@pytest.mark.parametrize("share, kept", [(None, False), (0.5, True)])
def test_the_weak_vehicle_is_kept_only_by_a_planner_that_knows_its_torque(basis, metric,
                                                                          share, kept):
    """The realistic vehicle with rotors of 3 N and a 0.05 N m torque clip, 3 s of the
    figure-8 in 12 m/s, RTI at 50 Hz, no noise, the evaluation's planner weights
    (position 80, rate 0.05): lost without the bounds (4.4 m RMSE), flown to 0.074 m with
    them."""
    mpc = MpcParams(backend="rti", period=0.02, position_weight=(80.0,) * 3,
                    rate_weight=0.05, attitude_authority=share)
    scenario = replace(figure8(12.0, duration=3.0), quadrotor=WEAK, mpc=mpc,
                       vehicle=VehicleModel())
    rmse = fly("ml-mpc", scenario, basis, metric).metrics["rmse"]
    assert (rmse < 0.15) == kept, rmse
