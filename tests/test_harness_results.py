"""A results directory's label says when the run replaced the method's model or conditions, or the cell's materials."""

from __future__ import annotations

from mogbench.harness.results import ResultsDir
from mogbench.methods.registry import get_method


def test_label_names_a_replaced_model_or_reading_of_the_conditions(tmp_path):
    method = get_method("mognet-plus-groups")
    base = {"method": method.name, "object_set": "frictional"}
    assert ResultsDir(tmp_path / "a", method, base).label == method.label
    assert ResultsDir(tmp_path / "b", method, {**base, "model": "mognet"}).label == f"{method.label} [model mognet]"
    both = ResultsDir(tmp_path / "c", method, {**base, "model": "m", "conditions": "paper"}).label
    assert both == f"{method.label} [model m, conditions paper]"
    cell = ResultsDir(tmp_path / "d", method, {**base, "backend_options": {"materials": "lab.toml"}}).label
    assert cell == f"{method.label} [materials lab.toml]"
