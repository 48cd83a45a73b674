"""The tuning search: the planner's weights, the a_dot model and the estimator's start for the
full method (ml-mpc), then the PID's integral gain for nominal-pid, on tuning seeds only.

A coordinate search: each stage flies its candidates (each the best so far with one group
of values changed) on the tuning grid below and keeps the one with the lowest objective
(if it is at least 1 % below the best so far's),
the geometric mean of ml-mpc's RMSE over the grid's runs (the mean of log RMSE: every
scenario counts by its relative error, not by its size). The grid: one lap of the
figure-8 (wind 4-13 m/s, any direction), the figure-8 in a swinging wind (6-12 m/s mean,
+- 4 m/s at 0.4 Hz) and the ground landing (3-6 m/s), all in-class, the
campaigns' sensor noise, RTI at 50 Hz, seeds 1000-1005: the evaluation flies seeds 0-19
and four truths this never sees. Each stage is a campaign of variants (``configurations:
[{name, configuration, changes}]``), its table written to ``OUTPUT/stage-<i>.csv``.

    python benchmarks/tuning.py [--workers 2] [--seeds 1000 6] [--output out/tuning]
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


def _spec(name, variants, seeds, output, backend="rti"):
    return {"name": name, "output": output, "backend": backend, "reference": None,
            "configurations": variants, "seeds": {"start": seeds[0], "count": seeds[1]},
            "scenarios": SCENARIOS, "truths": [{"name": "in-class"}], "noise": NOISE}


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


#: The robustness constraint every candidate must meet: the configuration tuned (the full
#: method, or nominal-pid for its gain) on 3 s of the
#: figure-8 in a 12 m/s crosswind with weak actuators (12 N of thrust, 0.05 N m of torque:
#: tests/test_faults.py's saturation flight), RTI, no noise, must stay within 0.15 m RMSE.
#: Stiffer plans ask for more than these actuators give and can lose the vehicle.
SATURATION_LIMIT = 0.15


def _saturation_rmse(changes, configuration="ml-mpc"):
    from drake_mlmpc.flight.artefacts import load_artefacts
    from drake_mlmpc.model.params import QuadrotorParams
    from drake_mlmpc.flight.runner import fly
    from drake_mlmpc.scenario.files import scenario_from_dict, scenario_to_dict
    from drake_mlmpc.scenario.scenario import figure8
    weak = {"quadrotor": {"max_thrust": 12.0, "max_torque": [0.05, 0.05, 0.05]},
            "mpc": {"backend": "rti", "period": 0.02}}
    data = _merge(_merge(scenario_to_dict(figure8(12.0, duration=3.0)), weak), changes)
    basis, metric = load_artefacts()
    return fly(configuration, scenario_from_dict(data, "the saturation flight"), basis,
               metric).metrics["rmse"]


def _describe(changes):
    parts = []
    for group, values in changes.items():
        for key, value in values.items():
            v = value[0] if isinstance(value, list) else value
            parts.append(f"{key}={v:g}" if isinstance(v, float) else f"{key}={v}")
    return ", ".join(parts) or "(as before)"


def _stage(title, index, configuration, candidates, best, args, backend="rti", seeds=None,
           decide=True):
    variants = [{"name": f"c{i}", "configuration": configuration,
                 "changes": _merge(best, c) if c else dict(best)} for i, c in enumerate(candidates)]
    # Named by what the stage flies: a rerun reuses (resumes) a stage flown before.
    key = hashlib.sha1(json.dumps(variants, sort_keys=True).encode()).hexdigest()[:10]
    output = os.path.join(args.output, f"stage-{index}-{key}.csv")
    start = time.perf_counter()
    run_campaign(_spec(f"tuning-{index}", variants, seeds or args.seeds, output, backend),
                 output, LocalExecutor(args.workers), progress=False)
    rows = read_results(output)
    print(f"\nstage {index}: {title} ({configuration}, {backend}; {len(rows)} runs in "
          f"{time.perf_counter() - start:.0f} s)")
    names = [s["name"] for s in SCENARIOS]
    print(f"{'candidate':<52}" + "".join(f"{n[:15]:>16}" for n in names)
          + f"{'saturated':>10}{'objective':>11}")
    scored = []
    for i, c in enumerate(candidates):
        value, cells = _objective(rows, f"c{i}")
        weak = _saturation_rmse(variants[i]["changes"], configuration)
        scored.append(value if weak < SATURATION_LIMIT else math.inf)
        print(f"{_describe(c)[-51:]:<52}" + "".join(f"{cells.get(n, math.nan):>16.4f}"
                                                    for n in names)
              + f"{weak:>10.3f}{value:>11.4f}" + ("" if weak < SATURATION_LIMIT else " lost"),
              flush=True)
    if not decide:
        return scored
    # The first candidate is the best so far: another must be 1 % better to replace it
    # (a smaller difference is within what the seeds decide).
    chosen = int(np.argmin(scored))
    if not scored[chosen] < 0.99 * scored[0]:
        chosen = 0
    print(f"chosen: {_describe(candidates[chosen])}")
    return variants[chosen]["changes"]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seeds", type=int, nargs=2, default=(1000, 6), metavar=("FIRST", "COUNT"))
    parser.add_argument("--output", default="out/tuning")
    parser.add_argument("--stages", type=int, nargs="*", default=None,
                        help="stage numbers to run (default: all, then the PID)")
    args = parser.parse_args(argv)
    os.makedirs(args.output, exist_ok=True)
    best = START
    for i, (title, candidates) in enumerate(STAGES):
        if args.stages is None or i in args.stages:
            best = _stage(title, i, "ml-mpc", candidates, best, args)
    # The position weight is shared by both back ends: the chosen weight, half and twice it,
    # again on the paper's (Ipopt at 5 Hz; 2 seeds, its runs cost 5 times RTI's) and with
    # RTI, and the weight with the lowest geometric mean of the two objectives is kept.
    chosen = best.get("mpc", {}).get("position_weight", [20.0])[0]
    weights = (chosen / 2, chosen, 2 * chosen)
    ipopt = _stage("the position weight on Ipopt at 5 Hz", len(STAGES) + 1, "ml-mpc",
                   [{"mpc": {"position_weight": _weights(w)}} for w in weights],
                   best, args, backend="ipopt", seeds=(args.seeds[0], 2), decide=False)
    rti = _stage("the same weights with RTI", len(STAGES) + 2, "ml-mpc",
                 [{"mpc": {"position_weight": _weights(w)}} for w in weights],
                 best, args, decide=False)
    both = [math.sqrt(a * b) for a, b in zip(ipopt, rti)]
    print("position weight   rti    ipopt   geometric mean")
    for w, a, b, c in zip(weights, rti, ipopt, both):
        print(f"{w:>15g} {a:.4f}  {b:.4f}  {c:.4f}")
    best = _merge(best, {"mpc": {"position_weight": _weights(weights[int(np.argmin(both))])}})
    print(f"\nthe full method's values: {_describe(best)}")
    pid = [_merge(best, {"tracking": {"k_integral": [k, k, k]}}) for k in PID_GAINS]
    if args.stages is None or len(STAGES) in args.stages:
        chosen = _stage("PID integral gain", len(STAGES), "nominal-pid", pid, {}, args)
        print(f"nominal-pid's values: {_describe(chosen)}")


if __name__ == "__main__":
    main()
