"""drake-mlmpc: meta-learning augmented MPC for disturbance-aware quadrotor flight, on Drake.

The package is a house of wings, each a subpackage that owns one role
(docs/architecture.md; a wing imports only the wings below it):

    core       registry, files, progress            the foundations
    model      params, dynamics, adaptation, forces, turbulence, trajectories, obstacles
    learning   phi, D_meta, DAIML                   ccm      Problem 1, the metric, bounds
    planner    Problem 2, SQP/RTI, back ends        tube     heuristic and calibrated tubes
    flightlogs PX4 / CSV logs as D_meta             systems  the LeafSystems
    scenario   Scenario, presets, files, truths, experiments
    diagrams   the wired configurations
    flight     configurations, simulate, metrics, build and fly
    report     tables, time series, plots, replay, the paper's comparison, glossary
    campaign   Monte-Carlo campaigns, tube calibration campaigns
    cli        the command line

One flight, through the wings:

    scenario ─► flight.runner.build ─► diagrams (systems: plant ◄ truth, estimator,
    CBAC ◄ planner ◄ tube) ─► flight.simulation.simulate ─► flight.metrics ─► report

Names moved since 0.4 still import from their old places, with a DeprecationWarning that
names the new one (:mod:`drake_mlmpc.core.moved`).
"""

__version__ = "0.13.0"

from .core.moved import install as _install_moved

_install_moved()
