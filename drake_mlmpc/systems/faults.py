"""Fault injection and fault counting: a noisy state sensor and a sample counter."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..model.params import FaultParams


def sensor_noise(faults: FaultParams, step: int) -> np.ndarray:
    """The measurement noise (12) held over sample ``step``: a deterministic function of
    (seed, step), so that a run is reproducible and independent of evaluation order."""
    rng = np.random.default_rng((int(faults.seed), int(step)))
    return faults.noise_std() * rng.standard_normal(12)


class StateSensor(LeafSystem):
    """The measured state: the true state plus Gaussian noise held over each period.

    .. pydrake_system::

        name: StateSensor
        input_ports:
        - state
        output_ports:
        - measured_state

    Ports:
        state (12): the plant's true state.
        measured_state (12): state + n_k, n_k ~ N(0, diag(std^2)) drawn from
            (seed, k) for t in [k T, (k + 1) T), T = ``faults.noise_period``.

    The sample n_k is discrete state, drawn by a periodic update at k T.
    """

    def __init__(self, faults: FaultParams):
        super().__init__()
        if not isinstance(faults, FaultParams):
            raise TypeError(f"faults must be FaultParams, got {type(faults).__name__}")
        self._faults = faults
        self._state = self.DeclareVectorInputPort("state", 12)
        self._noise = self.DeclareDiscreteState(sensor_noise(faults, 0))
        self.DeclarePeriodicDiscreteUpdateEvent(faults.noise_period, 0.0, self._draw)
        self.DeclareVectorOutputPort("measured_state", 12, self._calc,
                                     prerequisites_of_calc={self.xd_ticket(),
                                                            self._state.ticket()})

    def _draw(self, context, values) -> None:
        step = round(context.get_time() / self._faults.noise_period)
        values.get_mutable_vector(0).SetFromVector(sensor_noise(self._faults, step))

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._state.Eval(context)
                             + context.get_discrete_state(0).get_value())


class SampleCounter(LeafSystem):
    """Counts the periodic samples at which its input flag is raised (> 0.5).

    .. pydrake_system::

        name: SampleCounter
        input_ports:
        - flag
        output_ports:
        - count

    Ports:
        flag (1): e.g. the attitude loop's ``saturated``; unconnected reads as 0.
        count (1): samples (every ``period``) with the flag raised so far.
    """

    def __init__(self, period: float = 0.01):
        super().__init__()
        if not period > 0:
            raise ValueError(f"period must be positive, got {period!r}")
        self._flag = self.DeclareVectorInputPort("flag", 1)
        self._index = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("count", self._index)

    def _update(self, context, values) -> None:
        raised = self._flag.HasValue(context) and self._flag.Eval(context)[0] > 0.5
        values.get_mutable_vector(0).SetAtIndex(
            0, context.get_discrete_state(0).GetAtIndex(0) + (1.0 if raised else 0.0))
