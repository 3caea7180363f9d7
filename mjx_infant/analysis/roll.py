"""The torso roll's limit cycle: a Poincare section once per pacemaker cycle, the return map's
spread and multiplier, and the verdict. Pure NumPy; docs/analysis.md states the rules and the
thresholds' values."""
from __future__ import annotations

import numpy as np

from mjx_infant.analysis.contacts import drop_transient, time_slack
from mjx_infant.analysis.motion import window_speed

MIN_SECTION_POINTS = 5     # fewer Poincare points: no cycle
MAX_SPREAD = 0.15          # relative spread of the return points above this: no cycle
MIN_ROLL_AMPLITUDE = 0.01  # rad, peak to peak: below this the torso lies still
MIN_SPEED = 0.005          # m/s: below this the robot has stopped

VERDICTS = ("limit cycle", "no cycle")


def section_crossings(time, phase_pace, section_phase: float, transient: float) -> tuple[np.ndarray, np.ndarray]:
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
    keep = tc >= t[0] + transient - time_slack(t)
    return k[keep], f[keep]


def poincare(time, roll, roll_rate, phase_pace, section_phase: float, transient: float) -> np.ndarray:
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


def limit_cycle(time, roll, roll_rate, phase_pace, base=None, *, section_phase: float, transient: float,
                fell: bool = False, min_points: int = MIN_SECTION_POINTS, max_spread: float = MAX_SPREAD,
                min_roll_amplitude: float = MIN_ROLL_AMPLITUDE, min_speed: float = MIN_SPEED
                ) -> tuple[dict, dict]:
    """Whether the torso roll settles on a limit cycle locked to the pacemaker: ``(values,
    reasons)`` with ``section_points`` (of `poincare`), ``roll_amplitude_rad`` (peak to peak over
    the window), ``roll_return_spread`` (`return_spread` scaled by the roll's and roll rate's
    peak-to-peak amplitudes), ``roll_return_multiplier`` (`return_multiplier` on roll) and
    ``limit_cycle`` (one of `VERDICTS`; its reason lists every failed rule). ``base`` (T, 3), when
    given, adds the stopped-robot rule."""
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
        v = window_speed(time, base, transient)
        if not (abs(v) >= min_speed):
            fails.append(f"base speed {v:.3g} m/s below {min_speed} m/s (stopped)")
    if np.isfinite(spread) and spread > max_spread:
        fails.append(f"relative spread {spread:.3g} > {max_spread}")
    if np.isfinite(lam) and abs(lam) >= 1.0:
        fails.append(f"|multiplier| {abs(lam):.3g} >= 1")
    if not fails and not np.isfinite(spread):
        fails.append(why_spread)
    values = {"section_points": n, "roll_amplitude_rad": amp, "roll_return_spread": spread,
              "roll_return_multiplier": lam, "limit_cycle": VERDICTS[1] if fails else VERDICTS[0]}
    reasons = {"roll_amplitude_rad": None if np.isfinite(amp) else "no samples after the transient",
               "roll_return_spread": why_spread, "roll_return_multiplier": why_lam,
               "limit_cycle": "; ".join(fails) if fails else None}
    return values, reasons
