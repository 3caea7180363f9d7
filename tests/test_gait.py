"""Gait measures (mjx_infant.analysis: contacts, phases, roll, motion, and `gait.summarize` of them
all) on synthetic traces with known timing. Pure NumPy, fast.

Every trace here is built from a known answer: touch-downs from per-limb phase offsets, a duty
factor and a period; roll = A sin(pacemaker phase + a known perturbation) with its derivative as
roll_rate; the pacemaker phase 2 pi t / period mod 2 pi; the base moving forward at a known speed.
"""
import re
from pathlib import Path

import numpy as np
import pytest

from mjx_infant import config
from mjx_infant.analysis import contacts, gait, hildebrand, motion, phases, roll
from mjx_infant.experiment import AnalysisConfig
from mjx_infant.model.body import LIMBS

DT = 0.01
TWO_PI = 2 * np.pi
A = AnalysisConfig()  # the analysis defaults
RAW = config.replace(A, min_stance=0.0, min_swing=0.0)  # no debouncing


def clean(t, c, cfg=A):
    """(time, contact) as the metrics see them: debounced, the transient dropped."""
    return contacts.clean_contact(t, c, cfg.min_stance, cfg.min_swing, cfg.transient)

# offsets in LIMBS order (left_arm, right_arm, left_leg, right_leg), in cycles
TROT = (0.0, 0.5, 0.5, 0.0)         # LA with RL, RA with LL: diagonal couplets, D = 50
PACE = (0.0, 0.5, 0.0, 0.5)         # LA with LL, RA with RL: D = 0
LATERAL = (0.25, 0.75, 0.0, 0.5)    # LL 0, LA 0.25, RL 0.5, RA 0.75: D = 25
DIAGONAL = (0.75, 0.25, 0.0, 0.5)   # LL 0, RA 0.25, RL 0.5, LA 0.75: D = 75
BOUND = (0.0, 0.0, 0.5, 0.5)        # arms together, legs together, half a cycle apart: D = 50
GALLOP = (0.0, 0.1, 0.5, 0.6)       # a bound with a 0.1-cycle lead in each pair: D = 50


# --------------------------------------------------------------------------------------------
# synthetic trace builders
# --------------------------------------------------------------------------------------------

def contact_pattern(t, offsets, period=1.0, duty=0.75):
    """(T, 4) bool: limb i in contact from (offsets[i] + k) * period for duty * period."""
    off = np.asarray(offsets, dtype=float) * period
    return np.mod(t[:, None] - off[None, :] + 1e-9, period) < duty * period - 1e-9


def crawl(offsets=TROT, period=1.0, duty=0.75, seconds=12.0, amp=0.05, roll_phase=None,
          roll_noise=0.0, forward=0.03, seed=0):
    """Traces of a steady crawl: contacts from `contact_pattern`, roll = amp sin(pace +
    roll_phase) (+ noise), roll_rate its derivative (the perturbation's own rate ignored), base
    x = forward t."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds / DT)) * DT
    pace = TWO_PI * t / period
    phi = pace + (0.0 if roll_phase is None else roll_phase)
    w = TWO_PI / period
    base = np.stack([forward * t, 0.0 * t, 0.2 + 0.0 * t], axis=1)
    return {
        "time": t,
        "tip_contact": contact_pattern(t, offsets, period, duty),
        "roll": amp * np.sin(phi) + roll_noise * rng.standard_normal(t.size),
        "roll_rate": amp * w * np.cos(phi) + roll_noise * w * rng.standard_normal(t.size),
        "phase_pace": np.mod(pace, TWO_PI),
        "base": base,
        "limb_force": 10.0 * contact_pattern(t, offsets, period, duty),
    }


def from_periods(periods, offsets, duty=0.75):
    """(time, contact): every limb runs the same stride sequence `periods`, shifted by offsets
    (in cycles of the mean period); each stride in contact for duty of its own length."""
    starts = np.concatenate([[0.0], np.cumsum(periods)])
    t = np.arange(round((starts[-1] + 2.0) / DT)) * DT
    c = np.zeros((t.size, len(offsets)), bool)
    mean = float(np.mean(periods))
    for i, o in enumerate(offsets):
        for s, p in zip(starts[:-1] + o * mean + 0.5, periods):  # +0.5 s: start after t = 0
            c[(t >= s) & (t < s + duty * p), i] = True
    return t, c


def bouncy(contact, swing_graze_at=0.125):
    """The contact with every touch-down bouncing (10 ms contact, 20 ms lift, re-touch) and a
    10 ms graze ``swing_graze_at`` seconds after every lift-off (mid-swing)."""
    c = contact.copy()
    for i in range(c.shape[1]):
        col = contact[:, i].astype(np.int8)
        up = np.flatnonzero(np.diff(col) > 0) + 1
        down = np.flatnonzero(np.diff(col) < 0) + 1
        for k in up:
            c[k + 1:k + 3, i] = False
        for k in down + round(swing_graze_at / DT):
            if k < c.shape[0]:
                c[k, i] = True
    return c


def known_lags(offsets):
    o = np.asarray(offsets, dtype=float)
    return np.mod(o[None, :] - o[:, None], 1.0)


def circ_err(a, b):
    d = np.mod(np.asarray(a) - np.asarray(b), 1.0)
    return np.minimum(d, 1.0 - d)


def nan_without_reason(summary):
    """Paths of the NaNs in a `summarize` dict that have no reason string."""
    reasons, missing = summary["reasons"], []
    for key in ("duty_factor", "stride_period_s", "stride_period_cv"):
        for limb, v in summary[key].items():
            if np.isnan(v) and not isinstance(reasons[key].get(limb), str):
                missing.append(f"{key}[{limb}]")
    for i, a in enumerate(LIMBS):
        for j, b in enumerate(LIMBS):
            if np.isnan(summary["phase"][i, j]) and not isinstance(
                    reasons["phase"].get(a, {}).get(b), str):
                missing.append(f"phase[{a}][{b}]")
    for key in ("diagonality_percent", "speed_m_per_s", "roll_return_spread", "roll_return_multiplier",
                "roll_amplitude_rad"):
        if np.isnan(summary[key]) and not isinstance(reasons[key], str):
            missing.append(key)
    return missing


SUMMARY_KEYS = {
    "window_s", "strides", "duty_factor", "stride_period_s", "stride_period_cv", "phase",
    "phase_coherence", "diagonality_percent", "gait", "diagonal_in_phase", "hildebrand", "fore_duty_percent",
    "hind_duty_percent", "speed_m_per_s",
    "section_points", "roll_amplitude_rad", "roll_return_spread", "roll_return_multiplier",
    "limit_cycle", "reasons",
}


# --------------------------------------------------------------------------------------------
# contact events and debouncing
# --------------------------------------------------------------------------------------------

def test_limb_order():
    assert LIMBS == ("left_arm", "right_arm", "left_leg", "right_leg")
    assert (phases.LA, phases.RA, phases.LL, phases.RL) == (0, 1, 2, 3)


def test_events_midpoint_times():
    t = np.arange(8) * 0.1
    c = np.array([1, 0, 0, 1, 1, 0, 1, 1], bool)  # in contact at t=0: not a touch-down
    (td, lo), = contacts.events(t, c)
    np.testing.assert_allclose(td, [0.25, 0.55])
    np.testing.assert_allclose(lo, [0.05, 0.45])


def test_debounce_fills_bounces_then_drops_grazes():
    t = (np.arange(40) * DT).astype(np.float32)  # float32 times, as in traces.npz
    runs = ["00", "1111", "00", "111111", "000", "1", "0000", "111", "0000", "11", "0", "11",
            "0000", "11"]
    want = ["00", "1" * 12, "000", "0", "0000", "111", "0000", "11111", "0000", "00"]
    c = np.array(list("".join(runs))) == "1"
    want = np.array(list("".join(want))) == "1"
    assert c.size == want.size == 40
    # the 20 ms gap between two contacts is filled, a 30 ms gap is kept (not shorter than 30 ms);
    # the isolated 10 ms contact is dropped, a 30 ms contact is kept; a 10 ms gap is filled (2 + 1
    # + 2 samples: 50 ms of contact, kept); the 20 ms contact cut by the end of the trace is
    # dropped; the gap before the first contact is kept (it is not between two contacts)
    got = contacts.debounce(t, c, 0.03, 0.03)[:, 0]
    np.testing.assert_array_equal(got.astype(int), want.astype(int))
    np.testing.assert_array_equal(contacts.debounce(t, c, 0.0, 0.0)[:, 0], c)  # off: unchanged
    assert np.array_equal(contacts.debounce(t, got, 0.03, 0.03)[:, 0], got)  # idempotent


def test_bouncing_contact_gives_clean_measures():
    tr = crawl(TROT, period=1.0, duty=0.75, seconds=14.0)
    t, steady = tr["time"], tr["tip_contact"]
    dirty = bouncy(steady)
    n_clean = sum(td.size for td, _ in contacts.events(t, steady))
    assert sum(td.size for td, _ in contacts.events(t, dirty)) > 2.5 * n_clean  # bounce + graze
    for name, f, tol in (("duty", contacts.duty_factor, 0.02), ("cv", contacts.stride_period_cv, 0.02)):
        np.testing.assert_allclose(f(*clean(t, dirty)), f(*clean(t, steady)), atol=tol, err_msg=name)
    np.testing.assert_allclose(contacts.stride_period(*clean(t, dirty)), contacts.stride_period(*clean(t, steady)),
                               rtol=0.01)
    np.testing.assert_allclose(contacts.stride_period(*clean(t, steady)), 1.0, rtol=0.01)
    np.testing.assert_allclose(contacts.duty_factor(*clean(t, steady)), 0.75, atol=0.02)
    # without debouncing the same trace has three touch-downs a stride: the measures break
    assert np.all(contacts.stride_period_cv(*clean(t, dirty, RAW)) > 0.5)
    assert np.all(contacts.stride_period(*clean(t, dirty, RAW)) < 0.4)
    s_dirty = gait.summarize({**tr, "tip_contact": dirty})
    assert s_dirty["gait"] == "trot" and s_dirty["diagonal_in_phase"]
    assert gait.summarize({**tr, "tip_contact": dirty}, RAW)["gait"] == "irregular"


def test_transient_is_dropped():
    """A different gait (pace, 0.6 s strides) in the first 2 s, then a trot at 1.0 s strides."""
    tr = crawl(TROT, period=1.0, seconds=12.0)
    t = tr["time"]
    start = t < 2.0
    tr["tip_contact"][start] = contact_pattern(t[start], PACE, period=0.6, duty=0.6)
    s = gait.summarize(tr)  # default transient 2.0 s
    assert s["window_s"][0] == pytest.approx(2.0)
    assert s["gait"] == "trot"
    for limb in LIMBS:
        assert s["stride_period_s"][limb] == pytest.approx(1.0, rel=0.01)
        assert s["stride_period_cv"][limb] < 0.02
    kept = gait.summarize(tr, config.replace(A, transient=0.0))
    assert max(kept["stride_period_cv"].values()) > 0.1  # the start's strides are counted


def test_duty_factor_whole_strides_and_nan():
    t = np.arange(round(7.3 / DT)) * DT  # ends mid-stride: partial strides are excluded
    c = contact_pattern(t, TROT, duty=0.4)
    np.testing.assert_allclose(contacts.duty_factor(*clean(t, c)), 0.4, atol=0.02)
    c2 = c.copy()
    c2[:, 1] = False
    c2[300:320, 1] = True  # one touch-down only
    d = contacts.duty_factor(*clean(t, c2))
    assert np.isnan(d[1]) and not np.isnan(d[[0, 2, 3]]).any()
    assert np.isnan(contacts.stride_period_cv(*clean(t, c2))[1]) and np.isnan(contacts.stride_period(*clean(t, c2))[1])
    s = gait.summarize({"time": t, "tip_contact": c2, "roll": 0 * t, "roll_rate": 0 * t,
                        "phase_pace": np.mod(TWO_PI * t, TWO_PI), "base": np.zeros((t.size, 3))})
    assert "fewer than 2 touch-downs" in s["reasons"]["duty_factor"]["right_arm"]
    assert "fewer than 3 touch-downs" in s["reasons"]["stride_period_cv"]["right_arm"]
    assert set(s["reasons"]["duty_factor"]) == {"right_arm"}
    assert s["gait"] == "irregular" and "whole strides" in s["reasons"]["gait"]
    assert nan_without_reason(s) == []


def test_jittered_period_cv():
    rng = np.random.default_rng(0)
    periods = rng.normal(1.0, 0.1, size=300)
    t, c = from_periods(periods, TROT)
    cv = contacts.stride_period_cv(*clean(t, c, config.replace(A, transient=0.0)))
    drawn = np.std(periods, ddof=1) / np.mean(periods)
    assert np.all(np.abs(cv - drawn) < 0.005)  # only the 0.01 s sampling separates them
    np.testing.assert_allclose(contacts.duty_factor(*clean(t, c)), 0.75, atol=0.02)
    assert phases.gait_name(phases.phase_matrix(*clean(t, c)), A.phase_tol) == "trot"


# --------------------------------------------------------------------------------------------
# phases and gait names
# --------------------------------------------------------------------------------------------

def test_phase_matrix_trot():
    tr = crawl(TROT)
    t, c = clean(tr["time"], tr["tip_contact"])
    ph = phases.phase_matrix(t, c)
    assert np.all(circ_err(ph, known_lags(TROT)) < 0.02)
    assert np.all((ph >= 0) & (ph < 1))
    assert np.all(phases.phase_coherence(t, c) > 0.99)
    np.testing.assert_allclose(circ_err(phases.phase_offsets(t, c, reference=2), known_lags(TROT)[2]),
                               0.0, atol=0.02)
    # normalising by one limb's strides gives the same lags when all share one period
    assert np.all(circ_err(phases.phase_matrix(t, c, reference=0), known_lags(TROT)) < 0.02)


@pytest.mark.parametrize("offsets, name, d, diag", [
    (TROT, "trot", 50.0, True),
    (PACE, "pace", 0.0, False),
    (LATERAL, "lateral-sequence walk", 25.0, False),
    (DIAGONAL, "diagonal-sequence walk", 75.0, False),
    (BOUND, "bound/gallop", 50.0, False),
    (GALLOP, "bound/gallop", 50.0, False),
])
@pytest.mark.parametrize("period, duty", [(1.0, 0.75), (0.87, 0.6)])
def test_named_gaits(offsets, name, d, diag, period, duty):
    s = gait.summarize(crawl(offsets, period=period, duty=duty, seconds=14.0))
    assert np.all(circ_err(s["phase"], known_lags(offsets)) < 0.02)
    assert s["gait"] == name and s["reasons"]["gait"] is None
    assert circ_err(s["diagonality_percent"] / 100.0, d / 100.0) < 0.03  # D within 3 points
    assert s["diagonal_in_phase"] is diag
    for limb in LIMBS:
        assert s["duty_factor"][limb] == pytest.approx(duty, abs=0.02)
        assert s["stride_period_s"][limb] == pytest.approx(period, rel=0.01)


@pytest.mark.parametrize("d", [15.0, 35.0, 62.0, 85.0])
def test_walks_between_the_couplets(d):
    """Symmetrical walks at any D away from 0 and 50 take their Hildebrand name, D to 3 points."""
    x = d / 100.0
    offsets = (x, 0.5 + x, 0.0, 0.5)  # LL 0, LA x, RL 0.5, RA 0.5 + x
    s = gait.summarize(crawl(offsets, period=0.93, duty=0.7))
    assert abs(s["diagonality_percent"] - d) < 3.0
    assert s["gait"] == ("lateral-sequence walk" if d < 50 else "diagonal-sequence walk")
    assert not s["diagonal_in_phase"]


def test_irregular_phases():
    tr = crawl((0.0, 0.3, 0.1, 0.8))  # neither anti-phase nor in phase left-right
    s = gait.summarize(tr)
    assert s["gait"] == "irregular" and "left-right" in s["reasons"]["gait"]
    nan = np.full((4, 4), np.nan)
    assert phases.gait_name(nan, A.phase_tol) == "irregular" and not phases.diagonal_in_phase(nan, A.phase_tol)
    assert np.isnan(phases.diagonality(nan))


def test_irregular_without_consistent_phase():
    """Right leg on its own period: its lags to the others drift through the cycle."""
    tr = crawl(TROT, seconds=20.0)
    t = tr["time"]
    tr["tip_contact"][:, 3] = contact_pattern(t, (0.0,), period=1.37)[:, 0]
    s = gait.summarize(tr)
    assert min(s["stride_period_cv"].values()) < 0.02  # every limb is regular on its own
    assert s["phase_coherence"][0, 3] < phases.MIN_COHERENCE
    assert s["gait"] == "irregular" and "consistent phase" in s["reasons"]["gait"]
    assert not s["diagonal_in_phase"]


def test_irregular_from_stride_cv_and_too_few_strides():
    rng = np.random.default_rng(1)
    t, c = from_periods(np.clip(rng.normal(1.0, 0.4, size=30), 0.3, None), TROT)
    ph = phases.phase_matrix(*clean(t, c))
    cv = contacts.stride_period_cv(*clean(t, c))
    assert np.all(cv > phases.MAX_STRIDE_CV)
    assert phases.gait_name(ph, A.phase_tol, stride_cv=cv) == "irregular"
    short = gait.summarize(crawl(TROT, seconds=4.6))  # two whole strides after the transient
    assert short["gait"] == "irregular" and "whole strides" in short["reasons"]["gait"]
    assert phases.diagonal_in_phase(short["phase"], A.phase_tol)  # the two strides are a perfect trot, but
    assert short["diagonal_in_phase"] is False  # too few to claim it
    assert "whole strides" in short["reasons"]["diagonal_in_phase"]


def test_jittered_trot_has_no_consistent_phase():
    """Every touch-down jittered by up to +-0.15 cycle, independently: the mean phases are a
    trot's, but no stride keeps them, so neither a gait nor the paper's claim is named."""
    rng = np.random.default_rng(5)
    t = np.arange(round(80.0 / DT)) * DT
    c = np.zeros((t.size, 4), bool)
    for i, o in enumerate(TROT):
        for k in range(80):
            s0 = k + o + rng.uniform(-0.15, 0.15)
            c[(t >= s0) & (t < s0 + 0.4), i] = True
    tr = {**crawl(TROT, seconds=80.0), "tip_contact": c}
    s = gait.summarize(tr)
    assert np.all(circ_err(s["phase"], known_lags(TROT)) < 0.06)  # (nearest partner: unbiased)
    assert phases.diagonal_in_phase(s["phase"], A.phase_tol)  # the means alone would say "diagonal couplets"
    assert s["phase_coherence"][0, 3] < phases.MIN_COHERENCE
    assert s["gait"] == "irregular"
    assert s["diagonal_in_phase"] is False
    assert "consistent phase" in s["reasons"]["diagonal_in_phase"]


# --------------------------------------------------------------------------------------------
# Hildebrand's full names and the support-optimal lines
# --------------------------------------------------------------------------------------------

def symmetrical(d):
    """Offsets of a symmetrical gait with diagonality d [%]: LL 0, LA d, RL 1/2, RA 1/2 + d."""
    x = d / 100.0
    return (x, 0.5 + x, 0.0, 0.5)


LS, DS = "lateral-sequence", "diagonal-sequence"


@pytest.mark.parametrize("d, name", [
    (0.0, "pace"), (5.0, "pace"), (95.0, "pace"),               # within phase_tol of 0 / 100
    (12.0, f"{LS} lateral couplets"), (18.0, f"{LS} lateral couplets"),
    (19.0, f"{LS} singlefoot"), (25.0, f"{LS} singlefoot"), (31.0, f"{LS} singlefoot"),  # 25 +- 1/16 cycle
    (32.0, f"{LS} diagonal couplets"), (38.0, f"{LS} diagonal couplets"),  # 38: outside the trot's 40-60
    (42.0, "trot"), (50.0, "trot"), (58.0, "trot"),
    (62.0, f"{DS} diagonal couplets"), (68.0, f"{DS} diagonal couplets"),
    (69.0, f"{DS} singlefoot"), (75.0, f"{DS} singlefoot"), (81.0, f"{DS} singlefoot"),
    (82.0, f"{DS} lateral couplets"), (88.0, f"{DS} lateral couplets"),
])
@pytest.mark.parametrize("duty", [0.75, 0.6])
def test_hildebrand_names_of_symmetrical_gaits(d, name, duty):
    """Footfalls at a known D on a 1 s stride (every offset a whole number of samples, so the
    measured D is d): the name, D and the duty factors of fore and hind limbs."""
    s = gait.summarize(crawl(symmetrical(d), period=1.0, duty=duty, seconds=14.0))
    assert circ_err(s["diagonality_percent"] / 100.0, d / 100.0) < 0.002
    assert s["hildebrand"] == name and s["reasons"]["hildebrand"] is None
    assert s["hind_duty_percent"] == pytest.approx(100 * duty, abs=1.0)
    assert s["fore_duty_percent"] == pytest.approx(100 * duty, abs=1.0)
    # the refinement keeps classify_gait's sequence: LS below 50, DS above, trot and pace as they were
    coarse = {"trot": "trot", "pace": "pace", LS: "lateral-sequence walk", DS: "diagonal-sequence walk"}
    assert s["gait"] == coarse[name if name in ("trot", "pace") else name.split(" ")[0]]
    assert s["diagonal_in_phase"] is (name == "trot")


@pytest.mark.parametrize("offsets, name", [
    (BOUND, "bound/gallop"), (GALLOP, "bound/gallop"), ((0.0, 0.0, 0.0, 0.0), "bound/gallop"),  # pronk
    ((0.0, 0.3, 0.1, 0.8), "irregular"),
])
def test_hildebrand_keeps_the_other_names(offsets, name):
    s = gait.summarize(crawl(offsets, seconds=14.0))
    assert s["gait"] == s["hildebrand"] == name
    assert s["reasons"]["hildebrand"] == s["reasons"]["gait"]


def test_hildebrand_boundaries_and_duties():
    walk = {LS: "lateral-sequence walk", DS: "diagonal-sequence walk"}
    for d, couplets in ((18.74, "lateral couplets"), (18.75, "singlefoot"), (31.25, "singlefoot"),
                        (31.26, "diagonal couplets")):
        assert hildebrand.name(walk[LS], d) == f"{LS} {couplets}"
        assert hildebrand.name(walk[DS], 100.0 - d) == f"{DS} {couplets}"  # the mirror image about 50
    assert hildebrand.name(walk[LS], 30.0, singlefoot_tol=0.02) == f"{LS} diagonal couplets"
    assert {hildebrand.name(g, 50.0) for g in phases.GAITS} <= set(hildebrand.NAMES)
    # fore and hind duties apart: arms 0.6, legs 0.8 of the stride
    tr = crawl(symmetrical(25.0), duty=0.6, seconds=14.0)
    tr["tip_contact"][:, 2:] = contact_pattern(tr["time"], symmetrical(25.0), duty=0.8)[:, 2:]
    s = gait.summarize(tr)
    assert s["fore_duty_percent"] == pytest.approx(60.0, abs=1.0)
    assert s["hind_duty_percent"] == pytest.approx(80.0, abs=1.0)
    assert s["hildebrand"] == f"{LS} singlefoot"
    short = gait.summarize(crawl(TROT, seconds=2.5))  # no whole stride: no duty
    assert np.isnan(short["hind_duty_percent"]) and "legs" in short["reasons"]["hind_duty_percent"]


def test_bands_cover_the_names_in_order():
    b = hildebrand.bands(A.phase_tol)
    assert b[0][1] == 0.0 and b[-1][2] == 100.0
    assert all(b[k][2] == b[k + 1][1] and b[k][1] < b[k][2] for k in range(len(b) - 1))
    for band, lo, hi in b:  # a symmetrical walk inside each band, away from its edges, takes its name
        d = (lo + hi) / 2
        coarse = ("pace" if band == "pace" else "trot" if band == "trot" else
                  "lateral-sequence walk" if d < 50 else "diagonal-sequence walk")
        assert hildebrand.name(coarse, d) == band
    assert [lo for band, lo, _ in b if band == "trot"] == [40.0]


def test_support_optimal_lines():
    """Cartmill et al. 2002 at S_hind = S_fore = S: at S = 75 the LS walks' optimum is the singlefoot
    D = 25, at S = 60 the lateral couplets' D = 10 and the diagonal couplets' D = 40, and only as S
    nears 50 does the LS diagonal-couplets optimum reach the trot; each line only in its own band."""
    lines = hildebrand.support_optimal(np.array([50.0, 60.0, 75.0, 90.0]))
    lc, dc, ds = (lines[k] for k in hildebrand.SUPPORT_OPTIMAL)
    np.testing.assert_allclose(lc[1:3], [10.0, 25.0])
    np.testing.assert_allclose(dc[:3], [50.0, 40.0, 25.0])
    np.testing.assert_allclose(ds[:3], [50.0, 60.0, 75.0])
    assert np.isnan(lc[3]) and np.isnan(dc[3]) and np.isnan(ds[3])  # S = 90: D 40, 10, 90 leave the bands
    # S_fore enters the LS diagonal-couplets line alone
    split = hildebrand.support_optimal(70.0, fore=55.0)
    assert split[list(hildebrand.SUPPORT_OPTIMAL)[1]] == pytest.approx(45.0)
    assert split[list(hildebrand.SUPPORT_OPTIMAL)[0]] == pytest.approx(20.0)


def test_hildebrand_figure_draws_the_points(tmp_path):
    """The diagram is drawn, and its points land where their (duty, D) say: a trot at (75, 50) and a
    pace at (60, 3), against the same figure without points."""
    from PIL import Image

    from mjx_infant.analysis import figures

    trot, pace = gait.summarize(crawl(TROT)), gait.summarize(crawl(PACE, duty=0.6))
    figures.fig_hildebrand({"trot": [trot], "pace": [pace, gait.summarize(crawl(TROT, seconds=1.5))]},
                           tmp_path / "h.png", A.phase_tol, "test")
    figures.fig_hildebrand({"trot": [], "pace": []}, tmp_path / "empty.png", A.phase_tol, "test")
    a = np.asarray(Image.open(tmp_path / "h.png").convert("RGB"), float)
    b = np.asarray(Image.open(tmp_path / "empty.png").convert("RGB"), float)
    assert a.shape == b.shape and a.shape[0] > 400 and a.std() > 20
    plot = slice(0, int(0.65 * a.shape[1]))  # the diagram's axes; the legend (whose counts differ) is right of them
    changed = np.argwhere(np.abs(a[:, plot] - b[:, plot]).sum(axis=2) > 60)
    assert changed.size
    top = changed[changed[:, 0] < changed[:, 0].min() + 10]  # the trot's marker: D 50, duty 75
    bottom = changed[changed[:, 0] > changed[:, 0].max() - 10]  # the pace's: D 3, duty 60
    assert bottom[:, 0].mean() - top[:, 0].mean() > 0.3 * a.shape[0]
    assert top[:, 1].mean() > bottom[:, 1].mean() + 0.1 * a.shape[1]  # 75 % lies right of 60 %


# --------------------------------------------------------------------------------------------
# limit cycle
# --------------------------------------------------------------------------------------------

def test_section_once_per_pacemaker_cycle():
    """roll = A sin(4 pace) crosses zero upward four times a cycle; the section takes one point
    per pacemaker cycle after the transient, whatever the roll does."""
    period, seconds = 0.83, 15.0
    tr = crawl(TROT, period=period, seconds=seconds)
    t = tr["time"]
    r = 0.05 * np.sin(4 * TWO_PI * t / period)
    up = np.sum((r[:-1] < 0) & (r[1:] >= 0))
    wraps = np.arange(1, 100) * period  # phase_pace passes 0 at t = k * period
    cycles = np.sum((wraps >= 2.0) & (wraps <= t[-1]))
    pts = roll.poincare(t, r, tr["roll_rate"], tr["phase_pace"], 0.0, A.transient)
    assert abs(pts.shape[0] - cycles) <= 1
    assert up > 3.5 * cycles  # (the zero-crossing section would have taken four times as many)
    # without the transient: every cycle of the whole trace
    all_cycles = np.sum(wraps <= t[-1])
    assert abs(roll.poincare(t, r, tr["roll_rate"], tr["phase_pace"], 0.0, 0.0).shape[0] - all_cycles) <= 1


@pytest.mark.parametrize("section_phase", [np.pi / 2, np.pi, 0.0])
def test_section_at_the_chosen_phase(section_phase):
    """On roll = A sin(pace), the section at pace = p sits at (A sin p, A w cos p)."""
    a, period = 0.05, 0.9
    tr = crawl(TROT, period=period, amp=a, seconds=12.0)
    pts = roll.poincare(tr["time"], tr["roll"], tr["roll_rate"], tr["phase_pace"], section_phase, A.transient)
    w = TWO_PI / period
    # linear interpolation over one 0.01 s step: error below A (w dt)^2 / 8
    err = a * (w * DT) ** 2 / 8 * max(1.0, w) + 1e-9
    np.testing.assert_allclose(pts[:, 0], a * np.sin(section_phase), atol=err)
    np.testing.assert_allclose(pts[:, 1], a * w * np.cos(section_phase), atol=err)


def test_periodic_roll_is_a_limit_cycle():
    tr = crawl(TROT, period=1.0, amp=0.05, roll_noise=0.002, seconds=15.0)
    s = gait.summarize(tr)
    assert s["limit_cycle"] == "limit cycle" and s["reasons"]["limit_cycle"] is None
    assert s["roll_return_spread"] < roll.MAX_SPREAD
    assert abs(s["roll_return_multiplier"]) < 1
    assert s["section_points"] == pytest.approx(13, abs=1)
    assert s["speed_m_per_s"] == pytest.approx(0.03)
    assert nan_without_reason(s) == []


@pytest.mark.parametrize("noise", [1e-4, 0.0])
def test_fallen_robot_is_no_cycle(noise):
    """Crawling until a fall at 1 s, then lying on its side: roll constant (plus tiny noise),
    base still, contacts constant; the pacemaker keeps running."""
    tr = crawl(TROT, period=1.0, amp=0.05, seconds=12.0)
    t = tr["time"]
    rng = np.random.default_rng(3)
    down = t >= 1.0
    tr["roll"][down] = 1.2 + noise * rng.standard_normal(down.sum())
    tr["roll_rate"][down] = noise * rng.standard_normal(down.sum())
    tr["base"][down] = tr["base"][np.argmax(down) - 1] * [1, 1, 0.3]
    tr["tip_contact"][down] = [True, False, True, False]
    s = gait.summarize(tr)
    assert s["limit_cycle"] == "no cycle"
    assert "lying still" in s["reasons"]["limit_cycle"]
    assert "stopped" in s["reasons"]["limit_cycle"]
    assert s["section_points"] >= 9  # the section itself is fine: the verdict is the amplitude's
    assert s["gait"] == "irregular"
    assert np.isnan(s["stride_period_s"]["left_arm"]) and np.isnan(s["diagonality_percent"])
    assert nan_without_reason(s) == []


def test_fell_flag_and_stopped_robot():
    tr = crawl(TROT, roll_noise=0.001)
    assert gait.summarize(tr)["limit_cycle"] == "limit cycle"
    s = gait.summarize(tr, fell=True)
    assert s["limit_cycle"] == "no cycle" and "fell" in s["reasons"]["limit_cycle"]
    rocking = {**tr, "base": np.broadcast_to([0.1, 0.0, 0.2], tr["base"].shape)}
    s = gait.summarize(rocking)  # periodic roll, but going nowhere
    assert s["limit_cycle"] == "no cycle" and "stopped" in s["reasons"]["limit_cycle"]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_roll_with_random_walk_drift_is_no_cycle(seed):
    """The roll's phase relative to the pacemaker diffuses (0.5 rad per cycle, rms): the same
    trace without the drift is a limit cycle."""
    seconds = 20.0
    n = round(seconds / DT)
    rng = np.random.default_rng(seed)
    drift = np.cumsum(rng.standard_normal(n)) * 0.5 * np.sqrt(DT)  # per 1 s cycle: 0.5 rad
    steady = gait.summarize(crawl(TROT, seconds=seconds, roll_noise=0.001, seed=seed))
    s = gait.summarize(crawl(TROT, seconds=seconds, roll_phase=drift, roll_noise=0.001, seed=seed))
    assert steady["limit_cycle"] == "limit cycle"
    assert s["limit_cycle"] == "no cycle"
    assert s["roll_return_spread"] > roll.MAX_SPREAD > steady["roll_return_spread"]


def test_roll_detuned_from_the_pacemaker_is_no_cycle():
    """Roll at 1.02 times the pacemaker's frequency: each cycle differs little from the last, but
    the section point slides round the orbit (quasi-periodic, not locked: not a limit cycle)."""
    seconds = 20.0
    t = np.arange(round(seconds / DT)) * DT
    s = gait.summarize(crawl(TROT, seconds=seconds, roll_phase=0.02 * TWO_PI * t))
    assert s["limit_cycle"] == "no cycle"
    assert s["roll_return_spread"] > roll.MAX_SPREAD


def test_roll_with_random_phase_jumps_is_no_cycle():
    seconds = 20.0
    n = round(seconds / DT)
    rng = np.random.default_rng(7)
    jumps = rng.random(n) < 0.8 * DT  # about 0.8 jumps a second
    phase = np.cumsum(np.where(jumps, rng.uniform(0, TWO_PI, n), 0.0))
    s = gait.summarize(crawl(TROT, seconds=seconds, roll_phase=phase))
    assert jumps[round(2.0 / DT):].sum() >= 8
    assert s["limit_cycle"] == "no cycle"
    assert s["roll_return_spread"] > roll.MAX_SPREAD


def per_cycle_amplitude(lam, dev0, period=1.0, seconds=14.0):
    """roll = A_k sin(pace), A_k = 1 + dev0 lam^k in cycle k, switched at pace = pi (where the
    roll is 0, so it stays continuous): at pace = pi / 2 the roll is A_k, a return map with
    multiplier lam and fixed point 1."""
    tr = crawl(TROT, period=period, amp=1.0, seconds=seconds)
    t = tr["time"]
    k = np.floor(t / period + 0.5)  # cycle k spans pace in [2 pi k - pi, 2 pi k + pi)
    a = 0.05 * (1 + dev0 * lam ** k)
    pace = TWO_PI * t / period
    tr["roll"] = a * np.sin(pace)
    tr["roll_rate"] = a * TWO_PI / period * np.cos(pace)
    return tr


@pytest.mark.parametrize("lam", [0.6, -0.5, 0.85])
def test_multiplier_of_a_stable_cycle(lam):
    tr = per_cycle_amplitude(lam, dev0=1.0)
    pts = roll.poincare(tr["time"], tr["roll"], tr["roll_rate"], tr["phase_pace"], np.pi / 2, A.transient)
    assert roll.return_multiplier(pts) == pytest.approx(lam, abs=0.02)
    s = gait.summarize(tr, config.replace(A, section_phase=np.pi / 2))
    assert s["roll_return_multiplier"] == pytest.approx(lam, abs=0.02)
    assert s["limit_cycle"] == "limit cycle"


def test_unstable_cycle_is_no_cycle():
    tr = per_cycle_amplitude(1.25, dev0=0.005)
    s = gait.summarize(tr, config.replace(A, section_phase=np.pi / 2))
    assert s["roll_return_multiplier"] == pytest.approx(1.25, abs=0.02)
    assert s["roll_return_spread"] < roll.MAX_SPREAD  # the spread alone would pass it
    assert s["limit_cycle"] == "no cycle" and "multiplier" in s["reasons"]["limit_cycle"]


def test_return_map_measures():
    pts = np.array([[1.0, 10.0], [2.0, 10.0], [3.0, 10.0]])
    assert roll.return_spread(pts) == pytest.approx(np.std([1.0, 2.0, 3.0]))
    assert roll.return_spread(pts, (2.0, 1.0)) == pytest.approx(np.std([1.0, 2.0, 3.0]) / 2)
    assert roll.return_spread(np.tile([[0.0, 1.0]], (4, 1))) == 0.0
    assert np.isnan(roll.return_spread(pts, (0.0, 1.0)))
    assert np.isnan(roll.return_multiplier(pts[:2]))
    assert np.isnan(roll.return_multiplier(np.tile([[0.5, 1.0]], (5, 1))))  # converged
    geometric = np.stack([1 + 0.7 ** np.arange(8), np.zeros(8)], axis=1)
    assert roll.return_multiplier(geometric) == pytest.approx(0.7)


# --------------------------------------------------------------------------------------------
# speed, cost of transport, falls, summarize's inputs
# --------------------------------------------------------------------------------------------

def test_speed_cot_fall():
    t = np.arange(101) * 0.1  # 10 s
    base = np.zeros((101, 3))
    base[:, 0] = 0.05 * t + 0.3
    base[:, 1] = np.sin(t)  # sideways motion does not count
    base[:, 2] = np.where(t < 6.25, 0.25, 0.05)
    v = motion.speed(t, base)
    assert v == pytest.approx(0.05)
    assert motion.window_speed(t, base, 2.0) == pytest.approx(0.05)
    assert motion.body_lengths_per_second(v, 0.5) == pytest.approx(0.1)
    assert motion.cost_of_transport(98.1, 10.0, 2.0) == pytest.approx(0.5)
    assert motion.cost_of_transport(1.0, 10.0, 0.0) == np.inf
    assert motion.cost_of_transport(1.0, 10.0, -1.0) == np.inf
    np.testing.assert_allclose(motion.cost_of_transport(9.81, 1.0, np.array([1.0, 0.0, 2.0])),
                               [1.0, np.inf, 0.5])
    assert motion.first_fall(t, base[:, 2], 0.1) == pytest.approx(6.3)
    assert motion.first_fall(t, base[:, 2], 0.01) is None
    assert motion.fall_time(t, base[:, 2] < 0.1) == pytest.approx(6.3)
    assert motion.fall_time(t, np.zeros(101, bool)) is None


class Attrs:
    def __init__(self, d):
        self.__dict__.update(d)


def test_summarize_inputs_and_keys(tmp_path):
    tr = crawl(TROT, roll_noise=0.001)
    np.savez(tmp_path / "traces.npz", **{k: np.asarray(v, np.float32) if v.dtype == float else v
                                         for k, v in tr.items()})
    with np.load(tmp_path / "traces.npz") as npz:
        outs = [gait.summarize(tr), gait.summarize(Attrs(tr)), gait.summarize(npz)]
    for s in outs:
        assert set(s) == SUMMARY_KEYS
        assert set(s["reasons"]) >= {"duty_factor", "stride_period_s", "stride_period_cv", "phase",
                                     "diagonality_percent", "gait", "speed_m_per_s", "roll_return_spread",
                                     "roll_return_multiplier", "limit_cycle"}
        for key in ("strides", "duty_factor", "stride_period_s", "stride_period_cv"):
            assert tuple(s[key]) == LIMBS
        assert s["phase"].shape == (4, 4)
        assert s["gait"] == "trot" and s["diagonal_in_phase"] is True
        assert s["limit_cycle"] == "limit cycle"
        assert s["duty_factor"]["left_arm"] == pytest.approx(0.75, abs=0.02)
        assert s["speed_m_per_s"] == pytest.approx(0.03, rel=1e-3)
    assert outs[2]["section_points"] == outs[0]["section_points"]


def test_trace_shorter_than_transient():
    s = gait.summarize(crawl(TROT, seconds=1.5))
    assert s["gait"] == "irregular" and s["limit_cycle"] == "no cycle"
    assert np.isnan(s["speed_m_per_s"]) and nan_without_reason(s) == []
    assert np.isnan(s["window_s"][0]) and isinstance(s["reasons"]["window_s"], str)


# --------------------------------------------------------------------------------------------
# docs/analysis.md against the code
# --------------------------------------------------------------------------------------------

DOCS = (Path(__file__).parents[1] / "docs" / "analysis.md").read_text()


def test_docs_state_the_defaults_of_the_code():
    """Each `| `module.NAME` | value |` row of docs/analysis.md is the code's value, and every
    analysis setting and threshold has one."""
    import importlib

    rows = dict(re.findall(r"^\| `(\w+\.\w+)` \| ([-+.\deE]+) \|", DOCS, re.M))
    for name, value in rows.items():
        module, attr = name.split(".")
        code = (getattr(A, attr) if module == "analysis"
                else getattr(importlib.import_module(f"mjx_infant.analysis.{module}"), attr))
        assert float(value) == code, f"docs/analysis.md says {name} = {value}, the code {code}"
    thresholds = {f"{m.__name__.rsplit('.', 1)[1]}.{k}" for m in (contacts, phases, hildebrand, roll)
                  for k, v in vars(m).items()
                  if k.isupper() and isinstance(v, (int, float)) and k not in ("LA", "RA", "LL", "RL")}
    assert {f"analysis.{k}" for k in vars(A)} | thresholds <= set(rows)


def test_docs_name_every_metric():
    from mjx_infant.analysis import steps

    documented = set(re.findall(r"^\| `(\w+)` \|", DOCS, re.M))
    knees = {"knee_strides", *steps.KEYS, "knee_flights_per_cycle"}
    episode = {"body_lengths_per_s", "cost_of_transport", "fell", "fall_time_s"}  # report.gait_metrics's own
    assert documented == set(gait.summarize(crawl(TROT))) - {"reasons"} | knees | episode
