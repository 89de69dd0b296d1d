"""The command line's flags are the config dataclasses' fields: same names, same defaults,
the field's docstring as help, and a preset that flags override."""

from dataclasses import fields

import pytest

from mavtwin.agent.config import DQNConfig, RunConfig
from mavtwin.cli import build_parser
from mavtwin.cli.commands import train_configs
from mavtwin.errors import ConfigError
from mavtwin.flags import field_docs


def _train_actions():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return {a.dest: a for a in sub.choices["train"]._actions}


def test_every_config_field_is_a_train_flag_with_its_docstring_and_default():
    acts = _train_actions()
    for cls in (DQNConfig, RunConfig):
        docs = field_docs(cls)
        for f in fields(cls):
            a = acts[f.name]
            assert a.option_strings[0] == "--" + f.name.replace("_", "-")
            assert docs[f.name].split(".")[0] in " ".join(a.help.split()), (f.name, a.help)
            assert a.default is None  # absent means the dataclass's (or the preset's) value
    # the defaults users get are the dataclass's: no second set on the command line
    cfg, run = train_configs(build_parser().parse_args(["train"]))
    assert cfg == DQNConfig() and run == RunConfig()
    assert (cfg.steps, cfg.n_envs) == (1_000_000, 128)


def test_preset_then_flags_and_lists_in_one_syntax():
    p = build_parser()
    cfg, run = train_configs(p.parse_args(["train", "--preset", "paper", "--gamma", "0.95", "--physical", "2", "--no-double",
                                            "--vehicles", "udpout:127.0.0.1:1,udpout:127.0.0.1:2", "--vehicles", "udpout:127.0.0.1:3,udpout:127.0.0.1:4"]))
    assert (cfg.head, cfg.n_step, cfg.gamma, cfg.double) == ("joint", 1, 0.95, False)
    assert run.vehicles == tuple(f"udpout:127.0.0.1:{k}" for k in (1, 2, 3, 4)) and cfg.mavlink_worlds == 2
    with pytest.raises(ConfigError, match="not a multiple of --physical 3"):
        train_configs(p.parse_args(["train", "--physical", "3", "--vehicles", "udpout:127.0.0.1:1,udpout:127.0.0.1:2"]))
    with pytest.raises(ConfigError, match="gamma"):
        train_configs(p.parse_args(["train", "--gamma", "1.5"]))


def test_a_flag_means_one_thing():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, cmd in sub.choices.items():
        opts = {o for a in cmd._actions for o in a.option_strings}
        assert "--speed" not in opts and "--noise" not in opts, name  # speeds carry a unit; delta is --delta
        assert all(a.help for a in cmd._actions), name  # every flag has help
    assert "--speedup" in {o for a in sub.choices["replay"]._actions for o in a.option_strings}


def test_replay_checks_its_arguments_before_the_work(capsys):
    for extra, word in ((["--serve", "garbage"], "bad --serve URL 'garbage'"), (["--serve", "udpin:127.0.0.1:5"], "--serve URL"),
                        (["--speedup", "0"], "--speedup")):
        with pytest.raises(SystemExit) as e:
            build_parser().parse_args(["replay", "/no/such.tlog", *extra])  # refused before the log is even opened
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert word in err and "vehicle URL" not in err, err
