"""The whole configuration and the built infant: MuJoCo model, MJX model, indices, crawl state."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import jax
import mujoco
import numpy as np
from mujoco import mjx

from mjx_infant import body as body_lib
from mjx_infant import config as config_lib
from mjx_infant import touch as touch_lib
from mjx_infant.control import GaitConfig, ReflexConfig, ToneConfig
from mjx_infant.develop import AnnealConfig, RunConfig
from mjx_infant.floor import EDGES, FloorConfig
from mjx_infant.objective import ObjectiveConfig
from mjx_infant.params import ParamsConfig
from mjx_infant.rollout import EpisodeConfig
from mjx_infant.schedule import ScheduleConfig


@dataclass(frozen=True)
class Config:
    body: body_lib.BodyConfig = body_lib.BodyConfig()
    posture: body_lib.PostureConfig = body_lib.PostureConfig()
    floor: FloorConfig = FloorConfig()
    sim: body_lib.SimConfig = body_lib.SimConfig()
    params: ParamsConfig = ParamsConfig()
    gait: GaitConfig = GaitConfig()
    reflex: ReflexConfig = ReflexConfig()
    tones: ToneConfig = ToneConfig()
    episode: EpisodeConfig = EpisodeConfig()
    objective: ObjectiveConfig = ObjectiveConfig()
    schedule: ScheduleConfig = ScheduleConfig()
    anneal: AnnealConfig = AnnealConfig()
    run: RunConfig = RunConfig()


def load(path: str | Path | None = None, overrides: list[str] = ()) -> Config:
    """A Config from a YAML file (None: the defaults) and `key=value` overrides."""
    return config_lib.load(Config, path, overrides)


@dataclass(frozen=True)
class Infant:
    config: Config
    model: mujoco.MjModel
    mjx_model: mjx.Model
    idx: body_lib.Indices
    touch: touch_lib.Touch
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


def build(config: Config = Config()) -> Infant:
    model = body_lib.build_model(config.body, config.floor, config.sim)
    # This process's own device: MJX's default, jax.devices()[0], belongs to process 0 on a multi-host run.
    try:
        mjx_model = mjx.put_model(model, device=jax.local_devices()[0], impl=config.sim.impl)
    except (ImportError, RuntimeError, ValueError) as e:
        hint = ' (install the extra: pip install -e ".[warp]")' if config.sim.impl == "warp" else ""
        raise config_lib.ConfigError(f"sim.impl={config.sim.impl!r} cannot run here: {e}{hint}") from e
    idx = body_lib.indices(model)
    return Infant(config=config, model=model, mjx_model=mjx_model, idx=idx,
                  touch=touch_lib.make(model, mjx_model, idx),
                  qpos0=body_lib.crawl_qpos(model, config.body, config.posture))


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
