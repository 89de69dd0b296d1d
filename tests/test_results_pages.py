"""The docs' result blocks are their files' own: `scripts/results_pages.py --check` rebuilds
each from docs/results/ and fails on any difference, every generated figure names the commit
and CPU that made it, and no README row quotes a result file by hand."""

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _pages():
    spec = importlib.util.spec_from_file_location("results_pages", ROOT / "scripts" / "results_pages.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_result_block_is_rebuilt_from_its_files_unchanged():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "results_pages.py"), "--check"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr


def test_a_figure_edited_by_hand_is_caught_and_each_names_its_commit_and_cpu():
    pages = _pages()
    readme = (ROOT / "README.md").read_text()
    body = pages.BLOCK.search(readme).group("body")
    rows = [ln for ln in body.splitlines() if ln.startswith("| ") and not ln.startswith(("| result", "| ---"))]
    assert len(rows) >= 4
    for row in rows:
        assert re.search(r"commit `[0-9a-f]{12}`, [^)]+ cores\)", row), row
    digit = re.search(r"\d\.\d", rows[0])
    edited = readme.replace(rows[0], rows[0][:digit.start()] + str((int(digit.group()[0]) + 1) % 10) + rows[0][digit.start() + 1:])
    assert edited != readme and pages.render(edited) == readme  # the check would fail, and the rewrite restores it


def test_no_readme_row_outside_the_generated_block_quotes_a_result_file():
    readme = (ROOT / "README.md").read_text()
    outside = _pages().BLOCK.sub("", readme)
    assert not [ln for ln in outside.splitlines() if ln.startswith("| ") and "(docs/results/" in ln]
