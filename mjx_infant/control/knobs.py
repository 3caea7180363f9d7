"""The controller's settings: the config sections of the pattern generator (`cpg`, `CpgConfig`),
the hand reflex (`ReflexConfig`) and the tones (`ToneConfig`), and `ControlKnobs`, their numbers
as array leaves, so a sweep can vmap over them without recompiling."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant.config import param
from mjx_infant.errors import ConfigError


@dataclass(frozen=True)
class CpgConfig:
    """Pattern-generator settings that the optimiser does not tune."""

    period: float = param(1.0, lo=0.3, hi=5.0, doc="pacemaker cycle period [s]")
    swing_duration: float = param(0.25, lo=0.05, hi=2.0, doc="nominal swing duration [s] (paper: 0.25)")
    arm_stride: float = param(0.08, lo=0.0, hi=0.2, doc="hand stride length [m]")
    leg_stride: float = param(0.12, lo=0.0, hi=0.2,
                              doc="knee stride length [m]; longer than the hands' because the legs propel: the body "
                                  "travels about 0.14 m a cycle on 0.08 / 0.12, and a stance sweep shorter than that "
                                  "travel is dragged along the floor")
    arm_height: float = param(0.04, lo=0.0, hi=0.15, doc="hand lift in swing [m]")
    leg_height: float = param(0.03, lo=0.0, hi=0.1,
                              doc="knee lift above its hanging height at mid-swing [m], in the hip frame; reached "
                                  "through hip abduction, so it is met up to the hip roll limit (about 0.05 m). "
                                  "0.03 clears the floor by about 25 mm with the pelvis sagging on the swing side")
    leg_knee_flex: float = param(0.4, lo=0.0, hi=0.9,
                                 doc="extra knee flexion at mid-swing [rad], a sine bump over the swing: keeps the "
                                     "shank and foot spheres off the floor while the thigh swings forward")
    touchdown_debounce: float = param(0.02, lo=0.0, hi=0.2,
                                      doc="a tip must touch this long [s] (to the nearest control step) to count as "
                                          "a touch-down, so a graze or a bounce does not reset its oscillator")
    min_swing_fraction: float = param(0.5, lo=0.0, hi=1.0,
                                      doc="share of the swing stage before which a touch-down is ignored, so a tip "
                                          "catching the floor just after lift-off does not cut its swing short")
    coupling: float = param(10.0, lo=0.0, hi=1000.0, doc="entrainment rate K of eqs. 8-9 [1/s]")
    load_feedback: float = param(0.0, lo=0.0, hi=1000.0,
                                 doc="sigma of the limbs' local load feedback [rad/s per body weight] (Owaki et al. "
                                     "2013; control/cpg.py): a loaded limb holds its support until the others take "
                                     "its load. 0: the paper's network, whose phases only gamma sets")

    def check(self):
        if self.swing_duration >= self.period:
            raise ConfigError(f"swing_duration {self.swing_duration} must be shorter than period {self.period}")


@dataclass(frozen=True)
class ReflexConfig:
    enabled: bool = param(True)
    extensor: float = param(1.5, lo=0.0, hi=20.0, doc="g_ext, loaded elbow's extensor torque [N m]")
    flexor: float = param(1.0, lo=0.0, hi=20.0, doc="g_flex, other elbow's flexor torque [N m]")
    time_constant: float = param(0.15, lo=0.01, hi=2.0, doc="tau [s]")
    crossed: bool = param(False, doc="crossed inhibition: a hand's reflex does not fire while the other's is "
                                     "active, of two hands landing together only the more loaded fires, and a "
                                     "firing reflex sends the other arm into swing (control/reflex.py), so "
                                     "in-phase hands do not cancel")


@dataclass(frozen=True)
class ToneConfig:
    stiffness_scale: float = param(1.0, lo=0.0, lo_open=True, hi=10.0,
                                   doc="multiplies every K_P and K_D the tones controller applies (1: as tuned)")


class ControlKnobs(NamedTuple):
    """The numbers of CpgConfig, ReflexConfig and ToneConfig as array leaves, so sweeps can vmap them."""

    omega: jax.Array
    duty: jax.Array
    stride: jax.Array  # (4,) per limb
    height: jax.Array  # (4,)
    knee_flex: jax.Array  # extra knee flexion at mid-swing
    debounce: jax.Array  # touch-down debounce [s]
    min_swing: jax.Array  # share of the swing before a touch-down counts
    coupling: jax.Array
    load_feedback: jax.Array
    reflex_extensor: jax.Array
    reflex_flexor: jax.Array
    reflex_tau: jax.Array
    reflex_crossed: jax.Array  # 1: crossed inhibition
    stiffness: jax.Array  # scale of the tuned gains: the joints' stiffness relative to the tuned one


def make(g: CpgConfig, r: ReflexConfig, t: ToneConfig) -> ControlKnobs:
    on = 1.0 if r.enabled else 0.0
    f = jnp.float32
    return ControlKnobs(omega=f(2 * np.pi / g.period), duty=f(1 - g.swing_duration / g.period),
                        stride=jnp.asarray([g.arm_stride] * 2 + [g.leg_stride] * 2, f),
                        height=jnp.asarray([g.arm_height] * 2 + [g.leg_height] * 2, f),
                        knee_flex=f(g.leg_knee_flex), debounce=f(g.touchdown_debounce),
                        min_swing=f(g.min_swing_fraction), coupling=f(g.coupling), load_feedback=f(g.load_feedback),
                        reflex_extensor=f(on * r.extensor), reflex_flexor=f(on * r.flexor),
                        reflex_tau=f(r.time_constant), reflex_crossed=f(1.0 if r.crossed else 0.0),
                        stiffness=f(t.stiffness_scale))
