"""Gait measures on rollout traces: debounced contact events, duty factor, stride periods and their
coefficient of variation, inter-limb phase, Hildebrand's diagonality and a gait name, speed and cost
of transport, and the torso roll's limit cycle on a Poincare section at a fixed pacemaker phase.
Pure NumPy on plain arrays (no JAX), for notebooks and reports.

Inputs are the per-control-step traces of `mjx-infant simulate` (``traces.npz``) or of the rollout's
``Traces``, converted with ``np.asarray``: ``time`` (T,), ``tip_contact`` (T, 4) bool in `LIMBS`
order (left_arm, right_arm, left_leg, right_leg: hand tips and knee tips), ``roll`` (T,) [rad],
``roll_rate`` (T,) [rad/s], ``base`` (T, 3) upper-body position [m], ``phase_pace`` (T,) the
pacemaker oscillator's phase in [0, 2 pi). One rollout at a time (no leading batch axis). Every
array is converted to float64 / bool first.

Conventions (all of them, in one place):

* Analysed window. Every metric of a rollout (contact metrics, phases, speed, roll amplitude,
  Poincare section) uses only the samples with ``t >= t[0] + transient``; ``transient`` [s]
  defaults to `TRANSIENT` = 2.0 s (about two strides), the start from the initial posture.
  Debouncing runs on the whole trace first, then the transient is dropped.
* Debouncing, before any contact metric. Per limb, on the boolean contact: first every *gap*
  (a run of False between two runs of True) shorter than ``min_swing`` is filled (a bounce: the
  tip lifts and re-touches at once), then every *contact* (run of True) shorter than
  ``min_stance`` is dropped (a graze), including one cut by the start or end of the trace.
  Gaps at the start or end of the trace are never filled (they are not between two contacts).
  Defaults `MIN_STANCE` = `MIN_SWING` = 0.03 s (3 control steps). A run lasts from the edge time
  before its first sample to the edge time after its last (at the ends: the first / last sample),
  and durations are compared with a slack of 0.1 % of the median sample spacing, so a run of
  exactly ``min_stance`` on float32 times is kept. ``min_stance = min_swing = 0`` switches it off.
  `events` itself is raw (no debouncing, no transient); the metric functions debounce and drop the
  transient by their keyword arguments ``min_stance``, ``min_swing``, ``transient``.
* Edge times. A touch-down is a rising edge of the boolean contact (False at sample k-1, True at
  sample k), a lift-off a falling edge; its time is the midpoint ``(t[k-1] + t[k]) / 2`` of the two
  samples. A limb already in contact at the first analysed sample has no touch-down there.
* Strides are touch-down to touch-down of the same limb. Only whole strides, between a limb's first
  and last touch-down in the window, enter the duty factor, the periods and the phases. Stride
  period: the mean of the touch-down intervals (needs 2 touch-downs); its CV: ``std / mean`` with
  the sample standard deviation (ddof=1; needs 3 touch-downs). Duty factor: stance time within
  the whole strides over their total duration.
* Phase matrix ``phase[i, j]``: by how much limb j's touch-down *follows* limb i's, in cycles of
  limb i's current stride, in [0, 1): for each whole stride of i, the touch-down of j nearest its
  start (before or after), signed delay / stride period, mod 1; circular mean over strides.
  ``phase[i, i] = 0``. (The nearest touch-down, not the first one after: with jitter, a partner
  touching down just before would otherwise be replaced by its next touch-down, biasing in-phase
  pairs toward positive lags.) On a strictly periodic gait both give the same lags.
  ``coherence[i, j]`` in [0, 1] is the mean resultant length of those lags (1: the same lag every
  stride; near 0: no consistent phase).
* Diagonality D (Hildebrand): percent of the stride by which a forelimb's (arm's) touch-down
  follows the same-side hindlimb's (leg's), ``phase[LL, LA]`` and ``phase[RL, RA]``, the circular
  mean of the left and right sides, in [0, 100).
* Gait names (Hildebrand), `gait_name`, with ``a ~ b`` meaning within ``tol`` (`PHASE_TOL` = 0.1
  cycle) circularly, and D compared in cycles (D / 100) with the same ``tol`` (i.e. +-10 points):
  first ``'irregular'`` when any limb has fewer than `MIN_STRIDES` = 3 whole strides, when any
  limb's stride CV exceeds `MAX_STRIDE_CV` = 0.2 (or is NaN), when a phase entry is NaN, or when
  any off-diagonal ``coherence`` is below `MIN_COHERENCE` = 0.8 (no consistent phase); `summarize`
  applies all of these, `gait_name` those whose arrays it is given. Then, for
  a symmetrical gait (LA vs RA ~ 0.5 and LL vs RL ~ 0.5, each pair in anti-phase):
  ``'trot'`` when D ~ 50 and the diagonal limbs are together (LA ~ RL, RA ~ LL: diagonal
  couplets); ``'pace'`` when D ~ 0 (or 100) and same-side limbs are together (LA ~ LL, RA ~ RL);
  otherwise ``'lateral-sequence walk'`` for 0 < D < 50 and ``'diagonal-sequence walk'`` for
  50 < D < 100. For an asymmetrical gait, ``'bound/gallop'`` when the fore pair touches down
  together and the hind pair together (LA vs RA and LL vs RL each within `LEAD_TOL` = 0.2 cycle of
  in phase: a bound has no lead, a gallop a lead of up to ~0.2; four limbs together, a pronk, is
  in this family too). Anything else: ``'irregular'``. The duty factor does not enter the name.
* Naming caveat: what Tsujita & Masuda call a "diagonal sequence" (left hand moving with the right
  leg, right hand with the left leg, left and right in anti-phase) is Hildebrand's *diagonal
  couplets*, i.e. a trot (D ~ 50), not Hildebrand's diagonal-sequence walk (50 < D < 100).
  `diagonal_in_phase` tests the paper's claim: ``phase[LA, RL] ~ 0``, ``phase[RA, LL] ~ 0`` and
  ``phase[LA, RA] ~ 0.5`` within ``tol`` = `PHASE_TOL` = 0.1 cycle; in `summarize` it is also
  False unless every limb has `MIN_STRIDES` whole strides and the entries' coherence is at least
  `MIN_COHERENCE`.
* Speed: forward (x) displacement of ``base`` over the window's duration [m/s].
* Poincare section: one point per pacemaker cycle, where ``phase_pace`` (unwrapped) passes the
  section phase ``section_phase + 2 pi m`` going forward, i.e. samples k-1, k with
  s[k-1] < m <= s[k] for s = (unwrap(phase_pace) - section_phase) / 2 pi and an integer m
  (default section phase 0: where the phase wraps from 2 pi to 0). Roll and roll_rate are
  interpolated linearly between the two samples at the crossing; crossings timed before
  ``t[0] + transient`` are dropped. Points are (roll, roll_rate), in time order.
* Return map. Spread: the RMS distance of the section points from their centroid in the
  (roll, roll_rate) plane with roll scaled by its peak-to-peak amplitude over the window and
  roll_rate by its own (a dimensionless fraction of the cycle's size; 0 on a perfect limit cycle;
  it catches both cycle-to-cycle jitter and a slow drift of the section point, which the RMS
  distance between successive points would miss). Multiplier: the
  least-squares slope lambda of ``x[k+1] = lambda x[k] + c`` on the roll coordinate (the fixed
  point ``x* = c / (1 - lambda)`` is free, so this is the slope of x[k+1] - x* against x[k] - x*);
  NaN with fewer than 3 points or when x does not vary (a converged cycle).
* Limit-cycle verdict ``'limit cycle'`` / ``'no cycle'`` (`limit_cycle`): ``'no cycle'`` when
  the robot fell (``fell``), when there are fewer than `MIN_SECTION_POINTS` = 5 section points,
  when the roll's peak-to-peak amplitude over the window is below `MIN_ROLL_AMPLITUDE` = 0.01 rad
  (lying still: a fixed point, not a cycle), when the base's forward speed over the window is
  below `MIN_SPEED` = 0.005 m/s in magnitude (stopped; checked only when ``base`` is given), when
  the spread exceeds `MAX_SPREAD` = 0.15, or when |lambda| >= 1. A NaN multiplier (converged
  cycle) does not veto.
* Reasons. `summarize` pairs every NaN with a reason string in ``reasons``, under the same key:
  per-limb dicts (duty_factor, stride_period, stride_period_cv) hold only the NaN limbs;
  ``reasons['phase'][limb_i][limb_j]`` for NaN phase entries (``reasons['phase_coherence']`` one
  string); scalar entries (window, diagonality, speed, relative_spread, return_multiplier,
  roll_amplitude) are None when the value is fine. Also why the gait is ``'irregular'``
  (``reasons['gait']``), why ``diagonal_in_phase`` is False when the phase was not consistent
  (``reasons['diagonal_in_phase']``), and why the roll is ``'no cycle'``
  (``reasons['limit_cycle']``).
* Falls: `first_fall` returns the time of the first *sample* below the threshold (no interpolation).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

LIMBS = ("left_arm", "right_arm", "left_leg", "right_leg")  # = mjx_infant body.LIMBS
LA, RA, LL, RL = range(4)

MIN_STANCE = 0.03          # s: shorter contacts are grazes, dropped
MIN_SWING = 0.03           # s: shorter gaps between contacts are bounces, filled
TRANSIENT = 2.0            # s: start transient dropped before any metric
PHASE_TOL = 0.1            # cycles: "together" / "anti-phase" / D bands
LEAD_TOL = 0.2             # cycles: left-right lead still counted as a bound/gallop
MIN_STRIDES = 3            # whole strides per limb for a gait name
MAX_STRIDE_CV = 0.2        # stride-period CV above this: irregular
MIN_COHERENCE = 0.8        # resultant length of the lags below this: no consistent phase
MIN_SECTION_POINTS = 5     # fewer Poincare points: no cycle
MAX_SPREAD = 0.15          # relative spread of the return points above this: no cycle
MIN_ROLL_AMPLITUDE = 0.01  # rad, peak to peak: below this the torso lies still
MIN_SPEED = 0.005          # m/s: below this the robot has stopped

GAITS = ("trot", "pace", "lateral-sequence walk", "diagonal-sequence walk", "bound/gallop",
         "irregular")
VERDICTS = ("limit cycle", "no cycle")

__all__ = [
    "GAITS",
    "LEAD_TOL",
    "LIMBS",
    "MAX_SPREAD",
    "MAX_STRIDE_CV",
    "MIN_COHERENCE",
    "MIN_ROLL_AMPLITUDE",
    "MIN_SECTION_POINTS",
    "MIN_SPEED",
    "MIN_STANCE",
    "MIN_STRIDES",
    "MIN_SWING",
    "PHASE_TOL",
    "TRANSIENT",
    "VERDICTS",
    "body_lengths_per_second",
    "classify_gait",
    "clean_contact",
    "cost_of_transport",
    "debounce",
    "diagonal_in_phase",
    "diagonality",
    "drop_transient",
    "duty_factor",
    "events",
    "fall_time",
    "first_fall",
    "gait_name",
    "limit_cycle",
    "phase_coherence",
    "phase_matrix",
    "phase_offsets",
    "poincare",
    "return_multiplier",
    "return_spread",
    "section_crossings",
    "speed",
    "stride_period",
    "stride_period_cv",
    "stride_periods",
    "summarize",
]


# --------------------------------------------------------------------------------------------
# contact: edges, debouncing, transient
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

    Raw edges: no debouncing, no transient (see `clean_contact`). ``contact`` is (T, n) bool (or
    (T,), treated as one limb). An edge between samples k-1 and k is timed at their midpoint
    ``(t[k-1] + t[k]) / 2``. No edge is reported at the first sample, whatever its state.
    """
    t, c = _as_contact(time, contact)
    mid = 0.5 * (t[:-1] + t[1:])
    out = []
    for col in c.T:
        d = np.diff(col.astype(np.int8))
        out.append((mid[d > 0], mid[d < 0]))
    return out


def _slack(t) -> float:
    """Tolerance for comparing durations: 0.1 % of the median sample spacing."""
    return 1e-3 * float(np.median(np.diff(t))) if t.size > 1 else 0.0


def _run_bounds(t) -> np.ndarray:
    """(T + 1,) times bounding the samples: t[0], the edge midpoints, t[-1]."""
    return np.concatenate([t[:1], 0.5 * (t[:-1] + t[1:]), t[-1:]])


def _clear_short_runs(col: np.ndarray, bounds: np.ndarray, value: bool, shorter_than: float,
                      interior_only: bool) -> np.ndarray:
    """Copy of ``col`` with its runs of ``value`` lasting less than ``shorter_than`` flipped."""
    out = col.copy()
    n = col.size
    if n == 0:
        return out
    cuts = np.flatnonzero(col[1:] != col[:-1]) + 1
    starts, stops = np.r_[0, cuts], np.r_[cuts, n]
    for a, b in zip(starts, stops):
        if col[a] != value or (interior_only and (a == 0 or b == n)):
            continue
        if bounds[b] - bounds[a] < shorter_than:
            out[a:b] = not value
    return out


def debounce(time, contact, min_stance: float = MIN_STANCE, min_swing: float = MIN_SWING
             ) -> np.ndarray:
    """(T, n) bool contact with bounces filled and grazes dropped, per limb.

    First every gap between two contacts shorter than ``min_swing`` [s] is filled, then every
    contact shorter than ``min_stance`` [s] (also one cut by the trace's ends) is dropped; see the
    module docstring for how durations are measured. Both 0: unchanged.
    """
    t, c = _as_contact(time, contact)
    bounds, slack = _run_bounds(t), _slack(t)
    out = np.empty_like(c)
    for i in range(c.shape[1]):
        col = _clear_short_runs(c[:, i], bounds, False, min_swing - slack, interior_only=True)
        out[:, i] = _clear_short_runs(col, bounds, True, min_stance - slack, interior_only=False)
    return out


def drop_transient(time, *arrays, transient: float = TRANSIENT) -> tuple[np.ndarray, ...]:
    """``(time, *arrays)`` restricted to the samples with ``t >= t[0] + transient``."""
    t = np.asarray(time, dtype=float).reshape(-1)
    if t.size == 0:
        return (t,) + tuple(np.asarray(a) for a in arrays)
    keep = t >= t[0] + transient - _slack(t)
    return (t[keep],) + tuple(np.asarray(a)[keep] for a in arrays)


def clean_contact(time, contact, min_stance: float = MIN_STANCE, min_swing: float = MIN_SWING,
                  transient: float = TRANSIENT) -> tuple[np.ndarray, np.ndarray]:
    """``(time, contact)`` debounced on the whole trace (`debounce`), then with the start
    transient dropped (`drop_transient`): what every contact metric sees."""
    t, c = _as_contact(time, contact)
    return drop_transient(t, debounce(t, c, min_stance, min_swing), transient=transient)


def _clean_events(time, contact, min_stance, min_swing, transient):
    return events(*clean_contact(time, contact, min_stance, min_swing, transient))


# --------------------------------------------------------------------------------------------
# per-limb stride measures (value, reason) and their public wrappers
# --------------------------------------------------------------------------------------------

def _duty(td: np.ndarray, lo: np.ndarray) -> tuple[float, str | None]:
    if td.size < 2:
        return np.nan, f"fewer than 2 touch-downs after the transient ({td.size})"
    # (two touch-downs always have a lift-off between them, so lo is not empty here)
    nxt = np.searchsorted(lo, td[:-1], side="right")  # first lift-off after each touch-down
    end = np.where(nxt < lo.size, lo[np.minimum(nxt, lo.size - 1)], np.inf)
    end = np.minimum(end, td[1:])  # capped at the next touch-down
    return float(np.sum(end - td[:-1]) / (td[-1] - td[0])), None


def _mean_period(td: np.ndarray) -> tuple[float, str | None]:
    if td.size < 2:
        return np.nan, f"fewer than 2 touch-downs after the transient ({td.size})"
    return float(np.mean(np.diff(td))), None


def _period_cv(td: np.ndarray) -> tuple[float, str | None]:
    if td.size < 3:
        return np.nan, f"fewer than 3 touch-downs after the transient ({td.size})"
    p = np.diff(td)
    return float(np.std(p, ddof=1) / np.mean(p)), None


def duty_factor(time, contact, *, min_stance: float = MIN_STANCE, min_swing: float = MIN_SWING,
                transient: float = TRANSIENT) -> np.ndarray:
    """(n,) fraction of each limb's whole strides spent in contact, after `clean_contact`.

    Per stride [td_k, td_k+1), stance lasts from td_k to the first lift-off after it (capped at
    td_k+1); the duty factor is total stance / (td_last - td_first). NaN under 2 touch-downs.
    """
    ev = _clean_events(time, contact, min_stance, min_swing, transient)
    return np.asarray([_duty(td, lo)[0] for td, lo in ev])


def stride_periods(time, contact, *, min_stance: float = MIN_STANCE, min_swing: float = MIN_SWING,
                   transient: float = TRANSIENT) -> list[np.ndarray]:
    """Per limb, the touch-down to touch-down intervals [s] after `clean_contact` (empty under 2
    touch-downs)."""
    return [np.diff(td) for td, _ in _clean_events(time, contact, min_stance, min_swing, transient)]


def stride_period(time, contact, *, min_stance: float = MIN_STANCE, min_swing: float = MIN_SWING,
                  transient: float = TRANSIENT) -> np.ndarray:
    """(n,) mean stride period [s] of each limb after `clean_contact`; NaN under 2 touch-downs."""
    ev = _clean_events(time, contact, min_stance, min_swing, transient)
    return np.asarray([_mean_period(td)[0] for td, _ in ev])


def stride_period_cv(time, contact, *, min_stance: float = MIN_STANCE,
                     min_swing: float = MIN_SWING, transient: float = TRANSIENT) -> np.ndarray:
    """(n,) coefficient of variation ``std(T) / mean(T)`` (ddof=1) of each limb's stride periods
    after `clean_contact`; NaN under 3 touch-downs. A constant period (the paper's claim) gives
    0."""
    ev = _clean_events(time, contact, min_stance, min_swing, transient)
    return np.asarray([_period_cv(td)[0] for td, _ in ev])


# --------------------------------------------------------------------------------------------
# inter-limb phase
# --------------------------------------------------------------------------------------------

def _circstats(x) -> tuple[float, float]:
    """Circular mean in [0, 1) and mean resultant length in [0, 1] of phases in cycles;
    (NaN, NaN) for an empty input, mean NaN when the resultant vanishes."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return np.nan, np.nan
    z = np.mean(np.exp(2j * np.pi * x))
    r = float(min(abs(z), 1.0))
    if r < 1e-12:
        return np.nan, r
    return float(np.mod(np.angle(z) / (2 * np.pi), 1.0)) % 1.0, r  # (second mod: -0.0 -> 0)


def _circmean(x) -> float:
    return _circstats(x)[0]


def _cdist(a, b=0.0) -> float:
    """Circular distance between phases a and b in cycles, in [0, 0.5]; NaN if either is NaN."""
    d = np.mod(np.asarray(a, dtype=float) - b, 1.0)
    return float(np.minimum(d, 1.0 - d))


def _near(x, target, tol) -> bool:
    return bool(np.isfinite(x) and _cdist(x, target) < tol)


def _reference_periods(tds, reference, start) -> np.ndarray:
    tr = tds[reference]
    if tr.size < 2:
        return np.full(start.shape, np.nan)
    k = np.searchsorted(tr, start, side="right") - 1  # stride of the reference holding t_k
    ok = (k >= 0) & (k < tr.size - 1)
    kk = np.clip(k, 0, tr.size - 2)
    return np.where(ok, tr[kk + 1] - tr[kk], np.nan)


def _nearest_delay(tj: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Signed delay from each time in ``start`` to the nearest time in the sorted ``tj``."""
    m = np.searchsorted(tj, start)
    after = tj[np.minimum(m, tj.size - 1)] - start
    before = tj[np.maximum(m - 1, 0)] - start
    after = np.where(after >= 0, after, np.inf)
    before = np.where(before <= 0, before, -np.inf)
    return np.where(after <= -before, after, before)


def _phase_stats(tds: Sequence[np.ndarray], reference: int | None = None, limbs=LIMBS):
    """(mean lags, coherence, reasons) of `phase_matrix` from per-limb touch-down times.
    ``reasons[i][j]`` is a string where ``mean[i, j]`` is NaN, else None."""
    n = len(tds)
    names = list(limbs) if len(limbs) == n else [f"limb {i}" for i in range(n)]
    mean, coh = np.full((n, n), np.nan), np.full((n, n), np.nan)
    why: list[list[str | None]] = [[None] * n for _ in range(n)]
    for i in range(n):
        ti = tds[i]
        if ti.size < 2:
            for j in range(n):
                why[i][j] = f"{names[i]} has fewer than 2 touch-downs after the transient"
            continue
        start = ti[:-1]
        period = np.diff(ti) if reference is None else _reference_periods(tds, reference, start)
        mean[i, i], coh[i, i] = 0.0, 1.0
        for j in range(n):
            if j == i:
                continue
            tj = tds[j]
            if tj.size == 0:
                why[i][j] = f"{names[j]} has no touch-down after the transient"
                continue
            mean[i, j], coh[i, j] = _circstats(np.mod(_nearest_delay(tj, start) / period, 1.0))
            if not np.isfinite(coh[i, j]):
                why[i][j] = f"no lag of {names[j]} after {names[i]} (no reference stride)"
            elif not np.isfinite(mean[i, j]):
                why[i][j] = f"lags of {names[j]} after {names[i]} spread evenly: no mean phase"
    return mean, coh, why


def phase_matrix(time, contact, reference: int | None = None, *, min_stance: float = MIN_STANCE,
                 min_swing: float = MIN_SWING, transient: float = TRANSIENT) -> np.ndarray:
    """(n, n) mean phase lag ``phase[i, j]`` of limb j's touch-down after limb i's, in cycles
    [0, 1), after `clean_contact`.

    For each touch-down t_k of limb i that starts a whole stride (t_k+1 its next touch-down), take
    the touch-down of j nearest t_k (before or after) and divide the signed delay by the stride
    period t_k+1 - t_k; ``phase[i, j]`` is the circular mean of these lags (mod 1). The diagonal is
    0; NaN where i has no whole stride or j no touch-down. ``reference``: None (default)
    normalises by limb i's own current stride; an integer normalises every lag by the stride of
    that limb containing t_k instead.
    """
    ev = _clean_events(time, contact, min_stance, min_swing, transient)
    return _phase_stats([td for td, _ in ev], reference)[0]


def phase_coherence(time, contact, reference: int | None = None, *,
                    min_stance: float = MIN_STANCE, min_swing: float = MIN_SWING,
                    transient: float = TRANSIENT) -> np.ndarray:
    """(n, n) mean resultant length in [0, 1] of the lags behind `phase_matrix` (1: the same lag
    every stride; near 0: no consistent phase); NaN where the phase has no lags."""
    ev = _clean_events(time, contact, min_stance, min_swing, transient)
    return _phase_stats([td for td, _ in ev], reference)[1]


def phase_offsets(time, contact, reference: int = 0, **clean) -> np.ndarray:
    """(n,) phase lag of every limb's touch-down after limb ``reference``'s, in cycles [0, 1):
    row ``reference`` of `phase_matrix` (so entry ``reference`` is 0). ``clean``: the keyword
    arguments of `clean_contact` (min_stance, min_swing, transient)."""
    return phase_matrix(time, contact, **clean)[reference]


def diagonality(phase) -> float:
    """Hildebrand's diagonality D in percent of the stride, in [0, 100): the lag of a forelimb's
    (arm's) touch-down after the same-side hindlimb's (leg's), ``phase[LL, LA]`` and
    ``phase[RL, RA]`` circularly averaged, times 100. NaN if either is NaN."""
    p = np.asarray(phase, dtype=float)
    left, right = p[LL, LA], p[RL, RA]
    if not (np.isfinite(left) and np.isfinite(right)):
        return np.nan
    return 100.0 * _circmean([left, right])


def diagonal_in_phase(phase, tol: float = PHASE_TOL) -> bool:
    """The paper's "diagonal sequence" claim (Hildebrand's diagonal couplets, a trot): left arm
    with right leg and right arm with left leg in phase (``phase[LA, RL]`` and ``phase[RA, LL]``
    within ``tol`` cycles of 0, circularly), and the arms in anti-phase (``phase[LA, RA]`` within
    ``tol`` of 0.5). False with NaNs. Not Hildebrand's diagonal-sequence walk."""
    p = np.asarray(phase, dtype=float)
    return _near(p[LA, RL], 0.0, tol) and _near(p[RA, LL], 0.0, tol) and _near(p[LA, RA], 0.5, tol)


def _regularity_problem(stride_cv, strides, coherence, max_cv, min_strides, min_coherence,
                        limbs=LIMBS) -> str | None:
    """Why the strides or phases are too irregular to name a gait, or None."""
    if strides is not None:
        s = np.asarray(strides)
        bad = [f"{limbs[i]} ({int(s[i])})" for i in range(s.size) if s[i] < min_strides]
        if bad:
            return f"fewer than {min_strides} whole strides: " + ", ".join(bad)
    if stride_cv is not None:
        cv = np.asarray(stride_cv, dtype=float)
        bad = [f"{limbs[i]} ({cv[i]:.3g})" for i in range(cv.size)
               if not (np.isfinite(cv[i]) and cv[i] <= max_cv)]
        if bad:
            return f"stride-period CV above {max_cv} or undefined: " + ", ".join(bad)
    if coherence is not None:
        r = np.asarray(coherence, dtype=float)
        off = ~np.eye(r.shape[0], dtype=bool)
        if not np.all(np.isfinite(r[off])):
            return "phase undefined between some limbs"
        i, j = np.unravel_index(np.argmin(np.where(off, r, np.inf)), r.shape)
        if r[i, j] < min_coherence:
            return (f"no consistent phase: lags of {limbs[j]} after {limbs[i]} have resultant "
                    f"length {r[i, j]:.2f} < {min_coherence}")
    return None


def classify_gait(phase, tol: float = PHASE_TOL, *, lead_tol: float = LEAD_TOL,
                  coherence=None, stride_cv=None, strides=None, max_cv: float = MAX_STRIDE_CV,
                  min_strides: int = MIN_STRIDES, min_coherence: float = MIN_COHERENCE
                  ) -> tuple[str, str | None]:
    """``(name, why)``: the gait name of `gait_name` and, for ``'irregular'``, why (else None).

    ``coherence`` ((4, 4), `phase_coherence`), ``stride_cv`` ((4,), `stride_period_cv`) and
    ``strides`` ((4,) whole strides per limb) are optional; each one given is checked against
    ``min_coherence``, ``max_cv``, ``min_strides`` before the phases are named.
    """
    p = np.asarray(phase, dtype=float)
    problem = _regularity_problem(stride_cv, strides, coherence, max_cv, min_strides, min_coherence)
    if problem:
        return "irregular", problem
    pairs = [p[LA, RA], p[LL, RL], p[LL, LA], p[RL, RA], p[LA, RL], p[RA, LL], p[LA, LL], p[RA, RL]]
    if not np.all(np.isfinite(pairs)):
        return "irregular", "phase undefined between some limbs"
    if _near(p[LA, RA], 0.5, tol) and _near(p[LL, RL], 0.5, tol):  # symmetrical gait
        d = diagonality(p)
        if _near(d / 100.0, 0.5, tol) and _near(p[LA, RL], 0.0, tol) and _near(p[RA, LL], 0.0, tol):
            return "trot", None
        if _near(d / 100.0, 0.0, tol) and _near(p[LA, LL], 0.0, tol) and _near(p[RA, RL], 0.0, tol):
            return "pace", None
        if 0.0 < d < 50.0:
            return "lateral-sequence walk", None
        if 50.0 < d < 100.0:
            return "diagonal-sequence walk", None
        return "irregular", f"symmetrical, but D = {d:.1f} without matching couplets"
    if _near(p[LA, RA], 0.0, lead_tol) and _near(p[LL, RL], 0.0, lead_tol):
        return "bound/gallop", None
    return "irregular", (f"left-right lags (arms {p[LA, RA]:.2f}, legs {p[LL, RL]:.2f} cycle) "
                         "neither in anti-phase nor in phase")


def gait_name(phase, tol: float = PHASE_TOL, **checks) -> str:
    """Hildebrand's name for a (4, 4) `phase_matrix`: one of `GAITS`, by the rules in the module
    docstring. ``checks``: the keyword arguments of `classify_gait` (coherence, stride_cv,
    strides, lead_tol and their thresholds)."""
    return classify_gait(phase, tol, **checks)[0]


# --------------------------------------------------------------------------------------------
# speed, cost of transport, falls
# --------------------------------------------------------------------------------------------

def speed(time, base) -> float:
    """Mean forward speed [m/s]: x displacement of ``base`` (T, 3) over the trace's duration,
    ``(x[-1] - x[0]) / (t[-1] - t[0])``; NaN for a zero-length trace."""
    t = np.asarray(time, dtype=float).reshape(-1)
    x = np.asarray(base, dtype=float).reshape(t.size, -1)[:, 0]
    dt = t[-1] - t[0] if t.size else 0.0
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
# limit cycle: Poincare section at a fixed pacemaker phase
# --------------------------------------------------------------------------------------------

def section_crossings(time, phase_pace, section_phase: float = 0.0,
                      transient: float = TRANSIENT) -> tuple[np.ndarray, np.ndarray]:
    """``(k, f)``: for each forward pass of the pacemaker phase through ``section_phase``
    (mod 2 pi) at or after ``t[0] + transient``, the sample k just after it and the fraction
    f in (0, 1] of the step k-1 -> k at which it happens (linear in the unwrapped phase)."""
    t = np.asarray(time, dtype=float).reshape(-1)
    if t.size < 2:
        return np.zeros(0, int), np.zeros(0)
    s = (np.unwrap(np.asarray(phase_pace, dtype=float).reshape(-1)) - section_phase) / (2 * np.pi)
    m = np.floor(s)
    k = np.flatnonzero(m[1:] > m[:-1]) + 1
    f = (m[k] - s[k - 1]) / (s[k] - s[k - 1])
    tc = t[k - 1] + f * (t[k] - t[k - 1])
    keep = tc >= t[0] + transient - _slack(t)
    return k[keep], f[keep]


def poincare(time, roll, roll_rate, phase_pace, section_phase: float = 0.0,
             transient: float = TRANSIENT) -> np.ndarray:
    """Points (k, 2) of (roll, roll_rate) on the Poincare section ``phase_pace = section_phase``:
    one per pacemaker cycle after the transient, roll and roll_rate interpolated linearly at the
    crossing (`section_crossings`), in time order."""
    k, f = section_crossings(time, phase_pace, section_phase, transient)
    out = []
    for x in (roll, roll_rate):
        x = np.asarray(x, dtype=float).reshape(-1)
        out.append(x[k - 1] + f * (x[k] - x[k - 1]))
    return np.stack(out, axis=1)


def return_spread(points, scale=(1.0, 1.0)) -> float:
    """RMS distance of the points (k, 2) from their centroid, each column divided by ``scale``
    (in `limit_cycle`: the roll's and the roll rate's peak-to-peak amplitudes over the window, so
    the result is a fraction of the cycle's size). 0 on a perfect limit cycle; NaN with no points
    or a non-positive scale."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    sc = np.asarray(scale, dtype=float)
    if p.shape[0] == 0 or not np.all(sc > 0):
        return np.nan
    q = p / sc
    return float(np.sqrt(np.mean(np.sum((q - q.mean(axis=0)) ** 2, axis=1))))


def return_multiplier(points, coordinate: int = 0) -> float:
    """Multiplier lambda of the 1-D return map ``x[k+1] - x* = lambda (x[k] - x*)`` on column
    ``coordinate`` of the points (default 0: roll), least squares with a free fixed point
    (``x[k+1] = lambda x[k] + c``). |lambda| < 1: a stable cycle. NaN with fewer than 3 points or
    when x does not vary (a converged cycle)."""
    x = np.asarray(points, dtype=float).reshape(-1, 2)[:, coordinate]
    if x.size < 3:
        return np.nan
    x0, x1 = x[:-1], x[1:]
    v = np.var(x0)
    if not v > 1e-15 * max(1e-12, float(np.mean(x0 ** 2))):
        return np.nan
    return float(np.mean((x0 - x0.mean()) * (x1 - x1.mean())) / v)


def _ptp(x) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.ptp(x)) if x.size else np.nan


def limit_cycle(time, roll, roll_rate, phase_pace, base=None, *, section_phase: float = 0.0,
                transient: float = TRANSIENT, fell: bool = False,
                min_points: int = MIN_SECTION_POINTS, max_spread: float = MAX_SPREAD,
                min_roll_amplitude: float = MIN_ROLL_AMPLITUDE, min_speed: float = MIN_SPEED
                ) -> dict:
    """Whether the torso roll settles on a limit cycle locked to the pacemaker.

    Returns ``{'section_points': int, 'relative_spread': float, 'return_multiplier': float,
    'roll_amplitude': float, 'verdict': 'limit cycle' | 'no cycle', 'reason': str | None,
    'reasons': {'relative_spread': str | None, 'return_multiplier': str | None}}``: the number of
    `poincare` points, their `return_spread` scaled by the roll's and roll rate's peak-to-peak
    amplitudes over the window (``roll_amplitude`` is the roll's, rad), the `return_multiplier`
    on roll, the verdict by the rules in the module docstring with every failed rule in
    ``reason``, and why a NaN is NaN. ``base`` (T, 3), when given, adds the stopped-robot rule.
    """
    pts = poincare(time, roll, roll_rate, phase_pace, section_phase, transient)
    _t, r, w = drop_transient(time, roll, roll_rate, transient=transient)
    amp, amp_rate = _ptp(r), _ptp(w)
    spread = return_spread(pts, (amp, amp_rate))
    lam = return_multiplier(pts)
    n = int(pts.shape[0])
    why_spread = why_lam = None
    if not np.isfinite(spread):
        why_spread = ("no section points after the transient" if n == 0
                      else "roll or roll rate constant over the window")
    if not np.isfinite(lam):
        why_lam = (f"fewer than 3 section points ({n})" if n < 3
                   else "section roll does not vary (converged cycle)")
    fails = []
    if fell:
        fails.append("the robot fell")
    if n < min_points:
        fails.append(f"{n} section points < {min_points}")
    if not (amp >= min_roll_amplitude):
        fails.append(f"roll peak-to-peak {amp:.3g} rad < {min_roll_amplitude} rad (lying still)")
    if base is not None:
        tw, b = drop_transient(time, base, transient=transient)
        v = speed(tw, b) if tw.size else np.nan
        if not (abs(v) >= min_speed):
            fails.append(f"base speed {v:.3g} m/s below {min_speed} m/s (stopped)")
    if np.isfinite(spread) and spread > max_spread:
        fails.append(f"relative spread {spread:.3g} > {max_spread}")
    if np.isfinite(lam) and abs(lam) >= 1.0:
        fails.append(f"|multiplier| {abs(lam):.3g} >= 1")
    if not fails and not np.isfinite(spread):
        fails.append(why_spread)
    return {
        "section_points": n, "relative_spread": spread, "return_multiplier": lam,
        "roll_amplitude": amp, "verdict": VERDICTS[1] if fails else VERDICTS[0],
        "reason": "; ".join(fails) if fails else None,
        "reasons": {"relative_spread": why_spread, "return_multiplier": why_lam},
    }


# --------------------------------------------------------------------------------------------
# all at once
# --------------------------------------------------------------------------------------------

def _get(traces: Any, key: str):
    if isinstance(traces, Mapping) or hasattr(traces, "files"):  # dict or np.load(...) of .npz
        return np.asarray(traces[key])
    return np.asarray(getattr(traces, key))


def _by_limb(values, limbs) -> dict:
    return {name: v for name, v in zip(limbs, values)}


def summarize(traces: Any, contact: str = "tip_contact", *, transient: float = TRANSIENT,
              min_stance: float = MIN_STANCE, min_swing: float = MIN_SWING,
              tol: float = PHASE_TOL, section_phase: float = 0.0, fell: bool = False,
              limbs: Sequence[str] = LIMBS, **thresholds) -> dict:
    """Every measure above for one rollout's traces (the rollout's ``Traces``, a dict, or
    ``np.load('traces.npz')``), on the window after ``transient``, with debounced contacts.

    Keys: ``window`` (first, last analysed time [s]); ``strides``, ``duty_factor``,
    ``stride_period`` [s], ``stride_period_cv`` (dicts by limb; strides = whole strides);
    ``phase`` ((4, 4) `phase_matrix`), ``phase_coherence`` ((4, 4)), ``diagonality`` [%],
    ``gait`` (one of `GAITS`), ``diagonal_in_phase`` (bool), ``speed`` [m/s, forward, window];
    ``section_points``, ``relative_spread``, ``return_multiplier``, ``roll_amplitude`` [rad],
    ``limit_cycle`` (one of `VERDICTS`); ``reasons`` (see the module docstring). ``fell``: the
    robot fell (then ``'no cycle'``). ``thresholds``: any of ``lead_tol``, ``max_cv``,
    ``min_strides``, ``min_coherence`` (for the gait) and ``min_points``, ``max_spread``,
    ``min_roll_amplitude``, ``min_speed`` (for the limit cycle).
    """
    gait_keys = {"lead_tol", "max_cv", "min_strides", "min_coherence"}
    cycle_keys = {"min_points", "max_spread", "min_roll_amplitude", "min_speed"}
    unknown = set(thresholds) - gait_keys - cycle_keys
    if unknown:
        raise TypeError(f"summarize got unknown thresholds {sorted(unknown)}")
    gait_kw = {k: v for k, v in thresholds.items() if k in gait_keys}
    cycle_kw = {k: v for k, v in thresholds.items() if k in cycle_keys}
    min_strides = gait_kw.get("min_strides", MIN_STRIDES)
    min_coherence = gait_kw.get("min_coherence", MIN_COHERENCE)
    limbs = list(limbs)

    t_all = np.asarray(_get(traces, "time"), dtype=float).reshape(-1)
    base_all = _get(traces, "base")
    t, c = clean_contact(t_all, _get(traces, contact), min_stance, min_swing, transient)
    ev = events(t, c)
    tds = [td for td, _ in ev]
    duty = [_duty(td, lo) for td, lo in ev]
    period = [_mean_period(td) for td in tds]
    cv = [_period_cv(td) for td in tds]
    strides = [max(td.size - 1, 0) for td in tds]
    ph, coh, ph_why = _phase_stats(tds, None, limbs)
    d = diagonality(ph)
    name, gait_why = classify_gait(ph, tol, coherence=coh, stride_cv=[v for v, _ in cv],
                                   strides=strides, **gait_kw)
    consistent = _regularity_problem(None, strides, coh, np.inf, min_strides, min_coherence, limbs)
    diag = bool(diagonal_in_phase(ph, tol) and consistent is None)
    tw, b = drop_transient(t_all, base_all, transient=transient)
    v = speed(tw, b) if tw.size else np.nan
    cyc = limit_cycle(t_all, _get(traces, "roll"), _get(traces, "roll_rate"),
                      _get(traces, "phase_pace"), base_all, section_phase=section_phase,
                      transient=transient, fell=fell, **cycle_kw)

    def nan_reasons(pairs):
        return {limbs[i]: why for i, (val, why) in enumerate(pairs) if not np.isfinite(val)}

    reasons = {
        "window": None if t.size else "the trace is not longer than the transient",
        "duty_factor": nan_reasons(duty),
        "stride_period": nan_reasons(period),
        "stride_period_cv": nan_reasons(cv),
        "phase": {limbs[i]: {limbs[j]: ph_why[i][j] for j in range(len(limbs))
                             if not np.isfinite(ph[i, j])}
                  for i in range(len(limbs)) if not np.all(np.isfinite(ph[i]))},
        "phase_coherence": None if np.all(np.isfinite(coh)) else "NaN where the phase is NaN",
        "diagonality": None if np.isfinite(d) else
        "phase of an arm after the same-side leg is undefined (see reasons['phase'])",
        "gait": gait_why,
        "diagonal_in_phase": consistent if consistent and diagonal_in_phase(ph, tol) else None,
        "speed": None if np.isfinite(v) else "no time elapses after the transient",
        "relative_spread": cyc["reasons"]["relative_spread"],
        "return_multiplier": cyc["reasons"]["return_multiplier"],
        "roll_amplitude": None if np.isfinite(cyc["roll_amplitude"]) else
        "no samples after the transient",
        "limit_cycle": cyc["reason"],
    }
    return {
        "window": (float(t[0]), float(t[-1])) if t.size else (np.nan, np.nan),
        "strides": _by_limb(strides, limbs),
        "duty_factor": _by_limb([x for x, _ in duty], limbs),
        "stride_period": _by_limb([x for x, _ in period], limbs),
        "stride_period_cv": _by_limb([x for x, _ in cv], limbs),
        "phase": ph,
        "phase_coherence": coh,
        "diagonality": d,
        "gait": name,
        "diagonal_in_phase": diag,
        "speed": v,
        "section_points": cyc["section_points"],
        "relative_spread": cyc["relative_spread"],
        "return_multiplier": cyc["return_multiplier"],
        "roll_amplitude": cyc["roll_amplitude"],
        "limit_cycle": cyc["verdict"],
        "reasons": reasons,
    }
