"""Two tube campaigns' tables compared on the flights they share (the same course and
seed, so the same wind and noise): contacts, the body's closest approach, goal reached,
time to goal (paired) and path length, per course.

    python examples/tubes/compare.py out/tube-binding-test.csv out/tube-binding-heuristic.csv

A scenario named COURSE-SUFFIX in either table counts as COURSE.
"""

import argparse
import os

import numpy as np

from drake_mlmpc.campaign.table import read_table


def by_flight(path):
    return {(str(r["scenario"]).split("-")[0], int(r["seed"])): r for r in read_table(path)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("first")
    parser.add_argument("second")
    args = parser.parse_args()
    tables = {args.first: by_flight(args.first), args.second: by_flight(args.second)}
    shared = sorted(set(tables[args.first]) & set(tables[args.second]))
    print(f"{'course':<9}{'table':<34}{'runs':>5}{'contacts':>9}{'clearance min / median m':>26}"
          f"{'goal':>6}{'to goal s':>10}{'path m':>8}")
    for course in sorted({k[0] for k in shared}):
        keys = [k for k in shared if k[0] == course]
        for name, table in tables.items():
            rows = [table[k] for k in keys]
            clear = np.array([r["min_clearance"] for r in rows])
            goal = np.array([r["time_to_goal"] for r in rows])
            length = np.array([r["path_length"] for r in rows])
            ok = np.isfinite(goal)
            print(f"{course:<9}{os.path.basename(name)[:33]:<34}{len(rows):>5}{int(np.sum(clear < 0)):>9}"
                  f"{f'{clear.min():.3f} / {np.median(clear):.3f}':>26}{int(ok.sum()):>6}"
                  f"{(f'{goal[ok].mean():.2f}' if ok.any() else '-'):>10}{length.mean():>8.2f}")
        a, b = (tables[args.first], tables[args.second])
        both = [k for k in keys if np.isfinite(a[k]["time_to_goal"]) and np.isfinite(b[k]["time_to_goal"])]
        if both:
            d = np.array([a[k]["time_to_goal"] - b[k]["time_to_goal"] for k in both])
            print(f"{'':<9}time to goal, first - second: mean {d.mean():+.3f} s, largest "
                  f"|difference| {np.abs(d).max():.2f} s over {len(both)} pairs")


if __name__ == "__main__":
    main()
