"""A transit past obstacles in a crosswind, with the planners keeping their plans clear
(the ML-MPC inflating the obstacles by its tube); reports the minimum clearance to each.

    python examples/obstacle_course.py [--config all] [--backend ipopt] [--html out/obstacles.html]
"""

import argparse

from drake_mlmpc.runner import CONFIGS, format_table, run_experiment, write_json


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="all", choices=[*CONFIGS, "all"])
    parser.add_argument("--backend", default="ipopt", choices=["ipopt", "sqp", "rti"])
    parser.add_argument("--html", default=None)
    parser.add_argument("--plots", default=None)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    configs = CONFIGS if args.config == "all" else (args.config,)
    runs = run_experiment("obstacles", configs, args.backend, args.html, args.plots)
    print(format_table(runs))
    if args.json:
        write_json(runs, args.json, "obstacles", args.backend)


if __name__ == "__main__":
    main()
