"""The paper's soft landing (Fig. 4): descend to the ground and onto a moving platform.

Reports the final height error and the vertical speed at touchdown for each
configuration, nominal against the full method.

    python examples/soft_landing.py [--config all] [--backend ipopt] [--plots out]
    python examples/soft_landing.py --gain-sweep   # nominal error against its feedback gains
"""

import argparse

from drake_mlmpc.runner import (CONFIGS, format_table, nominal_landing_gain_sweep,
                                run_experiment, write_json)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="all", choices=[*CONFIGS, "all"])
    parser.add_argument("--backend", default="ipopt", choices=["ipopt", "sqp", "rti"])
    parser.add_argument("--plots", default=None)
    parser.add_argument("--json", default=None)
    parser.add_argument("--gain-sweep", action="store_true",
                        help="only the nominal landing, at several position-feedback gains")
    args = parser.parse_args(argv)
    if args.gain_sweep:
        print(f"{'omega [rad/s]':>14}{'final height error [cm]':>25}{'touchdown v_z [m/s]':>21}")
        for row in nominal_landing_gain_sweep():
            print(f"{row['omega']:>14.1f}{100 * row['final_height_error']:>25.1f}"
                  f"{row['touchdown_vertical_speed']:>21.3f}")
        return
    configs = CONFIGS if args.config == "all" else (args.config,)
    runs = run_experiment("landing", configs, args.backend, plots=args.plots)
    print(format_table(runs))
    if args.json:
        write_json(runs, args.json, "landing", args.backend)


if __name__ == "__main__":
    main()
