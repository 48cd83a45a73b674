"""drake-mlmpc: meta-learning augmented MPC for disturbance-aware quadrotor flight, on Drake.

The package is built in layers (docs/architecture.md lists them; a module imports only its
own layer and those below):

    foundations: params (dataclasses with units), registry, outputs, npzfile, progress,
        turbulence, glossary.
    models: dynamics (the one shared dynamics module), adaptation, disturbances,
        references, obstacles, learning (phi, DAIML), ccm (Problem 1, bounds), conformal.
    planner: planning (Problem 2 as a MathematicalProgram), sqp, backends.
    scenarios: a run as data.
    systems: the LeafSystems; truths and diagrams: the disturbance truths, the wired
        configurations.
    flying: artefacts, configurations (the registry of named configurations), simulation,
        metrics, runner (build, fly), scenario_files, experiments, reports, timeseries,
        plots, replay, datagen (the D_meta flights behind `drake-mlmpc train`).
    campaigns: campaign (Monte-Carlo campaigns), tubes (calibrating and testing tubes).
    front ends: cli, benchmarking.
"""

__version__ = "0.9.0"
