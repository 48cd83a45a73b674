"""The paper's figure-8 comparison: run, score, record and plot."""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from typing import Iterable, List, Optional

import numpy as np

from .runner import build
from .scenarios import Scenario, figure8
from .simulation import RunResult, simulate

#: The paper's configurations that exist so far, by name.
CONFIGURATIONS = {
    "nominal": "nominal MPC + position PD",
    "ml_cbac": "nominal MPC + ML-CBAC",
    "ml_mpc": "ML-MPC + CBAC (the full method)",
}


@dataclass(frozen=True)
class ComparisonOutput:
    """Results of :func:`run_figure8_comparison` and the files it wrote."""

    results: List[RunResult]
    html_files: List[str]
    plot_file: Optional[str]


def format_results(results: Iterable[RunResult]) -> str:
    """A plain-text table of the runs."""
    lines = [f"{'configuration:scenario':<28}{'RMSE [m]':>10}{'max [m]':>10}{'solves':>8}{'failed':>8}"
             f"{'median solve [ms]':>19}{'RTF':>7}{'|f_d| [N]':>11}{'est. err [N]':>14}"]
    for r in results:
        med = 1000 * float(np.median(r.solve_times)) if len(r.solve_times) else float("nan")
        force = err = float("nan")
        if r.true_force is not None:
            force = float(np.sqrt(np.mean(np.sum(r.true_force**2, axis=1))))
            e = r.estimate - r.true_force
            err = float(np.sqrt(np.mean(np.sum(e * e, axis=1))))
        lines.append(f"{r.name:<28}{r.rmse:>10.4f}{r.max_error:>10.4f}{r.solves:>8d}"
                     f"{r.failures:>8d}{med:>19.1f}{r.realtime_factor:>7.2f}{force:>11.3f}"
                     f"{err:>14.3f}")
    lines.append("|f_d|: RMS of the true disturbance force; est. err: RMS error of the online "
                 "estimate phi a_hat (shipped model).")
    return "\n".join(lines)


def plot_results(results: List[RunResult], path: str) -> str:
    """Writes a PNG: x-z path against the reference, lateral deviation y and position error."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with_force = any(r.true_force is not None for r in results)
    fig, axes = plt.subplots(1, 4 if with_force else 3, figsize=(20 if with_force else 15, 4.5))
    ref = results[0].references
    axes[0].plot(ref[:, 0], ref[:, 2], "k--", lw=1.2, label="reference")
    for r in results:
        axes[0].plot(r.states[:, 0], r.states[:, 2], label=f"{r.name} (RMSE {r.rmse:.3f} m)")
        axes[1].plot(r.times, r.states[:, 1], label=r.name)
        err = np.linalg.norm(r.states[:, 0:3] - r.references[:, 0:3], axis=1)
        axes[2].plot(r.times, err, label=r.name)
    axes[0].axhline(0.0, color="0.5", lw=0.8)
    axes[0].set(xlabel="x [m]", ylabel="z [m]", title="figure-8 in the x-z plane (ground z = 0)")
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[1].set(xlabel="t [s]", ylabel="y [m]", title="lateral deviation (wind along +y)")
    axes[2].set(xlabel="t [s]", ylabel="|p - p_r| [m]", title="position error")
    if with_force:
        for r in results:
            if r.true_force is None:
                continue
            line, = axes[3].plot(r.times, np.linalg.norm(r.true_force, axis=1), lw=1.5,
                                 label=f"{r.name} true")
            axes[3].plot(r.times, np.linalg.norm(r.estimate, axis=1), "--", color=line.get_color(),
                         lw=1.2, label=f"{r.name} phi a_hat")
        axes[3].set(xlabel="t [s]", ylabel="|f_d| [N]", title="disturbance force: true and online estimate")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run_figure8_comparison(wind_speeds=(0.0, 12.0), duration: float = 16.0,
                           out_dir: Optional[str] = None, record: bool = True,
                           scenarios: Optional[List[Scenario]] = None,
                           estimator_basis="shipped",
                           configurations=("nominal", "ml_cbac", "ml_mpc")) -> ComparisonOutput:
    """Runs each configuration on the figure-8 for each wind speed.

    ``configurations``: names from :data:`CONFIGURATIONS`. ``estimator_basis``: the
    learned basis of the AdaptiveEstimator (``"shipped"``: the package's model);
    in the nominal configuration it only observes, in ML-CBAC it feeds the CBAC.

    With ``out_dir``, writes one standalone Meshcat HTML recording per run
    (``<name>.html``) and ``figure8_comparison.png``.
    """
    if scenarios is None:
        scenarios = [figure8(w, duration=duration) for w in wind_speeds]
    if isinstance(estimator_basis, str) and estimator_basis == "shipped":
        from .learning import load_shipped_model
        estimator_basis = load_shipped_model()
    if estimator_basis is None and set(configurations) & {"ml_cbac", "ml_mpc"}:
        raise ValueError("the ml_cbac and ml_mpc configurations need a learned basis")
    meshcat = None
    if out_dir is not None:
        os.makedirs(out_dir, exist_ok=True)
        if record:
            from pydrake.geometry import Meshcat
            meshcat = Meshcat()
    for name in configurations:
        if name not in CONFIGURATIONS:
            raise ValueError(f"unknown configuration {name!r}; known: {sorted(CONFIGURATIONS)}")
    results, html_files = [], []
    for name in configurations:
        for base in scenarios:
            scenario = replace(base, name=f"{name}:{base.name}")
            if meshcat is not None:
                meshcat.Delete()
                meshcat.DeleteRecording()
            built = build(name.replace("_", "-"), scenario, meshcat, estimator_basis)
            result = simulate(built, meshcat=meshcat)
            results.append(result)
            if meshcat is None:
                continue
            # The plan line shows only the last plan; the recorded knots animate the plan.
            meshcat.Delete("/drake/mlmpc/plan")
            path = os.path.join(out_dir, f"{scenario.name.replace(':', '_')}.html")
            with open(path, "w") as f:
                f.write(meshcat.StaticHtml())
            html_files.append(path)
    plot_file = None
    if out_dir is not None:
        plot_file = plot_results(results, os.path.join(out_dir, "figure8_comparison.png"))
    return ComparisonOutput(results, html_files, plot_file)
