"""Where independent tasks run: in this process, in a local process pool, or
on a Ray cluster.

A task is ``fn(task)`` with ``fn`` a module-level function (so that every
executor can find it by name) and ``task`` a picklable value. Each task must
be a pure function of its argument: then the results are the same whichever
executor ran them, and only the order in which they arrive differs. Results
are yielded as tasks complete; ``run_tasks_indexed`` also says which task
each result belongs to.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any, TypeVar

from mogbench.errors import ConfigError

T = TypeVar("T")
R = TypeVar("R")

EXECUTORS = ("auto", "serial", "process", "ray")


def resolve_executor(executor: str, workers: int) -> str:
    """``auto`` is serial for one worker and a process pool otherwise."""
    if executor not in EXECUTORS:
        raise ConfigError(f"unknown executor {executor!r}; choose one of {', '.join(EXECUTORS)}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers must be a positive integer, got {workers!r}")
    if executor == "auto":
        return "serial" if workers == 1 else "process"
    if executor == "serial" and workers > 1:
        raise ConfigError("the serial executor runs one task at a time; use workers=1 or the process executor")
    return executor


def _check_fn(fn: Callable) -> None:
    qualname = getattr(fn, "__qualname__", "")
    if "<" in qualname or "." in qualname or getattr(fn, "__module__", None) in (None, "__main__"):
        raise ConfigError(
            f"task function {qualname or fn!r} must be a module-level function of an importable module "
            "(process and Ray workers import it by name)"
        )


def run_tasks_indexed(
    fn: Callable[[T], R],
    tasks: Iterable[T],
    workers: int = 1,
    executor: str = "auto",
    ray_address: str | None = None,
) -> Iterator[tuple[int, R]]:
    """Yield ``(index of the task, fn(task))`` as tasks complete."""
    kind = resolve_executor(executor, workers)
    _check_fn(fn)
    task_list = list(tasks)
    if not task_list:
        return
    if kind == "serial":
        for i, t in enumerate(task_list):
            yield i, fn(t)
    elif kind == "process":
        yield from _run_process_pool(fn, task_list, workers)
    else:
        yield from _run_ray(fn, task_list, workers, ray_address)


def run_tasks(
    fn: Callable[[T], R],
    tasks: Iterable[T],
    workers: int = 1,
    executor: str = "auto",
    ray_address: str | None = None,
) -> Iterator[R]:
    """Yield ``fn(task)`` for every task, as they complete (see module doc)."""
    for _, result in run_tasks_indexed(fn, tasks, workers, executor, ray_address):
        yield result


def _run_process_pool(fn: Callable[[T], R], tasks: list[T], workers: int) -> Iterator[tuple[int, R]]:
    # spawn, not fork: a worker starts from a clean interpreter, as a Ray
    # worker does, so no MuJoCo or thread state is inherited from the driver.
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=ctx)
    pending: dict[Future, int] = {}
    try:
        pending = {pool.submit(fn, t): i for i, t in enumerate(tasks)}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                i = pending.pop(fut)
                yield i, fut.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _import_roots(fn: Callable) -> list[str]:
    """Directories that must be on a Ray worker's path to import mogbench and fn."""
    import mogbench

    roots = [str(Path(mogbench.__file__).resolve().parent.parent)]
    mod = sys.modules.get(fn.__module__)
    top = sys.modules.get(fn.__module__.split(".")[0])
    for m in (mod, top):
        f = getattr(m, "__file__", None)
        if f:
            d = Path(f).resolve().parent
            if m is top and Path(f).name == "__init__.py":
                d = d.parent
            roots.append(str(d))
    return list(dict.fromkeys(roots))


def _run_ray(fn: Callable[[T], R], tasks: list[T], workers: int, address: str | None) -> Iterator[tuple[int, R]]:
    try:
        import ray
    except ImportError:
        raise ConfigError("the ray executor needs Ray: pip install 'mogbench[ray]'") from None

    started = False
    if not ray.is_initialized():
        init: dict[str, Any] = {"include_dashboard": False, "log_to_driver": True}
        if address is None:
            # A local cluster: its workers inherit this environment, so the
            # checkout (mogbench is run from it, not necessarily installed)
            # goes on their PYTHONPATH.
            init["num_cpus"] = workers
            saved = os.environ.get("PYTHONPATH")
            os.environ["PYTHONPATH"] = os.pathsep.join(_import_roots(fn) + ([saved] if saved else []))
            try:
                ray.init(**init)
            finally:
                if saved is None:
                    os.environ.pop("PYTHONPATH", None)
                else:
                    os.environ["PYTHONPATH"] = saved
        else:
            import mogbench

            # A remote cluster gets the package itself shipped with the job, and the
            # pinned floating-point kernels (numerics.py) set before its workers load numpy.
            from mogbench.numerics import PINNED_KERNELS, pinnable

            init["runtime_env"] = {"py_modules": [str(Path(mogbench.__file__).resolve().parent)],
                                   **({"env_vars": dict(PINNED_KERNELS)} if pinnable() else {})}
            try:
                ray.init(address=address, **init)
            except Exception as e:  # Ray raises ConnectionError, RuntimeError, ...
                raise ConfigError(f"cannot connect to the Ray cluster at {address!r}: {e}") from None
        started = True
    remote = ray.remote(num_cpus=1, max_retries=0)(fn)
    pending: dict[Any, int] = {}
    try:
        pending = {remote.remote(t): i for i, t in enumerate(tasks)}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                i = pending.pop(ref)
                yield i, ray.get(ref)
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
