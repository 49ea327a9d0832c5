"""experiments/sensitivity/sensitivity.py: ``--only`` names variants by prefix, says which it selected, and
refuses a prefix that selects none before anything is measured."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "experiments" / "sensitivity" / "sensitivity.py"


def test_an_only_that_selects_no_variant_is_refused_with_the_variants_named(tmp_path):
    out = tmp_path / "sens"
    done = subprocess.run([sys.executable, str(SCRIPT), "--only", "defaults,pad edgy", "-o", str(out)],
                          capture_output=True, text=True, cwd=SCRIPT.parents[2], timeout=120)
    assert done.returncode != 0
    assert "--only 'pad edgy': no variant's name starts with it" in done.stderr
    assert "pad edges rounded 1 mm" in done.stderr and "noslip iterations x2" in done.stderr
    assert not out.exists()  # refused before anything was written or measured
