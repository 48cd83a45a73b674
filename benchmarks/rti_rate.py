"""Why RTI tracked worse than Ipopt, and at what re-planning rate it does not.

    python benchmarks/rti_rate.py [--configurations ml-mpc ml-cbac] [--vehicles ideal realistic]
                                  [--planners ipopt:0.2 rti:0.02] [--changes '{"mpc": {...}}']

The campaigns fly RTI at 50 Hz and Ipopt at the scenario's 5 Hz. Each re-plan starts the
plan at the measured state, so at 50 Hz the CBAC's feedback has 20 ms to act before its
error is reset to zero and the vehicle is held mostly by the planner's own feedback (its
weights); at 5 Hz the CBAC tracks each plan for 0.2 s. This flies the noise-free figure-8
(one lap) in a steady 12 m/s and in 12 +- 6 m/s at 0.5 Hz with each back end at each
rate, and prints the RMSE, the RMSE from 2 s on (past the start-up) and the ratio of the
RMSE to Ipopt's at 5 Hz on the same flight. ``--changes`` flies every configuration with
scenario changes (a campaign variant's ``changes``, as JSON: the tuned values of
examples/campaigns/evaluation-realistic.yaml, say); ``--planners`` picks back ends and
periods (BACKEND:PERIOD, the first the reference).
"""

import argparse
import json
import time
from dataclasses import replace

import numpy as np

from drake_mlmpc.campaign.spec import _merge
from drake_mlmpc.flight.artefacts import load_artefacts
from drake_mlmpc.flight.runner import fly
from drake_mlmpc.model.params import IDEAL_VEHICLE, VehicleModel, WindProfile
from drake_mlmpc.scenario.files import scenario_from_dict, scenario_to_dict
from drake_mlmpc.scenario.scenario import figure8

WINDS = (("steady 12 m/s", WindProfile(speed=12.0)),
         ("12 +- 6 m/s at 0.5 Hz", WindProfile(kind="sinusoid", speed=12.0, amplitude=6.0,
                                                frequency=0.5)))
#: (back end, re-planning period [s]); the first Ipopt row is the reference.
PLANNERS = (("ipopt", 0.2), ("rti", 0.02), ("rti", 0.05), ("rti", 0.1), ("rti", 0.2),
            ("sqp", 0.2))


def late_rmse(run, after: float = 2.0) -> float:
    r = run.result
    err = np.linalg.norm(r.states[:, 0:3] - r.references[:, 0:3], axis=1)
    return float(np.sqrt(np.mean(err[r.times >= after] ** 2)))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configurations", nargs="+", default=["ml-mpc", "ml-cbac"])
    parser.add_argument("--vehicles", nargs="+", default=["ideal", "realistic"],
                        choices=["ideal", "realistic"])
    parser.add_argument("--duration", type=float, default=8.0)
    parser.add_argument("--planners", nargs="+", default=None, metavar="BACKEND:PERIOD",
                        help="back ends and re-planning periods [s] (default: "
                             + " ".join(f"{b}:{p:g}" for b, p in PLANNERS) + ")")
    parser.add_argument("--changes", default="{}", help="scenario changes (JSON)")
    args = parser.parse_args(argv)
    planners = PLANNERS if args.planners is None else tuple(
        (item.split(":")[0], float(item.split(":")[1])) for item in args.planners)
    changes = json.loads(args.changes)
    basis, metric = load_artefacts()
    print(f"{'vehicle':<10}{'configuration':<14}{'wind':<24}{'planner':<14}"
          f"{'RMSE m':>10}{'from 2 s':>10}{'/ first':>9}{'wall s':>8}")
    for vehicle in args.vehicles:
        model = IDEAL_VEHICLE if vehicle == "ideal" else VehicleModel()
        for config in args.configurations:
            for wind_name, wind in WINDS:
                reference = None
                for backend, period in planners:
                    sc = replace(figure8(12.0, duration=args.duration), wind=wind,
                                 vehicle=model)
                    if changes:
                        sc = scenario_from_dict(_merge(scenario_to_dict(sc), changes),
                                                "--changes")
                    sc = replace(sc, mpc=replace(sc.mpc, backend=backend, period=period))
                    start = time.perf_counter()
                    run = fly(config, sc, basis, metric)
                    wall = time.perf_counter() - start
                    rmse = run.metrics["rmse"]
                    reference = rmse if reference is None else reference
                    label = f"{backend} {1 / period:g} Hz"
                    print(f"{vehicle:<10}{config:<14}{wind_name:<24}{label:<14}"
                          f"{rmse:>10.4f}{late_rmse(run):>10.4f}{rmse / reference:>9.2f}"
                          f"{wall:>8.1f}", flush=True)


if __name__ == "__main__":
    main()
