"""Campaign throughput: runs per minute of the reliability campaign, this tree against an
earlier revision's, back to back in one run.

    python benchmarks/campaign_throughput.py --before REV [--seeds 20] [--workers 2]

The campaign is ``examples/campaigns/reliability.yaml`` (the full method with RTI at 50 Hz,
the figure-8 and the obstacle course, each run with its own wind and sensor noise) with
``--seeds`` seeds (the spec's own 100 give its 200 runs). Each tree flies it through its own
``drake-mlmpc campaign`` command on ``--workers`` local workers, into a fresh table, and
the command's own throughput line (runs per minute, worker start-up included) is read back;
this tree flies it twice, with its QP in OSQP's form and condensed. The RMSE of every run
is compared between the tables: the same runs must fly the same.
"""

import argparse
import csv
import os
import re
import subprocess
import sys
import tempfile

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SPEC = os.path.join(ROOT, "examples", "campaigns", "reliability.yaml")


def _spec(folder: str, seeds: int, qp: str, tree: str = ROOT) -> str:
    with open(SPEC, encoding="utf-8") as f:
        spec = yaml.safe_load(f)
    spec["seeds"] = seeds
    if not os.path.isdir(os.path.join(tree, "drake_mlmpc", "core")):
        # A tree before 0.10 has no vehicle models (it flies the ideal vehicle the spec names).
        spec.pop("vehicle", None)
    if qp != "osqp":
        spec["scenarios"] = [dict(s, mpc=dict(s.get("mpc", {}), qp=qp)) for s in spec["scenarios"]]
    path = os.path.join(folder, f"reliability-{qp}.yaml")
    with open(path, "w", encoding="utf-8") as f:
        yaml.safe_dump(spec, f)
    return path


def fly(tree: str, spec: str, output: str, workers: int):
    """(runs per minute, seconds) from the campaign command's throughput line."""
    env = dict(os.environ, PYTHONPATH=tree)
    done = subprocess.run([sys.executable, "-m", "drake_mlmpc.cli", "campaign", spec,
                           "--output", output, "--workers", str(workers)], env=env,
                          cwd=tempfile.gettempdir(), capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-2000:])
    match = re.search(r"flew (\d+) runs in (\d+) s.*: ([0-9.]+) runs/min", done.stderr)
    if match is None:
        raise RuntimeError(f"no throughput line in: {done.stderr[-2000:]}")
    return float(match.group(3)), float(match.group(2)), int(match.group(1))


def _rmse(path: str) -> dict:
    with open(path, newline="", encoding="utf-8") as f:
        return {row["run_id"]: float(row["rmse"]) for row in csv.DictReader(f)}


def compare(before: str, seeds: int = 20, workers: int = 2) -> str:
    from before_after import export
    with tempfile.TemporaryDirectory() as folder:
        os.makedirs(os.path.join(folder, "before"))
        old = export(before, os.path.join(folder, "before"))
        cases = (("before, osqp", old, "osqp"), ("after, osqp", ROOT, "osqp"),
                 ("after, condensed", ROOT, "condensed"))
        results, tables = [], {}
        for name, tree, qp in cases:
            table = os.path.join(folder, name.replace(", ", "-") + ".csv")
            results.append((name,) + fly(tree, _spec(folder, seeds, qp, tree), table, workers))
            tables[name] = _rmse(table)
    lines = [f"Reliability campaign, {2 * seeds} runs ({seeds} seeds x 2 scenarios), "
             f"{workers} workers, back to back", f"{'tree, QP':<20}{'runs':>6}{'s':>7}"
             f"{'runs/min':>10}{'vs before':>11}{'max |dRMSE| m':>15}"]
    base = results[0][1]
    reference = tables["before, osqp"]
    for name, rate, seconds, runs in results:
        drift = max(abs(tables[name][k] - reference[k]) for k in reference)
        lines.append(f"{name:<20}{runs:>6}{seconds:>7.0f}{rate:>10.1f}{rate / base:>11.2f}"
                     f"{drift:>15.1e}")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", required=True, help="the earlier revision (git)")
    parser.add_argument("--seeds", type=int, default=20, help="seeds (runs = 2 x seeds)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    sys.path.insert(0, HERE)
    print(compare(args.before, args.seeds, args.workers))


if __name__ == "__main__":
    main()
