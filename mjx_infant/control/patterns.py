"""Phase patterns: the footfall of each limb as a fraction of the cycle after the left arm's.

A pattern (x, y) puts the right arm x and the right leg y after the left arm, and the left leg at
x + y, so the left leg lags the right arm as the right leg lags the left arm: the symmetrical gaits
lie on x = 1/2, the primary gaits are `GAITS`. A limb touches down at phi_i = phi_pace + gamma_i = 0,
so a footfall at phase f of the pacemaker's cycle needs gamma_i = -2 pi f (a larger gamma lands
earlier)."""
from __future__ import annotations

import math

# name -> (x, y) = (RA - LA, RL - LA) footfall lags in cycles
GAITS = {"pronk": (0.0, 0.0), "bound": (0.0, 0.5), "pace": (0.5, 0.5), "trot": (0.5, 0.0),
         "ls_walk": (0.5, 0.25), "ds_walk": (0.5, 0.75)}


def lags(name: str) -> tuple[float, float] | None:
    """(x, y) of a named pattern: one of `GAITS`, or `d<D>` for the symmetrical gait whose
    forelimb lands D percent of the cycle after the same side's hindlimb (Hildebrand's
    diagonality: on x = 1/2 the left leg lands at 1/2 + y, so D = 50 - 100 y; `d50` is the
    trot, `d25` the lateral-sequence singlefoot); None where `name` is neither."""
    if name in GAITS:
        return GAITS[name]
    if name.startswith("d"):
        try:
            d = float(name[1:])
        except ValueError:
            return None
        if 0.0 <= d < 100.0:
            return 0.5, (0.5 - d / 100.0) % 1.0
    return None


def footfalls(x: float, y: float) -> tuple[float, float, float, float]:
    """LA, RA, LL, RL footfall phases [cycles] of the pattern (x, y)."""
    return 0.0, x % 1.0, (x + y) % 1.0, y % 1.0


def gamma(x: float, y: float) -> list[float]:
    """gamma_i = -2 pi f_i (mod 2 pi), LIMBS order."""
    return [(-2 * math.pi * f) % (2 * math.pi) for f in footfalls(x, y)]
