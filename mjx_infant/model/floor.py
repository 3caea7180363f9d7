"""The paper's visco-elastic, frictional floor (eq. 3) mapped onto MuJoCo's soft contacts.

The paper: at a contact point the normal reaction is a spring-damper on the penetration,
`L3 = K_E r + K_V dr/dt` (r: penetration depth), and the tangential force is Coulomb-bounded,
`|L_t| <= mu L3`, visco-elastic in stiction and viscous (K_V,friction) in slip.

MuJoCo's contact rows obey the force relation `R f = a_ref - a_c` exactly (Computation chapter),
with `a_ref = -b (J v) - k r`, regulariser `R = (1-d)/d * A_hat`, and, for the "direct" solref
`(-S, -D)` with a flat impedance d, `k = S/d`, `b = D/d`. A pyramidal contact of condim 3 has
n_e = 4 edge rows sharing one R; summing the edges gives the normal force

    f_n = (n_e / (d R)) (S r + D v) - (n_e / R) a_n .

So choosing, per contact sphere (R read off the compiled model, where it depends only on d and
the body's frozen inverse weight),

    S = K_E d R / n_e,     D = K_V d R / n_e,

makes the normal force exactly the paper's `K_E r + K_V dr/dt` whenever the contact point is not
accelerating (resting, rolling, steady sliding): the resting penetration is the physical one,
contact by contact. The error is the last term: a fictitious mass `n_e / R` that resists the
contact point's normal acceleration during impacts (about 1.1 kg at a knee, 0.6 kg at a hand at
the default d = 0.5; it grows as d/(1-d), which is why d is kept moderate). `added_mass` reports it.

Friction: `mu` is MuJoCo's sliding friction. In stiction the pyramidal edges give a purely viscous
tangential force with coefficient mu^2 K_V / 2 per contact (no tangential spring, so a loaded
contact creeps at F_t / (mu^2 K_V / 2)); the paper's separate slip viscosity K_V,friction has no
counterpart in a pyramidal cone, whose friction rows share the normal's solref, so it is not
modelled.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from mjx_infant.config import param


@dataclass(frozen=True)
class FloorConfig:
    """Physical floor parameters (SI units), per contact point."""

    stiffness: float = param(1.0e4, lo=0, lo_open=True, doc="K_E,floor [N/m]")
    damping: float = param(300.0, lo=0, doc="K_V,floor [N s/m]")
    friction: float = param(0.9, lo=0, lo_open=True, doc="mu, Coulomb coefficient (skin on floor)")
    impedance: float = param(0.5, lo=0.05, hi=0.95, doc="MuJoCo solimp d; sets the fictitious contact mass n_e d/((1-d) A_hat)")


EDGES = 4  # pyramidal cone, condim 3: 2 (condim - 1) edge rows per contact


class MuJoCoContact(NamedTuple):
    solref: tuple[float, float]
    solimp: tuple[float, float, float, float, float]
    friction: float


def solimp(cfg: FloorConfig) -> tuple[float, float, float, float, float]:
    # Flat impedance: (d0, dwidth, width, midpoint, power) with d0 = dwidth.
    return (cfg.impedance, cfg.impedance, 0.001, 0.5, 2.0)


def to_mujoco(cfg: FloorConfig, regulariser: float) -> MuJoCoContact:
    """Contact parameters of one sphere whose edge rows have regulariser R (see module docstring)."""
    scale = cfg.impedance * regulariser / EDGES
    return MuJoCoContact(solref=(-cfg.stiffness * scale, -cfg.damping * scale), solimp=solimp(cfg),
                         friction=cfg.friction)


def added_mass(regulariser: float) -> float:
    """The fictitious normal mass n_e / R [kg] that the mapping leaves at one contact."""
    return EDGES / regulariser


def resting_penetration(cfg: FloorConfig, load: float) -> float:
    """The physical model's penetration under a normal load [N]."""
    return load / cfg.stiffness
