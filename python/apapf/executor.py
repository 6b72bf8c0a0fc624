"""Where batch runs execute (``--executor`` of ``apapf batch`` and ``apapf bench peers``).

``local``: a pool of ``jobs`` spawned local processes (no thread state inherited).
``tcp://host:port``: the Dask scheduler at that address (``dask.distributed``, the
``dask`` extra), one task per run, so a batch spreads over a cluster.

Either way :func:`make_executor` yields one ``map_runs(fn, items, on_done=None)``
that returns ``[fn(item) for item in items]`` in submission order (deterministic
outputs whatever order runs finish in) and calls ``on_done(result)`` as each run
completes (progress bars). ``fn`` must be picklable (a module-level function or a
``functools.partial`` of one); files it reads must be readable on every worker.

Stopping: when ``map_runs`` raises (SIGINT / SIGTERM in the command line raise
there), runs not started are cancelled and the local workers are terminated at
once, instead of the pool waiting for the runs in progress; the runs reported to
``on_done`` before are what finished. Local workers ignore SIGINT, so Ctrl-C at a
terminal (sent to the whole process group) reaches only the parent, which decides.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import re
import signal
from collections.abc import Callable, Iterable, Iterator
from typing import Any

#: Seconds to wait for a Dask scheduler before giving up.
CONNECT_TIMEOUT_S = 5.0

_ADDRESS = re.compile(r"tcp://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>[0-9]{1,5})")

MapRuns = Callable[..., list[Any]]


def parse_executor(spec: Any) -> str:
    """``'local'`` or the scheduler address ``tcp://host:port``, checked; raises
    ``ValueError`` naming ``--executor`` otherwise."""
    if isinstance(spec, str):
        if spec == "local":
            return spec
        match = _ADDRESS.fullmatch(spec)
        if match and 1 <= int(match["port"]) <= 65535:
            return spec
    raise ValueError(f"--executor: expected 'local' or tcp://host:port, got {spec!r}")


def _check_jobs(jobs: Any) -> int:
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"--jobs: must be an integer >= 1, got {jobs!r}")
    return jobs


@contextlib.contextmanager
def make_executor(spec: str = "local", jobs: int = 1, *, inline_single: bool = False) -> Iterator[MapRuns]:
    """A context manager yielding ``map_runs(fn, items, on_done=None)`` (see the module
    doc). ``jobs`` sizes the local pool (Dask uses the cluster's workers). With
    ``inline_single``, ``local`` with one job runs in this process, one run after
    another (benchmarks whose timing must not include process start-up)."""
    spec = parse_executor(spec)
    jobs = _check_jobs(jobs)
    if spec == "local":
        if inline_single and jobs == 1:
            yield _map_inline
            return
        pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=jobs, mp_context=multiprocessing.get_context("spawn"), initializer=ignore_sigint
        )
        try:
            yield lambda fn, items, on_done=None: _map_futures(
                [pool.submit(fn, item) for item in items], concurrent.futures.as_completed, on_done
            )
        except BaseException:
            _abandon(pool)
            raise
        pool.shutdown(wait=True)
        return
    try:
        import distributed
    except ImportError:
        raise ValueError(
            f"--executor {spec}: needs dask.distributed, which is not installed: pip install 'apapf[dask]'"
        ) from None
    try:
        client = distributed.Client(spec, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as e:
        raise ValueError(
            f"--executor {spec}: no Dask scheduler reachable at {spec} within {CONNECT_TIMEOUT_S:g} s ({e})"
        ) from None
    with client:

        def map_runs(fn: Callable[[Any], Any], items: Iterable[Any], on_done=None) -> list[Any]:
            # pure=False: identical items (same task twice) are separate runs, not one cached result.
            futures = [client.submit(fn, item, pure=False) for item in items]
            try:
                return _map_futures(futures, distributed.as_completed, on_done)
            except BaseException:
                client.cancel(futures)
                raise

        yield map_runs


def ignore_sigint() -> None:
    """Worker-process initializer: SIGINT is the parent's to handle (see the module doc)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _abandon(pool: concurrent.futures.ProcessPoolExecutor) -> None:
    """Cancels the runs not started and terminates the workers at once."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    # Before 3.14 the pool has no public way to end runs in progress; its process
    # table is gone after shutdown, so it is read first.
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(1.0)


def _map_inline(fn: Callable[[Any], Any], items: Iterable[Any], on_done=None) -> list[Any]:
    results = []
    for item in items:
        results.append(fn(item))
        if on_done is not None:
            on_done(results[-1])
    return results


def _map_futures(futures: list[Any], as_completed: Callable[[list[Any]], Iterable[Any]], on_done) -> list[Any]:
    """Results in submission order; ``on_done`` in completion order; the first run
    that raised re-raises here."""
    if not futures:
        return []
    for future in as_completed(futures):
        result = future.result()
        if on_done is not None:
            on_done(result)
    return [f.result() for f in futures]
