"""The run report's verdict follows its numbers: above or below the heuristic in-process, and
what the MAVLink flight made of it, never set against the in-process heuristic."""

from mavtwin.evaluation.report import _verdict


def test_the_verdict_turns_with_the_sign_and_the_flight_is_its_own_basis():
    above = " ".join(_verdict(99483.0, 99134.0, 1_000_000, 98174.0))
    assert above.startswith("In-process, the trained policy beats the fly-to-placement heuristic by 349")
    assert "returned 98174, 1309 less than in-process" in above and "heuristic by 960" not in above
    below = " ".join(_verdict(98000.0, 99134.0, 300_000))
    assert "**In-process, the trained policy is below the fly-to-placement heuristic** (98000 against 99134, -1134)" in below
    assert "the run was short (300,000 transitions" in below and "Flown by MAVLink" not in below
    more = " ".join(_verdict(98000.0, 97000.0, 1_000_000, 98100.0))
    assert "100 more than in-process" in more
