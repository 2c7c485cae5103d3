"""Running a study: in-process (``synchronous``) or on Dask (``local``, ``processes`` or a
scheduler address), writing each finished batch to the result store.

* ``local`` (the default): an embedded ``dask.distributed.LocalCluster`` on this machine,
  ``workers`` processes with one thread each and BLAS limited to one thread per worker.
* ``processes``: the same with Dask's multiprocessing scheduler (no distributed
  dashboard; for machines where the distributed scheduler cannot start).
* ``tcp://HOST:PORT`` (or any address ``dask.distributed.Client`` accepts): an existing
  cluster; the study is the same, only where the tasks run changes. The workers must have
  ``exudyn-rotor`` installed.
* ``synchronous``: in this process, one batch after the other (debugging; identical table).

The model and the study travel to the workers as plain dicts (the raw model file), so a
sample is self-contained; results come back as rows and are written here.
"""
from __future__ import annotations

import contextlib
import os
import sys
import time
from dataclasses import dataclass

from ..model.errors import InputError
from .design import Sample
from .evaluate import evaluate_batch
from .store import ResultStore

SCHEDULERS = ("local", "processes", "synchronous")
#: finished rows are written at least this often [s]: a killed study loses at most this much work
FLUSH_S = float(os.environ.get("EXUDYN_ROTOR_SWEEP_FLUSH_S", "2.0"))
#: how long to wait for an existing scheduler at an address
CONNECT_TIMEOUT = "10s"


@dataclass
class RunStats:
    n_total: int
    n_skipped: int
    n_done: int
    n_failed: int
    wall_s: float
    scheduler: str
    workers: int

    @property
    def samples_per_s(self) -> float:
        return self.n_done / self.wall_s if self.wall_s > 0 else float("nan")


def batches(pending: list[Sample], size: int) -> list[list[Sample]]:
    return [pending[i:i + size] for i in range(0, len(pending), size)]


def _progress(total: int, enabled: bool):
    from tqdm import tqdm
    return tqdm(total=total, desc="sweep", unit="sample", disable=not enabled)


def _run_synchronous(jobs, call, on_done):
    for b in jobs:
        on_done(call(b))


def _started_pool(workers: int):
    """A process pool whose workers are all started (their standard error kept apart, see
    :func:`workers_quiet`) before it is handed to Dask."""
    from concurrent.futures import ProcessPoolExecutor

    from dask.multiprocessing import get_context
    with workers_quiet():
        pool = ProcessPoolExecutor(workers, mp_context=get_context())
        for f in [pool.submit(os.getpid) for _ in range(workers)]:
            f.result()
    return pool


def _run_dask_processes(jobs, call, on_done, workers):
    import dask
    from dask import delayed
    # the multiprocessing scheduler returns all at once; run it in groups for progress
    group = max(workers * 2, 1)
    pool = _started_pool(workers)
    try:
        for i in range(0, len(jobs), group):
            res = dask.compute(*[delayed(call)(b) for b in jobs[i:i + group]],
                               scheduler="processes", num_workers=workers, pool=pool)
            for r in res:
                on_done(r)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)   # no worker left behind


def _submit_all(client, jobs, call, on_done):
    from dask.distributed import as_completed
    futures = [client.submit(call, b, pure=False) for b in jobs]
    for fut in as_completed(futures):
        on_done(fut.result())


@contextlib.contextmanager
def workers_quiet():
    """Start worker processes with their standard error in an anonymous file of their own, so
    that a Ctrl-C (sent to the whole process group) ends in the one line this process prints:
    a worker then stops with a KeyboardInterrupt traceback that nobody sees, instead of every
    worker printing it on the terminal.

    Standard error (file descriptor 2) is inherited by the processes started inside and kept
    by them; this process gets its own back when the start is over. Its Ctrl-C handling is
    untouched, so a Ctrl-C during the start stops the study at once (ignoring SIGINT while
    the workers started, so that they inherited SIG_IGN, lost that Ctrl-C: the study went on)."""
    import tempfile
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):            # no standard error to protect
        yield
        return
    sink = tempfile.TemporaryFile()
    try:
        os.dup2(sink.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        sink.close()


def _quiet_unraisable(unraisable) -> None:
    """An exception at exit that nobody can act on (see :func:`_run_distributed`)."""


def _run_distributed(jobs, call, on_done, scheduler, workers):
    import logging
    from dask.distributed import Client, LocalCluster
    # this process and the workers log at CRITICAL only: while a cluster closes (Ctrl-C, an
    # error), a worker's heartbeat races the scheduler's shutdown and the nanny reports its
    # worker's end, each as an ERROR or WARNING with a traceback (the study's own one-line
    # messages say what happened)
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    os.environ["DASK_LOGGING__DISTRIBUTED"] = "critical"
    cluster = None
    try:
        if scheduler == "local":
            os.environ["OPENBLAS_NUM_THREADS"] = "1"     # inherited by the worker processes
            os.environ["OMP_NUM_THREADS"] = "1"
            os.environ["MKL_NUM_THREADS"] = "1"
            with workers_quiet():
                try:
                    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=logging.CRITICAL)
                except KeyboardInterrupt:
                    # Ctrl-C while the cluster started: Dask closes the half-started cluster at
                    # exit and reports its workers' unfinished start as an ignored exception,
                    # or through asyncio's logger ("Task exception was never retrieved")
                    sys.unraisablehook = _quiet_unraisable
                    logging.getLogger("asyncio").setLevel(logging.CRITICAL)
                    raise
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as e:
                raise InputError("<command line>", "--scheduler", f"cannot reach {scheduler!r} ({e})",
                                 "local, processes, synchronous or the address of a running Dask scheduler "
                                 "(tcp://HOST:PORT)") from None
        with client:
            _submit_all(client, jobs, call, on_done)
    finally:
        if cluster is not None:
            cluster.close()


def run_samples(model_raw: dict, model_source, study, pending: list[Sample], store: ResultStore,
                scheduler: str = "local", workers: int = 2, progress: bool = True,
                n_skipped: int = 0, client=None) -> RunStats:
    """Evaluate ``pending`` samples in batches and write each finished batch as a part.

    ``client``: an existing ``dask.distributed.Client`` to use (and leave open) instead of
    starting one for ``scheduler``."""
    import functools
    t0 = time.perf_counter()
    jobs = batches(pending, study.batch)
    call = functools.partial(evaluate_batch, model_raw, str(model_source) if model_source else None,
                             study.analyses)
    counts = {"done": 0, "failed": 0}
    bar = _progress(len(pending), progress)
    buffer: list[dict] = []
    last = [time.perf_counter()]

    def flush():
        if buffer:
            store.write_part(list(buffer))
            buffer.clear()
        last[0] = time.perf_counter()

    def on_done(rows):
        buffer.extend(rows)
        counts["done"] += len(rows)
        counts["failed"] += sum(1 for r in rows if r["status"] != "ok")
        bar.update(len(rows))
        if time.perf_counter() - last[0] >= FLUSH_S:
            flush()

    try:
        if not jobs:
            pass
        elif client is not None:
            _submit_all(client, jobs, call, on_done)
        elif scheduler == "synchronous":
            _run_synchronous(jobs, call, on_done)
        elif scheduler == "processes":
            _run_dask_processes(jobs, call, on_done, workers)
        else:
            _run_distributed(jobs, call, on_done, scheduler, workers)
    finally:
        flush()                # finished samples survive an error or Ctrl-C
        bar.close()
    if client is not None:
        scheduler, workers = str(client.scheduler.address), len(client.scheduler_info()["workers"])
    return RunStats(n_total=len(pending) + n_skipped, n_skipped=n_skipped, n_done=counts["done"],
                    n_failed=counts["failed"], wall_s=time.perf_counter() - t0, scheduler=scheduler,
                    workers=1 if scheduler == "synchronous" else workers)
