"""Monte-Carlo campaigns: a grid of scenarios x truths x wind conditions x seeds x configurations.

A campaign spec (YAML, or the same dict)::

    name: reliability
    configurations: [ml-mpc]          # names of drake_mlmpc.flight.configurations (--config list),
                                      # or variants {name, configuration, changes: {...}}
    backend: rti                      # ipopt | sqp | rti (rti re-plans at 50 Hz)
    seeds: 50                         # 0..49, an explicit list, or {start: 100, count: 50}
    scenarios:                        # scenario files' contents (drake_mlmpc.scenario.files)
      - {preset: figure8}
      - {preset: obstacles}
    winds:                            # one grid axis; drawn per seed where a range is given
      - {speed: [0.0, 12.0], direction: random}
    truths:                           # optional axis: named scenario overrides, drawn per seed
      - {name: in-class}
      - {name: dryden, truth: {kind: dryden, turbulence: moderate}}
      - {name: mismatch, true_quadrotor: {mass: {uniform: [1.1, 1.2]}}}
    noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
    vehicle: ideal                    # optional: every scenario's vehicle model that names
                                      # none (a kind, or VehicleModel's fields); default realistic
    model: out/model.npz              # optional: a model and a metric of your own (paths
    metric: out/metric.npz            # relative to the spec file); default: the shipped ones

A scenario entry may carry its own ``winds`` list, which replaces the spec's for it. A
truth is a name and the fields it changes in the run's scenario (merged at any depth, over
the drawn wind); a value ``{uniform: [lo, hi]}`` or ``{choice: [a, b, ...]}`` is drawn per
seed. Each run draws its wind (a speed uniform in a ``[lo, hi]`` range, a ``random``
horizontal direction), its truth's values, its sensor noise and its turbulence from its
seed only, so a run's numbers do not depend on which worker ran it or in what order. Runs
go through an executor (a local process pool, or Dask distributed for a cluster) and stream
into one CSV row each as they finish; an interrupted campaign resumes where it stopped.

The package's modules each do one job: :mod:`~drake_mlmpc.campaign.spec` (the spec and the
runs it expands to), :mod:`~drake_mlmpc.campaign.execution` (one run, the executors, the
resumable loop), :mod:`~drake_mlmpc.campaign.table` (the CSV), :mod:`~drake_mlmpc.campaign.statistics`
(intervals and paired ratios), :mod:`~drake_mlmpc.campaign.formatting` (the tables) and
:mod:`~drake_mlmpc.campaign.tube` (calibrating and testing a tube by campaigns).
"""

from .execution import (DaskExecutor, LocalExecutor, execute_run, make_executor, run_campaign,
                        throughput_line)
from .formatting import format_pivot, format_summary
from .spec import (CampaignSpecError, RunSpec, campaign_reference, draw_values, draw_wind,
                   expand_campaign, load_campaign, run_scenario)
from .statistics import grid_notes, mean_ci, paired_reference, summarize
from .table import (COLUMNS, TEXT_COLUMNS, TIMING_COLUMNS, ResultsTableError, read_results,
                    read_table, row_truth)
from ..core.moved import module_getattr as _module_getattr

__all__ = ["COLUMNS", "TEXT_COLUMNS", "TIMING_COLUMNS", "CampaignSpecError", "DaskExecutor",
           "LocalExecutor", "ResultsTableError", "RunSpec", "campaign_reference", "draw_values", "draw_wind",
           "execute_run", "expand_campaign", "format_pivot", "format_summary", "grid_notes", "load_campaign",
           "make_executor", "mean_ci", "paired_reference", "read_results", "read_table", "row_truth", "run_campaign", "run_scenario",
           "summarize", "throughput_line"]


# Names this module held before 0.10 (or 0.5) import from their new places, with a warning.
__getattr__ = _module_getattr(__name__)
