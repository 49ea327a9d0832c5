"""Open a replay in the Rerun viewer, or say how to when this machine has
no display. The viewer is the ``rerun`` program shipped with rerun-sdk, run
as ``python -m rerun`` with this interpreter so the viewer matches the SDK
that wrote the file."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path


def has_display(env: Mapping[str, str] | None = None) -> bool:
    env = os.environ if env is None else env
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def viewer_command(path: Path) -> list[str]:
    return [sys.executable, "-m", "rerun", str(path)]


def how_to_view(path: Path) -> str:
    return "\n".join([
        "no display here (DISPLAY / WAYLAND_DISPLAY unset); to watch the replay:",
        f"  on a machine with a display:  rerun {path}",
        "      (pip install 'rerun-sdk==0.41.*', or: python -m mogbench replay FILE.rrd there)",
        f"  from this machine in a browser:  rerun --serve-web {path}",
        "      then open the printed http://localhost:9090 address (forward the ports over ssh if remote)",
    ])


def spawn_viewer(path: Path) -> subprocess.Popen:
    """Start the viewer detached from this process; it keeps running after we exit."""
    return subprocess.Popen(viewer_command(path), stdin=subprocess.DEVNULL, start_new_session=True)
