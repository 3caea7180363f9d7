"""The controller's settings: the config sections of the pattern generator (`GaitConfig`), the
hand reflex (`ReflexConfig`) and the tones (`ToneConfig`), and `ControlKnobs`, their numbers as
array leaves, so a sweep can vmap over them without recompiling."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant.config import param
from mjx_infant.errors import ConfigError


@dataclass(frozen=True)
class GaitConfig:
    """Pattern-generator settings that the optimiser does not tune."""

    period: float = param(1.0, lo=0.3, hi=5.0, doc="pacemaker cycle period [s]")
    swing_duration: float = param(0.25, lo=0.05, hi=2.0, doc="nominal swing duration [s] (paper: 0.25)")
    arm_stride: float = param(0.06, lo=0.0, hi=0.2, doc="hand stride length [m]")
    leg_stride: float = param(0.05, lo=0.0, hi=0.2, doc="knee stride length [m]")
    arm_height: float = param(0.04, lo=0.0, hi=0.15, doc="hand lift in swing [m]")
    leg_height: float = param(0.02, lo=0.0, hi=0.15, doc="knee lift target in swing [m]")
    coupling: float = param(10.0, lo=0.0, hi=1000.0, doc="entrainment rate K of eqs. 8-9 [1/s]")

    def check(self):
        if self.swing_duration >= self.period:
            raise ConfigError(f"swing_duration {self.swing_duration} must be shorter than period {self.period}")


@dataclass(frozen=True)
class ReflexConfig:
    enabled: bool = param(True)
    extensor: float = param(1.5, lo=0.0, hi=20.0, doc="g_ext, loaded elbow's extensor torque [N m]")
    flexor: float = param(1.0, lo=0.0, hi=20.0, doc="g_flex, other elbow's flexor torque [N m]")
    time_constant: float = param(0.15, lo=0.01, hi=2.0, doc="tau [s]")


@dataclass(frozen=True)
class ToneConfig:
    stiffness_scale: float = param(1.0, lo=0.0, lo_open=True, hi=10.0,
                                   doc="multiplies every K_P and K_D the tones controller applies (1: as tuned)")


class ControlKnobs(NamedTuple):
    """The numbers of GaitConfig, ReflexConfig and ToneConfig as array leaves, so sweeps can vmap them."""

    omega: jax.Array
    duty: jax.Array
    stride: jax.Array  # (4,) per limb
    height: jax.Array  # (4,)
    coupling: jax.Array
    reflex_extensor: jax.Array
    reflex_flexor: jax.Array
    reflex_tau: jax.Array
    stiffness: jax.Array  # scale of the tuned gains: the joints' stiffness relative to the tuned one


def make(g: GaitConfig, r: ReflexConfig, t: ToneConfig) -> ControlKnobs:
    on = 1.0 if r.enabled else 0.0
    f = jnp.float32
    return ControlKnobs(omega=f(2 * np.pi / g.period), duty=f(1 - g.swing_duration / g.period),
                        stride=jnp.asarray([g.arm_stride] * 2 + [g.leg_stride] * 2, f),
                        height=jnp.asarray([g.arm_height] * 2 + [g.leg_height] * 2, f),
                        coupling=f(g.coupling), reflex_extensor=f(on * r.extensor), reflex_flexor=f(on * r.flexor),
                        reflex_tau=f(r.time_constant), stiffness=f(t.stiffness_scale))
