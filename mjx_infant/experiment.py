"""The experiment: the root `Config` of every section, loaded from YAML, and the few functions that
turn it into what the layers below take: the built `Infant`, the controller's and the run's knobs,
and the pure programs of a developmental run.

Static and numeric keys. `make_run` bakes into the program only what fixes shapes and structure;
the keys in `NUMERIC` reach it as array leaves (`knobs`). Configs that agree on every other key
(`static_signature`) share one compiled program, which is how a sweep group runs as one `vmap`.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant import config
from mjx_infant.config import param
from mjx_infant.control import knobs as control_knobs, params
from mjx_infant.control.knobs import ControlKnobs, CpgConfig, ReflexConfig, ToneConfig
from mjx_infant.control.params import ParamsConfig, Space
from mjx_infant.control.rollout import EpisodeConfig
from mjx_infant.errors import ConfigError
from mjx_infant.model import infant
from mjx_infant.model.body import BodyConfig, SimConfig
from mjx_infant.model.posture import PostureConfig
from mjx_infant.model.floor import FloorConfig
from mjx_infant.optim import development, objective, schedule
from mjx_infant.optim.development import AnnealConfig, Development, DevelopKnobs
from mjx_infant.optim.modes import MODES
from mjx_infant.optim.objective import ObjectiveConfig
from mjx_infant.optim.schedule import ScheduleConfig


@dataclass(frozen=True)
class RunConfig:
    chunk: int = param(5, lo=1, doc="SA iterations per jitted lax.scan chunk")
    checkpoint_every: int = param(10, lo=1, doc="iterations between checkpoints (a multiple of chunk)")
    keep_checkpoints: int = param(3, lo=1)
    max_nonfinite_iterations: int = param(3, lo=1, doc="iterations in a row with every rollout non-finite "
                                                       "after which the run fails")
    compile_cache: str = param("~/.cache/mjx_infant/jax", doc="jax persistent compilation cache ('': off)")


@dataclass(frozen=True)
class AnalysisConfig:
    """How `mjx-infant analyze` re-simulates and measures (docs/analysis.md documents each rule)."""

    seconds: float = param(12.0, lo=1.0, hi=600.0,
                           doc="re-simulation length [s], whatever the episode's: 10 cycles after the transient "
                               "at the default 1 s period, so at least 8 whole strides per limb")
    transient: float = param(2.0, lo=0.0, hi=60.0, doc="start transient dropped before any gait metric [s]")
    min_stance: float = param(0.03, lo=0.0, hi=1.0, doc="shorter contacts are grazes, dropped [s]")
    min_swing: float = param(0.03, lo=0.0, hi=1.0, doc="shorter gaps between contacts are bounces, filled [s]")
    phase_tol: float = param(0.1, lo=0.01, hi=0.25, doc="tolerance of 'together' / 'anti-phase' [cycles]")
    section_phase: float = param(0.0, lo=0.0, hi=6.2832, doc="pacemaker phase of the Poincare section [rad]")

    def check(self):
        if self.transient >= self.seconds:
            raise ConfigError(f"transient {self.transient} must be shorter than seconds {self.seconds}")


@dataclass(frozen=True)
class Config:
    RENAMED: ClassVar[dict[str, str]] = {"gait": "cpg"}  # old section name -> new (run folders keep loading)

    body: BodyConfig = BodyConfig()
    posture: PostureConfig = PostureConfig()
    floor: FloorConfig = FloorConfig()
    sim: SimConfig = SimConfig()
    params: ParamsConfig = ParamsConfig()
    cpg: CpgConfig = CpgConfig()
    reflex: ReflexConfig = ReflexConfig()
    tones: ToneConfig = ToneConfig()
    episode: EpisodeConfig = EpisodeConfig()
    objective: ObjectiveConfig = ObjectiveConfig()
    schedule: ScheduleConfig = ScheduleConfig()
    anneal: AnnealConfig = AnnealConfig()
    run: RunConfig = RunConfig()
    analysis: AnalysisConfig = AnalysisConfig()


def load(path: str | Path | None = None, overrides: list[str] = ()) -> Config:
    """A Config from a YAML file (None: the defaults) and `key=value` overrides."""
    return config.load(Config, path, overrides)


def check(cfg: Config, source: str) -> None:
    """What a develop run needs beyond each section's own bounds."""
    if cfg.run.checkpoint_every % cfg.run.chunk:
        raise ConfigError(f"'run.checkpoint_every' in {source}: {cfg.run.checkpoint_every} must be a multiple of "
                          f"run.chunk ({cfg.run.chunk})")
    if cfg.schedule.total % cfg.run.chunk:
        raise ConfigError(f"'schedule.stages.*.iterations' in {source}: the total over the stages "
                          f"({cfg.schedule.total}) must be a multiple of run.chunk ({cfg.run.chunk})")
    if cfg.anneal.initial and not Path(cfg.anneal.initial).is_file():
        raise ConfigError(f"'anneal.initial' in {source}: {cfg.anneal.initial} does not exist")
    MODES[cfg.anneal.mode].require(cfg.anneal)  # before a run folder is made
    _start_mask(cfg.anneal, space(cfg), source)


def resolve(cfg: Config) -> Config:
    """`cfg` with the engine `sim.impl=auto` picks on this host."""
    return config.replace(cfg, sim=infant.resolve(cfg.sim))


def build(cfg: Config = Config()) -> infant.Infant:
    return infant.build(cfg.body, cfg.posture, cfg.floor, cfg.sim)


def controller(cfg: Config) -> ControlKnobs:
    """The controller's numbers (cpg, reflex and tones sections) as array leaves."""
    return control_knobs.make(cfg.cpg, cfg.reflex, cfg.tones)


def space(cfg: Config) -> Space:
    return params.space(cfg.params)


# The config keys that reach the program only through `DevelopKnobs`, or not at all (`analysis`); a
# key names itself and everything under it. Configs that agree on every other key
# (`static_signature`) share one program.
NUMERIC = ("anneal.seed", "anneal.t0", "anneal.stage_accept", "anneal.stage_cooling", "anneal.final_cooling",
           "anneal.ess", "anneal.final_ess", "anneal.cool_limit", "anneal.crown_evals", "anneal.migration", "anneal.untrained", "anneal.untrained_gains", "anneal.untrained_fall_s", "anneal.sweeps", "anneal.t_min",
           "anneal.sigma0", "anneal.sigma_min", "anneal.sigma_fall_min", "anneal.sigma_max", "anneal.target_accept",
           "anneal.max_fall", "anneal.adapt_rate", "anneal.phase_step", "anneal.twist_step", "anneal.jump",
           "anneal.selection", "anneal.restart_rate", "anneal.initial", "anneal.init_spread", "anneal.random_start",
           "objective", "schedule", "cpg", "reflex", "tones", "analysis")


def knobs(cfg: Config, sp: Space) -> DevelopKnobs:
    a = cfg.anneal
    x0 = sp.to_unit(sp.load(a.initial)) if a.initial else jnp.full(sp.size, 0.5)
    table = schedule.make(cfg.schedule, sp).table
    return DevelopKnobs(key=jax.random.key(a.seed), sa=development.sa_params(a, sp),
                        stage_cooling=jnp.float32(a.stage_cooling), final_cooling=jnp.float32(a.final_cooling),
                        final_ess=jnp.float32(a.final_ess), crown_evals=jnp.float32(a.crown_evals),
                        sweeps=jnp.int32(a.sweeps),
                        w=jnp.float32(cfg.objective.w), scales=objective.scales(cfg.objective, cfg.episode.seconds),
                        control=controller(cfg),
                        schedule=jax.tree.map(jnp.asarray, table), x0=jnp.asarray(x0, jnp.float32),
                        init_spread=jnp.float32(a.init_spread), random_start=jnp.asarray(_start_mask(a, sp)),
                        untrained_random=jnp.bool_(a.untrained == "random"),
                        untrained_gains=jnp.float32(a.untrained_gains), untrained_fall_s=jnp.float32(a.untrained_fall_s))


def _start_mask(a: AnnealConfig, sp: Space, source: str = "the config") -> np.ndarray:
    try:
        return sp.group_mask(a.random_start).astype(np.float32)
    except ConfigError as e:
        raise ConfigError(f"'anneal.random_start' in {source}: {e}") from None


def static_signature(cfg: Config) -> str:
    """The part of a config that fixes the program: everything outside `NUMERIC`, plus the
    schedule's total length (the table's shape) and whether the chains' start is spread. Equal
    signatures can share one compiled run."""
    data = config.to_dict(cfg)
    for key in NUMERIC:
        *path, last = key.split(".")
        node = data
        for part in path:
            node = node[part]
        node.pop(last)
    # one start point for every chain is evaluated once: spread or not is a program's structure
    data["start_spread"] = development.spread(cfg.anneal)
    data["schedule_total"] = cfg.schedule.total
    return json.dumps(data, sort_keys=True)


def make_run(cfg: Config, body: infant.Infant | None = None, chunk: int | None = None, runs: int = 1) -> Development:
    """`development.make` on the config's static part (see `NUMERIC`); the numbers come in as
    `knobs(cfg, dev.space)`. `body`: an Infant already built from `cfg`; `chunk`: iterations per
    call (default `run.chunk`); `runs`: how many runs the caller stacks (a sweep group)."""
    sp = space(cfg)
    return development.make(build(cfg) if body is None else body, sp, cfg.episode, cfg.anneal,
                            schedule.make(cfg.schedule, sp), cfg.run.chunk if chunk is None else chunk, runs)
