"""Developmental annealing as pure functions: `make_run(infant, config)` gives `init(knobs)` and
`chunk(state, knobs)`, a `lax.scan` over SA iterations that evaluates the whole population with one
`vmap(rollout)` per iteration, under the stage schedule.

What is static and what is data. `make_run` bakes in only what fixes shapes and structure: the
body, the episode, the population size and mode, the parameter space and the schedule's length.
Every other number of the config reaches the program as `Knobs`, a PyTree of arrays built by
`knobs(config, space)`: the seed, the annealer's settings, the objective's scales and weight, the
gait, reflex and tones numbers, the whole stage schedule as a per-iteration table, and the start
point. So one compiled program serves every config that differs only in `NUMERIC` keys, and a
sweep runs many of them at once by `vmap` over stacked knobs (`static_signature` says which
configs can share a program).

Each chain keeps the objective *terms* of its current and best points, not only their costs (as
the annealer's `aux`, which travels with the points through acceptance and replica exchange): at
every iteration both costs are recomputed from the stored terms under that iteration's weights
(`Annealer.recost`) before the Metropolis test, so a change of alpha/beta between stages never
compares costs measured under two objectives.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjx_infant import anneal, config as config_lib, control, objective, params as params_lib, rollout
from mjx_infant import schedule as schedule_lib
from mjx_infant.config import ConfigError, param


@dataclass(frozen=True)
class AnnealConfig:
    population: int = param(64, lo=1, doc="SA chains (or walkers, or tempering rungs)")
    mode: str = param("chains", choices=("chains", "walkers", "tempering"))
    seed: int = param(0, lo=0)
    t0: float = param(1.0, lo=0, lo_open=True, doc="initial temperature (in units of U)")
    cooling: float = param(0.99, lo=0, lo_open=True, hi=1.0, doc="geometric cooling per iteration")
    t_min: float = param(1e-3, lo=0, lo_open=True)
    sigma0: float = param(0.08, lo=0, lo_open=True, hi=1.0, doc="initial proposal std (unit coordinates)")
    sigma_min: float = param(0.005, lo=0, lo_open=True, hi=1.0)
    sigma_max: float = param(0.3, lo=0, lo_open=True, hi=1.0)
    target_accept: float = param(0.3, lo=0.01, hi=0.99)
    adapt_rate: float = param(0.05, lo=0.0, hi=1.0, doc="step-size adaptation rate (0: fixed)")
    reheat: float = param(3.0, lo=1.0, doc="temperature factor at each stage change (1: none)")
    ladder_ratio: float = param(1.5, lo=1.0, doc="tempering: temperature ratio between rungs")
    initial: str = param("", doc="params JSON to start every chain from ('': the middle of the bounds)")
    init_spread: float = param(0.0, lo=0.0, hi=1.0, doc="std of the chains' start around it (unit coords)")

    def check(self):
        if not self.sigma_min <= self.sigma0 <= self.sigma_max:
            raise ConfigError(f"sigma0 {self.sigma0} must lie in [sigma_min {self.sigma_min}, sigma_max {self.sigma_max}]")


@dataclass(frozen=True)
class RunConfig:
    chunk: int = param(5, lo=1, doc="SA iterations per jitted lax.scan chunk")
    checkpoint_every: int = param(10, lo=1, doc="iterations between checkpoints (a multiple of chunk)")
    keep_checkpoints: int = param(3, lo=1)
    compile_cache: str = param("~/.cache/mjx_infant/jax", doc="jax persistent compilation cache ('': off)")


class Knobs(NamedTuple):
    """Every number of a run that may change without changing a shape, as array leaves."""

    key: jax.Array  # from anneal.seed
    sa: anneal.SAParams
    w: jax.Array  # eq. 20's alpha + beta = w
    scales: objective.Scales
    gait: control.Gait
    schedule: schedule_lib.Point  # the per-iteration table, (total, ...)
    x0: jax.Array  # (n,) unit-space start point
    init_spread: jax.Array


# The config keys that reach the program only through `Knobs` (a key names itself and everything
# under it). Configs that agree on every other key (`static_signature`) share one program.
NUMERIC = ("anneal.seed", "anneal.t0", "anneal.cooling", "anneal.t_min", "anneal.sigma0", "anneal.sigma_min",
           "anneal.sigma_max", "anneal.target_accept", "anneal.adapt_rate", "anneal.reheat", "anneal.initial",
           "anneal.init_spread", "objective", "schedule", "gait", "reflex", "tones")


def knobs(config, space: params_lib.Space) -> Knobs:
    a = config.anneal
    x0 = space.to_unit(space.load(a.initial)) if a.initial else jnp.full(space.size, 0.5)
    table = schedule_lib.make(config.schedule, space).table
    return Knobs(key=jax.random.key(a.seed), sa=sa_params(a), w=jnp.float32(config.objective.w),
                 scales=objective.scales(config.objective),
                 gait=control.gait(config.gait, config.reflex, config.tones),
                 schedule=jax.tree.map(jnp.asarray, table), x0=jnp.asarray(x0, jnp.float32),
                 init_spread=jnp.float32(a.init_spread))


def static_signature(config) -> str:
    """The part of a config that fixes the program: everything outside `NUMERIC`, plus the
    schedule's total length (the table's shape). Equal signatures can share one compiled run."""
    data = config_lib.to_dict(config)
    for key in NUMERIC:
        *path, last = key.split(".")
        node = data
        for part in path:
            node = node[part]
        node.pop(last)
    data["schedule_total"] = sum(getattr(config.schedule.stages, s).iterations for s in config.schedule.order)
    return json.dumps(data, sort_keys=True)


class Run(NamedTuple):
    """What `make_run` returns: pure functions plus the static pieces the job loop needs."""

    init: callable  # knobs -> SAState
    chunk: callable  # (SAState, knobs) -> (SAState, metrics of each iteration)
    space: params_lib.Space
    schedule: schedule_lib.Schedule
    annealer: anneal.Annealer
    steps_per_rollout: int


def sa_params(cfg: AnnealConfig) -> anneal.SAParams:
    f = jnp.float32
    return anneal.SAParams(t0=f(cfg.t0), cooling=f(cfg.cooling), t_min=f(cfg.t_min), sigma0=f(cfg.sigma0),
                           sigma_min=f(cfg.sigma_min), sigma_max=f(cfg.sigma_max),
                           target_accept=f(cfg.target_accept), adapt_rate=f(cfg.adapt_rate), reheat=f(cfg.reheat))


def make_run(infant, config, chunk_size: int, runs: int = 1) -> Run:
    """`config` is the whole `infant.Config`; only its static part is used (see `NUMERIC`): the
    numbers come in as `Knobs` (`knobs(config, run.space)` gives the config's own). `runs`: how
    many runs the caller stacks on a leading axis (a sweep group), for the backend's buffers."""
    a = config.anneal
    space = params_lib.space(config.params)
    sched = schedule_lib.make(config.schedule, space)
    run_one, _ = rollout.make_rollout(infant, space, config.episode, worlds=a.population * runs)
    # jit: traced under one mesh (job.run_group), init and chunk call it with the same types, so the
    # rollout is traced (and batched) once.
    evaluate = jax.jit(jax.vmap(run_one, in_axes=(0, 0, None)))
    annealer = anneal.Annealer(pop_size=a.population, num_dims=space.size, mode=a.mode, ladder_ratio=a.ladder_ratio)
    steps = int(round(config.episode.seconds / (infant.model.opt.timestep * config.episode.control_substeps)))
    steps *= config.episode.control_substeps

    def evaluate_at(x, it, key, point, kn: Knobs):
        g = kn.gait._replace(reflex_extensor=kn.gait.reflex_extensor * point.reflex,
                             reflex_flexor=kn.gait.reflex_flexor * point.reflex)
        keys = jax.random.split(jax.random.fold_in(key, it), a.population)
        return evaluate(jax.vmap(space.from_unit)(x), keys, g).terms

    def weights_at(point, kn: Knobs):
        return objective.weights(point.alpha_fraction, point.eye, kn.w)

    def init(kn: Knobs):
        k_start, k_sa, k_eval = jax.random.split(kn.key, 3)
        x = anneal.reflect(kn.x0 + kn.init_spread * jax.random.normal(k_start, (a.population, space.size)))
        point = schedule_lib.lookup(kn.schedule, 0)
        terms = evaluate_at(x, 0, k_eval, point, kn)
        f = objective.cost(terms, weights_at(point, kn), kn.scales)
        return annealer.init(k_sa, x, f, kn.sa, aux0=terms)

    def chunk(state: anneal.SAState, kn: Knobs):
        rollout_key = jax.random.fold_in(kn.key, 1)  # initial-state noise: fold_in(iteration)

        def step(state: anneal.SAState, _):
            it = state.iteration
            point = schedule_lib.lookup(kn.schedule, it)
            wt = weights_at(point, kn)
            state = annealer.recost(state, objective.cost(state.aux, wt, kn.scales),
                                    objective.cost(state.best_aux, wt, kn.scales))
            state, proposals = annealer.ask(state, kn.sa, point.mask)
            terms = evaluate_at(proposals, it, rollout_key, point, kn)
            f_new = objective.cost(terms, wt, kn.scales)
            state = annealer.tell(state, proposals, f_new, kn.sa, reheat=point.stage_start & (kn.sa.reheat > 1.0),
                                  aux_new=terms)
            return state, _metrics(it, point, wt, state, f_new, terms)

        return jax.lax.scan(step, state, None, length=chunk_size)

    return Run(init=init, chunk=chunk, space=space, schedule=sched, annealer=annealer, steps_per_rollout=steps)


def _metrics(it, point, wt, sa: anneal.SAState, f_new, terms):
    best = jnp.argmin(sa.best_f)
    out = {
        "iteration": it, "stage": point.stage, "alpha": wt.alpha, "beta": wt.beta, "eye_weight": wt.eye,
        "temperature": jnp.mean(sa.temperature), "sigma": jnp.mean(sa.sigma),
        "acceptance": jnp.mean(sa.accepted.astype(jnp.float32)),
        "best_U": sa.best_f[best], "best_x": sa.best_x[best], "best_chain": best,
        "U_mean": jnp.mean(f_new), "U_min": jnp.min(f_new), "U_max": jnp.max(f_new), "U_std": jnp.std(f_new),
        "current_U_mean": jnp.mean(sa.f),
    }
    for name, leaf in zip(rollout.Terms._fields, terms):
        leaf = leaf.astype(jnp.float32)
        out[f"{name}_mean"] = jnp.mean(leaf)
        out[f"{name}_min"] = jnp.min(leaf)
        out[f"{name}_max"] = jnp.max(leaf)
    for name, leaf in zip(rollout.Terms._fields, sa.best_aux):
        out[f"best_{name}"] = leaf[best]  # the population's best point's terms, in their own dtypes
    return out
