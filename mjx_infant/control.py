"""Tones (PD, eqs. 14-15), the hand reflex, and the joint targets of the pattern generator (eq. 12).

Joint targets: hand and knee tips follow `cpg.tip_target` (eq. 10) around their crawl-posture
positions, the offsets given in a level frame and turned into the torso frame by the posture's
nominal pitch; analytic IK (`ik`) turns them into shoulder pitch/roll and elbow, and hip
pitch/roll; the waist roll is the twist A_t sin(phi_B) (eq. 11) about its posture angle; every
other joint holds its posture angle. A knee lies at a fixed distance from its hip, so a knee
target only sets the thigh's direction: the knee clears the floor in swing only as far as the
torso's roll and pitch lift its hip.

Reflex (the paper's "asymmetric reflex on antagonistic actuators" at hand contact; the form is
ours): when a hand touches down, an activation r for that arm jumps to 1 and decays with time
constant tau. The loaded arm's elbow gets an extensor torque -g_ext r (support), the other arm's
elbow a flexor torque +g_flex r (it unloads and lifts for its swing). Elbow flexion is positive.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant import body as body_lib
from mjx_infant import cpg, ik
from mjx_infant.config import ConfigError, param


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


class Gait(NamedTuple):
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


def gait(g: GaitConfig, r: ReflexConfig, t: ToneConfig) -> Gait:
    on = 1.0 if r.enabled else 0.0
    f = jnp.float32
    return Gait(omega=f(2 * np.pi / g.period), duty=f(1 - g.swing_duration / g.period),
                stride=jnp.asarray([g.arm_stride] * 2 + [g.leg_stride] * 2, f),
                height=jnp.asarray([g.arm_height] * 2 + [g.leg_height] * 2, f),
                coupling=f(g.coupling), reflex_extensor=f(on * r.extensor), reflex_flexor=f(on * r.flexor),
                reflex_tau=f(r.time_constant), stiffness=f(t.stiffness_scale))


def pd(kp, kd, target, q, qd, limit):
    """Eqs. 14-15: T = K_P (target - q) - K_D qd, saturated at +-limit."""
    return jnp.clip(kp * (target - q) - kd * qd, -limit, limit)


@dataclass(frozen=True)
class Targets:
    """Static pieces of the target map, from the body and its crawl posture."""

    posture: np.ndarray  # (28,) posture angles
    pitch: float  # nominal torso pitch of the posture
    hand_neutral: np.ndarray  # (2, 3) hand relative to shoulder, upper-body frame
    knee_neutral: np.ndarray  # (2, 3) knee relative to hip, lower-body frame
    arm_idx: np.ndarray  # (2, 3) joint indices of (shoulder_pitch, shoulder_roll, elbow) per arm
    leg_idx: np.ndarray  # (2, 2) joint indices of (hip_pitch, hip_roll) per leg
    waist_roll: int
    elbows: np.ndarray  # (2,) joint indices of the elbows
    body: body_lib.BodyConfig


def make_targets(body: body_lib.BodyConfig, posture_cfg: body_lib.PostureConfig) -> Targets:
    pitch, _ = body_lib.crawl_angles(body, posture_cfg)
    names = list(body_lib.JOINT_NAMES)
    posture = np.zeros(len(names))
    for n, v in body_lib.crawl_angles(body, posture_cfg)[1].items():
        posture[names.index(n)] = v
    arm_idx = np.array([[names.index(f"{s}_{j}") for j in ("shoulder_pitch", "shoulder_roll", "elbow")] for s in "lr"])
    leg_idx = np.array([[names.index(f"{s}_{j}") for j in ("hip_pitch", "hip_roll")] for s in "lr"])
    sides = np.array([1.0, -1.0])
    hand = np.stack([np.asarray(ik.fk_arm(posture[arm_idx[k]], sides[k], body)) for k in range(2)])
    knee = np.stack([np.asarray(ik.fk_leg(posture[leg_idx[k]], sides[k], body)) for k in range(2)])
    return Targets(posture=posture, pitch=pitch, hand_neutral=hand, knee_neutral=knee, arm_idx=arm_idx,
                   leg_idx=leg_idx, waist_roll=names.index("waist_roll"), elbows=arm_idx[:, 2], body=body)


def joint_targets(t: Targets, state: cpg.CPGState, g: Gait, twist: jax.Array) -> jax.Array:
    """Eq. 12: (28,) joint targets from the oscillator phases."""
    level = cpg.tip_target(state.limb, g.duty, g.stride, g.height, jnp.zeros(3))  # (4, 3) offsets, level frame
    c, s = np.cos(t.pitch), np.sin(t.pitch)
    # torso frame = R_y(-pitch) world, so v_torso = R_y(pitch) v_level
    rot = jnp.asarray([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]], level.dtype)
    offsets = level @ rot.T
    sides = jnp.asarray([1.0, -1.0])
    arm = ik.arm_ik(jnp.asarray(t.hand_neutral) + offsets[:2], sides, t.body)  # (2, 3)
    leg = ik.leg_ik(jnp.asarray(t.knee_neutral) + offsets[2:], sides)  # (2, 2)
    q = jnp.asarray(t.posture, level.dtype)
    q = q.at[t.arm_idx.reshape(-1)].set(arm.reshape(-1)).at[t.leg_idx.reshape(-1)].set(leg.reshape(-1))
    return q.at[t.waist_roll].add(cpg.torso_twist(state.torso, twist))


def reflex_update(activation: jax.Array, hand_touchdown: jax.Array, dt, g: Gait) -> jax.Array:
    """(2,) arm activations: 1 at a hand's touch-down, then exponential decay."""
    return jnp.where(hand_touchdown, 1.0, activation * jnp.exp(-dt / g.reflex_tau))


def reflex_torque(t: Targets, activation: jax.Array, g: Gait) -> jax.Array:
    """(28,) reflex torques: extensor on the loaded elbow, flexor on the other."""
    elbow = -g.reflex_extensor * activation + g.reflex_flexor * activation[::-1]
    return jnp.zeros(len(t.posture), activation.dtype).at[t.elbows].set(elbow)
