"""The speed of this tree against an earlier revision's, side by side in one run.

    python benchmarks/before_after.py --before REV [--repeats 3] [--duration 16]

The revision is exported with ``git archive`` into a temporary folder and each measurement
runs in a fresh interpreter with that tree (or this one) first on the path, the two
alternating ``--repeats`` times:

1. the 100 Hz path per system, own time per call (``benchmarks/step_systems.py``, this
   tree's harness on both trees);
2. the full method's closed loop (ml-mpc, RTI at 50 Hz, the figure-8 in the 12 m/s
   crosswind, ``--duration`` s): real-time factor, and RMSE, which must not move;
   this tree's QP back ends each (``osqp``, and ``condensed`` where this tree has it).

Per call, the fastest of the repeats (each already the fastest of five rounds); per flight,
the best and the median real-time factor. A shared machine only ever slows a run down,
and here by up to twice, in phases of seconds: the fastest run is the steadier estimate.
Absolute times move between runs, the ratios in one run much less.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

FLIGHT = """
import json, logging, sys
from dataclasses import replace
logging.getLogger("drake").setLevel(logging.ERROR)
import os, drake_mlmpc
if os.path.isdir(os.path.join(os.path.dirname(drake_mlmpc.__file__), "flight")):  # 0.10 on
    from drake_mlmpc.flight.artefacts import load_artefacts
    from drake_mlmpc.flight.runner import fly
    from drake_mlmpc.scenario.scenario import figure8
else:  # a tree before 0.10, its modules still flat
    from drake_mlmpc.artefacts import load_artefacts
    from drake_mlmpc.runner import fly
    from drake_mlmpc.scenarios import figure8
basis, metric = load_artefacts()
duration, qp = float(sys.argv[1]), sys.argv[2]
sc = figure8(12.0, duration=duration)
if hasattr(sc, "vehicle"):  # since 0.10: the vehicle every tree before it flies
    sc = replace(sc, vehicle=replace(sc.vehicle, kind="ideal"))
mpc = replace(sc.mpc, backend="rti", period=0.02)
if qp != "osqp":
    mpc = replace(mpc, qp=qp)
fly("ml-mpc", replace(sc, mpc=replace(mpc), duration=1.0), basis, metric)  # warm-up
run = fly("ml-mpc", replace(sc, mpc=mpc), basis, metric).result
print(json.dumps({"rtf": run.realtime_factor, "rmse": run.rmse}))
"""


def export(rev: str, folder: str) -> str:
    """The tree of ``rev`` under ``folder`` (git archive | tar)."""
    archive = subprocess.run(["git", "-C", ROOT, "archive", rev], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
    return folder


def _run(tree: str, args) -> dict:
    env = dict(os.environ, PYTHONPATH=tree)
    out = subprocess.run([sys.executable] + args, env=env, cwd=tempfile.gettempdir(),
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _has_condensed(tree: str) -> bool:
    params = os.path.join(tree, "drake_mlmpc", "model", "params.py")
    if not os.path.exists(params):  # a tree before 0.10
        params = os.path.join(tree, "drake_mlmpc", "params.py")
    with open(params, encoding="utf-8") as f:
        return '"condensed"' in f.read()


def compare(before: str, repeats: int = 5, duration: float = 16.0) -> str:
    with tempfile.TemporaryDirectory() as folder:
        trees = {"before": export(before, folder), "after": ROOT}
        steps = {k: [] for k in trees}
        flights = {}
        for _ in range(repeats):
            for name, tree in trees.items():
                steps[name].append(_run(tree, [os.path.join(HERE, "step_systems.py"),
                                               "--json"]))
                qps = ["osqp"] + (["condensed"] if _has_condensed(tree) else [])
                for qp in qps:
                    flights.setdefault((name, qp), []).append(
                        _run(tree, ["-c", FLIGHT, str(duration), qp]))
    lines = [f"Before ({before}) and after (this tree), {repeats} runs alternating",
             "", "The 100 Hz path per system: own time per call (benchmarks/step_systems.py)",
             f"{'callback':<32}{'before us':>10}{'after us':>10}{'after/before':>14}"
             f"{'calls/s':>9}"]
    total = {"before": 0.0, "after": 0.0}
    for label in steps["after"][0]:
        us = {k: min(run[label][0] for run in steps[k]) for k in trees}
        rate = steps["after"][0][label][1]
        for k in trees:
            total[k] += us[k] * rate
        lines.append(f"{label:<32}{us['before']:>10.1f}{us['after']:>10.1f}"
                     f"{us['after'] / us['before']:>14.2f}{rate:>9.0f}")
    lines.append(f"{'per simulated second [ms]':<32}{total['before'] / 1e3:>10.1f}"
                 f"{total['after'] / 1e3:>10.1f}{total['after'] / total['before']:>14.2f}")
    lines += ["", f"Closed loop: ml-mpc, RTI at 50 Hz, figure-8 ({duration:g} s), 12 m/s "
              "crosswind", f"{'tree, QP':<20}{'RTF runs':>26}{'best':>7}{'ratio':>7}"
              f"{'median':>8}{'ratio':>7}{'RMSE m':>11}{'dRMSE m':>10}"]
    before_runs = [r["rtf"] for r in flights[("before", "osqp")]]
    base_best, base_median = max(before_runs), statistics.median(before_runs)
    base_rmse = flights[("before", "osqp")][0]["rmse"]
    for (name, qp), runs in flights.items():
        rtf = [r["rtf"] for r in runs]
        rmse = runs[0]["rmse"]
        best, median = max(rtf), statistics.median(rtf)
        lines.append(f"{name + ', ' + qp:<20}{' '.join(f'{v:.2f}' for v in rtf):>26}"
                     f"{best:>7.2f}{best / base_best:>7.2f}{median:>8.2f}"
                     f"{median / base_median:>7.2f}{rmse:>11.6f}{rmse - base_rmse:>10.1e}")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", required=True, help="the earlier revision (git)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=16.0, help="flight length [s]")
    args = parser.parse_args(argv)
    print(compare(args.before, args.repeats, args.duration))


if __name__ == "__main__":
    main()
