"""Which tube a run flies: a calibrated tube's scope (what its guarantee is conditioned on),
whether a run lies inside it, the shipped tube of each back end, and the choice the
ML-MPC configurations make (``MpcParams.tube``: heuristic, calibrated, auto, none).
"""

from __future__ import annotations

import os
from typing import Optional

import numpy as np


#: What a tube file whose scope records no QP or model was calibrated with: OSQP (the
#: default QP up to 0.12) and the phi shipped up to 0.12 (its :meth:`digest`).
LEGACY_QP = "osqp"
LEGACY_MODEL = "13a088f3c4fe1ccb"

#: The back ends that solve a QP (:attr:`~drake_mlmpc.model.params.MpcParams.qp` applies).
QP_BACKENDS = ("sqp", "rti")


def scenario_scope(scenario, configuration: str, model: str = "") -> dict:
    """What a calibrated tube's guarantee is conditioned on, for one run: the
    configuration, back end, its QP (where it solves one) and re-planning period, the
    model phi (``model``: its :meth:`~drake_mlmpc.learning.basis.DisturbanceBasis.digest`),
    the course (its obstacles), the wind's kind and speed, the truth, the sensor noise,
    the body's collision radius and the vehicle model's kind
    (``realistic+state_prediction`` with the state predictor)."""
    f = scenario.faults
    return {"configuration": configuration, "backend": scenario.mpc.backend,
            "qp": scenario.mpc.qp if scenario.mpc.backend in QP_BACKENDS else "",
            "model": model,
            "period": float(scenario.mpc.period),
            "course": [[*o.centre, o.radius, o.kind] for o in scenario.obstacles],
            "wind_kind": scenario.wind.kind, "wind_speed": float(scenario.wind.speed),
            "truth": scenario.truth.kind,
            "noise": [float(f.position_noise), float(f.velocity_noise),
                      float(f.attitude_noise), float(f.rate_noise)],
            "body_radius": float(scenario.quadrotor.body_radius),
            "vehicle": scenario.vehicle.kind + ("+state_prediction"
                                                if scenario.vehicle.realistic
                                                and scenario.vehicle.state_prediction else "")}


def out_of_scope(scope: Optional[dict], run: dict) -> str:
    """Why a run (:func:`scenario_scope`) lies outside a tube's calibrated ``scope`` (as
    :func:`~drake_mlmpc.campaign.tube.campaign_scope` writes it), or "" when it lies inside."""
    if not scope:
        return "the tube file records no scope (calibrated before scopes were recorded)"
    for key in ("configuration", "backend", "period", "body_radius"):
        mine, theirs = run[key], scope.get(key)
        same = (np.isclose(mine, theirs, rtol=0, atol=1e-9) if isinstance(mine, float)
                and isinstance(theirs, (int, float)) else mine == theirs)
        if not same:
            return f"{key} {mine!r} is not the calibration's {theirs!r}"
    if run.get("qp") and run["qp"] != scope.get("qp", LEGACY_QP):
        return (f"qp {run['qp']!r} is not the calibration's {scope.get('qp', LEGACY_QP)!r} "
                f"(MpcParams.qp)")
    if run.get("model") and run["model"] != scope.get("model", LEGACY_MODEL):
        return (f"the model phi {run['model']} is not the one the calibration flew "
                f"({scope.get('model', LEGACY_MODEL)}; phi digests)")
    if not any(_same_course(run["course"], c) for c in scope.get("courses", [])):
        return "this course was not among the calibration's courses"
    # A tube calibrated before the scope recorded its vehicle was calibrated on the ideal one.
    vehicles = scope.get("vehicles", ["ideal"])
    if run.get("vehicle", "ideal") not in vehicles:
        return f"vehicle {run['vehicle']!r} is not among the calibration's {vehicles}"
    for key, many in (("wind_kind", "wind_kinds"), ("truth", "truths")):
        if run[key] not in scope.get(many, []):
            return f"{key} {run[key]!r} is not among the calibration's {scope.get(many)}"
    lo, hi = scope.get("wind_speed", [0.0, 0.0])
    if not lo - 1e-9 <= run["wind_speed"] <= hi + 1e-9:
        return f"wind speed {run['wind_speed']:g} m/s outside the calibration's [{lo:g}, {hi:g}]"
    if not any(np.allclose(run["noise"], n, rtol=0, atol=1e-12) for n in scope.get("noise", [])):
        return f"sensor noise {run['noise']} is not the calibration's {scope.get('noise')}"
    return ""


def _same_course(a, b) -> bool:
    if len(a) != len(b):
        return False
    return all(x[4] == y[4] and np.allclose(x[:4], y[:4], rtol=0, atol=1e-9)
               for x, y in zip(a, b))


def shipped_tube(backend: str) -> str:
    """The shipped tube file for a back end (:data:`~drake_mlmpc.tube.calibrated.SHIPPED_TUBES`;
    the RTI one for a back end without its own)."""
    from .calibrated import SHIPPED_TUBE, SHIPPED_TUBES
    return SHIPPED_TUBES.get(backend, SHIPPED_TUBE)


def planner_tubes(scenario, basis, metric, configuration: str = "ml-mpc"):
    """(the tube the planner flies, {name: tube} to score, a note) for an ML-MPC
    configuration.

    ``scenario.mpc.tube``: "heuristic" (:func:`~drake_mlmpc.tube.heuristic.planning_tube`),
    "calibrated" (:func:`~drake_mlmpc.tube.calibrated.load_tube` of ``tube_file``, by default
    the back end's shipped file, :func:`shipped_tube`; an error if
    it was calibrated for another configuration or back end; flown outside its scope as
    asked), "none", or "auto": the calibrated tube where the run lies inside the scope
    its file was calibrated for (:func:`out_of_scope`), else the heuristic one, and the
    note says why. Both tubes are scored on every run where they apply (the calibrated
    one only for its own configuration)."""
    from .calibrated import load_tube
    from .heuristic import planning_tube
    mpc = scenario.mpc
    heuristic = planning_tube(metric, basis, mass=scenario.quadrotor.mass)
    tubes = {"heuristic": heuristic}
    calibrated, note = None, ""
    path = mpc.tube_file or shipped_tube(mpc.backend)
    if mpc.tube == "calibrated" or mpc.tube_file is not None or os.path.exists(path):
        calibrated = load_tube(path)
        if calibrated.normalisation == "covariance":
            calibrated = calibrated.with_basis(heuristic.phi_hover)
        meta = calibrated.metadata
        made_for = (meta.get("configuration"), meta.get("backend"))
        if made_for[0] == configuration:
            tubes["calibrated"] = calibrated
        if mpc.tube == "calibrated" and made_for != (configuration, mpc.backend):
            raise ValueError(f"{path}: calibrated for configuration {made_for[0]!r} on back end "
                             f"{made_for[1]!r}, not {configuration!r} on {mpc.backend!r}; "
                             f"calibrate one (drake-mlmpc tube calibrate) or use tube: heuristic")
        if mpc.tube == "auto" and scenario.obstacles:
            why = out_of_scope(meta.get("scope"),
                               scenario_scope(scenario, configuration, basis.digest()))
            if why:
                note = f"flew the heuristic tube: {os.path.basename(path)} is out of scope ({why})"
                calibrated = None
        elif mpc.tube == "auto" and made_for != (configuration, mpc.backend):
            calibrated = None
    flown = {"heuristic": heuristic, "calibrated": calibrated, "none": None,
             "auto": calibrated if calibrated is not None else heuristic}[mpc.tube]
    check_heuristic_covariance(scenario, flown is heuristic)
    return flown, tubes, note


def check_heuristic_covariance(scenario, heuristic: bool) -> None:
    """Refuses a course with obstacles flown on the heuristic tube with the estimator's
    fast IMU filter: the tube reads the filter's covariance, and with an
    ``imu_process_noise`` above ``process_noise`` (the default 5 against 0.5, to follow a
    changing wind) that covariance is no longer the estimate's error but the filter's
    bandwidth: the tube grows to metres (2.5 m on the obstacle course) and closes the
    course."""
    est = scenario.estimator
    if not (heuristic and scenario.obstacles and est.reads_imu(scenario.vehicle.realistic)):
        return
    if est.imu_process_noise > est.process_noise:
        raise ValueError(
            f"scenario {scenario.name!r}: the heuristic tube reads the estimator's covariance, "
            f"and with estimator.imu_process_noise {est.imu_process_noise:g} (above "
            f"process_noise {est.process_noise:g}: a filter tuned to follow a changing wind) "
            f"it is metres wide and closes the course; set imu_process_noise to the steady "
            f"wind's (the obstacle presets' 0.05), estimator.measurement: velocity, or "
            f"mpc.tube: none")
