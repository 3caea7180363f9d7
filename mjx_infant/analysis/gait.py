"""Gait measures on rollout traces: contact events, duty factor, stride periods, inter-limb phase,
Hildebrand's diagonality and a gait name, speed and cost of transport, and a Poincare section of
the torso roll. Pure NumPy on plain arrays (no JAX), for notebooks and reports.

Inputs are the per-control-step traces of `mjx-infant simulate` (``traces.npz``) or of
`mjx_infant.rollout.Traces`, converted with ``np.asarray``: ``time`` (T,), ``tip_contact``
(T, 4) bool in `LIMBS` order (left_arm, right_arm, left_leg, right_leg), ``roll`` (T,),
``roll_rate`` (T,), ``base`` (T, 3). One rollout at a time (no leading batch axis).

Conventions (all of them, in one place):

* Edge times. A touch-down is a rising edge of the boolean contact (False at sample k-1, True at
  sample k), a lift-off a falling edge; its time is the midpoint ``(t[k-1] + t[k]) / 2`` of the two
  samples. A limb already in contact at the first sample has no touch-down there (none observed).
* Strides are touch-down to touch-down of the same limb. Only whole strides, between a limb's first
  and last touch-down, enter the duty factor, the periods and the phases.
* Phase matrix ``phase[i, j]``: by how much limb j's touch-down *follows* limb i's, in cycles of
  limb i's current stride, in [0, 1). ``phase[i, i] = 0``; ``phase[j, i] = 1 - phase[i, j]`` (mod 1).
* Diagonality D (Hildebrand): percent of the stride by which a forelimb's (arm's) touch-down follows
  the same-side hindlimb's (leg's), the circular mean of the left and right sides, in [0, 100).
  D ~ 50 with diagonal limbs together: trot / diagonal couplets; 50 < D < 100: diagonal-sequence
  walk; 0 < D < 50: lateral-sequence walk; D ~ 0 (or 100): pace.
* Naming caveat: what Tsujita & Masuda call a "diagonal sequence" (left hand moving with the right
  leg, right hand with the left leg) is Hildebrand's *diagonal couplets*, i.e. a trot (D ~ 50),
  not Hildebrand's diagonal-sequence walk (50 < D < 100). `diagonal_in_phase` tests the paper's
  claim; `gait_name` uses Hildebrand's words.
* Poincare section (default): upward crossings of roll through ``level`` (0), i.e. roll[k-1] <
  level <= roll[k]; crossing time and roll_rate there interpolated linearly between the two samples.
  The section coordinate is the roll_rate at the crossing. Alternative ``section='maximum of
  roll'``: downward zero crossings of roll_rate (roll_rate[k-1] > 0 >= roll_rate[k]), section
  coordinate the interpolated roll there.
* Falls: `first_fall` returns the time of the first *sample* below the threshold (no interpolation).
"""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

LIMBS = ("left_arm", "right_arm", "left_leg", "right_leg")  # = mjx_infant.body.LIMBS
LA, RA, LL, RL = range(4)

SECTIONS = ("upward zero crossing of roll", "maximum of roll")

__all__ = [
    "LIMBS", "SECTIONS", "events", "duty_factor", "stride_periods", "period_cv", "phase_matrix",
    "phase_offsets", "diagonality", "gait_name", "diagonal_in_phase", "speed",
    "body_lengths_per_second", "cost_of_transport", "poincare", "return_spread",
    "return_multiplier", "fall_time", "first_fall", "summarize",
]


# --------------------------------------------------------------------------------------------
# contact events
# --------------------------------------------------------------------------------------------

def _as_contact(time, contact) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(time, dtype=float).reshape(-1)
    c = np.asarray(contact).astype(bool)
    if c.ndim == 1:
        c = c[:, None]
    if c.ndim != 2 or c.shape[0] != t.shape[0]:
        raise ValueError(f"contact must be (T,) or (T, n) with T = len(time) = {t.shape[0]}; "
                         f"got {c.shape}")
    return t, c


def events(time, contact) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per limb ``(touchdowns, liftoffs)``: times [s] of the rising and falling edges of contact.

    ``contact`` is (T, n) bool (or (T,), treated as one limb). An edge between samples k-1 and k
    is timed at their midpoint ``(t[k-1] + t[k]) / 2``. No edge is reported at the first sample,
    whatever its state.
    """
    t, c = _as_contact(time, contact)
    mid = 0.5 * (t[:-1] + t[1:])
    out = []
    for col in c.T:
        d = np.diff(col.astype(np.int8))
        out.append((mid[d > 0], mid[d < 0]))
    return out


def _touchdowns(time, contact) -> list[np.ndarray]:
    return [td for td, _ in events(time, contact)]


def duty_factor(time, contact) -> np.ndarray:
    """(n,) fraction of each limb's whole strides spent in contact.

    Uses the strides between the first and the last touch-down of the limb, so partial strides at
    the ends do not bias it: per stride [td_k, td_k+1), stance lasts from td_k to the first lift-off
    after it (capped at td_k+1); the duty factor is total stance / (td_last - td_first).
    NaN for a limb with fewer than 2 touch-downs.
    """
    out = []
    for td, lo in events(time, contact):
        if td.size < 2 or lo.size == 0:
            out.append(np.nan)
            continue
        nxt = np.searchsorted(lo, td[:-1], side="right")  # first lift-off after each touch-down
        end = np.where(nxt < lo.size, lo[np.minimum(nxt, lo.size - 1)], np.inf)
        end = np.minimum(end, td[1:])
        out.append(float(np.sum(end - td[:-1]) / (td[-1] - td[0])))
    return np.asarray(out)


def stride_periods(time, contact) -> list[np.ndarray]:
    """Per limb, the touch-down to touch-down intervals [s] (an empty array under 2 touch-downs)."""
    return [np.diff(td) for td in _touchdowns(time, contact)]


def period_cv(time, contact) -> np.ndarray:
    """(n,) coefficient of variation ``std(T) / mean(T)`` of each limb's stride periods.

    Sample standard deviation (ddof=1); NaN for a limb with fewer than 2 whole strides. A constant
    contact period (the paper's claim) gives 0.
    """
    out = []
    for p in stride_periods(time, contact):
        out.append(float(np.std(p, ddof=1) / np.mean(p)) if p.size >= 2 else np.nan)
    return np.asarray(out)


# --------------------------------------------------------------------------------------------
# inter-limb phase
# --------------------------------------------------------------------------------------------

def _circmean(x) -> float:
    """Circular mean of phases in cycles, in [0, 1); NaN for an empty input."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return np.nan
    z = np.mean(np.exp(2j * np.pi * x))
    if abs(z) < 1e-12:  # uniformly spread: no mean direction
        return np.nan
    return float(np.mod(np.angle(z) / (2 * np.pi), 1.0)) % 1.0  # (second mod: -0.0 -> 1.0 -> 0)


def _cdist(a, b=0.0) -> float:
    """Circular distance between phases a and b in cycles, in [0, 0.5]; NaN if either is NaN."""
    d = np.mod(np.asarray(a, dtype=float) - b, 1.0)
    return float(np.minimum(d, 1.0 - d))


def phase_matrix(time, contact, reference: int | None = None) -> np.ndarray:
    """(n, n) mean phase lag ``phase[i, j]`` of limb j's touch-down after limb i's, in cycles [0, 1).

    For each touch-down t_k of limb i that starts a whole stride (t_k+1 its next touch-down), take
    the first touch-down of j at or after t_k and divide the delay by the current stride period
    t_k+1 - t_k; ``phase[i, j]`` is the circular mean of these lags (mod 1). The diagonal is 0; NaN
    where i has no whole stride or j no touch-down after one.

    ``reference``: None (default) normalises by limb i's own current stride, as above; an integer
    normalises every lag by the stride of that limb containing t_k instead (the same in a gait with
    one common period; useful when one limb's touch-downs are the cleanest). For the lags of all
    limbs after one limb, see `phase_offsets`.
    """
    tds = _touchdowns(time, contact)
    n = len(tds)
    out = np.full((n, n), np.nan)
    for i in range(n):
        ti = tds[i]
        if ti.size < 2:
            continue
        start = ti[:-1]
        if reference is None:
            period = np.diff(ti)
        else:
            tr = tds[reference]
            if tr.size < 2:
                continue
            k = np.searchsorted(tr, start, side="right") - 1  # stride of the reference holding t_k
            ok = (k >= 0) & (k < tr.size - 1)
            period = np.where(ok, tr[np.clip(k + 1, 0, tr.size - 1)] - tr[np.clip(k, 0, tr.size - 1)],
                              np.nan)
        out[i, i] = 0.0
        for j in range(n):
            if j == i or tds[j].size == 0:
                continue
            tj = tds[j]
            m = np.searchsorted(tj, start, side="left")  # first touch-down of j at or after t_k
            has = m < tj.size
            lag = np.where(has, (tj[np.minimum(m, tj.size - 1)] - start) / period, np.nan)
            out[i, j] = _circmean(np.mod(lag, 1.0))
    return out


def phase_offsets(time, contact, reference: int = 0) -> np.ndarray:
    """(n,) phase lag of every limb's touch-down after limb ``reference``'s, in cycles [0, 1):
    row ``reference`` of `phase_matrix` (so entry ``reference`` is 0)."""
    return phase_matrix(time, contact)[reference]


def diagonality(phase) -> float:
    """Hildebrand's diagonality D in percent of the stride, in [0, 100).

    D = lag of a forelimb's (arm's) touch-down after the same-side hindlimb's (leg's):
    ``phase[LL, LA]`` and ``phase[RL, RA]``, circularly averaged, times 100. NaN if either is NaN.
    Trot / diagonal couplets: D ~ 50; diagonal-sequence walk 50..100; lateral-sequence 0..50;
    pace ~ 0 (equivalently 100).
    """
    p = np.asarray(phase, dtype=float)
    left, right = p[LL, LA], p[RL, RA]
    if not (np.isfinite(left) and np.isfinite(right)):
        return np.nan
    return 100.0 * _circmean([left, right])


def _near(x, target, tol) -> bool:
    return bool(np.isfinite(x) and _cdist(x, target) < tol)


def diagonal_in_phase(phase, tol: float = 0.1) -> bool:
    """The paper's "diagonal sequence" claim, exactly: left arm with right leg and right arm with
    left leg in phase (``phase[LA, RL]`` and ``phase[RA, LL]`` within ``tol`` cycles of 0,
    circularly), and the arms in anti-phase (``phase[LA, RA]`` within ``tol`` of 0.5)."""
    p = np.asarray(phase, dtype=float)
    return _near(p[LA, RL], 0.0, tol) and _near(p[RA, LL], 0.0, tol) and _near(p[LA, RA], 0.5, tol)


def gait_name(phase, tol: float = 0.1) -> str:
    """Name a (4, 4) `phase_matrix`, Hildebrand's way. Rules, in order ("a ~ b": within ``tol``
    cycles, circularly; pairs compare touch-down phases):

    1. ``'pronk'``: arms ~ together, legs ~ together, left leg ~ left arm (all four together).
    2. ``'trot'``: LA ~ RL and RA ~ LL (diagonal couplets), LA vs RA ~ 0.5 (= `diagonal_in_phase`).
    3. ``'pace'``: LA ~ LL and RA ~ RL (same-side couplets), LA vs RA ~ 0.5.
    4. ``'bound'``: arms ~ together, legs ~ together, arms vs legs ~ 0.5.
    5. Otherwise a symmetrical walk needs each pair of girdles in anti-phase (LA vs RA ~ 0.5 and
       LL vs RL ~ 0.5), else ``'irregular'``; then by the diagonality D (`diagonality`):
       ``'lateral sequence walk'`` for 0 < D < 50, ``'diagonal sequence walk'`` for 50 < D < 100.
       (D near 0, 50 or 100 is caught by 2 and 3 already when the pairs are symmetrical.)
    6. Anything else, or NaNs in the entries used: ``'irregular'``.

    Naming caveat: the paper's "diagonal sequence" (left hand with right leg, right hand with left
    leg in phase) is rule 2, a trot, not Hildebrand's 'diagonal sequence walk' of rule 5.
    """
    p = np.asarray(phase, dtype=float)
    arms_together = _near(p[LA, RA], 0.0, tol)
    legs_together = _near(p[LL, RL], 0.0, tol)
    arms_anti = _near(p[LA, RA], 0.5, tol)
    legs_anti = _near(p[LL, RL], 0.5, tol)
    if arms_together and legs_together and _near(p[LL, LA], 0.0, tol):
        return "pronk"
    if diagonal_in_phase(p, tol):
        return "trot"
    if _near(p[LA, LL], 0.0, tol) and _near(p[RA, RL], 0.0, tol) and arms_anti:
        return "pace"
    if arms_together and legs_together and _near(p[LL, LA], 0.5, tol):
        return "bound"
    if arms_anti and legs_anti:
        d = diagonality(p)
        if np.isfinite(d) and 0.0 < d < 50.0:
            return "lateral sequence walk"
        if np.isfinite(d) and 50.0 < d < 100.0:
            return "diagonal sequence walk"
    return "irregular"


# --------------------------------------------------------------------------------------------
# speed, cost of transport, falls
# --------------------------------------------------------------------------------------------

def speed(time, base) -> float:
    """Mean forward speed [m/s]: x displacement of ``base`` (T, 3) over the episode's duration,
    ``(x[-1] - x[0]) / (t[-1] - t[0])``; NaN for a zero-length episode."""
    t = np.asarray(time, dtype=float)
    x = np.asarray(base, dtype=float)[:, 0]
    dt = t[-1] - t[0]
    return float((x[-1] - x[0]) / dt) if dt > 0 else np.nan


def body_lengths_per_second(speed, body_length):
    """Speed in body lengths per second: ``speed / body_length`` (scalars or arrays)."""
    out = np.asarray(speed, dtype=float) / body_length
    return float(out) if out.ndim == 0 else out


def cost_of_transport(energy, mass, distance, g: float = 9.81):
    """Dimensionless cost of transport ``E / (m g d)`` (E [J], m [kg], d [m]); inf where d <= 0.
    Scalars in, float out; arrays broadcast."""
    e, m, d = (np.asarray(v, dtype=float) for v in (energy, mass, distance))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(d > 0, e / (m * g * np.where(d > 0, d, 1.0)), np.inf)
    return float(out) if out.ndim == 0 else out


def fall_time(time, fell) -> float | None:
    """Time of the first sample where the boolean trace ``fell`` is True, or None if never."""
    f = np.asarray(fell).astype(bool).reshape(-1)
    k = np.flatnonzero(f)
    return float(np.asarray(time, dtype=float)[k[0]]) if k.size else None


def first_fall(time, base_z, threshold: float) -> float | None:
    """Time of the first sample with ``base_z < threshold`` (no interpolation), or None if never.
    ``base_z`` is the base height trace, e.g. ``base[:, 2]``."""
    return fall_time(time, np.asarray(base_z, dtype=float) < threshold)


# --------------------------------------------------------------------------------------------
# Poincare section of the torso roll
# --------------------------------------------------------------------------------------------

def poincare(time, roll, roll_rate, section: str = "upward zero crossing of roll",
             level: float = 0.0) -> np.ndarray:
    """Points (k, 2) of (roll, roll_rate) on a Poincare section of the torso roll, in time order.

    ``section='upward zero crossing of roll'`` (default): samples where roll[k-1] < level <=
    roll[k]; the crossing is placed by linear interpolation of roll and roll_rate is interpolated
    there; points are (level, roll_rate) and the section coordinate is roll_rate (> 0).
    ``section='maximum of roll'``: roll_rate crossing 0 downward (roll_rate[k-1] > 0 >=
    roll_rate[k]); roll is interpolated there; points are (roll, 0), section coordinate roll.
    ``level`` shifts the roll section (for a roll that oscillates about a nonzero mean).
    """
    r = np.asarray(roll, dtype=float).reshape(-1)
    w = np.asarray(roll_rate, dtype=float).reshape(-1)
    if section == SECTIONS[0]:
        a, b, lev = r, w, level
        k = np.flatnonzero((a[:-1] < lev) & (a[1:] >= lev)) + 1
    elif section == SECTIONS[1]:
        a, b, lev = w, r, 0.0
        k = np.flatnonzero((a[:-1] > lev) & (a[1:] <= lev)) + 1
    else:
        raise ValueError(f"section must be one of {SECTIONS}; got {section!r}")
    s = (lev - a[k - 1]) / (a[k] - a[k - 1])  # in (0, 1]
    other = b[k - 1] + s * (b[k] - b[k - 1])
    pts = np.stack([np.full(k.size, lev), other], axis=1)
    return pts if section == SECTIONS[0] else pts[:, ::-1].copy()


def _section_coordinate(points, coordinate: int | None) -> np.ndarray:
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if coordinate is None:  # the coordinate that varies; the other one is the section's constant
        coordinate = int(np.argmax(np.ptp(p, axis=0))) if p.shape[0] else 1
    return p[:, coordinate]


def return_spread(points) -> float:
    """Spread of the return points: RMS distance of the points (k, 2) from their centroid,
    ``sqrt(mean |p - mean(p)|^2)``. On either section one coordinate is constant, so this is the
    (population) std of the section coordinate. 0 on a perfect limit cycle; NaN with no points."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if p.shape[0] == 0:
        return np.nan
    return float(np.sqrt(np.mean(np.sum((p - p.mean(axis=0)) ** 2, axis=1))))


def return_multiplier(points, coordinate: int | None = None) -> float:
    """Multiplier lambda of the 1-D return map ``x_k+1 - x* = lambda (x_k - x*)``.

    x is the section coordinate of the points from `poincare` (column ``coordinate``; by default
    the column that varies: roll_rate on the roll zero-crossing section, roll on the roll-maximum
    section). Fitted by least squares as ``x_k+1 = lambda x_k + c`` with an intercept, so the fixed
    point ``x* = c / (1 - lambda)`` is free. |lambda| < 1: a stable limit cycle (or a focus, when
    x* = 0). NaN with fewer than 3 points or when x_k does not vary (a converged cycle).
    """
    x = _section_coordinate(points, coordinate)
    if x.size < 3:
        return np.nan
    x0, x1 = x[:-1], x[1:]
    v = np.var(x0)
    if not v > 1e-15 * max(1.0, float(np.mean(x0 ** 2))):
        return np.nan
    return float(np.mean((x0 - x0.mean()) * (x1 - x1.mean())) / v)


# --------------------------------------------------------------------------------------------
# all at once
# --------------------------------------------------------------------------------------------

def _get(traces: Any, key: str):
    if isinstance(traces, Mapping) or hasattr(traces, "files"):  # dict or np.load(...) of .npz
        return np.asarray(traces[key])
    return np.asarray(getattr(traces, key))


def summarize(traces: Any, contact: str = "tip_contact", tol: float = 0.1,
              limbs: Sequence[str] = LIMBS) -> dict:
    """The measures above for one rollout's traces: a `mjx_infant.rollout.Traces`, a dict, or
    ``np.load('traces.npz')``. Keys: duty_factor, period_mean, period_cv (dicts by limb),
    phase (the (4, 4) matrix), diagonality, gait, diagonal_in_phase, speed, poincare_spread,
    poincare_multiplier."""
    t = _get(traces, "time")
    c = _get(traces, contact)
    ph = phase_matrix(t, c)
    pts = poincare(t, _get(traces, "roll"), _get(traces, "roll_rate"))
    periods = stride_periods(t, c)
    return {
        "duty_factor": dict(zip(limbs, duty_factor(t, c).tolist())),
        "period_mean": dict(zip(limbs, [float(np.mean(p)) if p.size else np.nan for p in periods])),
        "period_cv": dict(zip(limbs, period_cv(t, c).tolist())),
        "phase": ph,
        "diagonality": diagonality(ph),
        "gait": gait_name(ph, tol),
        "diagonal_in_phase": diagonal_in_phase(ph, tol),
        "speed": speed(t, _get(traces, "base")),
        "poincare_spread": return_spread(pts),
        "poincare_multiplier": return_multiplier(pts),
    }
