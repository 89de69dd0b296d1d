"""The docs' examples run as written, with small step counts."""

import re
import subprocess
import sys
from pathlib import Path

from mavtwin.model.baselines import heuristic_return
from mavtwin.model.scenario import load

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def run(name: str, *args: str) -> str:
    r = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_cleanrl_style_dqn_over_the_vector_env():
    out = run("cleanrl_dqn.py", "--total-timesteps", "6400", "--num-envs", "32", "--learning-starts", "1000")
    m = re.search(r"greedy return in the physical space: ([\d.]+)", out)
    assert "6400 transitions" in out and m, out
    ret = float(m.group(1))
    assert 0 < ret < 50 * 2112.1  # a real episode's return, below the static bound


def test_pettingzoo_loop_flies_the_heuristic_exactly():
    out = run("pettingzoo_loop.py", "--episodes", "2")
    fleet = [float(x) for x in re.findall(r"fleet sum rate ([\d.]+)", out)]
    # the agents fly the fly-to-placement heuristic; its return, as the model computes it alone
    assert fleet == [round(heuristic_return(load("paper")), 1)] * 2, out
