"""Tests of the QuadrotorPlant LeafSystem and of parameter validation."""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.systems.analysis import Simulator

from drake_mlmpc.model.dynamics import full_dynamics, full_dynamics_jacobian
from drake_mlmpc.model.params import MpcParams, QuadrotorParams, WindProfile
from drake_mlmpc.scenario.scenario import Scenario
from drake_mlmpc.systems.plant import QuadrotorPlant

PARAMS = QuadrotorParams()


def _random_state(rng):
    x = np.empty(12)
    x[0:3] = rng.normal(size=3)
    x[3:6] = rng.normal(size=3)
    x[6:9] = rng.uniform(-0.8, 0.8, size=3)
    x[9:12] = rng.normal(scale=1.0, size=3)
    return x


def _plant_context(plant, x, u, f_dist=None):
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context, x)
    plant.GetInputPort("thrust_torque").FixValue(context, np.asarray(u, dtype=float))
    if f_dist is not None:
        plant.GetInputPort("disturbance_force").FixValue(context, np.asarray(f_dist, dtype=float))
    return context


def _derivatives(plant, context):
    return plant.EvalTimeDerivatives(context).CopyToVector()


def test_ports_and_sizes():
    plant = QuadrotorPlant(PARAMS)
    assert plant.num_input_ports() == 2
    assert plant.num_output_ports() == 1
    assert plant.GetInputPort("thrust_torque").size() == 4
    assert plant.GetInputPort("disturbance_force").size() == 3
    assert plant.GetOutputPort("state").size() == 12
    assert plant.CreateDefaultContext().num_continuous_states() == 12
    assert plant.params is PARAMS


def test_derivatives_equal_full_dynamics():
    rng = np.random.default_rng(0)
    params = QuadrotorParams(mass=1.4, inertia=(0.01, 0.012, 0.02))
    plant = QuadrotorPlant(params)
    for _ in range(8):
        x = _random_state(rng)
        u = np.concatenate([[rng.uniform(2.0, 20.0)], rng.normal(scale=0.3, size=3)])
        f = rng.normal(size=3)
        context = _plant_context(plant, x, u, f)
        assert_allclose(_derivatives(plant, context), full_dynamics(x, u, f, params),
                        rtol=1e-12, atol=1e-12)


def test_state_output_is_state():
    rng = np.random.default_rng(1)
    plant = QuadrotorPlant(PARAMS)
    x = _random_state(rng)
    context = _plant_context(plant, x, [9.81, 0, 0, 0])
    assert_allclose(plant.GetOutputPort("state").Eval(context), x, rtol=0, atol=0)


@pytest.mark.parametrize("seed", [2, 3])
def test_derivatives_consistent_with_simulation(seed):
    """Simulating the plant alone for a short dt reproduces its Taylor expansion.

    (x(dt) - x(0)) / dt = f + dt/2 * A f + O(dt^2), where A is the state
    Jacobian at x(0); so the first-order residual shrinks linearly with dt and
    the second-order one quadratically.
    """
    rng = np.random.default_rng(seed)
    plant = QuadrotorPlant(PARAMS)
    x0 = _random_state(rng)
    u = np.array([12.0, 0.05, -0.03, 0.01])
    f = rng.normal(size=3)
    xdot = full_dynamics(x0, u, f, PARAMS)
    A, _, _ = full_dynamics_jacobian(x0, u, f, PARAMS)
    first, second = [], []
    for dt in (1e-2, 1e-3):
        context = _plant_context(plant, x0, u, f)
        simulator = Simulator(plant, context)
        integrator = simulator.get_mutable_integrator()
        integrator.set_target_accuracy(1e-12)
        integrator.set_maximum_step_size(dt / 10)
        simulator.Initialize()
        simulator.AdvanceTo(dt)
        x1 = context.get_continuous_state_vector().CopyToVector()
        quotient = (x1 - x0) / dt
        first.append(np.linalg.norm(quotient - xdot))
        second.append(np.linalg.norm(quotient - xdot - 0.5 * dt * A @ xdot))
        assert_allclose(quotient, xdot, rtol=0, atol=5.0 * dt * max(1.0, np.linalg.norm(A @ xdot)))
    # Residual of the first-order expansion is O(dt): ~10x smaller for 10x smaller dt.
    assert 5.0 < first[0] / first[1] < 20.0
    # Second-order expansion is an order of magnitude better than the first.
    assert second[0] < 0.1 * first[0]
    assert second[1] < 0.1 * first[1]
    # ... and its own residual is O(dt^2).
    assert 40.0 < second[0] / second[1] < 250.0


def test_unconnected_disturbance_reads_as_zero():
    rng = np.random.default_rng(4)
    plant = QuadrotorPlant(PARAMS)
    x = _random_state(rng)
    u = np.array([10.0, 0.1, 0.0, -0.1])
    d_unfixed = _derivatives(plant, _plant_context(plant, x, u))
    d_zero = _derivatives(plant, _plant_context(plant, x, u, np.zeros(3)))
    f = np.array([0.5, -1.0, 2.0])
    d_force = _derivatives(plant, _plant_context(plant, x, u, f))
    assert_allclose(d_unfixed, d_zero, rtol=0, atol=0)
    assert not np.allclose(d_force, d_zero)
    assert_allclose(d_force[3:6] - d_zero[3:6], f / PARAMS.mass, atol=1e-12)
    assert_allclose(np.delete(d_force - d_zero, [3, 4, 5]), 0.0, atol=0)


def test_no_direct_feedthrough():
    plant = QuadrotorPlant(PARAMS)
    out = plant.GetOutputPort("state").get_index()
    for name in ("thrust_torque", "disturbance_force"):
        port = plant.GetInputPort(name).get_index()
        assert plant.HasDirectFeedthrough(int(port), int(out)) is False
    assert plant.HasAnyDirectFeedthrough() is False


def test_hover_equilibrium_through_plant():
    plant = QuadrotorPlant(PARAMS)
    x = np.zeros(12)
    x[0:3] = [1.0, 2.0, 3.0]
    x[8] = 0.7  # yaw does not matter for hover
    u = [PARAMS.mass * PARAMS.gravity, 0.0, 0.0, 0.0]
    assert_allclose(_derivatives(plant, _plant_context(plant, x, u)), np.zeros(12),
                    rtol=0, atol=1e-12)
    assert_allclose(_derivatives(plant, _plant_context(plant, x, u, np.zeros(3))), np.zeros(12),
                    rtol=0, atol=1e-12)
    # Without thrust the vehicle falls at g.
    d = _derivatives(plant, _plant_context(plant, x, [0.0, 0, 0, 0]))
    assert_allclose(d[5], -PARAMS.gravity, rtol=1e-14)


# --------------------------------------------------------------------------- bad input


def test_set_initial_state_rejects_wrong_size():
    plant = QuadrotorPlant(PARAMS)
    context = plant.CreateDefaultContext()
    with pytest.raises(ValueError) as info:
        plant.set_initial_state(context, np.zeros(11))
    assert "11" in str(info.value)


def test_set_initial_state_rejects_nan():
    plant = QuadrotorPlant(PARAMS)
    context = plant.CreateDefaultContext()
    x = np.zeros(12)
    x[4] = np.nan
    with pytest.raises(ValueError) as info:
        plant.set_initial_state(context, x)
    assert "nan" in str(info.value).lower()
    # The context was left untouched.
    assert_allclose(context.get_continuous_state_vector().CopyToVector(), np.zeros(12))


def test_plant_rejects_wrong_params_type():
    with pytest.raises(TypeError):
        QuadrotorPlant({"mass": 1.0})


def test_quadrotor_params_rejects_negative_mass():
    with pytest.raises(ValueError) as info:
        QuadrotorParams(mass=-1.0)
    assert "mass" in str(info.value)
    assert "-1.0" in str(info.value)


def test_quadrotor_params_rejects_bad_inertia():
    with pytest.raises(ValueError, match="inertia"):
        QuadrotorParams(inertia=(1.0, -0.1, 1.0))
    with pytest.raises(ValueError, match="inertia"):
        QuadrotorParams(inertia=((1.0, 0.2, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))
    # A valid symmetric full inertia is accepted and stored as 3x3.
    J = ((1.0, 0.2, 0.0), (0.2, 1.0, 0.0), (0.0, 0.0, 1.0))
    assert_allclose(QuadrotorParams(inertia=J).inertia_matrix, np.array(J))
    assert_allclose(QuadrotorParams(inertia=(1.0, 2.0, 3.0)).inertia_matrix, np.diag([1.0, 2, 3]))


def test_scenario_rejects_bad_initial_state():
    with pytest.raises(ValueError):
        Scenario(initial_state=(0.0,) * 11)
    with pytest.raises(ValueError) as info:
        Scenario(initial_state=(float("nan"),) + (0.0,) * 11)
    assert "nan" in str(info.value).lower()
    s = Scenario(initial_state=(1.0,) + (0.0,) * 11)
    assert_allclose(s.start_state(), np.r_[1.0, np.zeros(11)])


def test_wind_profile_rejects_unknown_kind():
    with pytest.raises(ValueError, match="tornado"):
        WindProfile(kind="tornado")


def test_mpc_params_rejects_zero_horizon():
    with pytest.raises(ValueError, match="horizon"):
        MpcParams(horizon=0)
    assert MpcParams(horizon=1).horizon == 1
