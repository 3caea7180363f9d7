"""The joint targets of the pattern generator (eq. 12): hand and knee tips follow
`cpg.tip_target` (eq. 10) around their crawl-posture positions, the offsets given in a level frame
and turned into the torso frame by the posture's nominal pitch; analytic IK (`ik`) turns them into
shoulder pitch/roll and elbow, and hip pitch/roll; the waist roll is the twist A_t sin(phi_B)
(eq. 11) about its posture angle; every other joint holds its posture angle, but the knees, which
keep the shank's posture pitch against the hip's and flex by a sine bump over the swing. A knee
lies at a fixed distance from its hip, so a swing knee is lifted by abducting the hip (the IK keeps
its forward offset and height) on top of what the twist's pelvic tilt gives; the knee flexion
raises the shank and foot, which would otherwise dip as the thigh swings forward.
"""
from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant.control import cpg, ik
from mjx_infant.control.knobs import ControlKnobs
from mjx_infant.model.body import JOINT_NAMES, BodyConfig
from mjx_infant.model.posture import PostureConfig, crawl_angles


@dataclass(frozen=True)
class Targets:
    """Static pieces of the target map, from the body and its crawl posture."""

    posture: np.ndarray  # (28,) posture angles
    pitch: float  # nominal torso pitch of the posture
    hand_neutral: np.ndarray  # (2, 3) hand relative to shoulder, upper-body frame
    knee_neutral: np.ndarray  # (2, 3) knee relative to hip, lower-body frame
    arm_idx: np.ndarray  # (2, 3) joint indices of (shoulder_pitch, shoulder_roll, elbow) per arm
    leg_idx: np.ndarray  # (2, 2) joint indices of (hip_pitch, hip_roll) per leg
    knees: np.ndarray  # (2,) joint indices of the knees
    waist_roll: int
    elbows: np.ndarray  # (2,) joint indices of the elbows
    body: BodyConfig


def make_targets(body: BodyConfig, posture_cfg: PostureConfig) -> Targets:
    pitch, _ = crawl_angles(body, posture_cfg)
    names = list(JOINT_NAMES)
    posture = np.zeros(len(names))
    for n, v in crawl_angles(body, posture_cfg)[1].items():
        posture[names.index(n)] = v
    arm_idx = np.array([[names.index(f"{s}_{j}") for j in ("shoulder_pitch", "shoulder_roll", "elbow")] for s in "lr"])
    leg_idx = np.array([[names.index(f"{s}_{j}") for j in ("hip_pitch", "hip_roll")] for s in "lr"])
    sides = np.array([1.0, -1.0])
    hand = np.stack([np.asarray(ik.fk_arm(posture[arm_idx[k]], sides[k], body)) for k in range(2)])
    knee = np.stack([np.asarray(ik.fk_leg(posture[leg_idx[k]], sides[k], body)) for k in range(2)])
    return Targets(posture=posture, pitch=pitch, hand_neutral=hand, knee_neutral=knee, arm_idx=arm_idx,
                   leg_idx=leg_idx, knees=np.array([names.index(f"{s}_knee") for s in "lr"]), waist_roll=names.index("waist_roll"), elbows=arm_idx[:, 2], body=body)


def joint_targets(t: Targets, state: cpg.CPGState, g: ControlKnobs, twist: jax.Array) -> jax.Array:
    """Eq. 12: (28,) joint targets from the oscillator phases."""
    level = cpg.tip_target(state.limb, g.duty, g.stride, g.height, jnp.zeros(3))  # (4, 3) offsets, level frame
    c, s = np.cos(t.pitch), np.sin(t.pitch)
    # torso frame = R_y(-pitch) world, so v_torso = R_y(pitch) v_level
    rot = jnp.asarray([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]], level.dtype)
    offsets = level @ rot.T
    sides = jnp.asarray([1.0, -1.0])
    arm = ik.arm_ik(jnp.asarray(t.hand_neutral) + offsets[:2], sides, t.body)  # (2, 3)
    leg = ik.leg_ik(jnp.asarray(t.knee_neutral) + offsets[2:], t.body)  # (2, 2)
    q = jnp.asarray(t.posture, level.dtype)
    # Hip and knee pitch about parallel axes: the knee turning against the hip keeps the shank at its
    # posture pitch, so the support knee sphere does not roll along the floor as the hip passes over
    # it, and the swing thigh's forward travel does not tip the foot down; the swing adds its bump.
    flex = g.knee_flex * jnp.sin(jnp.pi * cpg.swing_progress(state.limb[2:], g.duty))  # 0 in support
    knee = q[t.knees] + q[t.leg_idx[:, 0]] - leg[:, 0] + flex
    q = q.at[t.arm_idx.reshape(-1)].set(arm.reshape(-1)).at[t.leg_idx.reshape(-1)].set(leg.reshape(-1))
    return q.at[t.knees].set(knee).at[t.waist_roll].add(cpg.torso_twist(state.torso, twist))
