"""Compiled kernels: numba's ``njit`` as the project uses it.

A few inner loops of the planner (the necessary conditions under
Monte-Carlo perturbations, the walk of a tree ensemble) run per
(candidate, sample) or per (candidate, tree) pair; in numpy each step
allocates an array the size of the whole batch, in a compiled loop it is a
few registers.

Each kernel is compiled for the explicit signatures it declares, when its
module is imported, so that no plan's timing ever includes a compilation and
an argument of another dtype (a float64 array where the float32 arithmetic is
specified) is a TypeError rather than a silently different result. Kernels
are cached on disk (``cache=True``: beside the module, or in numba's user
cache when the package directory is read-only): the first import on a
machine compiles (about 3 s for all), later imports load (about 0.3 s). They
release the GIL (``nogil``) and never use fast-math, so that their
floating-point results are the IEEE results of the same expressions in
numpy, operation for operation.
"""

from __future__ import annotations

from typing import Any, Callable, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])


def kernel(*signatures: str) -> Callable[[F], F]:
    """``numba.njit(signatures, cache=True, nogil=True)``, compiled eagerly
    for ``signatures`` (numba's type strings) and for nothing else; no
    fast-math, no parallelism (a plan runs in one thread; the harness
    parallelises over episodes)."""

    def decorate(fn: F) -> F:
        try:
            return numba.njit(list(signatures), cache=True, nogil=True)(fn)  # type: ignore[return-value]
        except RuntimeError:  # no writable cache location at all: compile in memory, in every process
            return numba.njit(list(signatures), cache=False, nogil=True)(fn)  # type: ignore[return-value]

    return decorate
