"""Commands that say what they do: a description and an example atop every help, defaults in
one style, no reStructuredText, and each sharp edge a newcomer met answered in one line."""

import json
import re
import subprocess
import sys

import pytest

from mavtwin.cli import build_parser as mavtwin_parser
from sim_vehicles.cli import build_parser as sim_parser
from sim_vehicles.fit.cli import build_parser as fit_parser
from sim_vehicles.wire.urls import parse
from sim_vehicles.world.cli import build_parser as world_parser


def subcommands(p):
    for action in p._actions:
        if hasattr(action, "choices") and isinstance(action.choices, dict):
            return dict(action.choices)
    return {}


def helps():
    yield "mavtwin", mavtwin_parser()
    for name, sp in subcommands(mavtwin_parser()).items():
        yield f"mavtwin {name}", sp
    yield "sim-vehicles", sim_parser()
    yield "sim-vehicles fit", fit_parser()
    yield "radio-world", world_parser()


@pytest.mark.parametrize("name,parser", list(helps()), ids=lambda x: x if isinstance(x, str) else "")
def test_every_help_has_a_description_an_example_and_one_style(name, parser):
    text = parser.format_help()
    if name != "mavtwin":
        assert "example" in text and re.search(rf"\n  {re.escape(name.split()[0])} ", text), text[:600]
    assert "``" not in text  # no RST
    assert not re.search(r"\(default [^:]", text), re.findall(r"\(default [^:)]*", text)  # one style: "(default: X)"
    for action in parser._actions:  # every option with a default says it
        if action.option_strings and action.default not in (None, False, [], "==SUPPRESS==") and action.help != "==SUPPRESS==":
            assert "default" in (action.help or "") or "(default: " in parser._get_formatter()._expand_help(action), action.dest


def run(*args, module="mavtwin"):
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=120)


def test_sharp_edges_get_one_line(tmp_path):
    r = run("train", "--steps", "-5")
    assert r.returncode == 1 and r.stderr.strip() == "mavtwin: error: --steps -5: must be a whole number > 0", r.stderr
    r = run("report", str(tmp_path))
    assert r.returncode == 1 and len(r.stderr.strip().splitlines()) == 1 and "is not a run directory" in r.stderr, r.stderr
    r = run("--out", "udpout:127.0.0.1:14550", module="sim_vehicles")
    assert r.returncode == 2 and "--out is now --gcs" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert str(parse("udpin://127.0.0.1:14550")) == "udpin:127.0.0.1:14550"  # MAVSDK's spelling
    assert str(parse("udpout://127.0.0.1:14560")) == "udpout:127.0.0.1:14560"


def test_train_takes_k_from_the_vehicle_urls(fleet_factory, tmp_path):
    fleet = fleet_factory(2, "--lockstep")
    r = run("train", "--vehicles", f"{fleet.url(1)},{fleet.url(2)}", "--clock", fleet.clock_url, "--steps", "1280",
            "--n-envs", "64", "--select-every", "0", "--out", str(tmp_path / "run"))
    assert r.returncode == 0, r.stderr
    assert "--physical not given: K = 2, one physical UAV per vehicle URL" in r.stderr
    assert json.loads((tmp_path / "run" / "config.json").read_text())["physical"] == 2
    r = run("evaluate", str(tmp_path / "run"), "--vehicles", f"{fleet.url(1)},{fleet.url(2)}")
    assert r.returncode == 1 and "evaluate flies all M = 4 UAVs" in r.stderr and "leave --vehicles out" in r.stderr, r.stderr


def test_help_and_commands_that_train_nothing_load_no_torch(tmp_path):
    """`mavtwin --help`, `keygen` and `hand-back` answer without importing torch: it was 2.2 s
    of CPU on every such call (the config read the state names from the torch module)."""
    code = ("import sys; from mavtwin.cli import main\n"
            "for argv in (['keygen', sys.argv[1]], ['hand-back', sys.argv[1] + '-no-run']):\n"
            "    main(argv)\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print('torch' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path / "key")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "False"
