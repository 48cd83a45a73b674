"""Flying a campaign: one run (never raises: a crash is a row), the executors that run many
(a local process pool, or Dask distributed for a cluster) and the loop that streams each
finished run into the table and resumes a table that already holds some."""

from __future__ import annotations

import contextlib
import csv
import logging
import os
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Callable, Dict, Iterator, List, Mapping, Optional, Sequence

import numpy as np

from ..flight.artefacts import load_artefacts
from ..core.progress import Progress
from ..flight.runner import fly
from ..flight.metrics import REGISTRY as METRICS
from .spec import RunSpec, expand_campaign, run_scenario
from .table import COLUMNS, check_header, drop_torn_tail, read_table, row_key

_ARTEFACTS: dict = {}


def _artefacts(model: Optional[str] = None, metric: Optional[str] = None):
    """The model and metric of a run (None: the shipped ones), loaded once per worker process."""
    key = (model, metric)
    if key not in _ARTEFACTS:
        _ARTEFACTS[key] = load_artefacts(model, metric)
    return _ARTEFACTS[key]


def execute_run(run: RunSpec) -> Dict[str, object]:
    """Runs one campaign run and returns its table row; never raises (a crash is a row)."""
    row: Dict[str, object] = {c: float("nan") for c in COLUMNS}
    row.update(run_id=run.run_id, scenario=run.scenario_name, truth=run.truth_name,
               configuration=run.name,
               backend=run.backend, wind_index=run.wind_index, seed=run.seed, crashed=0,
               error="", nan_state=0, obstacle_contacts=0, model=run.model or "",
               metric=run.metric or "")
    start = time.perf_counter()
    try:
        scenario = run_scenario(run)
        direction = scenario.wind.unit_direction
        row.update(wind_speed=scenario.wind.speed, wind_direction_x=direction[0],
                   wind_direction_y=direction[1], wind_direction_z=direction[2],
                   duration=scenario.duration)
        basis, metric = _artefacts(run.model, run.metric)
        flown = fly(run.configuration, scenario, basis, metric, params=run.params or None)
        result, m = flown.result, flown.metrics
        nan_state = not np.all(np.isfinite(result.states))
        row.update(nan_state=int(nan_state), crashed=int(nan_state),
                   error="non-finite state" if nan_state else "")
        # Every metric declared as a column, as its declaration reads it from the flight's.
        row.update({declared.name: declared.row_value(m) for declared in METRICS.entries()
                    if declared.column and declared.source == "run"})
    except Exception as err:  # a crash is a result, not the end of the campaign
        row.update(crashed=1, error=f"{type(err).__name__}: {err}".replace("\n", " ")[:300])
        traceback.print_exc(file=sys.stderr)
    row["wall_time"] = time.perf_counter() - start
    return row


class LocalExecutor:
    """A pool of local worker processes (spawned: each loads Drake on its own)."""

    def __init__(self, workers: Optional[int] = None):
        if workers is not None and workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers!r}")
        self.workers = workers or max(1, (os.cpu_count() or 1))

    def map_unordered(self, fn: Callable, items: Sequence) -> Iterator:
        if self.workers == 1:
            for item in items:
                yield fn(item)
            return
        import multiprocessing
        pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_start_worker, initargs=(os.getpid(),))
        try:
            with single_threaded_numerics():  # the workers spawn here, with this environment
                futures = [pool.submit(fn, item) for item in items]
            for future in as_completed(futures):
                yield future.result()
        except BaseException:  # Ctrl-C (or a failing caller): stop the workers now
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()


#: The thread counts of the numerical libraries in a local campaign's workers: one each, as
#: Dask's nanny sets them for its workers. A worker's linear algebra is small (the condensed
#: QP's largest product is 80 x 180 x 80); OpenBLAS's threads, which spin while they wait,
#: would otherwise put two threads of each worker on the same cores (measured: the condensed
#: QP's campaign at 0.4 times the runs per minute).
WORKER_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@contextlib.contextmanager
def single_threaded_numerics():
    """Sets :data:`WORKER_THREADS` in the environment (where the user has not set them) for
    the worker processes started inside the block, and restores it after."""
    saved = {k: os.environ.get(k) for k in WORKER_THREADS}
    for k, v in WORKER_THREADS.items():
        os.environ.setdefault(k, v)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def make_executor(workers: Optional[int] = None, scheduler=None):
    """The executor a command line asks for: Dask at ``scheduler`` (``tcp://HOST:PORT``) when
    given, else a local pool of ``workers`` processes (None: one per CPU). Close a
    DaskExecutor when done (:meth:`DaskExecutor.close`)."""
    return DaskExecutor(scheduler) if scheduler else LocalExecutor(workers)


def _start_worker(parent: int) -> None:
    """Workers leave Ctrl-C to the parent, which stops them (no traceback per worker), and
    end themselves within a second of the death of ``parent`` (the pid of the process that
    started the pool) however it died: a parent killed outright cannot stop them, and they
    would fly on, orphaned, and keep the machine busy.

    The parent's pid comes from the parent, not from ``os.getppid()`` here: a worker is
    still importing when it gets here, and a parent killed during the import has already
    handed its children to another process, which the worker would then take for its
    parent and never see die."""
    import signal
    import threading
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


class DaskExecutor:
    """Dask distributed: ``address`` is a scheduler (``tcp://HOST:PORT``) or a Client."""

    def __init__(self, address):
        try:
            from distributed import Client
        except ImportError as err:  # pragma: no cover - depends on the install
            raise RuntimeError("the Dask executor needs 'distributed' "
                               "(pip install 'drake-mlmpc[cluster]')") from err
        self._own = not hasattr(address, "submit")
        self.client = Client(address) if self._own else address

    def map_unordered(self, fn: Callable, items: Sequence) -> Iterator:
        from distributed import as_completed as dask_completed
        futures = [self.client.submit(fn, item, pure=False) for item in items]
        for future in dask_completed(futures):
            yield future.result()

    def close(self) -> None:
        if self._own:
            self.client.close()


def run_campaign(spec: Mapping, output: str, executor=None, progress: bool = True,
                 limit: Optional[int] = None) -> List[Dict[str, object]]:
    """Runs the campaign's runs not yet in ``output`` (CSV), appending a row per run as it
    finishes; returns this campaign's rows of the table (other runs a shared table holds
    are left out). ``limit``: run at most that many new runs. A table written with other
    columns (another version) is refused, not appended to."""
    runs = expand_campaign(spec)
    for model, metric in {(r.model, r.metric) for r in runs}:
        _artefacts(model, metric)  # a bad model or metric file fails here, before any run
    check_header(output)
    notes = [drop_torn_tail(output)]
    problems: List[str] = []
    # A row is done for this campaign if it was flown with the same model and metric files.
    keys = {row_key(r.run_id, r.model, r.metric) for r in runs}
    done = {row_key(row["run_id"], row.get("model"), row.get("metric"))
            for row in read_table(output, problems)}
    for note in [n for n in notes if n] + problems:
        logging.getLogger("drake_mlmpc").warning(note)
    todo = [r for r in runs if row_key(r.run_id, r.model, r.metric) not in done]
    skipped = len(runs) - len(todo)
    if limit is not None:
        todo = todo[:limit]
    executor = executor or LocalExecutor()
    folder = os.path.dirname(os.path.abspath(output))
    os.makedirs(folder, exist_ok=True)
    new_file = not os.path.exists(output) or os.path.getsize(output) == 0
    start = time.perf_counter()
    crashed = 0
    with open(output, "a", newline="", encoding="utf-8") as f, \
            Progress(len(todo), "campaign", "run", enabled=progress) as bar:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        if new_file:
            writer.writeheader()
        for i, row in enumerate(executor.map_unordered(execute_run, todo), start=1):
            writer.writerow({k: row.get(k, "") for k in COLUMNS})
            f.flush()
            crashed += int(row["crashed"])
            elapsed = time.perf_counter() - start
            bar.update(1, crashed=crashed, already_done=skipped,
                       runs_per_min=f"{60.0 * i / max(elapsed, 1e-9):.1f}")
    if progress:
        sys.stderr.write(throughput_line(len(todo), time.perf_counter() - start,
                                         getattr(executor, "workers", None)) + "\n")
    return [row for row in read_table(output)
            if row_key(row["run_id"], row.get("model"), row.get("metric")) in keys]


def throughput_line(runs: int, seconds: float, workers: Optional[int] = None) -> str:
    """"flew N runs in T s (R runs/min[, W workers])": a campaign's throughput."""
    rate = 60.0 * runs / seconds if seconds > 0 else float("nan")
    on = f" on {workers} workers" if workers else ""
    return f"flew {runs} runs in {seconds:.0f} s{on}: {rate:.1f} runs/min"
