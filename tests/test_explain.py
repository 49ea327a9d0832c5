"""``mogbench explain``: one attempt of a saved episode re-simulated and watched."""

from __future__ import annotations

import json

import pytest
from test_cli_run_mujoco import small_scene

from mogbench.errors import ConfigError, ResultsError
from mogbench.harness.declutter import Limits
from mogbench.harness.episode import EpisodeSpec, run_episode
from mogbench.validation.explain import explain


@pytest.fixture(scope="module")
def episode_file(tmp_path_factory):
    """Three attempts of MOG-Net on two clusters of benchmark scene 1, saved as ``run`` saves them."""
    sc = small_scene(2, seed=1)
    spec = EpisodeSpec("mognet", "small", 1, sc.to_json(), "<test>", "frictional", limits=Limits(max_attempts=3))
    doc = run_episode(spec)
    path = tmp_path_factory.mktemp("episodes") / "small.json"
    path.write_text(json.dumps(doc))
    return path


def test_spec_reads_back_from_its_document(episode_file):
    doc = json.loads(episode_file.read_text())
    spec = EpisodeSpec.from_document(doc)
    assert spec.to_json() == doc["spec"] and spec.scene == doc["scene"]


@pytest.mark.slow
def test_an_attempt_is_re_simulated_and_watched_through_its_phases(episode_file):
    doc = json.loads(episode_file.read_text())
    executed = [a for a in doc["record"]["attempts"] if a["outcome"] is not None]
    attempt = max(executed, key=lambda a: len(a["outcome"]["extra"]["lifted"]))["index"]
    e = explain(episode_file, attempt, period_s=0.5)
    assert e.recorded == doc["record"]["attempts"][attempt]
    # samples every half second of simulated time and at each phase's end, in time order
    times = [s.time_s for s in e.samples]
    assert times == sorted(times) and e.samples
    ends = [s.phase for s in e.samples if s.at_end]
    assert {"closing", "lift", "transit to the box", "release"} <= set(ends), ends
    # the objects the pads touched are followed; what they delivered was held at the end of the lift
    out = doc["record"]["attempts"][attempt]["outcome"]
    end_of_lift = [s for s in e.samples if s.at_end and s.phase == "lift"][-1]
    held = {o.object_id for o in end_of_lift.objects if o.held}
    assert out["extra"]["lifted"] and set(out["extra"]["lifted"]) <= held
    for o in end_of_lift.objects:
        for c in o.contacts:
            assert c.normal_n >= 0 and 0 <= c.cone.total <= 1.05
            if c.other.endswith("pad"):
                assert abs(c.across_pad_mm) <= 11.5  # on the pad, at most on its edge
    assert set(out["in_box"]) <= {o.object_id for o in end_of_lift.objects}
    assert "same outcome as recorded" in e.text()
    json.dumps(e.to_json())


@pytest.mark.slow
def test_an_episode_that_does_not_reproduce_is_refused(episode_file, tmp_path):
    doc = json.loads(episode_file.read_text())
    a = next(a for a in doc["record"]["attempts"] if a["outcome"] is not None)
    a["outcome"]["in_box"] = [*a["outcome"]["in_box"], 999]
    bad = tmp_path / "tampered.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(ResultsError, match="differs from the recorded one"):
        explain(bad, a["index"])


def test_bad_requests_are_refused_before_simulating(episode_file, tmp_path):
    doc = json.loads(episode_file.read_text())
    n = len(doc["record"]["attempts"])
    with pytest.raises(ConfigError, match=r"attempts 0\.\."):
        explain(episode_file, n)
    with pytest.raises(ConfigError, match="positive"):
        explain(episode_file, 0, period_s=0.0)
    with pytest.raises(ResultsError, match="no such file"):
        explain(tmp_path / "missing.json", 0)
    (tmp_path / "summary.json").write_text(json.dumps({"metrics": {}}))
    with pytest.raises(ResultsError, match="not a mogbench episode"):
        explain(tmp_path / "summary.json", 0)
    real = dict(doc, spec=dict(doc["spec"], backend="real"))
    (tmp_path / "real.json").write_text(json.dumps(real))
    with pytest.raises(ConfigError, match="re-simulates"):
        explain(tmp_path / "real.json", 0)
    none = json.loads(json.dumps(doc))
    none["record"]["attempts"][0]["outcome"] = None
    (tmp_path / "none.json").write_text(json.dumps(none))
    with pytest.raises(ConfigError, match="no grasp"):
        explain(tmp_path / "none.json", 0)


def test_the_cli_exits_non_zero_on_a_bad_file(tmp_path, capsys):
    from mogbench.cli.main import main

    assert main(["explain", str(tmp_path / "missing.json"), "--attempt", "0"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_a_bench_holds_row_trial_is_found_by_name_and_drawn_as_the_suite_draws_it():
    from mogbench.validation.bench import row_trial
    from mogbench.validation.trials import trial_seed

    t = row_trial("face-to-face 4-gon k=2", 3, seed=7)
    assert (t.config, t.index, t.seed, t.layout.k) == ("face-to-face 4-gon k=2", 3, trial_seed(t.config, 3, 7), 2)
    assert t.jitter and t.control_noise and not row_trial(t.config, 3, exact=True).jitter
    with pytest.raises(ConfigError, match="no such row"):
        row_trial("face-to-face 9-gon k=2", 0)
    with pytest.raises(ConfigError, match="0 or more"):
        row_trial(t.config, -1)


@pytest.mark.slow
def test_a_row_trial_is_watched_whole_and_ends_as_the_suite_trial_does():
    from mogbench.validation.bench import row_trial
    from mogbench.validation.explain import explain_trial
    from mogbench.validation.trials import run_trial

    t = row_trial("face-to-face 4-gon k=2", 0)
    e = explain_trial(t, period_s=0.5)
    suite = run_trial(t)
    assert len(set(e.recorded["outcome"]["in_box"])) == suite["delivered"] == 2  # two squares: held and delivered
    end_of_lift = [s for s in e.samples if s.at_end and s.phase == "lift"][-1]
    assert {o.object_id for o in end_of_lift.objects} == {0, 1}  # the whole row is followed
    pads = {c.other for o in end_of_lift.objects for c in o.contacts if c.other.endswith("pad")}
    assert pads == {"left_pad", "right_pad"} and not e.lost()
    assert e.text().splitlines()[0] == "face-to-face 4-gon k=2, trial 0: simulated"


@pytest.mark.parametrize("argv,message", [
    ([], "not both or neither"),
    (["x.json", "--row", "face-to-face 4-gon k=2"], "not both or neither"),
    (["x.json"], "needs --attempt"),
    (["--row", "face-to-face 4-gon k=2", "--every", "0"], "positive"),
    (["--row", "face-to-face 4-gon k=2", "--object-set", "wood"], "wood"),
])
def test_the_cli_refuses_what_it_cannot_explain(argv, message, capsys):
    from mogbench.cli.main import main

    assert main(["explain", *argv]) == 2
    assert message in capsys.readouterr().err
