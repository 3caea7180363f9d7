"""The developmental stages of section 2 as data, and iteration -> (stage, alpha, mask, ...) as pure
functions of the SA iteration (jit-friendly; alpha uses optax's joined schedules).

Stages (paper section 2, eqs. 21-23):
1. tones: the tones controller stiffens neck, trunk, hips, arms and legs, in that order (the
   stage's iterations are split into five blocks, each unfreezing one more group); intension:
   follow the command signal, alpha >> beta.
2. primitive: crawling emerges from alternating hands with the asymmetric hand reflex; phases,
   twist and arm gains tune; alpha ~ beta.
3. efficient: the legs' tones complete; fast, low-effort crawling; everything tunes; alpha << beta.
4. bipedal: raise the eyes; the eye-height term is on.
`order` lists the stages to run; reversing or shuffling it (or dropping stages) is a config change.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from mjx_infant.config import param
from mjx_infant.control.params import DEV_GROUPS, Space
from mjx_infant.errors import ConfigError

STAGES = ("tones", "primitive", "efficient", "bipedal")


@dataclass(frozen=True)
class StageConfig:
    iterations: int = param(50, lo=1)
    alpha: float = param(0.5, lo=0.0, hi=1.0, doc="alpha / w; beta = w - alpha (eq. 20)")
    eye: float = param(0.0, lo=0.0, doc="weight of the eye-height reward")
    reflex: bool = param(True, doc="hand reflex on during this stage")
    groups: tuple[str, ...] = param(("gains:neck", "gains:trunk", "gains:hips", "gains:arms", "gains:legs",
                                     "gamma", "twist"), doc="parameter groups that tune")
    sequential: bool = param(False, doc="unfreeze `groups` one after another within the stage")
    merge: bool = param(False, doc="anneal.islands: at this stage's start every island takes the states of the "
                                   "island holding the lowest standing cost, so that all members tune the "
                                   "winning pattern's gains from here on (no effect on the run's first stage)")
    refine: float = param(0.0, lo=0.0, hi=0.5,
                          doc="anneal.islands: > 0, at this stage's start the islands merge (as with merge) and "
                              "island k's legs then land c_k * refine cycles later than the winner's, c = 0, 1, -1, "
                              "2, -2, ...: the winning pattern and its neighbours, each tuning the winner's gains on "
                              "its own pattern through the stage (on the symmetrical line D moves by -100 refine "
                              "per unit of c); no effect on the run's first stage")


@dataclass(frozen=True)
class Stages:
    tones: StageConfig = StageConfig(alpha=0.9, reflex=False, sequential=True,
                                     groups=tuple(f"gains:{g}" for g in DEV_GROUPS))
    primitive: StageConfig = StageConfig(alpha=0.5, groups=("gains:arms", "gamma", "twist"))
    efficient: StageConfig = StageConfig(alpha=0.1)
    bipedal: StageConfig = StageConfig(alpha=0.1, eye=1.0)


@dataclass(frozen=True)
class ScheduleConfig:
    order: tuple[str, ...] = param(STAGES, doc="stages to run, in order")
    stages: Stages = Stages()
    ramp: int = param(10, lo=0, doc="iterations over which alpha moves to a new stage's value")

    @property
    def total(self) -> int:
        """Iterations over the stages in `order`."""
        return sum(getattr(self.stages, name).iterations for name in self.order)

    def check(self):
        if not self.order:
            raise ConfigError("order: at least one stage is needed")
        for name in self.order:
            if name not in STAGES:
                raise ConfigError(f"order: unknown stage {name!r}; stages are {list(STAGES)}")


class StageRow(NamedTuple):
    """What the schedule says at one iteration. Stacked over iterations it is the schedule's
    `table`: arrays of shape (total, ...), so every number of the schedule (stage order, lengths,
    alpha values, ramps, masks) is array data and two schedules of the same total length differ
    only in data (a sweep vmaps over them)."""

    stage: jax.Array  # index into `order`
    alpha_fraction: jax.Array
    eye: jax.Array
    reflex: jax.Array  # 1.0 on, 0.0 off
    mask: jax.Array  # (n,) 0/1 over the flat parameter vector
    stage_start: jax.Array  # bool: first iteration of a stage (the run's first included)
    stage_iteration: jax.Array  # iterations of this stage before this one
    stage_length: jax.Array  # the stage's iterations
    merge: jax.Array  # bool: a stage that merges the islands starts at this iteration (after the run's first)
    refine: jax.Array  # that stage's `refine` where one that refines starts (after the run's first), else 0


def lookup(table: StageRow, iteration) -> StageRow:
    """The row of `table` at `iteration` (clamped to the last row)."""
    i = jnp.minimum(iteration, table.stage.shape[0] - 1)
    return jax.tree.map(lambda col: jnp.asarray(col)[i], table)


@dataclass(frozen=True)
class Schedule:
    """The stage names (static) and the per-iteration table built from the config."""

    order: tuple[str, ...]
    table: StageRow  # numpy columns, (total, ...)

    @property
    def total(self) -> int:
        return int(self.table.stage.shape[0])

    def at(self, iteration) -> StageRow:
        return lookup(self.table, iteration)


def make(cfg: ScheduleConfig, space: Space) -> Schedule:
    stages = [getattr(cfg.stages, name) for name in cfg.order]
    ends = np.cumsum([st.iterations for st in stages])
    total = int(ends[-1])
    schedules, prev = [], stages[0].alpha
    for st in stages:
        schedules.append(optax.linear_schedule(prev, st.alpha, max(cfg.ramp, 1) if prev != st.alpha else 1))
        prev = st.alpha
    alpha = optax.join_schedules(schedules, [int(e) for e in ends[:-1]])
    its = np.arange(total)
    stage = np.searchsorted(ends, its, side="right")
    masks, start = np.zeros((total, space.size), np.float32), 0
    for st, end in zip(stages, ends):
        k = len(st.groups) if st.sequential else 1  # sequential: unfreeze one more group per block
        cuts = [start + round((end - start) * (j + 1) / k) for j in range(k)]
        for j, (lo, hi) in enumerate(zip([start] + cuts[:-1], cuts)):
            masks[lo:hi] = space.group_mask(st.groups[: j + 1] if st.sequential else st.groups)
        start = int(end)
    refine = np.zeros(total, np.float32)
    refine[ends[:-1]] = [st.refine for st in stages[1:]]  # a stage's start, the run's first excepted
    table = StageRow(stage=stage.astype(np.int32),
                  alpha_fraction=np.asarray(jax.vmap(alpha)(its), np.float32),
                  eye=np.asarray([st.eye for st in stages], np.float32)[stage],
                  reflex=np.asarray([float(st.reflex) for st in stages], np.float32)[stage],
                  mask=masks, stage_start=np.isin(its, np.concatenate([[0], ends[:-1]])),
                  stage_iteration=(its - np.concatenate([[0], ends[:-1]])[stage]).astype(np.int32),
                  stage_length=np.asarray([st.iterations for st in stages], np.int32)[stage],
                  merge=np.isin(its, ends[:-1][np.asarray([st.merge or st.refine > 0 for st in stages[1:]], bool)]),
                  refine=refine)
    return Schedule(order=tuple(cfg.order), table=table)
