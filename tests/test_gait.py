"""Gait measures (mjx_infant.gait) on synthetic traces with known timing. Pure NumPy, fast."""
import math

import numpy as np
import pytest

from mjx_infant.analysis import gait
from mjx_infant.model import body

DT = 0.01


def pattern(offsets, period=1.0, duty=0.75, dt=DT, seconds=10.0):
    """(time, contact) with limb i touching down at offsets[i] * period + k * period."""
    t = np.arange(round(seconds / dt)) * dt
    off = np.asarray(offsets, dtype=float) * period
    c = np.mod(t[:, None] - off[None, :] + 1e-9, period) < duty * period
    return t, c


def from_periods(periods, offsets, duty=0.75, dt=DT):
    """(time, contact): every limb runs the same stride sequence `periods`, shifted by offsets
    (in cycles of the mean period); each stride in contact for duty of its own length."""
    starts = np.concatenate([[0.0], np.cumsum(periods)])
    t = np.arange(round((starts[-1] + 2.0) / dt)) * dt
    c = np.zeros((t.size, len(offsets)), bool)
    mean = float(np.mean(periods))
    for i, o in enumerate(offsets):
        for s, p in zip(starts[:-1] + o * mean + 0.5, periods):  # +0.5 s: start after t = 0
            c[(t >= s) & (t < s + duty * p), i] = True
    return t, c


def known_lags(offsets):
    o = np.asarray(offsets, dtype=float)
    return np.mod(o[None, :] - o[:, None], 1.0)


def circ_err(a, b):
    d = np.mod(np.asarray(a) - np.asarray(b), 1.0)
    return np.minimum(d, 1.0 - d)


# offsets in LIMBS order: left_arm, right_arm, left_leg, right_leg
TROT = (0.0, 0.5, 0.5, 0.0)
LATERAL = (0.25, 0.75, 0.0, 0.5)   # LL 0, LA 0.25, RL 0.5, RA 0.75: D = 25
DIAGONAL = (0.75, 0.25, 0.0, 0.5)  # LL 0, RA 0.25, RL 0.5, LA 0.75: D = 75
PACE = (0.0, 0.5, 0.0, 0.5)
BOUND = (0.0, 0.0, 0.5, 0.5)
PRONK = (0.0, 0.0, 0.0, 0.0)


def test_limb_order_matches_body():
    assert gait.LIMBS == body.LIMBS


def test_events_midpoint_times():
    t = np.arange(8) * 0.1
    c = np.array([1, 0, 0, 1, 1, 0, 1, 1], bool)  # in contact at t=0: not a touch-down
    (td, lo), = gait.events(t, c)
    np.testing.assert_allclose(td, [0.25, 0.55])
    np.testing.assert_allclose(lo, [0.05, 0.45])


def test_trot_diagonal_couplets():
    t, c = pattern(TROT)
    np.testing.assert_allclose(gait.duty_factor(t, c), 0.75, atol=0.02)
    ph = gait.phase_matrix(t, c)
    assert np.all(circ_err(ph, known_lags(TROT)) < 0.02)
    assert np.all((ph >= 0) & (ph < 1))
    assert gait.diagonal_in_phase(ph)
    assert gait.gait_name(ph) == "trot"
    assert gait.diagonality(ph) == pytest.approx(50.0, abs=2.0)
    assert np.all(gait.period_cv(t, c) < 0.01)
    for p in gait.stride_periods(t, c):
        np.testing.assert_allclose(p, 1.0, atol=0.011)
    np.testing.assert_allclose(circ_err(gait.phase_offsets(t, c, reference=2), known_lags(TROT)[2]),
                               0.0, atol=0.02)
    # normalising by one limb's strides gives the same lags when all share one period
    assert np.all(circ_err(gait.phase_matrix(t, c, reference=0), known_lags(TROT)) < 0.02)


def test_duty_factor_whole_strides_and_nan():
    t, c = pattern(TROT, duty=0.4, seconds=7.3)  # ends mid-stride: partial strides are excluded
    np.testing.assert_allclose(gait.duty_factor(t, c), 0.4, atol=0.02)
    c2 = c.copy()
    c2[:, 1] = False
    c2[300:320, 1] = True  # one touch-down only
    d = gait.duty_factor(t, c2)
    assert math.isnan(d[1]) and not np.isnan(d[[0, 2, 3]]).any()
    assert math.isnan(gait.period_cv(t, c2)[1])


@pytest.mark.parametrize("offsets, name, d", [
    (LATERAL, "lateral sequence walk", 25.0),
    (DIAGONAL, "diagonal sequence walk", 75.0),
    (PACE, "pace", 0.0),
    (BOUND, "bound", 50.0),
    (PRONK, "pronk", 0.0),
])
def test_named_gaits(offsets, name, d):
    t, c = pattern(offsets)
    ph = gait.phase_matrix(t, c)
    assert np.all(circ_err(ph, known_lags(offsets)) < 0.02)
    assert gait.gait_name(ph) == name
    assert circ_err(gait.diagonality(ph) / 100.0, d / 100.0) < 0.02
    assert gait.diagonal_in_phase(ph) is False


def test_irregular_and_nan_phase():
    t, c = pattern((0.0, 0.3, 0.1, 0.8))  # no left/right symmetry
    assert gait.gait_name(gait.phase_matrix(t, c)) == "irregular"
    nan = np.full((4, 4), np.nan)
    assert gait.gait_name(nan) == "irregular" and not gait.diagonal_in_phase(nan)
    assert math.isnan(gait.diagonality(nan))


def test_jittered_period_cv():
    rng = np.random.default_rng(0)
    periods = rng.normal(1.0, 0.1, size=300)
    t, c = from_periods(periods, TROT)
    cv = gait.period_cv(t, c)
    assert np.all(np.abs(cv - 0.1) < 0.03)
    drawn = np.std(periods, ddof=1) / np.mean(periods)
    assert np.all(np.abs(cv - drawn) < 0.005)  # only the 0.01 s sampling separates them
    np.testing.assert_allclose(gait.duty_factor(t, c), 0.75, atol=0.02)
    assert gait.gait_name(gait.phase_matrix(t, c)) == "trot"


@pytest.mark.parametrize("zeta", [0.02, 0.05, 0.1])
def test_poincare_damped_oscillator(zeta):
    w = 2 * np.pi
    wd = w * math.sqrt(1 - zeta ** 2)
    t = np.arange(0.0, 30.0, 0.002)
    env = np.exp(-zeta * w * t)
    roll = env * np.sin(wd * t)
    rate = env * (wd * np.cos(wd * t) - zeta * w * np.sin(wd * t))
    exact = math.exp(-2 * math.pi * zeta / math.sqrt(1 - zeta ** 2))
    for section in gait.SECTIONS:
        pts = gait.poincare(t, roll, rate, section=section)
        assert pts.shape[1] == 2 and pts.shape[0] >= 25
        lam = gait.return_multiplier(pts)
        assert lam == pytest.approx(exact, rel=0.02)
    up = gait.poincare(t, roll, rate)
    assert np.all(up[:, 0] == 0.0) and np.all(up[:, 1] > 0)
    top = gait.poincare(t, roll, rate, section="maximum of roll")
    assert np.all(top[:, 1] == 0.0) and np.all(top[:, 0] > 0)
    with pytest.raises(ValueError):
        gait.poincare(t, roll, rate, section="nope")


def test_poincare_limit_cycle_smooth():
    """roll = A(t) sin(2 pi t), A(t) = 1 + (A0 - 1) lam^t: on the upward roll crossings (t = k)
    the roll rate is 2 pi A_k, a return map with multiplier lam and fixed point 2 pi."""
    lam, a0 = 0.6, 2.0
    t = np.arange(0.0, 12.0, 0.001)
    a = 1 + (a0 - 1) * lam ** t
    da = (a0 - 1) * math.log(lam) * lam ** t
    roll = a * np.sin(2 * np.pi * t)
    rate = da * np.sin(2 * np.pi * t) + a * 2 * np.pi * np.cos(2 * np.pi * t)
    pts = gait.poincare(t, roll, rate)
    assert gait.return_multiplier(pts) == pytest.approx(lam, abs=0.05)
    # spread shrinks as the trajectory settles on the cycle
    assert gait.return_spread(pts[-4:]) < 0.1 * gait.return_spread(pts[:4])


def test_poincare_limit_cycle_per_cycle():
    """Amplitude A_k = 1 + (A0 - 1) lam^k held through each cycle, switched at the downward roll
    crossings (so roll stays continuous): the roll maxima follow the map exactly."""
    lam, a0 = 0.6, 0.2
    t = np.arange(0.0, 15.0, 0.001)
    k = np.floor(t + 0.5)  # cycle k spans [k - 0.5, k + 0.5): its maximum is at k + 0.25
    a = 1 + (a0 - 1) * lam ** k
    roll = a * np.sin(2 * np.pi * t)
    rate = a * 2 * np.pi * np.cos(2 * np.pi * t)
    for section in gait.SECTIONS:
        pts = gait.poincare(t, roll, rate, section=section)
        assert gait.return_multiplier(pts) == pytest.approx(lam, abs=0.05)
    assert math.isnan(gait.return_multiplier(pts[:2]))
    assert math.isnan(gait.return_multiplier(np.tile([[0.0, 1.0]], (5, 1))))  # converged


def test_return_spread():
    pts = np.array([[0.0, 1.0], [0.0, 2.0], [0.0, 3.0]])
    assert gait.return_spread(pts) == pytest.approx(np.std([1.0, 2.0, 3.0]))
    assert gait.return_spread(np.tile([[0.0, 1.0]], (4, 1))) == 0.0


def test_speed_cot_fall():
    t = np.arange(101) * 0.1  # 10 s
    base = np.zeros((101, 3))
    base[:, 0] = 0.05 * t + 0.3
    base[:, 1] = np.sin(t)  # sideways motion does not count
    base[:, 2] = np.where(t < 6.25, 0.25, 0.05)
    v = gait.speed(t, base)
    assert v == pytest.approx(0.05)
    assert gait.body_lengths_per_second(v, 0.5) == pytest.approx(0.1)
    assert gait.cost_of_transport(98.1, 10.0, 2.0) == pytest.approx(0.5)
    assert gait.cost_of_transport(1.0, 10.0, 0.0) == math.inf
    assert gait.cost_of_transport(1.0, 10.0, -1.0) == math.inf
    np.testing.assert_allclose(gait.cost_of_transport(9.81, 1.0, np.array([1.0, 0.0, 2.0])),
                               [1.0, np.inf, 0.5])
    assert gait.first_fall(t, base[:, 2], 0.1) == pytest.approx(6.3)
    assert gait.first_fall(t, base[:, 2], 0.01) is None
    assert gait.fall_time(t, base[:, 2] < 0.1) == pytest.approx(6.3)
    assert gait.fall_time(t, np.zeros(101, bool)) is None


def test_summarize_dict_traces():
    t, c = pattern(TROT)
    traces = {"time": t, "tip_contact": c, "roll": 0.1 * np.sin(2 * np.pi * t),
              "roll_rate": 0.2 * np.pi * np.cos(2 * np.pi * t),
              "base": np.stack([0.02 * t, 0 * t, 0.2 + 0 * t], axis=1)}
    s = gait.summarize(traces)
    assert s["gait"] == "trot" and s["diagonal_in_phase"]
    assert s["speed"] == pytest.approx(0.02)
    assert s["duty_factor"]["left_arm"] == pytest.approx(0.75, abs=0.02)
    assert s["poincare_spread"] < 1e-3
