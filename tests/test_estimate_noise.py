"""The estimate's error process: its draws are random.gauss's to the bit (written out for
speed), and it is a function of vehicle time alone."""

import math
import random

from sim_vehicles.estimate_noise import _KEEP, _SCALE, HEADING_SIGMA_RAD, EstimateNoise


def _reference(seed: str, steps: int, sigma: float) -> list[list[float]]:
    """The process as first written: four random.gauss calls a step."""
    rng = random.Random(seed)
    sizes = (sigma, sigma, sigma, HEADING_SIGMA_RAD)
    hist = [[s * rng.gauss(0.0, 1.0) for s in sizes]]
    for _ in range(steps):
        hist.append([n * _KEEP + s * _SCALE * rng.gauss(0.0, 1.0) for n, s in zip(hist[-1], sizes)])
    return hist


def test_the_draws_are_gauss_to_the_bit():
    noise = EstimateNoise("vehicle-7")
    ref = _reference("vehicle-7", 300, 0.05)
    for step in range(0, 301, 7):  # read now and then: the skipped steps are drawn on the way
        assert noise.at(step * 100_000 + 50_000, 0.05) == ref[step]


def test_it_depends_on_time_not_on_how_often_it_is_read():
    often, seldom = EstimateNoise("v"), EstimateNoise("v")
    seen = {t: often.at(t, 0.1) for t in range(0, 20_000_000, 25_000)}
    for t in (0, 3_000_000, 19_975_000):
        assert seldom.at(t, 0.1) == seen[t]
    assert all(math.isfinite(x) for x in seen[19_975_000])
