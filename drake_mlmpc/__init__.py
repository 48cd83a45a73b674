"""drake-mlmpc: meta-learning augmented MPC for disturbance-aware quadrotor flight, on Drake.

Modules:
    params: frozen parameter dataclasses with units.
    dynamics: the one shared dynamics module (rotation, Euler-rate map, full and
        reduced models, Jacobians, batched RK4).
    disturbances: the simulated wind and ground-effect truth.
    references: figure-8 and moving-platform trajectories as data.
    planning: the planner's MathematicalProgram and the Plan.
    systems: the LeafSystems; diagrams: the wired configurations.
    configurations: the registry of named configurations.
    scenarios, config: runs as data (dataclasses, YAML files).
    runner, simulation, campaign: flying, scoring and Monte-Carlo campaigns.
    datagen: the D_meta flights and DAIML training behind `drake-mlmpc train`.
"""

__version__ = "0.4.0"
