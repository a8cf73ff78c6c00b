"""The report's swing-up curve: its transition search, in parallel on θ2 alone, against the curve itself."""
import numpy as np
import pytest

from flexarm.ocp.reference import _end_theta2, _search_transition, _swingup_segment, swing_up
from flexarm.physics.params import ArmParams
from flexarm.presets import PLANTS
from flexarm._kernels.goal import wrap

ARMS = {"report": ArmParams(), "dp-c1.1": PLANTS["dp-c1.1"].params}


def curve_end(p, dt, n):
    """θ2 at the transition's last sample of the whole curve (one rest sample, the cubic, then π) as the search
    made it before, the curve stored whole."""
    theta1 = np.full(n + 3, np.pi)
    theta1[0] = 0.0
    for i in range(n):
        tau = i / (n - 1)
        theta1[i + 1] = np.pi * (3 * tau * tau - 2 * tau * tau * tau)
    xs, us = np.empty((n + 1, 4)), np.empty(n + 1)
    _swingup_segment(theta1, p, dt, xs, us)
    return xs[n, 1]


@pytest.mark.parametrize("arm", ARMS)
def test_the_search_ends_where_the_curve_ends_to_the_bit(arm):
    p = ARMS[arm].vector()
    for n in (2, 3, 100, 777, 2500):
        assert _end_theta2(p, 1e-3, n) == curve_end(p, 1e-3, n)


@pytest.mark.parametrize("arm", ARMS)
@pytest.mark.parametrize("low, high", [(100, 399), (100, 398), (2, 2), (5, 5), (2, 3)])
def test_the_search_picks_the_first_curve_nearest_upright(arm, low, high):
    p = ARMS[arm].vector()
    ends = np.array([curve_end(p, 1e-3, n) for n in range(low, high + 1)])
    errors = np.abs([wrap(e) for e in ends])
    n, end = _search_transition(p, 1e-3, low, high)
    assert n == low + int(np.argmin(errors)) and end == ends[n - low]
    assert swing_up(ARMS[arm], n_range=(low, high)).transition == (7500, 7500 + n - 1)


def test_a_transition_that_cannot_fit_is_refused_by_name():
    with pytest.raises(ValueError, match="does not fit in T = 7600"):
        swing_up(ArmParams(), T=7600, n_rest=7500, n_range=(200, 300))
