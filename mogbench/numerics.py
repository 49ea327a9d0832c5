"""Floating-point kernels pinned, so that a seed gives the same episode on every x86-64 machine.

An episode is chaotic: a grasp chosen from scores that differ in the last bit,
or an IK solution a few ulps off, sends the rest of it elsewhere. The same
code, seeds and libraries gave the CI experiment's robot PPH 522 on the machine
that made the committed results (its CPU was not recorded) and 463 on an AMD
EPYC with AVX2 for Rand-Net, and 436 against 465 for Frictionless MOG
(docs/results.md, "Reproducibility across machines"). Two libraries pick
their kernels by the CPU they find:

- **OpenBLAS** (numpy's and scipy's linear algebra: the IK's solves, the MLPs'
  matrix products) runs a kernel per CPU family, and kernels of different
  vector widths sum in different orders. On this AMD machine forcing the
  ``Sandybridge`` kernels instead of the ``Haswell`` ones it chose changed
  four of the five CI methods' figures.
- **numpy** dispatches some loops (transcendental functions, sorting) to
  AVX-512 implementations where the CPU has them.

So before numpy loads, ``pin_kernels`` asks both for the kernels every x86-64
machine with AVX2 and FMA has (OpenBLAS ``Haswell``, numpy up to ``X86_V3``).
MuJoCo's wheel, numba's kernels (no fast-math: ``jit.py``) and glibc's libm
are not known to choose their code by CPU between such machines. The pin is
applied when ``mogbench`` is imported, so it holds for the CLI, the test suite
and every worker process; it cannot act if numpy was loaded first, which
``kernels_in_use`` then shows. On other
machines (no AVX2, or not x86-64) nothing is pinned and results are
reproducible on that machine only. ``MOGBENCH_NATIVE_KERNELS=1`` leaves the
libraries' own choice (for speed measurements)."""

from __future__ import annotations

import os
import platform
import sys
from collections.abc import MutableMapping
from pathlib import Path

from mogbench.machine import CPUINFO, cpuinfo_field

PINNED_KERNELS = {
    "OPENBLAS_CORETYPE": "Haswell",
    # numpy 2.4's names for its AVX-512 dispatch targets (pyproject asks for numpy >= 2.4)
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
}
"""What every pinned process sets: OpenBLAS's and numpy's kernels for AVX2 + FMA."""
NATIVE_ENV = "MOGBENCH_NATIVE_KERNELS"
OTHER_OPENBLAS_KERNELS = ("Sandybridge", "Nehalem")
"""OpenBLAS kernel families (AVX, SSE4.2) that every machine able to run the pinned ones also runs: each
sums in another order, so each gives another floating-point sample of a chaotic experiment
(``regress --update`` records them, and the regression's limits sit below all of them)."""
_loaded_before_pin = "numpy" in sys.modules
"""numpy was imported before mogbench: its OpenBLAS chose its kernels before the pin."""


def pinnable(machine: str | None = None, cpuinfo: Path = CPUINFO) -> bool:
    """Whether this machine runs the pinned kernels: x86-64 with AVX2 and FMA
    (forcing OpenBLAS's Haswell kernels anywhere else would crash it)."""
    machine = platform.machine() if machine is None else machine
    flags = set((cpuinfo_field("flags", cpuinfo) or "").split())
    return machine.lower() in ("x86_64", "amd64") and {"avx2", "fma"} <= flags


def pin_kernels(environ: MutableMapping[str, str] = os.environ, can_pin: bool | None = None) -> bool:
    """Set ``PINNED_KERNELS`` in ``environ`` (overriding what was there) unless
    ``MOGBENCH_NATIVE_KERNELS=1`` or the machine cannot run them. Returns
    whether it pinned. Takes effect only in libraries not yet loaded."""
    if environ.get(NATIVE_ENV, "") not in ("", "0"):
        return False
    if not (pinnable() if can_pin is None else can_pin):
        return False
    environ.update(PINNED_KERNELS)
    return True


def other_kernels_env(openblas_kernel: str, environ: MutableMapping[str, str] = os.environ) -> dict[str, str]:
    """An environment for a child process that runs OpenBLAS's ``openblas_kernel`` instead of the pin."""
    env = {k: v for k, v in environ.items() if k not in PINNED_KERNELS}
    return {**env, NATIVE_ENV: "1", "OPENBLAS_CORETYPE": openblas_kernel}


def kernels_in_use() -> dict[str, object]:
    """What this process actually runs: numpy's and scipy's BLAS libraries' kernel families and
    numpy's highest dispatch level, read from the loaded libraries."""
    import numpy as np
    import scipy.linalg  # noqa: F401  (its own OpenBLAS: loaded here, so that the list never depends on what ran before)
    from threadpoolctl import threadpool_info

    from numpy._core._multiarray_umath import __cpu_features__ as features  # what is enabled, after the pin
    levels = [lvl for lvl in ("X86_V4", "X86_V3", "X86_V2") if features.get(lvl)]
    loaded = [i for i in threadpool_info() if i.get("user_api") == "blas"]
    # numpy's and scipy's own builds only: other wheels bundle theirs (opencv's OpenBLAS 0.3.15), loaded or
    # not depending on what ran before in the process, and none of them computes an episode
    ours = [i for i in loaded if any(f"{lib}.libs" in str(i.get("filepath", "")) for lib in ("numpy", "scipy"))]
    blas = sorted({f"{i.get('internal_api')} {i.get('version')} {i.get('architecture')}" for i in ours or loaded})
    return {
        "machine": platform.machine(),
        "blas": blas,
        "numpy_simd": levels[0] if levels else "baseline",
        "numpy": np.__version__,
        "pinned": all(os.environ.get(k) == v for k, v in PINNED_KERNELS.items()),
        "numpy_loaded_before_pin": _loaded_before_pin,
    }


def numerics_signature() -> str:
    """One line naming the kernels and their libraries' versions: results are expected to agree
    bit for bit where it agrees (and the CI regression checks that they do)."""
    k = kernels_in_use()
    blas = ", ".join(k["blas"]) or "no blas"  # type: ignore[arg-type]
    return f"{k['machine']}: {blas}; numpy {k['numpy']} {k['numpy_simd']}"

