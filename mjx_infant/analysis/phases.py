"""Inter-limb phases of one rollout's touch-downs: the phase matrix and its coherence, Hildebrand's
diagonality and gait name, and the paper's "diagonal sequence" claim (`diagonal_in_phase`). Pure
NumPy; docs/analysis.md states the rules and the thresholds' values."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mjx_infant.analysis.contacts import events
from mjx_infant.model.body import LIMBS

LA, RA, LL, RL = range(4)  # indices in LIMBS

LEAD_TOL = 0.2       # cycles: left-right lead still counted as a bound/gallop
MIN_STRIDES = 3      # whole strides per limb for a gait name
MAX_STRIDE_CV = 0.2  # stride-period CV above this: irregular
MIN_COHERENCE = 0.8  # resultant length of the lags below this: no consistent phase

GAITS = ("trot", "pace", "lateral-sequence walk", "diagonal-sequence walk", "bound/gallop", "irregular")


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


def _near(x, target, tol) -> bool:
    """Whether phase x is within tol of target, circularly (in cycles); False for NaN."""
    if not np.isfinite(x):
        return False
    d = np.mod(np.asarray(x, dtype=float) - target, 1.0)
    return bool(float(np.minimum(d, 1.0 - d)) < tol)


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


def _phase_stats(tds: Sequence[np.ndarray], reference: int | None = None):
    """(mean lags, coherence, reasons) of `phase_matrix` from per-limb touch-down times.
    ``reasons[i][j]`` is a string where ``mean[i, j]`` is NaN, else None."""
    n = len(tds)
    names = list(LIMBS) if len(LIMBS) == n else [f"limb {i}" for i in range(n)]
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


def phase_matrix(time, contact, reference: int | None = None) -> np.ndarray:
    """(n, n) mean phase lag ``phase[i, j]`` of limb j's touch-down after limb i's, in cycles
    [0, 1), of the contact as given (clean it first: `contacts.clean_contact`).

    For each touch-down t_k of limb i that starts a whole stride, the touch-down of j nearest t_k
    (before or after), its signed delay over the stride period, mod 1; the circular mean over
    strides. The diagonal is 0; NaN where i has no whole stride or j no touch-down. ``reference``:
    None normalises by limb i's own current stride, an integer by that limb's stride holding t_k.
    """
    return _phase_stats([td for td, _ in events(time, contact)], reference)[0]


def phase_coherence(time, contact, reference: int | None = None) -> np.ndarray:
    """(n, n) mean resultant length in [0, 1] of the lags behind `phase_matrix` (1: the same lag
    every stride; near 0: no consistent phase); NaN where the phase has no lags."""
    return _phase_stats([td for td, _ in events(time, contact)], reference)[1]


def phase_offsets(time, contact, reference: int = 0) -> np.ndarray:
    """(n,) phase lag of every limb's touch-down after limb ``reference``'s, in cycles [0, 1):
    row ``reference`` of `phase_matrix` (so entry ``reference`` is 0)."""
    return phase_matrix(time, contact)[reference]


def diagonality(phase) -> float:
    """Hildebrand's diagonality D in percent of the stride, in [0, 100): the lag of a forelimb's
    (arm's) touch-down after the same-side hindlimb's (leg's), ``phase[LL, LA]`` and
    ``phase[RL, RA]`` circularly averaged, times 100. NaN if either is NaN."""
    p = np.asarray(phase, dtype=float)
    left, right = p[LL, LA], p[RL, RA]
    if not (np.isfinite(left) and np.isfinite(right)):
        return np.nan
    return 100.0 * _circstats([left, right])[0]


def diagonal_in_phase(phase, tol: float) -> bool:
    """The paper's "diagonal sequence" claim: left arm with right leg and right arm with left leg in
    phase (``phase[LA, RL]`` and ``phase[RA, LL]`` within ``tol`` cycles of 0, circularly), and the
    arms in anti-phase (``phase[LA, RA]`` within ``tol`` of 0.5). False with NaNs. On a symmetrical
    gait this is D within ``tol`` of 50: at `summarize`'s ``analysis.phase_tol`` (0.1) the trot
    alone (D 40-60), at 1/8 the diagonal limbs landing within 1/8 cycle (D 37.5-62.5); either way
    narrower than Hildebrand's diagonal couplets (D 25-75) and not his diagonal-sequence walks."""
    p = np.asarray(phase, dtype=float)
    return _near(p[LA, RL], 0.0, tol) and _near(p[RA, LL], 0.0, tol) and _near(p[LA, RA], 0.5, tol)


def _regularity_problem(stride_cv, strides, coherence, max_cv, min_strides, min_coherence) -> str | None:
    """Why the strides or phases are too irregular to name a gait, or None."""
    if strides is not None:
        s = np.asarray(strides)
        bad = [f"{LIMBS[i]} ({int(s[i])})" for i in range(s.size) if s[i] < min_strides]
        if bad:
            return f"fewer than {min_strides} whole strides: " + ", ".join(bad)
    if stride_cv is not None:
        cv = np.asarray(stride_cv, dtype=float)
        bad = [f"{LIMBS[i]} ({cv[i]:.3g})" for i in range(cv.size)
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
            return (f"no consistent phase: lags of {LIMBS[j]} after {LIMBS[i]} have resultant "
                    f"length {r[i, j]:.2f} < {min_coherence}")
    return None


def classify_gait(phase, tol: float, *, lead_tol: float = LEAD_TOL, coherence=None, stride_cv=None,
                  strides=None, max_cv: float = MAX_STRIDE_CV, min_strides: int = MIN_STRIDES,
                  min_coherence: float = MIN_COHERENCE) -> tuple[str, str | None]:
    """``(name, why)``: Hildebrand's name of a (4, 4) `phase_matrix`, one of `GAITS`, and for
    ``'irregular'`` why (else None). ``coherence`` ((4, 4), `phase_coherence`), ``stride_cv``
    ((4,)) and ``strides`` ((4,) whole strides per limb) are optional; each one given is checked
    against ``min_coherence``, ``max_cv``, ``min_strides`` before the phases are named."""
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


def gait_name(phase, tol: float, **checks) -> str:
    """`classify_gait`'s name alone; ``checks``: its keyword arguments."""
    return classify_gait(phase, tol, **checks)[0]


def measures(time, contact, tol: float, strides: Sequence[int], stride_cv: Sequence[float]) -> tuple[dict, dict]:
    """``(values, reasons)`` of a cleaned contact (`contacts.clean_contact`), given its limbs' whole
    strides and stride CVs: ``phase``, ``phase_coherence`` ((4, 4) arrays), ``diagonality_percent``,
    ``gait`` and ``diagonal_in_phase`` (False unless every limb has `MIN_STRIDES` whole strides and
    every lag a coherence of `MIN_COHERENCE`)."""
    touchdowns = [td for td, _ in events(time, contact)]
    ph, coh, why = _phase_stats(touchdowns)
    d = diagonality(ph)
    name, gait_why = classify_gait(ph, tol, coherence=coh, stride_cv=stride_cv, strides=strides)
    inconsistent = _regularity_problem(None, strides, coh, np.inf, MIN_STRIDES, MIN_COHERENCE)
    claim = diagonal_in_phase(ph, tol)
    n = len(touchdowns)
    values = {"phase": ph, "phase_coherence": coh, "diagonality_percent": d, "gait": name,
              "diagonal_in_phase": bool(claim and inconsistent is None)}
    reasons = {
        "phase": {LIMBS[i]: {LIMBS[j]: why[i][j] for j in range(n) if not np.isfinite(ph[i, j])}
                  for i in range(n) if not np.all(np.isfinite(ph[i]))},
        "phase_coherence": None if np.all(np.isfinite(coh)) else "NaN where the phase is NaN",
        "diagonality_percent": None if np.isfinite(d) else
        "phase of an arm after the same-side leg is undefined (see reasons['phase'])",
        "gait": gait_why,
        "diagonal_in_phase": inconsistent if inconsistent and claim else None,
    }
    return values, reasons
