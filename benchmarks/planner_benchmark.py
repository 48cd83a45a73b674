"""Planner solve time (median, p90) along the figure-8 and the closed loop's real-time factor.

    python benchmarks/planner_benchmark.py [--duration 16] [--no-closed-loop]
"""

import argparse
import logging

from drake_mlmpc.report.timing import print_planner_benchmark


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=16.0, help="trajectory length [s]")
    parser.add_argument("--no-closed-loop", action="store_true")
    args = parser.parse_args(argv)
    # Each solve stopped at Ipopt's iteration cap logs a hint; the table counts them (ok %).
    logging.getLogger("drake").setLevel(logging.ERROR)
    print_planner_benchmark(args.duration, closed_loop=not args.no_closed_loop)


if __name__ == "__main__":
    main()
