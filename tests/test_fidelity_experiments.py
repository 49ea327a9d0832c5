"""Issue 12's experiment options: the conditions reading and the scene split
in experiment files and on the command line, the held-out split's files,
and the shipped experiment files."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mogbench.errors import ConfigError, SceneError
from mogbench.harness.experiment import build_experiment, load_toml
from mogbench.paths import EXPERIMENTS_DIR, SCENES_DIR
from mogbench.scene.splits import (BENCHMARK_SEEDS, CONFIRM_SEEDS, HELD_OUT_SEEDS, TEST_SEEDS, reserved_seed,
                                   split_index, split_scenes)

REPO = Path(__file__).resolve().parent.parent


def _mogbench(*args: object) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    return subprocess.run([sys.executable, "-m", "mogbench", *map(str, args)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("split, seeds", [("test", TEST_SEEDS), ("confirm", CONFIRM_SEEDS)])
def test_held_out_split_is_the_generator_output_and_disjoint(split, seeds):
    from mogbench.learning.collect import FIRST_COLLECTION_SEED
    from mogbench.scene.generate import generate_scene

    scenes = split_scenes(split)
    assert [s.seed for s in scenes] == list(seeds) and len(scenes) == 20
    assert {s.path.parent.name for s in scenes} == {split}
    others = [BENCHMARK_SEEDS, *(v for k, v in HELD_OUT_SEEDS.items() if k != split)]
    assert all(not set(seeds) & set(o) for o in others)
    assert min(seeds) > max(BENCHMARK_SEEDS) and max(seeds) < FIRST_COLLECTION_SEED
    assert [reserved_seed(s) for s in (seeds[0], seeds[-1])] == [split, split]
    for s in (scenes[0], scenes[-1]):  # the committed files are what `scene --seed N` writes
        assert json.loads(s.path.read_text()) == json.loads(json.dumps(generate_scene(s.seed).to_json()))
    doc = json.loads(split_index(split).read_text())  # and the index is what write_index writes of them
    assert doc["name"] == split and f"scenes/{split}/seed_N.json" in doc["command"]
    assert [e["seed"] for e in doc["scenes"]] == list(seeds)


def test_collection_refuses_split_seeds():
    from mogbench.learning.collect import ChunkTask

    for seed in (3, 100, 119, 200, 219):
        with pytest.raises(ConfigError, match="collides with the"):
            ChunkTask("random", seed)
    with pytest.raises(ConfigError, match="confirm 200-219"):
        ChunkTask("random", 205)
    for seed in (120, 199, 220):
        ChunkTask("random", seed)


def test_split_index_refuses_a_scene_of_another_split(tmp_path):
    d = tmp_path / "confirm"
    shutil.copytree(SCENES_DIR / "confirm", d)
    index = d / "split.json"
    doc = json.loads(index.read_text())
    doc["scenes"][3]["seed"] = 103  # a test scene listed among the confirmation scenes
    index.write_text(json.dumps(doc))
    with pytest.raises(SceneError, match=r"scenes\[3\] has seed 103, outside split 'confirm'"):
        split_scenes("confirm", index)
    assert reserved_seed(1000) is None and reserved_seed(0) == "benchmark"


def test_split_and_conditions_keys():
    exp = build_experiment({"methods": ["sog"], "split": "test", "conditions": "paper"}, {})
    assert [s.seed for s in exp.scenes] == list(TEST_SEEDS) and exp.scenes[0].name == "seed_100"
    assert exp.conditions == "paper" and exp.split == "test"
    spec = exp.episode_specs("sog")[0]
    assert spec.conditions == "paper" and spec.identity()["conditions"] == "paper"
    # the default reading leaves the identity as it was, so old results resume
    assert "conditions" not in build_experiment({"methods": ["sog"]}, {"seeds": 1}).episode_specs("sog")[0].identity()
    assert [s.seed for s in build_experiment({"methods": ["sog"]}, {"split": "test", "seeds": 3}).scenes] == [100, 101, 102]
    assert [s.seed for s in build_experiment({"methods": ["sog"]}, {"split": "test", "seeds": "104,100"}).scenes] == [104, 100]
    assert [s.seed for s in build_experiment({"methods": ["sog"], "split": "benchmark"}, {"seeds": 2}).scenes] == [0, 1]
    assert [s.seed for s in build_experiment({"methods": ["sog"]}, {"split": "confirm", "seeds": 2}).scenes] == [200, 201]


@pytest.mark.parametrize("file, cli, message", [
    ({"methods": ["sog"], "conditions": "fingertip"}, {}, "conditions: unknown conditions 'fingertip'"),
    ({"methods": ["sog"]}, {"conditions": "x"}, "--conditions: unknown conditions 'x'"),
    ({"methods": ["sog"], "split": "train"}, {}, "unknown split 'train'"),
    ({"methods": ["sog"]}, {"split": "test", "seeds": "3,100"}, r"seed\(s\) \[3\] are not in split"),
    ({"methods": ["sog"]}, {"split": "test", "seeds": 21}, "has 20 scenes"),
])
def test_bad_options(file, cli, message):
    with pytest.raises(ConfigError, match=message):
        build_experiment(file, cli)


def test_missing_or_corrupt_split_files(tmp_path):
    d = tmp_path / "test"
    shutil.copytree(SCENES_DIR / "test", d)
    index = d / "split.json"
    assert len(split_scenes("test", index)) == 20
    (d / "seed_105.json").write_text((d / "seed_105.json").read_text().replace("1", "2", 1))
    with pytest.raises(SceneError, match=r"seed_105\.json: does not match the checksum"):
        split_scenes("test", index)
    (d / "seed_105.json").unlink()
    with pytest.raises(SceneError, match=r"seed_105\.json: scene of split 'test' cannot be read"):
        split_scenes("test", index)
    index.write_text("{not json")
    with pytest.raises(SceneError, match=r"split\.json: scene split index is not valid JSON"):
        split_scenes("test", index)
    index.unlink()
    with pytest.raises(SceneError, match=r"split\.json: cannot read the scene split index"):
        split_scenes("test", index)


def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("old")
    for args, msg in [(["run", "--method", "sog", "--conditions", "bogus", "--out", out], "--conditions"),
                      (["run", "--method", "sog", "--split", "nope", "--out", out], "unknown split"),
                      (["collect", "--policy", "filtered", "--conditions", "bogus", "-o", out], "--conditions"),
                      (["plan", "--scene", SCENES_DIR / "seed_000.json", "--conditions", "bogus"], "--conditions"),
                      (["audit", "conditions", "--samples", "0", "-o", out], "--samples"),
                      (["audit", "conditions", "--samples", "2.5", "-o", out], "--samples")]:
        p = _mogbench(*args)
        assert p.returncode == 2 and msg in p.stderr, (args, p.stderr)
    assert sorted(x.name for x in out.iterdir()) == ["keep.txt"] and (out / "keep.txt").read_text() == "old"


def test_shipped_fidelity_experiments_parse():
    paper = build_experiment(load_toml(EXPERIMENTS_DIR / "table2_paper.toml"), {})
    assert paper.conditions == "paper" and paper.methods == ("sog", "randnet", "mognet")
    test = build_experiment(load_toml(EXPERIMENTS_DIR / "table2_test.toml"), {})
    assert test.split == "test" and len(test.scenes) == 20 and len(test.methods) == 5
    per = build_experiment(load_toml(EXPERIMENTS_DIR / "table2_perception.toml"), {})
    assert per.perception and len(per.methods) == 5 and [s.seed for s in per.scenes] == list(range(10))
    ci = build_experiment(load_toml(EXPERIMENTS_DIR / "ci.toml"), {})
    assert ci.split == "benchmark" and ci.conditions == "parallel-jaw"


def test_planner_switches_reading():
    from mogbench.methods.registry import get_method

    for name in ("sog", "frictionless-mog"):
        assert get_method(name).make_planner(None, "paper").config.conditions == "paper"
        assert get_method(name).make_planner(None).config.conditions == "parallel-jaw"


def test_split_index_checksums_match_files():
    doc = json.loads((SCENES_DIR / "test" / "split.json").read_text())
    for item in doc["scenes"]:
        assert hashlib.sha256((SCENES_DIR / "test" / item["file"]).read_bytes()).hexdigest() == item["sha256"]


def test_perception_experiment_runs_one_scene(tmp_path):
    # Perception in the loop end to end (render -> recover_state -> plan -> pick): one scene, one attempt.
    p = _mogbench("run", "--config", EXPERIMENTS_DIR / "table2_perception.toml", "--method", "mognet", "--seeds", 1,
                  "--max-attempts", 1, "-q", "--out", tmp_path / "perc")
    assert p.returncode == 0, p.stderr
    doc = json.loads((tmp_path / "perc" / "episodes" / "seed_000.json").read_text())
    assert doc["spec"]["perception"] is True and doc["metrics"]["pick_attempts"] == 1


def test_models_key_replaces_a_methods_learned_model():
    from mogbench.methods.registry import get_method

    exp = build_experiment({"methods": ["sog", "mognet"], "models": {"mognet": "randnet"}}, {"seeds": 1})
    assert exp.models == {"mognet": "randnet"}
    spec = exp.episode_specs("mognet")[0]
    assert spec.model == "randnet" and spec.identity()["model"] == "randnet"
    assert "model" not in exp.episode_specs("sog")[0].identity()  # untouched methods keep their identity
    planner = get_method("mognet").make_planner(None, None, spec.model)
    assert planner.scorer.name == "randnet"
    assert get_method("mognet").make_planner().scorer.name == "mognet"  # the factory's own is left alone
    # the command line's METHOD=MODEL overrides the file
    exp = build_experiment({"methods": ["mognet"], "models": {"mognet": "randnet"}}, {"models": ["mognet=mognet"]})
    assert exp.models == {"mognet": "mognet"}


@pytest.mark.parametrize("file, cli, message", [
    ({"methods": ["sog"], "models": {"mognet": "randnet"}}, {}, r"models\.mognet: method 'mognet' is not in this run"),
    ({"methods": ["mognet"], "models": {"mognet": 3}}, {}, r"models\.mognet: expected a model name"),
    ({"methods": ["mognet"], "models": "randnet"}, {}, "models must be a table"),
    ({"methods": ["mognet"]}, {"models": ["mognet"]}, r"--model 'mognet': expected METHOD=MODEL"),
])
def test_bad_models(file, cli, message):
    with pytest.raises(ConfigError, match=message):
        build_experiment(file, cli)


def test_models_refused_for_a_method_without_a_learned_model_or_missing(tmp_path):
    from mogbench.errors import ModelError
    from mogbench.methods.registry import get_method

    with pytest.raises(ConfigError, match=r"models\.sog: method 'sog' does not score with a learned model"):
        get_method("sog").make_planner(None, None, "randnet")
    with pytest.raises(ModelError, match="not found"):
        get_method("mognet").make_planner(None, None, str(tmp_path / "nowhere"))
    out = tmp_path / "out"
    p = _mogbench("run", "--method", "mognet", "--seeds", 1, "--model", f"mognet={tmp_path / 'nowhere'}", "--out", out)
    assert p.returncode != 0 and "nowhere" in p.stderr and not out.exists()
