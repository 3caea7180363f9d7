"""The crawling start posture on hands and knees: its joint angles from the body's lengths, and
the qpos that puts the hand and knee spheres just on the floor."""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from mjx_infant.config import param
from mjx_infant.errors import ConfigError
from mjx_infant.model.body import JOINTS, SIDES, BodyConfig
from mjx_infant.model.indices import indices


@dataclass(frozen=True)
class PostureConfig:
    """The crawling start posture on hands and knees (angles in rad)."""

    elbow_flexion: float = param(0.15, lo=0.0, hi=1.5, doc="slightly bent, so the elbow stays off its limit")
    knee_flexion: float = param(1.70, lo=1.2, hi=2.4, doc="above pi/2 lifts the shank (and feet) off the floor")
    foot_pitch_down: float = param(0.30, lo=-0.5, hi=1.0, doc="foot direction below horizontal")



def crawl_angles(body: BodyConfig = BodyConfig(), posture: PostureConfig = PostureConfig()) -> tuple[float, dict]:
    """Torso pitch and joint angles of the hands-and-knees posture.

    Sagittal geometry: each hand lies straight below its shoulder and each knee straight below
    its hip, so the torso pitches nose-up by asin((arm drop - thigh) / torso length). A joint's
    angle is its world angle plus that pitch, because the torso frame is pitched by it.
    """
    a1, a2, e = body.upper_arm_length, body.lower_arm_length, posture.elbow_flexion
    s = math.atan2(a2 * math.sin(e), a1 + a2 * math.cos(e))  # upper arm tilts back so the hand is below
    drop = a1 * math.cos(s) + a2 * math.cos(s - e)
    sin_p = (drop - body.thigh_length) / body.torso_length
    if abs(sin_p) >= 1:
        raise ConfigError("body: arms and thighs cannot both reach the floor in the crawl posture")
    pitch = math.asin(sin_p)
    k = posture.knee_flexion
    angles = {
        "neck_pitch": pitch,  # level head
        **{f"{p}_shoulder_pitch": s + pitch for p, _ in SIDES},
        **{f"{p}_elbow": e for p, _ in SIDES},
        **{f"{p}_hip_pitch": pitch for p, _ in SIDES},
        **{f"{p}_knee": k for p, _ in SIDES},
        # foot points backward, `foot_pitch_down` below horizontal: world angle k + a = pi - down
        **{f"{p}_ankle_pitch": math.pi - posture.foot_pitch_down - k for p, _ in SIDES},
    }
    for name, v in angles.items():
        lo, hi = next(jt.range for jt in JOINTS if jt.name == name)
        if not lo <= v <= hi:
            raise ConfigError(f"posture: {name} = {v:.3f} rad is outside its range [{lo}, {hi}]")
    return pitch, angles


def crawl_qpos(model: mujoco.MjModel, body: BodyConfig = BodyConfig(),
               posture: PostureConfig = PostureConfig()) -> np.ndarray:
    """qpos of the crawl posture with the hand and knee spheres just touching the floor."""
    pitch, angles = crawl_angles(body, posture)
    qpos = model.qpos0.copy()
    qpos[3:7] = [math.cos(-pitch / 2), 0, math.sin(-pitch / 2), 0]  # nose-up: rotate by -pitch about y
    for name, v in angles.items():
        qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]] = v
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    idx = indices(model)
    tip_z = data.geom_xpos[idx.candidates[idx.tips], 2]
    qpos[2] -= tip_z.mean() - body.contact_radius
    return qpos

