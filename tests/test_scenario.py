"""Scenario files: every constant of the reference scenario, and errors that name the key."""

import pytest

from mavtwin.model.scenario import ScenarioError, load


def test_paper_scenario_constants():
    s = load("paper")
    assert (s.users.count, s.uavs.count) == (100, 4)
    assert s.channel.power_w == 0.1 and s.channel.noise_dbm_per_hz == -174.0
    assert s.uavs.height_m == 5.0 and s.uavs.speed_mps == 8.0
    assert (s.area.width_m, s.area.height_m) == (200.0, 200.0)
    assert s.episode.slots == 50 and s.episode.tau_s == 1.0
    assert s.twin.noise_model == "per_pair" and s.costs.beta < 0
    # SNR at 1 m: g0 p / (sigma^2 B) = 1e-4 * 0.1 / (10^(-20.4) * 1e6)
    assert s.channel.snr_at_l0 == pytest.approx(1e-5 / (10 ** (-20.4) * 1e6), rel=1e-12)


def test_users_drawn_from_seed():
    s = load("paper")
    a, b = s.user_xy(), s.user_xy()
    assert a.shape == (100, 2) and (a == b).all()
    assert ((a >= 0) & (a <= 200)).all()
    other = s.replace(users__seed=1).user_xy()
    assert not (other == a).all()


@pytest.mark.parametrize(
    "body, key",
    [
        ("[channel]\ntheta = -1.0\n", "channel.theta"),
        ("[costs]\nbeta = 0.5\n", "costs.beta"),
        ("[twin]\nnoise_model = 'sideways'\n", "twin.noise_model"),
        ("[twin]\ndelta = -0.1\n", "twin.delta"),
        ("[uavs]\ncount = 'four'\n", "uavs.count"),
        ("[uavs]\nhangar_xy_m = [500.0, 0.0]\n", "uavs.hangar_xy_m"),
        ("[episode]\nslots = 0\n", "episode.slots"),
        ("[area]\nwidth_m = nan\n", "area.width_m"),
        ("[area]\ncolour = 'red'\n", "area.colour"),
    ],
)
def test_bad_value_names_the_key(tmp_path, body, key):
    f = tmp_path / "bad.toml"
    f.write_text(body)
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        load(f)


def test_unknown_name_and_broken_file(tmp_path):
    with pytest.raises(ScenarioError, match="no scenario named 'nope'.*paper"):
        load("nope")
    f = tmp_path / "broken.toml"
    f.write_text("[users\ncount = 3")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load(f)
    with pytest.raises(ScenarioError, match="cannot read"):
        load(tmp_path / "missing.toml")


@pytest.mark.parametrize("name, changed", [("paper-m8", {"uavs": {"count": 8}}), ("paper-m16", {"uavs": {"count": 16}}),
                                           ("paper-m32", {"uavs": {"count": 32}}), ("paper-users1", {"users": {"seed": 1}}),
                                           ("paper-users2", {"users": {"seed": 2}}), ("paper-users7", {"users": {"seed": 7}}),
                                           ("paper-users9", {"users": {"seed": 9}}), ("paper-users19", {"users": {"seed": 19}}),
                                           ("paper-users112", {"users": {"seed": 112}})])
def test_packaged_variants_are_the_paper_but_for_what_they_name(name, changed):
    from dataclasses import asdict

    paper, s = load("paper"), load(name)
    for sec in ("users", "uavs", "area", "channel", "episode", "twin", "costs"):
        want = {**asdict(getattr(paper, sec)), **changed.get(sec, {})}
        assert asdict(getattr(s, sec)) == want, sec


def test_a_base_is_merged_relative_to_the_file_and_errors_name_the_problem(tmp_path):
    (tmp_path / "a.toml").write_text('base = "paper"\n[uavs]\ncount = 6\n')
    (tmp_path / "b.toml").write_text('base = "a.toml"\n[users]\nseed = 9\n')
    s = load(tmp_path / "b.toml")
    assert (s.uavs.count, s.users.seed, s.uavs.speed_mps) == (6, 9, 8.0)
    (tmp_path / "c.toml").write_text('base = "c.toml"\n')
    with pytest.raises(ScenarioError, match="deeper than 8"):
        load(tmp_path / "c.toml")
    (tmp_path / "d.toml").write_text("base = 3\n")
    with pytest.raises(ScenarioError, match="base must be"):
        load(tmp_path / "d.toml")
    (tmp_path / "e.toml").write_text('base = "paper"\n[uavs]\ncount = 0\n')
    with pytest.raises(ScenarioError, match="uavs.count"):
        load(tmp_path / "e.toml")
