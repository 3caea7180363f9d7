"""Do the knees step? Per knee, over one closed-loop rollout's traces: how long each flight lasts
(against the nominal swing), how high the knee lifts, where it lands, and how far it slides while
it touches the floor. Needs the body model (the knee spheres' kinematics from `qpos`);
docs/analysis.md defines each measure.
"""
from __future__ import annotations

import itertools
from typing import NamedTuple

import mujoco
import numpy as np

from mjx_infant.model.body import LIMBS

# The per-stride measures, as `knee_steps` names them: flight / nominal swing, clearance [mm],
# landing ahead of the lift-off [mm], slip in support [% of the stride length].
KEYS = ("knee_air_per_swing", "knee_clearance_mm", "knee_ahead_mm", "knee_slip_percent")
KNEES = LIMBS[2:]  # the legs' contact tips are the knee spheres


class Knees(NamedTuple):
    """What the knee steps need beside the traces."""

    model: mujoco.MjModel
    swing_duration: float  # the CPG's nominal swing [s] (`cpg.swing_duration`)
    radius: float  # of the knee spheres [m] (`body.contact_radius`)


def knee_tracks(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World position (T, 2, 3) and orientation (T, 2, 3, 3) of the left and right knee spheres."""
    data = mujoco.MjData(model)
    ids = [model.geom(f"{s}_knee_contact").id for s in "lr"]
    pos, rot = np.empty((len(qpos), 2, 3)), np.empty((len(qpos), 2, 3, 3))
    for k, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pos[k], rot[k] = data.geom_xpos[ids], data.geom_xmat[ids].reshape(2, 3, 3)
    return pos, rot


def _sliding(pos: np.ndarray, rot: np.ndarray, radius: float) -> np.ndarray:
    """(T - 1,) horizontal displacement of the sphere's bottom material point, sample to sample."""
    bottom = np.array([0.0, 0.0, -radius])
    turn = np.einsum("tij,tkj->tik", rot[1:], rot[:-1]) - np.eye(3)  # R_k+1 R_k^T - 1
    step = np.diff(pos, axis=0) + turn @ bottom
    return np.linalg.norm(step[:, :2], axis=1)


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[begin, end) sample ranges of the True runs of a boolean trace."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    return list(zip(np.flatnonzero(~m[:-1] & m[1:]), np.flatnonzero(m[:-1] & ~m[1:])))


def steps(contact: np.ndarray, stance: np.ndarray, start: int) -> list[tuple[int, int]]:
    """[lift, land) of the knee's flight in each CPG swing stage that begins at or after `start`,
    for stages whose knee lifted and landed within the trace."""
    out = []
    air = [(a, b) for a, b in runs(~contact) if a >= 1 and b < len(contact)]
    for s0, s1 in runs(~stance):
        over = [(a, b) for a, b in air if a < s1 and b > s0]
        if s0 >= start and over:
            out.append(max(over, key=lambda f: f[1] - f[0]))
    return out


def knee_steps(model: mujoco.MjModel, traces: dict, swing_duration: float, radius: float,
               skip: float) -> list[dict]:
    """Per knee (left, right): each of `KEYS` as an array over the strides after `skip` seconds, and
    'knee_flights_per_cycle', from a rollout's traces (NumPy arrays, `rollout.Traces` fields)."""
    t = np.asarray(traces["time"])
    dt = float(t[1] - t[0])
    pos, rot = knee_tracks(model, traces["qpos"])
    start = int(np.searchsorted(t, skip))
    out = []
    for k in range(2):
        contact, stance = traces["tip_contact"][:, 2 + k], traces["stance"][:, 2 + k]
        st = steps(contact, stance, start)
        slide = _sliding(pos[:, k], rot[:, k], radius)
        rows = []
        for (a, b), (nxt, _) in itertools.pairwise(st):
            travel = max(np.linalg.norm(traces["base"][nxt, :2] - traces["base"][a, :2]), 1e-9)  # 0: lying still
            touching = contact[b:nxt][1:] & contact[b:nxt][:-1]  # sample steps spent in contact
            rows.append({"knee_air_per_swing": (b - a) * dt / swing_duration,
                         "knee_clearance_mm": 1e3 * (pos[a:b, k, 2].max() - radius),
                         "knee_ahead_mm": 1e3 * (pos[b, k, 0] - pos[a - 1, k, 0]),
                         "knee_slip_percent": 100 * slide[b:nxt - 1][touching].sum() / travel})
        v = {key: np.asarray([r[key] for r in rows]) for key in KEYS}
        span = contact[st[0][0]:st[-1][0]] if len(st) > 1 else contact[:0]
        v["knee_flights_per_cycle"] = len(runs(~span)) / (len(st) - 1) if len(st) > 1 else np.nan
        out.append(v)
    return out


def measures(knees: Knees, traces: dict, transient: float) -> tuple[dict, dict]:
    """``(values, reasons)`` by knee (`KNEES`) over the strides after the transient: ``knee_strides``,
    each of `KEYS` as its mean, min and max over the strides, and ``knee_flights_per_cycle`` (all
    flights / strides: 1 for a clean step; a bounce, or a flicker of contact in support, adds one)."""
    per_knee = knee_steps(knees.model, traces, knees.swing_duration, knees.radius, transient)
    values = {"knee_strides": {}, **{key: {} for key in KEYS}, "knee_flights_per_cycle": {}}
    reasons = {key: {} for key in values if key != "knee_strides"}
    for knee, v in zip(KNEES, per_knee):
        n = len(v[KEYS[0]])
        values["knee_strides"][knee] = n
        values["knee_flights_per_cycle"][knee] = v["knee_flights_per_cycle"]
        for key in KEYS:
            x = v[key]
            values[key][knee] = ({"mean": float(np.mean(x)), "min": float(np.min(x)), "max": float(np.max(x))}
                                 if n else {"mean": np.nan, "min": np.nan, "max": np.nan})
        if not n:
            for key in reasons:
                reasons[key][knee] = "fewer than 2 knee steps after the transient"
    return values, reasons
