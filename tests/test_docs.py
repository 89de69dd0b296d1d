"""The docs site builds with no broken link or missing page, the CLI reference is the
parsers' own, and the README stays a front door whose links all lead somewhere."""

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_site_builds_strict(tmp_path):
    mkdocs = Path(sys.executable).parent / "mkdocs"
    r = subprocess.run([str(mkdocs), "build", "--strict", "--site-dir", str(tmp_path / "site")], cwd=ROOT, capture_output=True,
                       text=True, timeout=300, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert r.returncode == 0, r.stderr[-3000:]
    assert "WARNING" not in r.stderr, r.stderr[-3000:]
    for page in ("index.html", "cli/index.html", "rl-libraries/index.html", "guides/train-over-mavlink/index.html"):
        assert (tmp_path / "site" / page).is_file(), page


def test_the_cli_reference_is_generated_from_the_parsers():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "cli_reference.py"), "--check"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    text = (ROOT / "docs" / "cli.md").read_text()
    for sub in ("train", "evaluate", "report", "replay", "scenario", "reproduce", "plan", "main", "keygen", "demo"):
        assert f"### `mavtwin {sub}`" in text
    assert "## `sim-vehicles`" in text and "## `radio-world`" in text


def test_the_readme_is_a_front_door_whose_links_resolve():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text)
    assert len(links) > 20
    missing = [link for link in links if not link.startswith("http") and not (ROOT / link).exists()]
    assert not missing, missing


def test_the_readmes_result_figures_are_in_the_result_files_they_link():
    """A headline row that links a generated result page quotes it: every number in the row's
    figure cell appears in that page, so no figure is copied by hand and left to go stale."""
    rows = [ln for ln in (ROOT / "README.md").read_text().splitlines() if ln.startswith("| ") and "(docs/results/" in ln]
    assert rows, "no headline row links a generated result page"
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        page = ROOT / re.search(r"\((docs/results/[^)#\s]+)", cells[-1]).group(1)
        text = page.read_text()
        numbers = re.findall(r"[−+-]?\d[\d,]*(?:\.\d+)?", cells[1])
        missing = [n for n in numbers if n.replace("−", "-").replace(",", "") not in text.replace(",", "")]
        assert not missing, (row, missing)


def test_the_licence_matches_pyproject_and_the_citation_names_the_paper():
    import tomllib

    import yaml

    assert tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["license"] == "MIT" and cff["version"] == tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    paper = cff["references"][0]
    assert paper["title"].startswith("Imperfect Digital Twin Assisted") and paper["year"] == 2023
    for page in (ROOT / "README.md", ROOT / "docs" / "index.md"):  # the paper is named on the front doors
        assert "Imperfect Digital Twin Assisted Low" in page.read_text().replace("\n", " ")


def test_every_repository_path_the_docs_name_exists():
    """A backticked path from the repository's top (`mavtwin/...`, `tests/...`, `scripts/...`,
    ...) names a file or folder that is there (a glob matches at least one)."""
    import re

    top = r"(?:mavtwin|sim_vehicles|tests|scripts|benchmarks|docs|\.ci)"
    pat = re.compile(rf"`({top}/[A-Za-z0-9_./*-]*)`")
    pages = [ROOT / "README.md", *(p for p in (ROOT / "docs").rglob("*.md") if "results" not in p.relative_to(ROOT / "docs").parts)]
    missing = [(str(page.relative_to(ROOT)), path) for page in pages for path in pat.findall(page.read_text())
               if not (list(ROOT.glob(path)) if "*" in path else (ROOT / path).exists())]
    assert not missing, missing


def test_no_hand_written_page_is_past_300_lines():
    """A guide or reference page past 300 lines is split by what it holds (cli.md, generated
    from the parsers, is the one exception; the results pages are generated and shorter)."""
    pages = [p for p in (ROOT / "docs").rglob("*.md") if p.name != "cli.md"]
    assert len(pages) > 20
    long = {str(p.relative_to(ROOT)): n for p in pages if (n := len(p.read_text().splitlines())) > 300}
    assert not long, long
