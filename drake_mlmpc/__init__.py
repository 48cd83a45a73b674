"""drake-mlmpc: meta-learning augmented MPC for disturbance-aware quadrotor flight, on Drake.

Modules:
    params: frozen parameter dataclasses with units.
    dynamics: the one shared dynamics module (rotation, Euler-rate map, full and
        reduced models, Jacobians, batched RK4).
    disturbances: the simulated wind and ground-effect truth.
    references: figure-8 and moving-platform trajectories as data.
    planning: the planner's MathematicalProgram and the Plan.
    systems: the LeafSystems; diagrams: the wired configurations.
    scenarios, simulation, experiments: runs as data, and their scoring.
"""

__version__ = "0.1.0"
