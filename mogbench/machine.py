"""The machine a figure was measured on.

Speed figures (``bench``) mean little without it: the same commit ran
``bench sim`` at 25-27x real time per CPU second on one 2-core machine and at
11.5-15.2x on another (docs/mujoco.md, "Speed"), so every bench prints this
beside its figures."""

from __future__ import annotations

import os
import platform
from pathlib import Path


CPUINFO = Path("/proc/cpuinfo")


def cpuinfo_field(name: str, cpuinfo: Path = CPUINFO) -> str | None:
    """The first processor's ``name`` line in the kernel's cpuinfo, or None (no such file or line)."""
    try:
        for line in cpuinfo.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == name:
                return value.strip()
    except OSError:
        pass
    return None


def cpu_model(cpuinfo: Path = CPUINFO) -> str:
    """The processor's name as the kernel reports it, else the platform's guess."""
    return cpuinfo_field("model name", cpuinfo) or platform.processor() or platform.machine() or "unknown"


def describe_machine() -> dict[str, str | int | None]:
    """Processor, core count, the versions that set a figure's speed and the
    floating-point kernels that set its episodes (``numerics.py``)."""
    import mujoco
    import numpy

    from mogbench.numerics import numerics_signature

    return {
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "numpy": numpy.__version__,
        "kernels": numerics_signature(),
    }
