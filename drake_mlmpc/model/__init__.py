"""The models, pure numpy: what the vehicle and its world are, shared by every wing above.

- :mod:`~drake_mlmpc.model.params`: every parameter dataclass, frozen, with units.
- :mod:`~drake_mlmpc.model.dynamics`: the one dynamics module (rotation, Euler rates, the
  full and reduced models and their Jacobians) of the plant, the planner, the CCM
  synthesis and the tests.
- :mod:`~drake_mlmpc.model.adaptation`: the online adaptation law (Theorem 1, discrete).
- :mod:`~drake_mlmpc.model.forces`: the simulated force laws (drag, ground effect, wind).
- :mod:`~drake_mlmpc.model.turbulence`: Dryden turbulence.
- :mod:`~drake_mlmpc.model.trajectories`: the reference trajectories x_r(t) as data.
- :mod:`~drake_mlmpc.model.obstacles`: obstacles, their clearance from the body, contact.
- :mod:`~drake_mlmpc.model.actuators`: the realistic vehicle's mixer, rotor lag and the
  accelerometer's specific force.

The learned basis phi lives in :mod:`drake_mlmpc.learning`; the contraction metric in
:mod:`drake_mlmpc.ccm`.
"""
