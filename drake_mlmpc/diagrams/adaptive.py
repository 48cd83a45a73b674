"""Configurations 2 and 3 of the paper: a planner with the ML-CBAC and the estimator below it."""

from __future__ import annotations

from typing import Optional

from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..planner.problem import MpcProblem
from ..scenario.scenario import Scenario
from ..systems.cbac import Cbac, NominalEquivalentState
from ..systems.mpc import MlMpc, NominalMpc
from .wiring import (BuiltDiagram, DisturbanceFactory, add_estimator, add_loggers, add_reference,
                     add_scenario_vehicle, add_visualization, check_scenario)


def _defaults(scenario, basis, metric, obstacles):
    check_scenario(scenario)
    if basis is None:
        from ..learning import load_shipped_model
        basis = load_shipped_model()
    if metric is None:
        from ..ccm import load_shipped_metric
        metric = load_shipped_metric()
    obstacles = scenario.obstacles if obstacles is None else tuple(obstacles)
    return basis, metric, obstacles


def build_adaptive_configuration(scenario: Scenario, planner, basis, metric, label: str,
                                 meshcat: Optional[Meshcat] = None,
                                 disturbance: Optional[DisturbanceFactory] = None,
                                 tube=None) -> BuiltDiagram:
    """Wires ``planner`` (a NominalMpc or an MlMpc) above the Cbac ("cbac"), with the
    AdaptiveEstimator ("estimator") feeding a_hat to the Cbac (and, for an MlMpc, a_hat
    and P to the planner) and using the plan's desired_state and ``metric`` for its
    tracking term. With ``scenario.cbac.cancellation == "whole"`` (a NominalMpc only), the
    planner plans from the NominalEquivalentState ("nominal_state") of the measured state.
    An MlMpc's plan_adaptation (the coefficients each plan was solved with) feeds the
    Cbac's, for ``cancellation == "residual"``.
    Logs desired_state, adaptation, covariance, control, plan_positions and plan_velocities (and
    tube_margins where a tube inflates obstacles). ``tube``: the planner's tube, recorded in
    the result for scoring."""
    builder = DiagramBuilder()
    reference = add_reference(builder, scenario)
    surface = reference.GetOutputPort("surface_state") if scenario.is_landing else None
    builder.AddSystem(planner)
    planner.set_name("planner")
    vehicle = add_scenario_vehicle(builder, scenario, surface, disturbance)
    measured = vehicle.measured
    learned = isinstance(planner, MlMpc)
    whole = scenario.cbac.cancellation == "whole"
    if whole and learned:
        raise ValueError("cbac.cancellation 'whole' is for a disturbance-unaware planner; "
                         "below the ML-MPC (which predicts phi(x_d) a_hat) use 'residual' or "
                         "'difference'")
    if scenario.cbac.cancellation == "residual" and not learned:
        raise ValueError("cbac.cancellation 'residual' cancels what an ML-MPC's plan did not "
                         "predict; below a disturbance-unaware planner use 'whole'")
    if not whole:
        builder.Connect(measured, planner.GetInputPort("state"))
    builder.Connect(reference.GetOutputPort("reference_horizon"),
                    planner.GetInputPort("reference_horizon"))
    estimator, estimate_logger = add_estimator(
        builder, scenario, basis, vehicle, reference, planner.GetOutputPort("desired_state"),
        metric)
    if whole:
        nominal_state = builder.AddSystem(NominalEquivalentState(basis, scenario.quadrotor))
        nominal_state.set_name("nominal_state")
        builder.Connect(measured, nominal_state.GetInputPort("state"))
        builder.Connect(estimator.GetOutputPort("adaptation"),
                        nominal_state.GetInputPort("adaptation"))
        builder.Connect(vehicle.applied, nominal_state.GetInputPort("thrust_torque"))
        if surface is not None:
            builder.Connect(surface, nominal_state.GetInputPort("surface_state"))
        builder.Connect(nominal_state.GetOutputPort("nominal_state"),
                        planner.GetInputPort("state"))
    if learned:
        builder.Connect(estimator.GetOutputPort("adaptation"), planner.GetInputPort("adaptation"))
        builder.Connect(estimator.GetOutputPort("covariance"), planner.GetInputPort("covariance"))
        if scenario.estimator.models_rate:
            builder.Connect(estimator.GetOutputPort("adaptation_rate"),
                            planner.GetInputPort("adaptation_rate"))
    cbac = builder.AddSystem(Cbac(metric, basis, scenario.quadrotor, scenario.cbac))
    cbac.set_name("cbac")
    builder.Connect(measured, cbac.GetInputPort("state"))
    builder.Connect(planner.GetOutputPort("desired_state"), cbac.GetInputPort("desired_state"))
    builder.Connect(planner.GetOutputPort("desired_input"), cbac.GetInputPort("desired_input"))
    builder.Connect(estimator.GetOutputPort("adaptation"), cbac.GetInputPort("adaptation"))
    if learned:
        builder.Connect(planner.GetOutputPort("plan_adaptation"),
                        cbac.GetInputPort("plan_adaptation"))
    if surface is not None:
        builder.Connect(surface, cbac.GetInputPort("surface_state"))
        if learned:
            builder.Connect(surface, planner.GetInputPort("surface_state"))
    builder.Connect(cbac.GetOutputPort("attitude_command"),
                    vehicle.attitude.GetInputPort("attitude_command"))
    loggers = add_loggers(builder, scenario, vehicle, reference, planner)
    extra = {}
    for name, port in (("desired_state", planner.GetOutputPort("desired_state")),
                       ("adaptation", estimator.GetOutputPort("adaptation")),
                       ("covariance", estimator.GetOutputPort("covariance")),
                       ("control", cbac.GetOutputPort("control"))):
        extra[name] = LogVectorOutput(port, builder, scenario.log_period)
        extra[name].set_name(f"{name}_logger")
    # Every plan's start time, knot positions and velocities, for the tube's scores (see conformal.py).
    for name in ("plan_positions", "plan_velocities"):
        extra[name] = LogVectorOutput(planner.GetOutputPort(name), builder, scenario.mpc.period)
        extra[name].set_name(f"{name}_logger")
    if tube is not None and scenario.obstacles and planner.HasOutputPort("tube_margins"):
        # The tube that inflates the obstacles, at every re-plan (for the plots and exports).
        extra["tube_margins"] = LogVectorOutput(planner.GetOutputPort("tube_margins"), builder,
                                                scenario.mpc.period)
        extra["tube_margins"].set_name("tube_margins_logger")
    if meshcat is not None:
        add_visualization(builder, scenario, meshcat, vehicle.plant, planner, reference)
    diagram = builder.Build()
    diagram.set_name(f"{label}:{scenario.name}")
    return BuiltDiagram(diagram, scenario, *loggers, estimate_logger, extra, tube)


def build_mpc_ml_cbac(scenario: Scenario, meshcat: Optional[Meshcat] = None, basis=None,
                      metric=None, obstacles=None,
                      disturbance: Optional[DisturbanceFactory] = None) -> BuiltDiagram:
    """Configuration 2: reference -> NominalMpc -> Cbac (M from ``metric``, a_hat from the
    estimator) -> geometric attitude loop -> plant. The Cbac cancels what
    ``scenario.cbac.cancellation`` says: "whole" is the registry's ``ml-cbac``
    (Neural-Fly-like), "difference" (the default of CbacParams) its ``ml-cbac-diff``. ``basis``/``metric`` default to the
    shipped model and metric; ``obstacles`` (default: the scenario's) are kept out of the
    plan without inflation (the nominal planner has no tube); ``disturbance`` as in
    :func:`~drake_mlmpc.diagrams.build_nominal_mpc`. Systems are named as in
    :func:`build_adaptive_configuration`."""
    basis, metric, obstacles = _defaults(scenario, basis, metric, obstacles)
    planner = NominalMpc(scenario.quadrotor, scenario.mpc,
                         MpcProblem(scenario.quadrotor, scenario.mpc, None, obstacles)
                         if obstacles else None, scenario.faults)
    return build_adaptive_configuration(scenario, planner, basis, metric, "ml-cbac", meshcat,
                                        disturbance)


def build_ml_mpc(scenario: Scenario, meshcat: Optional[Meshcat] = None, basis=None, metric=None,
                 obstacles=None, tube=None,
                 disturbance: Optional[DisturbanceFactory] = None) -> BuiltDiagram:
    """Configuration 3, the full method: MlMpc (phi a_hat in the prediction, obstacles
    inflated by ``tube``, None: not inflated) -> Cbac -> geometric attitude loop -> plant,
    with the estimator feeding a_hat and P to both the planner and the CBAC, and the plan's
    coefficients to the CBAC. The CBAC cancels what ``scenario.cbac`` says: the registry's
    ``ml-mpc`` sets "residual", ``ml-mpc-paper`` "difference" (Theorem 1, CbacParams'
    default);
    ``disturbance`` as in :func:`~drake_mlmpc.diagrams.build_nominal_mpc`."""
    basis, metric, obstacles = _defaults(scenario, basis, metric, obstacles)
    planner = MlMpc(scenario.quadrotor, scenario.mpc, basis, obstacles, tube, scenario.faults,
                    scenario.estimator.rate_time_constant)
    return build_adaptive_configuration(scenario, planner, basis, metric, "ml-mpc", meshcat,
                                        disturbance, tube)
