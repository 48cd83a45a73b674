"""How much of the nominal configuration's landing error its position feedback sets:
the paper's soft landing (Fig. 4) flown at several feedback gains (k_p = w^2,
k_v = 2 zeta w). ``drake-mlmpc run landing`` compares the configurations.

    python examples/soft_landing.py [--surface ground|platform]
"""

import argparse
from dataclasses import replace

from drake_mlmpc.model.params import TrackingGains
from drake_mlmpc.flight.runner import fly
from drake_mlmpc.scenario.scenario import landing_on


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--surface", default="ground", choices=["ground", "platform"])
    parser.add_argument("--omegas", type=float, nargs="+", default=[4.0, 3.0, 2.5, 2.0],
                        help="natural frequencies of the position feedback [rad/s]")
    parser.add_argument("--damping", type=float, default=0.9)
    args = parser.parse_args(argv)
    print(f"{'omega [rad/s]':>14}{'final height error [cm]':>25}{'touchdown v_z [m/s]':>21}")
    for w in args.omegas:
        gains = TrackingGains(k_position=(w * w,) * 3, k_velocity=(2 * args.damping * w,) * 3)
        m = fly("nominal", replace(landing_on(args.surface), tracking=gains)).metrics
        print(f"{w:>14.1f}{100 * m['final_height_error']:>25.1f}"
              f"{m['touchdown_vertical_speed']:>21.3f}")


if __name__ == "__main__":
    main()
