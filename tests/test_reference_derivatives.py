"""The references' acceleration and jerk: each trajectory's against finite differences of its
own velocity and acceleration, and the reference systems' ports giving them."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_mlmpc.model.trajectories import Figure8, PlatformMotion, Transit, random_sum_of_sines
from drake_mlmpc.systems.references import Figure8Reference, MovingPlatform, ReferenceSource

TRAJECTORIES = {
    "figure8": Figure8(),
    "platform": PlatformMotion(heave_amplitude=0.1, heave_frequency=0.4),
    "transit": Transit(),
    "sum-of-sines": random_sum_of_sines(np.random.default_rng(3), 0.3, 1.5, 10.0),
}


@pytest.mark.parametrize("name", list(TRAJECTORIES))
def test_acceleration_and_jerk_are_the_derivatives_of_velocity_and_acceleration(name):
    trajectory = TRAJECTORIES[name]
    # Away from the platform's end of descent (a kink in p at 4.75 s, not a force).
    t = np.concatenate([np.linspace(0.3, 4.6, 25), np.linspace(4.9, 7.7, 25)])
    h = 1e-5
    d = trajectory.derivatives(t)
    velocity_fd = (trajectory.sample(t + h)[:, 3:6] - trajectory.sample(t - h)[:, 3:6]) / (2 * h)
    jerk_fd = (trajectory.derivatives(t + h)[:, 0:3]
               - trajectory.derivatives(t - h)[:, 0:3]) / (2 * h)
    assert np.abs(d[:, 0:3] - velocity_fd).max() < 1e-7
    assert np.abs(d[:, 3:6] - jerk_fd).max() < 1e-7
    assert np.abs(d).max() > 1e-2  # something moves: the test could fail


class _NoDerivatives:
    def sample(self, times):
        return Figure8().sample(times)


@pytest.mark.parametrize("system, trajectory", [
    (Figure8Reference(TRAJECTORIES["figure8"]), TRAJECTORIES["figure8"]),
    (MovingPlatform(TRAJECTORIES["platform"]), TRAJECTORIES["platform"]),
    (ReferenceSource(TRAJECTORIES["transit"]), TRAJECTORIES["transit"]),
    (ReferenceSource(_NoDerivatives()), None),
])
def test_the_reference_ports_give_acceleration_and_jerk(system, trajectory):
    builder = DiagramBuilder()
    builder.AddSystem(system)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetTime(1.3)
    sub = system.GetMyContextFromRoot(context)
    a = system.GetOutputPort("acceleration").Eval(sub)
    j = system.GetOutputPort("jerk").Eval(sub)
    if trajectory is None:  # a trajectory without derivatives: NaN, never a made-up zero
        assert np.all(np.isnan(a)) and np.all(np.isnan(j))
    else:
        expected = trajectory.derivatives(1.3)[0]
        np.testing.assert_array_equal(np.concatenate([a, j]), expected)
