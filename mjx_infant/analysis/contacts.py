"""Contacts of one rollout: touch-down and lift-off times, debouncing, the start transient, and the
per-limb stride measures (duty factor, stride period and its CV). Pure NumPy on (T,) times and
(T, n) bool contacts in `LIMBS` order; docs/analysis.md states the conventions."""
from __future__ import annotations

import numpy as np

from mjx_infant.model.body import LIMBS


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
    """Per limb ``(touchdowns, liftoffs)``: times [s] of the rising and falling edges of the contact
    as given (raw: clean it first with `clean_contact`). ``contact`` is (T, n) bool, or (T,) for
    one limb. An edge between samples k-1 and k is timed at their midpoint; none at the first
    sample, whatever its state."""
    t, c = _as_contact(time, contact)
    mid = 0.5 * (t[:-1] + t[1:])
    out = []
    for col in c.T:
        d = np.diff(col.astype(np.int8))
        out.append((mid[d > 0], mid[d < 0]))
    return out


def time_slack(t) -> float:
    """Tolerance for comparing times and durations: 0.1 % of the median sample spacing (so a run
    of exactly ``min_stance`` on float32 times is kept)."""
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


def debounce(time, contact, min_stance: float, min_swing: float) -> np.ndarray:
    """(T, n) bool contact with bounces filled and grazes dropped, per limb: first every gap
    between two contacts shorter than ``min_swing`` [s] is filled, then every contact shorter than
    ``min_stance`` [s] (also one cut by the trace's ends) is dropped. Both 0: unchanged."""
    t, c = _as_contact(time, contact)
    bounds, slack = _run_bounds(t), time_slack(t)
    out = np.empty_like(c)
    for i in range(c.shape[1]):
        col = _clear_short_runs(c[:, i], bounds, False, min_swing - slack, interior_only=True)
        out[:, i] = _clear_short_runs(col, bounds, True, min_stance - slack, interior_only=False)
    return out


def drop_transient(time, *arrays, transient: float) -> tuple[np.ndarray, ...]:
    """``(time, *arrays)`` restricted to the samples with ``t >= t[0] + transient``."""
    t = np.asarray(time, dtype=float).reshape(-1)
    if t.size == 0:
        return (t,) + tuple(np.asarray(a) for a in arrays)
    keep = t >= t[0] + transient - time_slack(t)
    return (t[keep],) + tuple(np.asarray(a)[keep] for a in arrays)


def clean_contact(time, contact, min_stance: float, min_swing: float, transient: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``(time, contact)`` debounced on the whole trace (`debounce`), then with the start transient
    dropped (`drop_transient`): what every contact metric sees."""
    t, c = _as_contact(time, contact)
    return drop_transient(t, debounce(t, c, min_stance, min_swing), transient=transient)


# Per-limb stride measures, each (value, why it is NaN or None), from one limb's touch-downs (and
# lift-offs): only whole strides, between its first and last touch-down, count.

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


def duty_factor(time, contact) -> np.ndarray:
    """(n,) fraction of each limb's whole strides spent in contact: per stride [td_k, td_k+1),
    stance from td_k to the first lift-off after it (capped at td_k+1); total stance over
    td_last - td_first. NaN under 2 touch-downs."""
    return np.asarray([_duty(td, lo)[0] for td, lo in events(time, contact)])


def stride_periods(time, contact) -> list[np.ndarray]:
    """Per limb, the touch-down to touch-down intervals [s] (empty under 2 touch-downs)."""
    return [np.diff(td) for td, _ in events(time, contact)]


def stride_period(time, contact) -> np.ndarray:
    """(n,) mean stride period [s] of each limb; NaN under 2 touch-downs."""
    return np.asarray([_mean_period(td)[0] for td, _ in events(time, contact)])


def stride_period_cv(time, contact) -> np.ndarray:
    """(n,) coefficient of variation ``std(T) / mean(T)`` (ddof=1) of each limb's stride periods;
    NaN under 3 touch-downs. A constant period (the paper's claim) gives 0."""
    return np.asarray([_period_cv(td)[0] for td, _ in events(time, contact)])


def measures(time, contact) -> tuple[dict, dict]:
    """``(values, reasons)`` of a cleaned contact (`clean_contact`): ``window_s`` (first, last
    time), and by limb ``strides`` (whole strides), ``duty_factor``, ``stride_period_s``,
    ``stride_period_cv``. A per-limb reason dict holds the NaN limbs only."""
    t = np.asarray(time, dtype=float).reshape(-1)
    ev = events(t, contact)
    duty = [_duty(td, lo) for td, lo in ev]
    period = [_mean_period(td) for td, _ in ev]
    cv = [_period_cv(td) for td, _ in ev]

    def by_limb(pairs):
        return {limb: value for limb, (value, _) in zip(LIMBS, pairs)}

    def nan_reasons(pairs):
        return {limb: why for limb, (value, why) in zip(LIMBS, pairs) if not np.isfinite(value)}

    values = {"window_s": (float(t[0]), float(t[-1])) if t.size else (np.nan, np.nan),
              "strides": {limb: max(td.size - 1, 0) for limb, (td, _) in zip(LIMBS, ev)},
              "duty_factor": by_limb(duty), "stride_period_s": by_limb(period), "stride_period_cv": by_limb(cv)}
    reasons = {"window_s": None if t.size else "the trace is not longer than the transient",
               "duty_factor": nan_reasons(duty), "stride_period_s": nan_reasons(period),
               "stride_period_cv": nan_reasons(cv)}
    return values, reasons
