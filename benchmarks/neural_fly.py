"""Neural-Fly's figure-8 at its wind speeds, scored by its metric, beside its real flights.

    python benchmarks/neural_fly.py [--spec examples/campaigns/neural-fly.yaml]
                                    [--table out/neural-fly.csv] [--workers 2] [--no-run]

Flies ``examples/campaigns/neural-fly.yaml`` (every configuration; a rerun resumes the
table) and prints, per truth, the mean position error after the first 10 s (Neural-Fly's
metric, ``settled_error``) of each configuration at each wind speed in cm with its 95 %
bootstrap interval, the paired ratio of that error to ``ml-mpc``'s on the same seed (the
geometric mean, with its interval), and below them the real-flight figures Neural-Fly
published (O'Connell et al. 2022, Science Robotics, table of tracking errors at 8.5 and
12.1 m/s: INDI 8.3 / 10.1 cm, L1 11.0 / 21.0 cm, Neural-Fly 5.4 / 8.9 cm). Those are real
flights of another vehicle in a wind tunnel; ours are this library's simulation: they
are beside each other for scale, not compared. The last line says whether ``ml-mpc`` is
below every other configuration at every wind speed (each other configuration's paired
ratio interval above 1).
"""

import argparse
import math
import os

from drake_mlmpc.campaign import read_results, run_campaign
from drake_mlmpc.campaign.execution import LocalExecutor
from drake_mlmpc.campaign.spec import load_campaign
from drake_mlmpc.campaign.statistics import summarize
from drake_mlmpc.flight.configurations import names as registered_configurations

#: Neural-Fly's published real-flight mean errors [cm] at 8.5 and 12.1 m/s.
PUBLISHED = {"INDI": {8.5: 8.3, 12.1: 10.1}, "L1": {8.5: 11.0, 12.1: 21.0},
             "Neural-Fly": {8.5: 5.4, 12.1: 8.9}}
REFERENCE = "ml-mpc"


def _speed(scenario: str) -> float:
    return float(scenario.split("wind")[-1])


def tables(rows, reference: str = REFERENCE):
    """{truth: {configuration: {speed: (mean, lo, hi, ratio, ratio_lo, ratio_hi, runs,
    crashed)}}}: ``settled_error`` [m] over the table's rows and its paired ratio to
    ``reference``'s run on the same scenario, truth and seed (the campaign summary's,
    :func:`~drake_mlmpc.campaign.statistics.summarize` with ``ratio_of``)."""
    out = {}
    for s in summarize(rows, reference, ratio_of="settled_error"):
        out.setdefault(s["truth"], {}).setdefault(s["configuration"], {})[
            _speed(s["scenario"])] = (
            s["settled_error_mean"], s["settled_error_lo"], s["settled_error_hi"],
            s["ratio_mean"], s["ratio_lo"], s["ratio_hi"], s["runs"], s["crashes"])
    return out


def format_tables(result, reference: str = REFERENCE) -> str:
    order = {c: i for i, c in enumerate(registered_configurations())}
    lines = []
    verdict = True
    for truth, configs in result.items():
        speeds = sorted({s for c in configs.values() for s in c})
        lines.append(f"\n{truth}: mean position error after 10 s [cm], mean [95% CI] "
                     f"(ratio to {reference}, paired)")
        lines.append("| configuration | " + " | ".join(f"{s:g} m/s" for s in speeds) + " |")
        lines.append("|---|" + "---|" * len(speeds))
        for config in sorted(configs, key=lambda c: (order.get(c, 99), c)):
            cells = []
            for s in speeds:
                mean, lo, hi, ratio, rlo, rhi, runs, crashed = configs[config].get(
                    s, (math.nan,) * 6 + (0, 0))
                cell = f"{100 * mean:.2f} [{100 * lo:.2f}, {100 * hi:.2f}]"
                if config != reference:
                    cell += f" ({ratio:.2f} [{rlo:.2f}, {rhi:.2f}])"
                    verdict = verdict and math.isfinite(rlo) and rlo > 1.0
                if crashed:
                    cell += f", {crashed} of {runs} crashed"
                cells.append(cell)
            lines.append(f"| {config} | " + " | ".join(cells) + " |")
        for name, figures in PUBLISHED.items():
            lines.append(f"| {name} (real flights, Neural-Fly's table) | " + " | ".join(
                f"{figures[s]:.1f}" if s in figures else "—" for s in speeds) + " |")
    lines.append(f"\n{reference} below every other configuration at every wind speed and "
                 f"truth (each paired interval above 1): {'yes' if verdict else 'no'}")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", default="examples/campaigns/neural-fly.yaml")
    parser.add_argument("--table", default=None, help="the results table (default: the "
                                                      "spec's output)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-run", action="store_true", help="read the table only")
    args = parser.parse_args(argv)
    spec = load_campaign(args.spec)
    table = args.table or spec["output"]
    if not args.no_run:
        os.makedirs(os.path.dirname(table) or ".", exist_ok=True)
        run_campaign(spec, table, LocalExecutor(args.workers))
    print(format_tables(tables(read_results(table))))


if __name__ == "__main__":
    main()
