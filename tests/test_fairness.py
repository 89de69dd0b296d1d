"""The fairness figures beside the sum rate (``mavtwin/model/fairness.py``)."""

import numpy as np
import pytest

from mavtwin.model import fairness


def test_jains_index_is_one_for_equal_users_and_one_over_n_when_one_gets_all():
    assert fairness.jain(np.full(10, 3.0)) == pytest.approx(1.0)
    assert fairness.jain(np.array([5.0] + [0.0] * 9)) == pytest.approx(0.1)
    assert fairness.jain(np.array([1.0, 3.0])) == pytest.approx(16 / 20)


def test_each_user_takes_its_best_uav_and_the_means_sum_to_the_sum_rate():
    rates = np.array([[[1.0, 4.0], [2.0, 0.5], [3.0, 3.0]],   # slot 0: users take 4, 2, 3
                      [[2.0, 1.0], [0.0, 6.0], [1.0, 1.0]]])  # slot 1: users take 2, 6, 1
    s = fairness.summary(rates)
    assert np.array_equal(fairness.user_means(rates), [3.0, 4.0, 2.0])
    assert s["sum_rate"] == pytest.approx(9.0) and s["min_user_rate"] == 2.0
    assert s["p5_user_rate"] == pytest.approx(np.percentile([3.0, 4.0, 2.0], 5)) and s["jain_index"] == pytest.approx(81 / 87)
