"""The tuning search: every configuration's own values, on tuning seeds only, by one
coordinate search.

A coordinate search: each stage flies its candidates (each the best so far with one group
of values changed: scenario ``changes``, or the configuration's ``params``) on the tuning
grid below and keeps the one with the lowest objective (if it is at least 1 % below the
best so far's), the geometric mean of the configuration's RMSE over the grid's runs (the
mean of log RMSE: every scenario counts by its relative error, not by its size). The grid:
one lap of the figure-8 (wind 4-13 m/s, any direction), the figure-8 in a swinging wind
(6-12 m/s mean, +- 4 m/s at 0.4 Hz) and the ground landing (3-6 m/s), all in-class, the
campaigns' sensor noise, RTI at 50 Hz, seeds 1000-1005: the evaluation flies seeds 0-19
and truths this never sees. Each stage is a campaign of variants (``configurations:
[{name, configuration, changes, params}]``), its table written to ``OUTPUT/stage-*.csv``;
a rerun resumes the stages flown before.

``--vehicle realistic`` (the default) searches every configuration on the realistic
vehicle (:data:`REALISTIC`: the planner's weights and the estimator for the full method,
the position loops' gains for ``nominal``, ``nominal-pid``, ``indi``, ``indi-mpc`` and
``l1``, L1's predictor and filter, INDI's filter, the estimator for the other learned
configurations). ``--vehicle ideal`` is the search that chose the ideal vehicle's values
(version 0.6: :data:`STAGES` for ml-mpc, then the PID's integral gain).

``--start-from SPEC --stage TITLE ...`` flies only the named stages, each configuration
from the values the campaign spec flies it with: a search continued on today's code
(the last stage of every configuration, the state predictor, by default).

    python benchmarks/tuning.py [--vehicle realistic|ideal] [--configurations indi l1 ...]
                                [--workers 2] [--seeds 1000 6] [--output out/tuning]
    python benchmarks/tuning.py --start-from examples/campaigns/evaluation-realistic.yaml
                                [--stage "the state predictor"] [--output out/tuning-from]
                                [--backend ipopt --seeds 1000 2]
"""

import argparse
import hashlib
import json
import math
import os
import time

import numpy as np

from drake_mlmpc.campaign import read_results, run_campaign
from drake_mlmpc.campaign.execution import LocalExecutor
from drake_mlmpc.campaign.spec import _merge

NOISE = {"position_noise": 0.005, "velocity_noise": 0.02, "attitude_noise": 0.003,
         "rate_noise": 0.02}
SCENARIOS = [
    {"preset": "figure8", "name": "figure8", "duration": 8.0,
     "winds": [{"speed": [4.0, 13.0], "direction": "random"}]},
    {"preset": "figure8", "name": "figure8-swinging", "duration": 8.0,
     "winds": [{"speed": [6.0, 12.0], "direction": "random", "kind": "sinusoid",
                "amplitude": 4.0, "frequency": 0.4}]},
    {"preset": "landing_ground", "name": "landing_ground",
     "winds": [{"speed": [3.0, 6.0], "direction": "random"}]},
]


def _weights(w):
    return [float(w)] * 3


#: Where the search starts: version 0.5's planner weights and adaptation law (the defaults
#: it was run on), written out so that it starts there whatever the defaults are now.
START = {"mpc": {"position_weight": _weights(20.0), "velocity_weight": _weights(1.0),
                 "attitude_weight": _weights(0.5), "thrust_weight": 0.05, "rate_weight": 0.2},
         "estimator": {"rate_time_constant": 0.0, "rate_process_noise": 0.0,
                       "prior": "trained", "initial_covariance_scale": 1.0}}

#: The stages of the search: (what is tuned, candidates as scenario changes). The first
#: candidate of each stage is "no change" (the best so far).
STAGES = [
    ("position and velocity weights", [
        {"mpc": {"position_weight": _weights(p), "velocity_weight": _weights(v)}}
        for p in (20.0, 50.0, 100.0, 200.0, 500.0, 1000.0) for v in (1.0, 4.0, 10.0)]),
    ("attitude and input weights", [
        {}, {"mpc": {"attitude_weight": _weights(2.0)}}, {"mpc": {"rate_weight": 0.05}},
        {"mpc": {"thrust_weight": 0.01}}]),
    ("a_dot model", [
        {}, {"estimator": {"rate_time_constant": 0.5, "rate_process_noise": 50.0}},
        {"estimator": {"rate_time_constant": 1.0, "rate_process_noise": 20.0}},
        {"estimator": {"rate_time_constant": 0.25, "rate_process_noise": 200.0}}]),
    ("estimator start", [
        {}, {"estimator": {"initial_covariance_scale": 4.0}},
        {"estimator": {"initial_covariance_scale": 16.0}},
        {"estimator": {"prior": "zero"}}]),
    # What a first search without the saturation constraint chose at its grids' edges
    # (position weight 2000 and 5000, rate weight 0.02, tau 0.15 s), and the input weight
    # that also helped there.
    ("beyond the first grids' edges", [
        {}, {"mpc": {"position_weight": _weights(2000.0)}},
        {"mpc": {"position_weight": _weights(5000.0)}}, {"mpc": {"thrust_weight": 0.01}},
        {"mpc": {"rate_weight": 0.02}},
        {"estimator": {"rate_time_constant": 0.15, "rate_process_noise": 400.0}}]),
]

#: The PID's integral gains tried on the chosen planner [1/s^3]: 24, 48 and 96 were added as
#: each edge won; 96 is near the PID loop's Routh limit k_i < k_v k_p = 115 (k_p 16, k_v 7.2).
PID_GAINS = (3.0, 6.0, 12.0, 24.0, 48.0, 96.0)


def _loop_gains(pairs):
    return [{"params": {"k_p": kp, "k_d": kd}} for kp, kd in pairs]


def _tracking_gains(pairs):
    """The nominal position loop's (k_position, k_velocity) candidates."""
    return [{"changes": {"tracking": {"k_position": _weights(kp), "k_velocity": _weights(kv)}}}
            for kp, kv in pairs]


def _integral_gains(gains):
    """The PID's integral-gain candidates."""
    return [{"params": {"k_integral": _weights(k)}} for k in gains]


def _position_weights(weights):
    """The planner's position-weight candidates (the velocity weight as before)."""
    return [{"changes": {"mpc": {"position_weight": _weights(p)}}} for p in weights]


#: The position loops' (k_p [1/s^2], k_d [1/s]) tried: the textbook 64 and 16 (a double pole
#: at 8 rad/s) is the start; double poles at 5, 6, 7 and 10 rad/s, and 8 rad/s less and more
#: damped.
LOOP_GAINS = ((25.0, 10.0), (36.0, 12.0), (49.0, 14.0), (100.0, 20.0), (64.0, 12.0),
              (64.0, 24.0))

#: The estimator's candidates for the learned configurations: its a_dot model and its start.
ESTIMATOR = [
    {}, {"changes": {"estimator": {"rate_time_constant": 0.25, "rate_process_noise": 200.0}}},
    {"changes": {"estimator": {"rate_time_constant": 0.5, "rate_process_noise": 50.0}}},
    {"changes": {"estimator": {"initial_covariance_scale": 4.0}}},
    {"changes": {"estimator": {"process_noise": 2.0}}}]

#: The other learned configurations' estimator candidates: ESTIMATOR and the IMU path's Q
#: the full method's own stage chose (the realistic vehicle's estimator reads the IMU
#: since 0.11, where ``process_noise`` does not act).
ESTIMATOR_OTHERS = ESTIMATOR + [{"changes": {"estimator": {"imu_process_noise": 50.0}}}]

#: The search on the realistic vehicle, configuration by configuration, each from the
#: library's values. The planner's weights are chosen on the full method (ml-mpc, first)
#: and every configuration with a planner flies them; every stage's first candidate is "no
#: change" (the best so far).
REALISTIC = {
    "ml-mpc": [
        ("position and velocity weights", [{}] + [
            {"changes": {"mpc": {"position_weight": _weights(p), "velocity_weight": _weights(v)}}}
            for p, v in ((10.0, 1.0), (40.0, 1.0), (80.0, 1.0), (20.0, 2.0), (40.0, 4.0),
                         (20.0, 0.5))]),
        ("input weights", [{}, {"changes": {"mpc": {"thrust_weight": 0.05}}},
                           {"changes": {"mpc": {"thrust_weight": 0.002}}},
                           {"changes": {"mpc": {"rate_weight": 0.05}}},
                           {"changes": {"mpc": {"rate_weight": 0.5}}}]),
        ("estimator", ESTIMATOR),
        # Since the planner knows the rotors (MpcParams.attitude_authority): the stiffer
        # weights beyond the first grid's edge (80), the share of the torque the plan may
        # take, the rate weight, the re-planning period (RTI at 5 and 10 Hz) and the IMU
        # filter's process noise.
        ("position and velocity weights with the rotors' bounds", [{}] + [
            {"changes": {"mpc": {"position_weight": _weights(p), "velocity_weight": _weights(v)}}}
            for p, v in ((160.0, 1.0), (320.0, 1.0), (640.0, 1.0), (160.0, 2.0),
                         (320.0, 4.0))]),
        ("the plan's share of the torque", [{}] + [
            {"changes": {"mpc": {"attitude_authority": a}}} for a in (0.3, 0.7, 0.9)]),
        ("rate weight", [{}] + [{"changes": {"mpc": {"rate_weight": r}}}
                                for r in (0.01, 0.02, 0.1)]),
        ("re-planning period [s]", [{}] + [{"changes": {"mpc": {"period": p}}}
                                           for p in (0.1, 0.2)]),
        ("the IMU filter's process noise", [{}] + [
            {"changes": {"estimator": {"imu_process_noise": q}}} for q in (1.0, 50.0)]),
        # 640 won at that grid's edge.
        ("position weight beyond the grid's edge", [{}] + _position_weights((1280.0, 2560.0)))],
    "ml-cbac": [("estimator", ESTIMATOR_OTHERS)],
    "ml-cbac-diff": [("estimator", ESTIMATOR_OTHERS)],
    "ml-mpc-paper": [("estimator", ESTIMATOR_OTHERS)],
    "offset-free": [("estimator", ESTIMATOR_OTHERS)],
    "nominal": [("position loop gains", [{}] + _tracking_gains(
        ((9.0, 6.0), (25.0, 10.0), (36.0, 12.0), (16.0, 4.0))))],
    "nominal-pid": [("integral gain", [{}] + _integral_gains((3.0, 12.0, 24.0, 48.0))),
                    # 48 won at the grid's edge (k_i < k_v k_p = 432 for stability).
                    ("integral gain beyond the grid's edge",
                     [{}] + _integral_gains((96.0, 192.0)))],
    "indi": [("position loop gains", [{}] + _loop_gains(LOOP_GAINS)),
             ("the filter's cutoff [Hz]", [{}] + [{"params": {"cutoff": c}}
                                                  for c in (10.0, 20.0, 45.0)])],
    "indi-mpc": [("position loop gains", [{}] + _loop_gains(LOOP_GAINS)),
                 ("the filter's cutoff [Hz]", [{}] + [{"params": {"cutoff": c}}
                                                      for c in (10.0, 20.0, 45.0)])],
    "l1": [("position loop gains", [{}] + _loop_gains(LOOP_GAINS)),
           ("predictor pole [1/s] and filter cutoff [Hz]", [{}] + [
               {"params": {"predictor_pole": a, "cutoff": c}}
               for a, c in ((10.0, 2.0), (40.0, 10.0), (20.0, 10.0), (20.0, 2.0))]),
           # With the campaigns' noise every gain of the first stage lost the vehicle through
           # the 5 Hz filter (the law's gain m / T_s passes 4 N per 0.02 m/s of velocity
           # noise): the gains again, on the filter chosen.
           ("position loop gains, again", [{}] + _loop_gains(((64.0, 16.0),) + LOOP_GAINS)),
           # 1 Hz (the library's) won at the filter grid's lower edge: 0.5 and 0.7 Hz below.
           ("filter cutoff below the grid's edge [Hz]", [{}] + [{"params": {"cutoff": c}}
                                                                for c in (0.5, 0.7)]),
           ("filter cutoff [Hz], again", [{}] + [{"params": {"cutoff": c}}
                                                 for c in (1.0, 3.0)])],
}

#: The stage every configuration flies last: PX4 EKF2's output predictor, which carries the
#: vehicle's 10 ms late state forward with the IMU before the position controllers read it
#: (``vehicle: {state_prediction: true}``), is part of the flight stack a practitioner
#: runs, and each configuration keeps it where it flies better with it. Flown on 0.12's
#: code, where it was off by default, every configuration kept it (objective 0.0105 ->
#: 0.0058 for ml-mpc, 0.0148 -> 0.0109 for indi), and since 0.13 it is the default: the
#: stage now flies the default against the late state.
PREDICTOR_STAGE = ("the state predictor", [
    {}, {"changes": {"vehicle": {"state_prediction": False}}}])

#: With the predictor (every configuration kept it: docs/evaluation.md, version 0.13) the
#: loops have the phase the late state took, so each configuration's main values are
#: searched again on it.
RETUNE = "with the state predictor"
_IMU_Q = [{}] + [{"changes": {"estimator": {"imu_process_noise": q}}} for q in (5.0, 200.0)]
_GAINS = [{}] + _loop_gains(((64.0, 16.0),) + LOOP_GAINS)
RETUNED = {
    "ml-mpc": _IMU_Q + _position_weights((640.0, 2560.0))
    + [{"changes": {"estimator": {"rate_time_constant": 0.0, "rate_process_noise": 0.0}}}],
    "ml-cbac": _IMU_Q, "ml-mpc-paper": _IMU_Q, "offset-free": _IMU_Q,
    "nominal": [{}] + _tracking_gains(((25.0, 10.0), (49.0, 14.0), (64.0, 16.0))),
    "nominal-pid": [{}] + _integral_gains((24.0, 96.0)),
    "indi": _GAINS + [{"params": {"cutoff": c}} for c in (10.0, 45.0)],
    "indi-mpc": _GAINS, "l1": _GAINS}
for _name, _stages in REALISTIC.items():
    _stages.append(PREDICTOR_STAGE)
    if _name in RETUNED:
        _stages.append((RETUNE, RETUNED[_name]))
# 2560 won at that grid's edge.
REALISTIC["ml-mpc"].append((RETUNE + ": position weight beyond the grid's edge",
                            [{}] + _position_weights((5120.0,))))

#: The stages ``--start-from SPEC --backend ipopt`` flies (Ipopt at 5 Hz; never part of the
#: RTI search): Ipopt's own position weight, from the Ipopt spec's 80. At RTI's weights
#: Ipopt stops at its iteration cap and loses the vehicle.
IPOPT = {"ml-mpc": [("the position weight on Ipopt at 5 Hz",
                     [{}] + _position_weights((320.0, 1280.0)))]}

#: What the realistic search gives each configuration that it does not tune itself: the
#: nominal position loop's gains, which the PID's integral gain is tuned on.
INHERITS = {"nominal-pid": "nominal"}


def _spec(name, variants, seeds, output, backend="rti", vehicle="ideal"):
    return {"name": name, "output": output, "backend": backend, "reference": None,
            "configurations": variants, "seeds": {"start": seeds[0], "count": seeds[1]},
            "scenarios": [dict(s, vehicle={"kind": vehicle}) for s in SCENARIOS],
            "truths": [{"name": "in-class"}], "noise": NOISE}


def _objective(rows, label):
    rmse = np.array([float(r["rmse"]) for r in rows if r["configuration"] == label])
    crashed = sum(int(float(r["crashed"])) for r in rows if r["configuration"] == label)
    if crashed or not len(rmse) or not np.all(np.isfinite(rmse)):
        return math.inf, {}
    cells = {}
    for r in rows:
        if r["configuration"] == label:
            cells.setdefault(r["scenario"], []).append(float(r["rmse"]))
    return float(np.exp(np.mean(np.log(rmse)))), {k: float(np.mean(v)) for k, v in cells.items()}


#: The robustness constraint every candidate must meet: the configuration tuned on 3 s of
#: the figure-8 in a 12 m/s crosswind with weak actuators, RTI, no noise, on the vehicle
#: searched, must stay within 0.15 m RMSE. Stiffer loops ask for more than these actuators
#: give and can lose the vehicle. The ideal vehicle's are tests/test_faults.py's saturation
#: flight (12 N of thrust, 0.05 N m of torque); the realistic vehicle's are rotors of 3 N
#: each (12 N together), whose torque is what their differences give: with the ideal
#: vehicle's 0.05 N m clip on top, every configuration but nominal lost the realistic
#: vehicle (ml-mpc 0.69 m; indi loses both vehicles already at 0.1 N m).
SATURATION_LIMIT = 0.15
WEAK = {"ideal": {"max_thrust": 12.0, "max_torque": [0.05, 0.05, 0.05]},
        "realistic": {"max_thrust": 12.0}}

#: The realistic vehicle's harder flight: its 3 N rotors and the ideal vehicle's 0.05 N m
#: torque clip on top. A candidate may not lose it where the stage's first candidate (the
#: best so far) keeps it: with the planner's rotor bounds the full method keeps it at every
#: stiffness tried (tests/test_rotor_bounds.py), INDI and L1, which read no plan, at none.
WEAK_TORQUE = {"max_thrust": 12.0, "max_torque": [0.05, 0.05, 0.05]}


def _saturation_rmse(candidate, configuration="ml-mpc", vehicle="ideal", quadrotor=None):
    """The RMSE of the saturation flight (``quadrotor``: the weak vehicle's parameters,
    default ``WEAK[vehicle]``)."""
    from drake_mlmpc.flight.artefacts import load_artefacts
    from drake_mlmpc.flight.runner import fly
    from drake_mlmpc.scenario.files import scenario_from_dict, scenario_to_dict
    from drake_mlmpc.scenario.scenario import figure8
    weak = {"quadrotor": quadrotor or WEAK[vehicle], "mpc": {"backend": "rti", "period": 0.02},
            "vehicle": {"kind": vehicle}}
    data = _merge(_merge(scenario_to_dict(figure8(12.0, duration=3.0)), weak),
                  candidate.get("changes", {}))
    basis, metric = load_artefacts()
    return fly(configuration, scenario_from_dict(data, "the saturation flight"), basis,
               metric, params=candidate.get("params") or None).metrics["rmse"]


def _describe(candidate):
    parts = []
    for group, values in list(candidate.get("changes", {}).items()) + [
            ("params", candidate.get("params", {}))]:
        for key, value in values.items():
            v = value[0] if isinstance(value, list) else value
            parts.append(f"{key}={v:g}" if isinstance(v, float) else f"{key}={v}")
    return ", ".join(parts) or "(as before)"


def _combine(best, candidate):
    """The best so far with ``candidate``'s changes and parameters over it."""
    return {"changes": _merge(best.get("changes", {}), candidate.get("changes", {})),
            "params": {**best.get("params", {}), **candidate.get("params", {})}}


def _stage(title, index, configuration, candidates, best, args, backend="rti", seeds=None,
           decide=True, vehicle="ideal"):
    combined = [_combine(best, c) for c in candidates]
    variants = [{"name": f"c{i}", "configuration": configuration, "changes": c["changes"],
                 **({"params": c["params"]} if c["params"] else {})}
                for i, c in enumerate(combined)]
    # Named by what the stage flies: a rerun reuses (resumes) a stage flown before.
    key = hashlib.sha1(json.dumps([variants, vehicle] if vehicle != "ideal" else variants,
                                  sort_keys=True).encode()).hexdigest()[:10]
    output = os.path.join(args.output, f"stage-{index}-{key}.csv")
    start = time.perf_counter()
    run_campaign(_spec(f"tuning-{index}", variants, seeds or args.seeds, output, backend,
                       vehicle), output, LocalExecutor(args.workers), progress=False)
    rows = read_results(output)
    print(f"\nstage {index}: {title} ({configuration}, {backend}, the {vehicle} vehicle; "
          f"{len(rows)} runs in {time.perf_counter() - start:.0f} s)")
    names = [s["name"] for s in SCENARIOS]
    realistic = vehicle == "realistic"
    print(f"{'candidate':<52}" + "".join(f"{n[:15]:>16}" for n in names)
          + f"{'saturated':>10}" + (f"{'0.05 N m':>10}" if realistic else "")
          + f"{'objective':>11}")
    scored, first_keeps = [], False
    for i, c in enumerate(candidates):
        value, cells = _objective(rows, f"c{i}")
        weak = _saturation_rmse(combined[i], configuration, vehicle)
        lost = not weak < SATURATION_LIMIT
        clipped = math.nan
        if realistic:
            clipped = _saturation_rmse(combined[i], configuration, vehicle, WEAK_TORQUE)
            if i == 0:
                first_keeps = clipped < SATURATION_LIMIT
            lost = lost or (first_keeps and not clipped < SATURATION_LIMIT)
        scored.append(math.inf if lost else value)
        print(f"{_describe(c)[-51:]:<52}" + "".join(f"{cells.get(n, math.nan):>16.4f}"
                                                    for n in names)
              + f"{weak:>10.3f}" + (f"{clipped:>10.3f}" if realistic else "")
              + f"{value:>11.4f}" + (" lost" if lost else ""), flush=True)
    if not decide:
        return scored
    # The first candidate is the best so far: another must be 1 % better to replace it
    # (a smaller difference is within what the seeds decide).
    chosen = int(np.argmin(scored))
    if not scored[chosen] < 0.99 * scored[0]:
        chosen = 0
    print(f"chosen: {_describe(candidates[chosen])}")
    return combined[chosen]


def search_realistic(args):
    """Each configuration of ``args.configurations`` (default: every one of
    :data:`REALISTIC`) searched on the realistic vehicle; returns {configuration: {changes,
    params}} and writes it to OUTPUT/chosen-realistic.json."""
    chosen, planner = {}, {}
    for configuration in args.configurations or list(REALISTIC):
        # Stage numbers by configuration (its place in REALISTIC), so that a rerun of some
        # configurations finds the stages it flew before.
        index = 100 + 10 * list(REALISTIC).index(configuration)
        # Every configuration with a planner flies the full method's chosen weights.
        best = {"changes": dict(planner), "params": {}}
        if configuration in INHERITS and INHERITS[configuration] in chosen:
            best = _combine(best, chosen[INHERITS[configuration]])
        best = _fly_stages(configuration, REALISTIC[configuration], best, index, args)
        if configuration == "ml-mpc":
            planner = {"mpc": best["changes"].get("mpc", {})} if best["changes"].get("mpc") \
                else {}
        chosen[configuration] = best
    return _write_chosen(chosen, args, "chosen-realistic.json")


def _fly_stages(configuration, stages, best, index, args, backend="rti"):
    """``stages`` of ``configuration`` in turn from ``best`` (stage numbers from ``index``);
    returns the values chosen."""
    for title, candidates in stages:
        best = _stage(title, index, configuration, candidates, best, args, backend=backend,
                      vehicle="realistic")
        index += 1
    print(f"{configuration}'s values: {_describe(best)}", flush=True)
    return best


def _write_chosen(chosen, args, name):
    path = os.path.join(args.output, name)
    with open(path, "w") as f:
        json.dump(chosen, f, indent=1, sort_keys=True)
    print(f"wrote {path}")
    return chosen


def search_from(args):
    """The stages named ``args.stage`` of each configuration of ``args.configurations``
    (default: every one of :data:`REALISTIC` the spec flies; with ``--backend ipopt`` the
    stages of :data:`IPOPT`), each from the values the
    campaign spec ``args.start_from`` flies it with (a search continued from values chosen
    before, on today's code); writes OUTPUT/chosen-from.json."""
    from drake_mlmpc.campaign.spec import load_campaign
    spec = load_campaign(args.start_from)
    values = {v["name"]: {"changes": v.get("changes") or {}, "params": v.get("params") or {}}
              for v in spec["configurations"] if isinstance(v, dict)}
    chosen = {}
    for configuration in args.configurations or [c for c in REALISTIC if c in values]:
        if configuration not in values:
            raise SystemExit(f"{args.start_from} does not fly {configuration!r}")
        best = values[configuration]
        index = 500 + 10 * list(REALISTIC).index(configuration)
        searched = IPOPT.get(configuration, []) if args.backend == "ipopt" \
            else REALISTIC[configuration]
        stages = [(t, c) for t, c in searched if t in args.stage]
        if not stages:
            print(f"\n{configuration}: no stage named {args.stage}; its values as the spec "
                  f"flies them", flush=True)
        chosen[configuration] = _fly_stages(configuration, stages, best, index, args,
                                            args.backend)
    return _write_chosen(chosen, args, "chosen-from.json")


def evaluation_variants(chosen):
    """The campaign variants that fly each configuration with its chosen values (the
    ``configurations`` of examples/campaigns/realistic.yaml)."""
    return [{"name": c, "configuration": c,
             **({"changes": v["changes"]} if v.get("changes") else {}),
             **({"params": v["params"]} if v.get("params") else {})}
            for c, v in chosen.items()]


def search_ideal(args):
    """The search that chose the ideal vehicle's values (version 0.6)."""
    best = {"changes": START, "params": {}}
    for i, (title, candidates) in enumerate(STAGES):
        if args.stages is None or i in args.stages:
            best = _stage(title, i, "ml-mpc", [{"changes": c} for c in candidates], best, args)
    # The position weight is shared by both back ends: the chosen weight, half and twice it,
    # again on the paper's (Ipopt at 5 Hz; 2 seeds, its runs cost 5 times RTI's) and with
    # RTI, and the weight with the lowest geometric mean of the two objectives is kept.
    chosen = best["changes"].get("mpc", {}).get("position_weight", [20.0])[0]
    weights = (chosen / 2, chosen, 2 * chosen)
    candidates = [{"changes": {"mpc": {"position_weight": _weights(w)}}} for w in weights]
    ipopt = _stage("the position weight on Ipopt at 5 Hz", len(STAGES) + 1, "ml-mpc",
                   candidates, best, args, backend="ipopt", seeds=(args.seeds[0], 2),
                   decide=False)
    rti = _stage("the same weights with RTI", len(STAGES) + 2, "ml-mpc", candidates, best,
                 args, decide=False)
    both = [math.sqrt(a * b) for a, b in zip(ipopt, rti)]
    print("position weight   rti    ipopt   geometric mean")
    for w, a, b, c in zip(weights, rti, ipopt, both):
        print(f"{w:>15g} {a:.4f}  {b:.4f}  {c:.4f}")
    best = _combine(best, candidates[int(np.argmin(both))])
    print(f"\nthe full method's values: {_describe(best)}")
    pid = [{"changes": {"tracking": {"k_integral": [k, k, k]}}} for k in PID_GAINS]
    if args.stages is None or len(STAGES) in args.stages:
        chosen = _stage("PID integral gain", len(STAGES), "nominal-pid", pid,
                        {"changes": {}, "params": {}}, args)
        print(f"nominal-pid's values: {_describe(chosen)}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", choices=("realistic", "ideal"), default="realistic")
    parser.add_argument("--configurations", nargs="*", default=None,
                        help="the configurations searched on the realistic vehicle (default: "
                             "all, in the order of REALISTIC)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seeds", type=int, nargs=2, default=(1000, 6), metavar=("FIRST", "COUNT"))
    parser.add_argument("--output", default="out/tuning")
    parser.add_argument("--start-from", default=None, metavar="SPEC",
                        help="fly only the stages named --stage, from the values this "
                             "campaign spec flies each configuration with")
    parser.add_argument("--stage", nargs="*", default=[PREDICTOR_STAGE[0]], metavar="TITLE",
                        help="with --start-from: the stages flown (default: the state "
                             "predictor)")
    parser.add_argument("--backend", default="rti", choices=("rti", "ipopt"),
                        help="with --start-from: the back end the stages fly (default rti, "
                             "at its default period; ipopt at 5 Hz)")
    parser.add_argument("--stages", type=int, nargs="*", default=None,
                        help="the ideal search's stage numbers to run (default: all, then "
                             "the PID)")
    args = parser.parse_args(argv)
    os.makedirs(args.output, exist_ok=True)
    if args.start_from:
        search_from(args)
    elif args.vehicle == "ideal":
        search_ideal(args)
    else:
        unknown = set(args.configurations or ()) - set(REALISTIC)
        if unknown:
            parser.error(f"no search for {sorted(unknown)}; searched: {list(REALISTIC)}")
        search_realistic(args)


if __name__ == "__main__":
    main()
