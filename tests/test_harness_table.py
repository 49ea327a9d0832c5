from mogbench.harness.table import same_episodes


def _summary(method: str, digests: dict[str, str | None]) -> dict:
    return {"method": method, "episodes": [{"scene": sc, **({"record_digest": d} if d else {})}
                                           for sc, d in digests.items()]}


def test_runs_of_one_method_are_compared_episode_by_episode():
    a = _summary("mognet", {"seed_000": "sha256:1", "seed_001": "sha256:2", "seed_002": "sha256:3"})
    b = _summary("mognet", {"seed_000": "sha256:1", "seed_001": "sha256:9", "seed_002": "sha256:3"})
    other = _summary("sog", {"seed_000": "sha256:1"})
    lines = same_episodes([a, other, b], ["runs/a", "runs/s", "runs/b"])
    assert lines == ["- mognet: 2 of 3 common episodes of runs/b are runs/a's, bit for bit"]
    assert same_episodes([a, other], ["runs/a", "runs/s"]) == []  # one run per method: nothing to say


def test_a_summary_without_digests_cannot_be_compared():
    a = _summary("mognet", {"seed_000": "sha256:1"})
    old = _summary("mognet", {"seed_000": None})
    (line,) = same_episodes([old, a], ["old", "new"])
    assert "cannot tell" in line
