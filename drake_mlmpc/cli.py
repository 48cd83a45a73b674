"""The ``drake-mlmpc`` command."""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="drake-mlmpc", description="drake-mlmpc: "
                                     "disturbance-aware quadrotor planning and control")
    sub = parser.add_subparsers(dest="command", required=True)
    fig = sub.add_parser("figure8", help="the figure-8 comparison (nominal MPC, with/without wind)")
    fig.add_argument("--out", default="out")
    fig.add_argument("--duration", type=float, default=16.0)
    fig.add_argument("--wind", type=float, nargs="+", default=[0.0, 12.0])
    fig.add_argument("--no-record", action="store_true")
    bench = sub.add_parser("benchmark", help="planner solve times and closed-loop real-time factor")
    bench.add_argument("--duration", type=float, default=16.0)
    args = parser.parse_args(argv)
    if args.command == "figure8":
        from .experiments import format_results, run_figure8_comparison
        out = run_figure8_comparison(args.wind, args.duration, args.out, not args.no_record)
        print(format_results(out.results))
        for path in out.html_files + ([out.plot_file] if out.plot_file else []):
            print(f"wrote {path}")
    elif args.command == "benchmark":
        from .benchmarking import print_planner_benchmark
        print_planner_benchmark(duration=args.duration)
    return 0


if __name__ == "__main__":
    sys.exit(main())
