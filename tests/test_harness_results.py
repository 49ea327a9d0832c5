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


def test_results_of_another_cell_are_refused_by_name(tmp_path):
    """Each simulated episode's identity carries the cell's materials digest: a
    results directory written in another cell (another materials file, or the
    default before it changed) does not resume, and the error says why."""
    import pytest

    from mogbench.backends.mujoco import materials
    from mogbench.errors import ResultsError
    from mogbench.harness.experiment import build_experiment
    from mogbench.harness.results import run_options

    soft = tmp_path / "soft.toml"
    soft.write_text("[materials.frictional.object-object]\ncontact_timeconst_s = 0.005\n")
    default = build_experiment(None, {"methods": "sog", "seeds": 1}).episode_specs("sog")[0]
    other = build_experiment(None, {"methods": "sog", "seeds": 1,
                                    "backend_options": {"materials": str(soft)}}).episode_specs("sog")[0]
    assert default.identity()["cell"] == materials.cell_digest()
    assert other.identity()["cell"] == materials.cell_digest(materials.load_materials(soft)) != materials.cell_digest()
    # The digest follows the numbers, not the prose of the sources.
    reworded = tmp_path / "reworded.toml"
    reworded.write_text('[materials.frictional.object-object]\nsource = "measured on our bench"\n')
    assert materials.cell_digest(materials.load_materials(reworded)) == materials.cell_digest()
    method = get_method("sog")
    ResultsDir(tmp_path / "run", method, run_options(default))
    opts = {**run_options(default), "backend_options": {"materials": str(soft)}, "cell": other.identity()["cell"]}
    with pytest.raises(ResultsError, match="contact materials differ"):
        ResultsDir(tmp_path / "run", method, opts)
    # A directory written before episodes carried the cell (the soft-contact default) is refused too.
    legacy = {k: v for k, v in run_options(default).items() if k != "cell"}
    ResultsDir(tmp_path / "legacy", method, legacy)
    with pytest.raises(ResultsError, match="cell: None vs 'sha256:"):
        ResultsDir(tmp_path / "legacy", method, run_options(default))
