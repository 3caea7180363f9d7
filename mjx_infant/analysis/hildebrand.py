"""Hildebrand's full names of the symmetrical gaits and the geometry of his diagram (duty factor on x,
diagonality D on y): the named bands of D, Cartmill, Lemelin & Schmitt 2002's support-optimal lines,
and what published infant studies say about where crawling infants lie on it. Pure NumPy;
docs/analysis.md states the rules and the tolerances.

The sequence (lateral: 0 < D < 50, a forelimb lands after its own side's hindlimb; diagonal:
50 < D < 100) and the couplets (the distance of D from the nearest pace, 0 or 100: below 25 the
same-side limbs land as pairs, lateral couplets; at 25 four evenly spaced footfalls, singlefoot;
above 25 the diagonal limbs land as pairs, diagonal couplets) refine `phases.classify_gait`'s two
walks; its trot, pace, bound/gallop and irregular keep their names.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from mjx_infant.model.body import LIMBS

SINGLEFOOT_TOL = 1 / 16  # cycles: D within this of 25 or 75 is a singlefoot (half a step of the 1/8 grid)

SEQUENCES = {"lateral-sequence walk": "lateral-sequence", "diagonal-sequence walk": "diagonal-sequence"}
COUPLETS = ("lateral couplets", "singlefoot", "diagonal couplets")
NAMES = ("trot", "pace", *(f"{s} {c}" for s in SEQUENCES.values() for c in COUPLETS), "bound/gallop", "irregular")


def couplets(d: float, singlefoot_tol: float = SINGLEFOOT_TOL) -> str:
    """One of `COUPLETS` for a diagonality ``d`` [%]: by the lag from the nearest pace (0 or 100)."""
    from_pace = min(d, 100.0 - d) / 100.0  # cycles: 0 pace, 0.25 singlefoot, 0.5 trot
    if abs(from_pace - 0.25) <= singlefoot_tol:
        return "singlefoot"
    return "lateral couplets" if from_pace < 0.25 else "diagonal couplets"


def name(gait: str, d: float, singlefoot_tol: float = SINGLEFOOT_TOL) -> str:
    """Hildebrand's full name (one of `NAMES`) of a gait that `phases.classify_gait` named ``gait``,
    with diagonality ``d`` [%]: its two walks split by their couplets, every other name kept."""
    if gait not in SEQUENCES:
        return gait
    return f"{SEQUENCES[gait]} {couplets(d, singlefoot_tol)}"


def bands(tol: float, singlefoot_tol: float = SINGLEFOOT_TOL) -> list[tuple[str, float, float]]:
    """``(name, D_low, D_high)`` [%] from 0 to 100, each band of D a symmetrical gait with consistent
    couplets takes that name in: pace and trot within ``tol`` cycles of 0/100 and 50 (where
    `classify_gait` names them when the couplets' limbs land together), singlefoot within
    ``singlefoot_tol`` of 25 and 75, the couplets between."""
    p, s, t = 100 * tol, 100 * (0.25 - singlefoot_tol), 100 * (0.25 + singlefoot_tol)
    edges = [0, p, s, t, 50 - p, 50 + p, 100 - t, 100 - s, 100 - p, 100]
    names = ["pace", "lateral-sequence lateral couplets", "lateral-sequence singlefoot",
             "lateral-sequence diagonal couplets", "trot", "diagonal-sequence diagonal couplets",
             "diagonal-sequence singlefoot", "diagonal-sequence lateral couplets", "pace"]
    return [(n, float(a), float(b)) for n, a, b in zip(names, edges[:-1], edges[1:])]


# Cartmill, Lemelin & Schmitt 2002 (Zool J Linn Soc, doi:10.1046/j.1096-3642.2002.00038.x):
# the D at which time on two feet is shortest, in its own band of D (S the duty factor in %).
SUPPORT_OPTIMAL = {
    "LS lateral couplets: D = S_hind − 50": ((0.0, 25.0), lambda hind, fore: hind - 50.0),
    "LS diagonal couplets: D = 100 − S_fore": ((25.0, 50.0), lambda hind, fore: 100.0 - fore),
    "DS diagonal couplets: D = S_hind": ((50.0, 75.0), lambda hind, fore: hind),
}


def support_optimal(hind, fore=None) -> dict[str, np.ndarray]:
    """Per line of `SUPPORT_OPTIMAL`, its D [%] at hindlimb duty ``hind`` and forelimb duty ``fore``
    [%] (``fore`` defaults to ``hind``: one duty plotted), NaN where D leaves the line's band."""
    h = np.asarray(hind, dtype=float)
    f = h if fore is None else np.asarray(fore, dtype=float)
    out = {}
    for label, ((lo, hi), line) in SUPPORT_OPTIMAL.items():
        d = line(h, f)
        out[label] = np.where((d >= lo) & (d <= hi), d, np.nan)
    return out


def measures(gait: str, d: float, duty_factor: Mapping[str, float], why: str | None,
             singlefoot_tol: float = SINGLEFOOT_TOL) -> tuple[dict, dict]:
    """``(values, reasons)``: ``hildebrand`` (`name`), and ``fore_duty_percent`` and
    ``hind_duty_percent``, the mean duty factor [%] of the arms and of the legs (the diagram's x),
    from `phases.measures`' gait and D (``why``: its reason for the gait) and `contacts.measures`'
    duty factor by limb."""
    duty = np.asarray([duty_factor[limb] for limb in LIMBS], dtype=float)
    values = {"hildebrand": name(gait, d, singlefoot_tol),
              "fore_duty_percent": 100.0 * float(np.mean(duty[:2])),
              "hind_duty_percent": 100.0 * float(np.mean(duty[2:]))}
    reasons = {"hildebrand": why,
               **{k: None if np.isfinite(values[k]) else f"a duty factor of the {limbs} is undefined "
                  "(see reasons['duty_factor'])" for k, limbs in (("fore_duty_percent", "arms"),
                                                                  ("hind_duty_percent", "legs"))}}
    return values, reasons


# What published studies of infants crawling on hands and knees say about the diagram, from their
# abstracts: statements, not (duty, D) values. The project holds none of their numbers that would place
# infants on the diagram, so the figure draws them as cited notes, and Righetti et al.'s lateral-sequence
# walks as the region 0 < D < 50 at a walking duty factor (above 50 %).
INFANTS = (
    ("Righetti et al. 2015 (Front Neurol 6:17)", "7 ten-month-olds: a lateral-sequence walking gait"),
    ("Patrick, Noah & Yang 2009 (J Neurophysiol 101:603)",
     "diagonal limbs together (trot-like); at low speeds the four limbs more evenly spaced in time"),
    ("Patrick, Noah & Yang 2012 (J Neurophysiol, doi:10.1152/jn.00029.2012)",
     "22 infants: 86 % alternating (trot-like), 14 % all limbs in synchrony, none pace-like"),
)
