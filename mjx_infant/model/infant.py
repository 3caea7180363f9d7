"""The built infant: MuJoCo model, MJX model, indices, touch sensing and the crawl posture, with
the body, posture, floor and sim settings it was built from. Nothing of the experiment (gait,
objective, optimiser) lives here."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import mujoco
import numpy as np
from mujoco import mjx

from mjx_infant.errors import ConfigError
from mjx_infant.model.body import BodyConfig, SimConfig, build_model
from mjx_infant.model.indices import Indices, indices
from mjx_infant.model.posture import PostureConfig, crawl_qpos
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
    def engine(self) -> str:
        """The physics engine the rollout runs: "jax", "warp" (both MJX) or "c" (MuJoCo C)."""
        return self.sim.impl

    @property
    def mass(self) -> float:
        """The whole body's mass [kg], as the simulation has it (the cost of transport's)."""
        return float(self.model.body_mass.sum())

    @property
    def weight(self) -> float:
        """The whole body's weight [N]: the unit of the limbs' loads (`cpg.load_feedback`)."""
        return self.mass * float(-self.model.opt.gravity[2])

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
        # Each candidate or body sphere makes at most one contact with the floor, each contact EDGES
        # pyramid rows, and each joint limit one row: no buffer can overflow.
        ncon = len(self.idx.candidates) + len(self.idx.body_geoms)
        return mjx.put_data(self.model, data, device=jax.local_devices()[0], impl="warp",
                            naconmax=ncon * max(1, worlds), njmax=ncon * EDGES + self.model.njnt)


def resolve(sim: SimConfig) -> SimConfig:
    """`sim` with `impl=auto` made concrete: MuJoCo C on a host without an accelerator, where it
    is several times faster than MJX (docs/benchmarks.md), else MJX's JAX backend."""
    if sim.impl != "auto":
        return sim
    return dataclasses.replace(sim, impl="c" if jax.default_backend() == "cpu" else "jax")


def build(body: BodyConfig = BodyConfig(), posture: PostureConfig = PostureConfig(),
          floor: FloorConfig = FloorConfig(), sim: SimConfig = SimConfig()) -> Infant:
    sim = resolve(sim)
    model = build_model(body, floor, sim)
    # This process's own device: MJX's default, jax.devices()[0], belongs to process 0 on a multi-host run.
    # The C engine keeps an MJX model too, for the open-loop MJX benchmark beside it.
    try:
        mjx_model = mjx.put_model(model, device=jax.local_devices()[0], impl="jax" if sim.impl == "c" else sim.impl)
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
