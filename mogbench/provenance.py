"""Which code a figure was measured with.

A measurement runs for minutes to hours, in worker processes that import the
package when they start. If the source changes while it runs, later workers
run other code than earlier ones, and the figure belongs to neither version
(a ``bench holds`` of 2026-12-18 was lost that way). So every ``bench``
records the commit, whether the work tree had uncommitted changes, and a
digest of the package's source, taken when the measurement starts and again
when it ends; a digest that moved marks the figures as measured on changing
code.
"""

from __future__ import annotations

import hashlib
import subprocess
from dataclasses import dataclass
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
SOURCE_SUFFIXES = (".py", ".c")


def source_digest(root: Path = PACKAGE_DIR) -> str:
    """SHA-256 (16 hex digits) over the relative paths and contents of the package's source files."""
    h = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.suffix in SOURCE_SUFFIXES and p.is_file()):
        h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _git(root: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


@dataclass(frozen=True)
class CodeRevision:
    commit: str | None
    """The checkout's HEAD, or None outside a git work tree (an installed wheel)."""
    dirty: bool | None
    """Uncommitted changes to tracked files; None when there is no git work tree."""
    source: str
    """``source_digest`` of the package."""

    def as_dict(self) -> dict[str, object]:
        return {"commit": self.commit, "dirty": self.dirty, "source": self.source}


def code_revision(root: Path = PACKAGE_DIR) -> CodeRevision:
    commit = _git(root, "rev-parse", "HEAD")
    status = _git(root, "status", "--porcelain", "--untracked-files=no", "--", ".") if commit else None
    return CodeRevision(commit, None if status is None else bool(status), source_digest(root))


def measured_with(before: CodeRevision, after: CodeRevision) -> dict[str, object]:
    """What a figure records: the revision at the start, and whether the source changed before the end."""
    return {**before.as_dict(), "changed_during_run": before.source != after.source}
