"""Which code a bench figure was measured with (mogbench.provenance), and the warning when it changed mid-run."""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess

import pytest

from mogbench.provenance import CodeRevision, code_revision, measured_with, source_digest


def _package(tmp_path):
    root = tmp_path / "pkg"
    root.mkdir()
    (root / "a.py").write_text("x = 1\n")
    (root / "sub").mkdir()
    (root / "sub" / "b.c").write_text("int f(void) { return 0; }\n")
    (root / "notes.txt").write_text("not source\n")
    return root


def test_the_source_digest_follows_the_source_and_nothing_else(tmp_path):
    root = _package(tmp_path)
    d = source_digest(root)
    assert source_digest(root) == d
    (root / "notes.txt").write_text("edited, but not source\n")
    assert source_digest(root) == d
    (root / "sub" / "b.c").write_text("int f(void) { return 1; }\n")
    assert source_digest(root) != d
    (root / "sub" / "b.c").write_text("int f(void) { return 0; }\n")
    assert source_digest(root) == d
    (root / "a.py").rename(root / "c.py")  # same content, another module
    assert source_digest(root) != d


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_the_revision_names_the_commit_and_uncommitted_changes(tmp_path):
    root = _package(tmp_path)
    outside = code_revision(root)
    assert outside.commit is None and outside.dirty is None and outside.source == source_digest(root)

    def git(*args):
        subprocess.run(["git", "-C", str(root), *args], check=True, capture_output=True)

    git("init", "-q")
    git("add", "-A")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    clean = code_revision(root)
    assert clean.commit == head and clean.dirty is False
    (root / "untracked.py").write_text("y = 2\n")  # untracked files are not "uncommitted changes"
    assert code_revision(root).dirty is False
    (root / "a.py").write_text("x = 2\n")
    assert code_revision(root).dirty is True


def test_a_bench_whose_source_changed_while_it_ran_says_so(monkeypatch, capsys):
    import mogbench.cli.bench as cli_bench

    revisions = iter([CodeRevision("abc", False, "1111"), CodeRevision("abc", False, "2222")])
    monkeypatch.setattr(cli_bench, "code_revision", lambda: next(revisions))
    p = argparse.ArgumentParser()
    cli_bench.add_arguments(p)
    args = p.parse_args(["diameters", "--json"])
    assert cli_bench.run(args) == 0
    out = capsys.readouterr()
    figures = json.loads(out.out)
    assert figures["code"] == {"commit": "abc", "dirty": False, "source": "1111", "changed_during_run": True}
    assert "source changed while this ran" in out.err
    assert measured_with(CodeRevision(None, None, "1"), CodeRevision(None, None, "1"))["changed_during_run"] is False
