"""Static index arrays into a built model's qpos, qvel and geoms, in actuator (joint) order: what
the engines, the touch sensors and the posture read the body's state by."""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from mjx_infant.model.body import BODY_GEOMS, CANDIDATES, JOINT_NAMES, TIPS


@dataclass(frozen=True)
class Indices:
    """Static index arrays into qpos/qvel/geoms, in actuator (joint) order."""

    qpos: np.ndarray  # (28,) qpos address of each actuated joint
    dof: np.ndarray  # (28,) dof address
    candidates: np.ndarray  # (16,) geom id of each contact candidate (CANDIDATES order)
    candidate_limb: np.ndarray  # (16,) limb index of each candidate
    tips: np.ndarray  # (4,) candidate index of each limb's tip (hand, hand, knee, knee)
    body_geoms: np.ndarray  # (4,) geom id of each of BODY_GEOMS
    eyes_site: int
    floor: int


def indices(model: mujoco.MjModel) -> Indices:
    jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINT_NAMES]
    gid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n, _, _ in CANDIDATES]
    names = [n for n, _, _ in CANDIDATES]
    return Indices(
        qpos=np.asarray(model.jnt_qposadr[jid]), dof=np.asarray(model.jnt_dofadr[jid]),
        candidates=np.asarray(gid), candidate_limb=np.asarray([lb for _, lb, _ in CANDIDATES]),
        tips=np.asarray([names.index(t) for t in TIPS]),
        body_geoms=np.asarray([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in BODY_GEOMS], int),
        eyes_site=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "eyes"),
        floor=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor"),
    )
