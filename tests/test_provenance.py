"""A result names the commit that made it, with "+changes" only where the code differs."""

import subprocess

from mavtwin.run import provenance


def _git(repo, *args):
    subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, timeout=60)


def _stamp(monkeypatch, repo) -> str:
    monkeypatch.setattr(provenance, "ROOT", repo)
    provenance.commit.cache_clear()
    try:
        return provenance.commit()
    finally:
        provenance.commit.cache_clear()


def test_a_result_file_being_written_is_no_change_but_code_is(tmp_path, monkeypatch):
    repo = tmp_path / "repo"
    (repo / "mavtwin").mkdir(parents=True)
    (repo / "docs" / "results").mkdir(parents=True)
    (repo / "mavtwin" / "code.py").write_text("x = 1\n")
    (repo / "docs" / "results" / "runs.jsonl").write_text('{"run": 1}\n')
    _git(repo, "init", "-q")
    _git(repo, "add", "-A")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "one")
    clean = _stamp(monkeypatch, repo)
    assert len(clean) == 12 and "+" not in clean
    (repo / "docs" / "results" / "runs.jsonl").write_text('{"run": 1}\n{"run": 2}\n')  # a sweep appending its runs
    assert _stamp(monkeypatch, repo) == clean
    (repo / "mavtwin" / "code.py").write_text("x = 2\n")
    assert _stamp(monkeypatch, repo) == clean + "+changes"
