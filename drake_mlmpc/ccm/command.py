"""Synthesize, verify and save the contraction metric: what ``drake-mlmpc ccm`` runs."""

from __future__ import annotations

import os
import time

from ..model.params import QuadrotorParams
from .synthesis import SynthesisConfig, synthesize, verify


def synthesize_and_report(output: str, config: SynthesisConfig = SynthesisConfig(),
                          params: QuadrotorParams = QuadrotorParams(), progress: bool = True):
    """Runs the synthesis, verifies both metric kinds on held-out points, saves, and returns
    (metric, report lines)."""
    start = time.perf_counter()
    metric = synthesize(config, params, progress=progress)
    synth_time = time.perf_counter() - start
    fraction = verify(metric, params, config.verify_points, config.seed + 1)
    lines = ["line search (constant metric on the grid corners):",
             f"  {'alpha [1/s]':>12}{'omega_chi':>12}{'alpha/sqrt(omega_chi)':>24}"]
    for a, chi, score in metric.metadata.get("line_search", []):
        lines.append(f"  {a:>12.2f}{chi:>12.3f}{score:>24.4f}")
    for item in metric.metadata.get("rejected_alphas", []):
        lines.append(f"  alpha = {item['alpha']:g} rejected on the full grid: {item['reason'][:160]}")
    n_grid = metric.nu.size
    lines += [f"alpha = {metric.alpha:g} 1/s, omega_chi = {metric.omega_chi:.3f} (pointwise, "
              f"max over {n_grid} grid points), nu <= {config.nu_max:g}",
              f"held-out points satisfying the contraction condition (pointwise metric): "
              f"{100 * fraction:.1f} % of {config.verify_points}"]
    if metric.constant_w_bar is not None:
        const = verify(metric.with_kind("constant"), params, config.verify_points, config.seed + 1)
        lines.append(f"constant metric: alpha = {metric.constant_alpha:g} 1/s, omega_chi = "
                     f"{metric.constant_omega_chi:.3f}, held-out points satisfying it: "
                     f"{100 * const:.1f} %")
    else:
        lines.append("constant metric: infeasible on the grid for every candidate alpha")
    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    metric.metadata["verified_fraction"] = fraction
    metric.save(output)
    lines += [f"synthesis wall time: {synth_time:.1f} s", f"wrote {output}"]
    return metric, lines
