"""The built infant: MuJoCo model, MJX model, indices, touch sensing and the crawl posture, with
the body, posture, floor and sim settings it was built from. Nothing of the experiment (gait,
objective, optimiser) lives here."""
from __future__ import annotations

from dataclasses import dataclass

import jax
import mujoco
import numpy as np
from mujoco import mjx

from mjx_infant.errors import ConfigError
from mjx_infant.model.body import BodyConfig, Indices, PostureConfig, SimConfig, build_model, crawl_qpos, indices
from mjx_infant.model.touch import Touch, make as make_touch
from mjx_infant.model.floor import EDGES, FloorConfig


@dataclass(frozen=True)
class Infant:
    body: BodyConfig
    posture: PostureConfig
    floor: FloorConfig
    sim: SimConfig
    model: mujoco.MjModel
    mjx_model: mjx.Model
    idx: Indices
    touch: Touch
    qpos0: np.ndarray  # the crawl posture

    @property
    def warp(self) -> bool:
        """Whether the MJX model runs on MuJoCo Warp (`sim.impl=warp`) rather than the JAX backend."""
        return self.mjx_model.impl == mjx.Impl.WARP

    def crawl_data(self, worlds: int = 1) -> mjx.Data:
        """An MJX state at rest in the crawl posture. `worlds`: how many copies of it one batched
        call will step (Warp sizes its contact pool, shared by all worlds, from it)."""
        data = mujoco.MjData(self.model)
        data.qpos[:] = self.qpos0
        mujoco.mj_forward(self.model, data)
        if not self.warp:
            return mjx.put_data(self.model, data, device=jax.local_devices()[0])
        # Each candidate sphere makes at most one contact with the floor, each contact EDGES pyramid
        # rows, and each joint limit one row: no buffer can overflow.
        ncand = len(self.idx.candidates)
        return mjx.put_data(self.model, data, device=jax.local_devices()[0], impl="warp",
                            naconmax=ncand * max(1, worlds), njmax=ncand * EDGES + self.model.njnt)


def build(body: BodyConfig = BodyConfig(), posture: PostureConfig = PostureConfig(),
          floor: FloorConfig = FloorConfig(), sim: SimConfig = SimConfig()) -> Infant:
    model = build_model(body, floor, sim)
    # This process's own device: MJX's default, jax.devices()[0], belongs to process 0 on a multi-host run.
    try:
        mjx_model = mjx.put_model(model, device=jax.local_devices()[0], impl=sim.impl)
    except (ImportError, RuntimeError, ValueError) as e:
        hint = ' (install the extra: pip install -e ".[warp]")' if sim.impl == "warp" else ""
        raise ConfigError(f"sim.impl={sim.impl!r} cannot run here: {e}{hint}") from e
    idx = indices(model)
    return Infant(body=body, posture=posture, floor=floor, sim=sim, model=model, mjx_model=mjx_model, idx=idx,
                  touch=make_touch(model, mjx_model, idx), qpos0=crawl_qpos(model, body, posture))


HOLD_KP, HOLD_KD = 30.0, 0.6  # a PD hold that keeps the crawl posture (N m/rad, N m s/rad)


def settle(infant: Infant, seconds: float = 1.0) -> mujoco.MjData:
    """MuJoCo C state after `seconds` under a PD hold of the crawl posture; its `ctrl` holds the
    last hold torques (gravity and the floor's resting forces balanced)."""
    m = infant.model
    data = mujoco.MjData(m)
    data.qpos[:] = infant.qpos0
    target, lim = infant.qpos0[infant.idx.qpos], m.actuator_ctrlrange[:, 1]
    for _ in range(int(round(seconds / m.opt.timestep))):
        tau = HOLD_KP * (target - data.qpos[infant.idx.qpos]) - HOLD_KD * data.qvel[infant.idx.dof]
        data.ctrl[:] = np.clip(tau, -lim, lim)
        mujoco.mj_step(m, data)
    return data
