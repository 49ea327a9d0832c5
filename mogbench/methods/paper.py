"""The paper's Table II (physical decluttering, 10 scenes of 58 objects, mean
+- 95% CI), the one place mogbench keeps those figures.

Source: Agboh et al., "Learning to Efficiently Plan Robust Frictional
Multi-Object Grasps", IROS 2023, Table II.
"""

from __future__ import annotations

from mogbench.methods.base import PaperRow

TABLE2: dict[str, PaperRow] = {
    "sog": PaperRow((51.5, 2.2), (188.9, 9.2), (0.59, 0.0), (0.11, 0.0), (98.5, 0.7), (80.7, 3.6)),
    "randnet": PaperRow((67.0, 3.0), (321.9, 19.9), (0.93, 0.1), (0.53, 0.1), (99.5, 0.7), (54.9, 3.3)),
    "frictionless-mog": PaperRow((68.9, 5.6), (370.5, 48.3), (1.30, 0.2), (2.21, 0.2), (99.0, 0.8), (43.0, 5.6)),
    "frictionless-mognet": PaperRow((71.5, 5.7), (392.1, 24.8), (1.26, 0.1), (0.59, 0.1), (97.8, 1.4), (44.0, 2.4)),
    "mognet": PaperRow((82.6, 3.8), (580.7, 29.1), (1.83, 0.1), (0.35, 0.1), (100.0, 0.0), (30.6, 1.6)),
}
