"""Atomic file writes: write to a temporary file beside the target, fsync,
then rename, so an interrupted run never leaves a half-written file. And the
converse for a start that produced nothing: remove what it wrote."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes_atomic(path: Path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp makes the file 0600; results are meant to be shared like
        # any file the user writes, so give it the umask's usual permissions.
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_text_atomic(path: Path, text: str) -> None:
    write_bytes_atomic(path, text.encode())


def write_json_atomic(path: Path, obj: object) -> None:
    write_text_atomic(path, json.dumps(obj, indent=1, sort_keys=False) + "\n")


def remove_start(out: Path, files: Iterable[str | Path]) -> None:
    """Undo what a start that produced nothing wrote into a new directory
    ``out``: unlink ``files`` (paths; missing ones are fine), then remove every
    directory under ``out``, and ``out`` itself, that is left empty, deepest
    first. Anything else stays: a directory holding a file is kept."""
    for f in files:
        Path(f).unlink(missing_ok=True)
    out = Path(out)
    for d in sorted((p for p in out.rglob("*") if p.is_dir()), key=lambda p: -len(p.parts)) + [out]:
        try:
            d.rmdir()
        except OSError:
            pass
