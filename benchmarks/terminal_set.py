"""The landings with and without the terminal set X_goal of eq. ocp_goal (5 cm, 0.1 m/s
around the reference's final knot), for the nominal and the full method on both back ends.

    .venv/bin/python benchmarks/terminal_set.py
"""

import math
from dataclasses import replace

from drake_mlmpc.flight.artefacts import load_artefacts
from drake_mlmpc.planner.backends import with_backend
from drake_mlmpc.flight.runner import fly
from drake_mlmpc.scenario.scenario import landing_on


def main():
    basis, metric = load_artefacts()
    print(f"{'surface':<10}{'backend':<8}{'configuration':<14}{'X_goal':<8}{'RMSE m':>9}"
          f"{'max m':>8}{'final m':>9}{'fallbacks':>10}")
    for surface in ("ground", "platform"):
        for backend in ("ipopt", "rti"):
            for config in ("nominal", "ml-mpc"):
                for on in (False, True):
                    sc = with_backend(landing_on(surface), backend)
                    if not on:
                        sc = replace(sc, mpc=replace(sc.mpc, terminal_position_tolerance=math.inf,
                                                     terminal_velocity_tolerance=math.inf))
                    m = fly(config, sc, basis, metric).metrics
                    print(f"{surface:<10}{backend:<8}{config:<14}{'on' if on else 'off':<8}"
                          f"{m['rmse']:>9.4f}{m['max_error']:>8.4f}{m['final_error']:>9.4f}"
                          f"{m['fallbacks']:>10d}", flush=True)


if __name__ == "__main__":
    main()
