"""The PNG plots of a run (``--plots DIR``): path, errors and disturbance force per scenario,
each configuration in its registry colour (:func:`~drake_mlmpc.flight.configurations.colour_of`)."""

from __future__ import annotations

import os
from typing import Dict, List

import numpy as np

from ..flight.configurations import colour_of
from ..core.files import atomic_path
from ..flight.runner import Run
from ..scenario.scenario import Scenario, disturbance_summary


def write_plots(runs: List[Run], folder: str, experiment: str) -> List[str]:
    """Three PNGs per scenario flown, ``{scenario}_path.png``, ``{scenario}_error.png`` and
    ``{scenario}_force.png``, drawn for what the scenario is (its reference, obstacles and
    disturbance, not the experiment's name), each configuration in its registry colour:

    * path: a figure-8 in the x-z plane with, below, the deviation across the figure's
      plane (y) over time; a landing as height over the surface against time, with the
      surface; an obstacle course in the x-y plane with the obstacles and the wind;
    * error: the position error to the reference over time and, below, the error to the
      plan being flown on a log scale, with the tube the planner inflated the obstacles by
      where it flew one; configurations that logged no plan are named there;
    * force: the true disturbance force and each estimate phi a_hat per axis [N] (left out
      when no configuration estimates it).

    ``experiment`` names the figures' titles; each subtitle names the disturbance."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(folder, exist_ok=True)
    groups: Dict[str, List[Run]] = {}
    for r in runs:
        groups.setdefault(r.scenario.name, []).append(r)
    paths = []
    for name, group in groups.items():
        scenario = group[0].scenario
        title = f"{experiment}: {name}"
        paths.append(_plot_path(plt, group, scenario, folder, title))
        paths.append(_plot_error(plt, group, folder, title))
        if any(r.result.estimate is not None for r in group):
            paths.append(_plot_force(plt, group, folder, title))
    return paths


def disturbance_line(group: List[Run]) -> str:
    """What pushed the vehicles of ``group``: the scenario's wind and truth (or the class of
    a disturbance source flown in place of the truth)."""
    return disturbance_summary(group[0].scenario, group[0].result.disturbance_source)


def _label(r: Run) -> str:
    return f"{r.configuration} (RMSE {r.metrics['rmse']:.3f} m)"


def _plot_path(plt, group: List[Run], scenario: Scenario, folder: str, title: str) -> str:
    first = group[0].result
    pushed = disturbance_line(group)
    if scenario.is_landing:
        fig, ax = plt.subplots(figsize=(8, 4.5))
        surface = scenario.reference.surface(first.times)[:, 2]
        ax.plot(first.times, first.references[:, 2] - surface, "k--", lw=1,
                label="reference")
        ax.axhline(0.0, color="0.3", lw=3, label="surface")
        for r in group:
            s = scenario.reference.surface(r.result.times)[:, 2]
            ax.plot(r.result.times, r.result.states[:, 2] - s, color=colour_of(r.configuration),
                    label=_label(r))
        ax.set(xlabel="t [s]", ylabel="height over the surface [m]",
               title=f"{title}: height over the surface (reference dashed)\n{pushed}")
        return _save(fig, ax, folder, f"{scenario.name}_path.png")
    if scenario.obstacles:
        import matplotlib.patches as patches
        fig, ax = plt.subplots(figsize=(8, 5))
        ax.plot(first.references[:, 0], first.references[:, 1], "k--", lw=1, label="reference")
        body = scenario.simulated_quadrotor.body_radius  # the body contacts are scored for
        for i, o in enumerate(scenario.obstacles):
            ax.add_patch(patches.Circle(o.centre[:2], o.radius, color="r", alpha=0.3))
            if body > 0:  # where the centre may not go: the obstacle grown by the body
                ax.add_patch(patches.Circle(o.centre[:2], o.grown_radius(body), fill=False,
                                            color="r", ls=":", lw=1,
                                            label="grown by the body" if i == 0 else None))
        for r in group:
            ax.plot(r.result.states[:, 0], r.result.states[:, 1],
                    color=colour_of(r.configuration), label=_label(r))
        w = scenario.wind.speed * np.asarray(scenario.wind.unit_direction)
        if np.linalg.norm(w[:2]) > 0:
            x0, y0 = first.references[0, 0:2]
            ax.annotate("", xy=(x0 + 0.05 * w[0], y0 - 0.6 + 0.05 * w[1]), xytext=(x0, y0 - 0.6),
                        arrowprops=dict(arrowstyle="->", color="0.25", lw=2))
            ax.text(x0, y0 - 0.7, f"wind {scenario.wind.speed:g} m/s", color="0.25",
                    fontsize=8, va="top")
        ax.set(xlabel="x [m]", ylabel="y [m]",
               title=f"{title}: path seen from above (reference dashed)\n{pushed}")
        ax.set_aspect("equal", adjustable="datalim")
        return _save(fig, ax, folder, f"{scenario.name}_path.png")
    fig, (ax, ax_y) = plt.subplots(2, 1, figsize=(8, 7), height_ratios=(2, 1))
    ax.plot(first.references[:, 0], first.references[:, 2], "k--", lw=1, label="reference")
    for r in group:
        ax.plot(r.result.states[:, 0], r.result.states[:, 2], color=colour_of(r.configuration),
                label=_label(r))
        ax_y.plot(r.result.times, r.result.states[:, 1] - r.result.references[:, 1],
                  color=colour_of(r.configuration))
    ax.set(xlabel="x [m]", ylabel="z [m]", title=f"{title}: path in the x-z plane "
           f"(reference dashed)\n{pushed}")
    ax.set_aspect("equal", adjustable="datalim")
    ax_y.axhline(0.0, color="k", lw=0.8, ls="--")
    ax_y.set(xlabel="t [s]", ylabel="y - y_r [m]",
             title="deviation across the figure's plane (y)")
    ax_y.grid(True, alpha=0.3)
    return _save(fig, ax, folder, f"{scenario.name}_path.png")


def _plot_error(plt, group: List[Run], folder: str, title: str) -> str:
    planned = [r for r in group if "desired_state" in r.result.signals]
    unplanned = [r.configuration for r in group if "desired_state" not in r.result.signals]
    fig, axes = plt.subplots(2 if planned else 1, 1, figsize=(8, 7.5 if planned else 4),
                             squeeze=False)
    ax = axes[0, 0]
    for r in group:
        e = np.linalg.norm(r.result.states[:, 0:3] - r.result.references[:, 0:3], axis=1)
        ax.plot(r.result.times, e, color=colour_of(r.configuration), label=_label(r))
    ax.set(xlabel="t [s]", ylabel="|p - p_r| [m]", title=f"{title}: error to the reference")
    if planned:
        ax_p = axes[1, 0]
        tubes = False
        for r in planned:
            d = r.result.signals["desired_state"]
            n = min(len(d), len(r.result.states))
            e = np.linalg.norm(r.result.states[:n, 0:3] - d[:n, 0:3], axis=1)
            # On a log scale every configuration is visible, the millimetres of the adaptive
            # ones beside the decimetres of the nominal one; a zero error is drawn at 1e-6 m.
            ax_p.plot(r.result.times[:n], np.maximum(e, 1e-6), color=colour_of(r.configuration),
                      label=r.configuration)
            margins = r.result.signals.get("tube_margins")
            if margins is not None and np.any(margins[:, 0] > 0):
                times = r.result.signal_times["tube_margins"]
                ax_p.step(times, margins[:, 0], where="post", color=colour_of(r.configuration),
                          ls="--", lw=1.2, label=f"{r.configuration}: tube e_1 "
                          f"({r.metrics.get('tube', 'flown')})")
                tubes = True
        ax_p.set_yscale("log")
        what = "error to the plan being flown (log scale)"
        if tubes:
            what += "; dashed: the tube e_1 the obstacles were inflated by"
        ax_p.set(xlabel="t [s]", ylabel="|p - p_d| [m]", title=what)
        ax_p.grid(True, alpha=0.3, which="both")
        ax_p.legend(fontsize=7)
        if unplanned:
            ax_p.text(0.01, 0.02, f"not shown (no plan logged): {', '.join(unplanned)}",
                      transform=ax_p.transAxes, fontsize=8, color="0.3")
    return _save(fig, ax, folder, f"{group[0].scenario.name}_error.png")


def _plot_force(plt, group: List[Run], folder: str, title: str) -> str:
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    first = group[0].result
    for k, axis in enumerate("xyz"):
        ax = axes[k]
        if first.true_force is not None:
            ax.plot(first.times, first.true_force[:, k], "k", lw=2, alpha=0.5, label="true")
        for r in group:
            if r.result.estimate is not None:
                ax.plot(r.result.times, r.result.estimate[:, k],
                        color=colour_of(r.configuration), label=f"{r.configuration}: phi a_hat")
        ax.set(ylabel=f"f_{axis} [N]")
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"{title}: disturbance force, true and estimated\n{disturbance_line(group)}")
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7)
    return _save(fig, axes[0], folder, f"{group[0].scenario.name}_force.png")


def _save(fig, ax, folder: str, name: str) -> str:
    import matplotlib.pyplot as plt
    ax.grid(True, alpha=0.3)
    if ax.get_lines():
        ax.legend(fontsize=7)
    fig.tight_layout()
    path = os.path.join(folder, name)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
