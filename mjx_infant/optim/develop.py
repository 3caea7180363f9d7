"""Developmental annealing as pure functions: `make_run(...)` gives `init(knobs)` and
`chunk(state, knobs)`, a `lax.scan` over SA iterations that evaluates the whole population with one
`vmap(rollout)` per iteration, under the stage schedule.

What is static and what is data. `make_run` bakes in only what fixes shapes and structure: the
body, the episode, the population size and mode, the parameter space and the schedule's length.
Every other number reaches the program as `DevelopKnobs`, a PyTree of arrays (`experiment.knobs`
builds a config's own): the seed, the annealer's settings, the objective's scales and weight, the
controller's numbers, the whole stage schedule as a per-iteration table, and the start point. So
one compiled program serves every config that differs only in those numbers, and a sweep runs many
of them at once by `vmap` over stacked knobs (`experiment.static_signature` says which configs can
share a program).

Each chain keeps the objective *terms* of its current and best points, not only their costs (as
the annealer's `aux`, which travels with the points through acceptance and replica exchange): at
every iteration both costs are recomputed from the stored terms under that iteration's weights
(`Annealer.recost`) before the Metropolis test, so a change of alpha/beta between stages never
compares costs measured under two objectives.

The objective is noisy: every rollout starts from its own random initial state (the rollout key;
`evaluate_at` folds the iteration into the run's key and splits one key per member). With
`anneal.noise: paired` (the default) the current points are re-evaluated at every iteration under
the same keys as their proposals (common random numbers, see `anneal`), so each Metropolis test
compares two points under one draw of the noise: 2 rollouts per member and iteration. With
`stored` the current cost is the stored one (1 rollout per member and iteration), which a lucky
draw holds. Either way, the population's best point is re-evaluated every iteration on
`anneal.best_evals` fresh keys, and its mean and standard deviation are logged beside the stored
(single-draw, biased low) `best_U`.

`anneal.mode` may also name an evosax strategy (`es.MODES`: CMA-ES, SNES, OpenAI-ES). `es.Strategy`
has the annealer's `init / ask / tell / recost / best`, so the same step drives it under the same
schedule, masks, re-costing and re-evaluation of the best; an ES re-samples every member every
generation, so it evaluates P rollouts per iteration (plus the best's K) whatever `anneal.noise`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp

from mjx_infant.config import param
from mjx_infant.control import rollout
from mjx_infant.control.knobs import ControlKnobs
from mjx_infant.control.params import Space
from mjx_infant.control.rollout import EpisodeConfig, Terms
from mjx_infant.errors import ConfigError
from mjx_infant.model.infant import Infant
from mjx_infant.optim import anneal, es, objective, schedule


@dataclass(frozen=True)
class AnnealConfig:
    population: int = param(64, lo=1, doc="SA chains (or walkers, or tempering rungs, or an ES's samples)")
    mode: str = param("walkers", choices=anneal.MODES + tuple(es.MODES),
                      doc="the annealer's modes, or an evosax strategy (optim/es.py)")
    seed: int = param(0, lo=0)
    t0: float = param(1.0, lo=0, lo_open=True, doc="initial temperature (in units of U)")
    cooling: float = param(0.99, lo=0, lo_open=True, hi=1.0, doc="geometric cooling per iteration")
    t_min: float = param(1e-3, lo=0, lo_open=True)
    sigma0: float = param(0.08, lo=0, lo_open=True, hi=1.0, doc="initial proposal std (unit coordinates)")
    sigma_min: float = param(0.005, lo=0, lo_open=True, hi=1.0)
    sigma_max: float = param(0.3, lo=0, lo_open=True, hi=1.0)
    target_accept: float = param(0.3, lo=0.01, hi=0.99)
    adapt_rate: float = param(0.3, lo=0.0, hi=1.0, doc="step-size adaptation rate (0: fixed)")
    reheat: float = param(3.0, lo=1.0, doc="temperature factor at each stage change (1: none)")
    selection: float = param(0.0, lo=0.0, hi=100.0,
                             doc="resample the chains toward their winners after each step, with weights "
                                 "exp(-selection (U - min U) / T) (0: independent chains; chains only)")
    ess: float = param(0.5, lo=0.01, hi=0.99, doc="walkers: the effective sample size each temperature step "
                                                  "keeps, as a fraction of the population")
    ladder_ratio: float = param(1.5, lo=1.0, doc="tempering: temperature ratio between rungs")
    rungs: int = param(8, lo=1, doc="tempering: rungs per replica (the ladder spans ladder_ratio**(rungs-1))")
    noise: str = param("paired", choices=("paired", "stored"),
                       doc="paired: re-evaluate the current points under their proposals' keys; stored: not "
                           "(the annealer's modes only)")
    best_evals: int = param(4, lo=2, doc="fresh rollouts of the population's best at every iteration")
    initial: str = param("", doc="params JSON to start every chain from ('': the middle of the bounds)")
    init_spread: float = param(0.0, lo=0.0, hi=1.0, doc="std of the chains' start around it (unit coords; "
                                                        "the annealer's modes only)")
    random_start: tuple[str, ...] = param((), doc="parameter groups (as in schedule.stages.*.groups) whose start "
                                          "each chain draws uniformly over their bounds (the annealer's modes only)")

    def check(self):
        if not self.sigma_min <= self.sigma0 <= self.sigma_max:
            raise ConfigError(f"sigma0 {self.sigma0} must lie in [sigma_min {self.sigma_min}, sigma_max {self.sigma_max}]")
        if self.mode in ("walkers", "tempering") and self.selection > 0:
            why = ("the walkers resample by their temperature steps" if self.mode == "walkers" else
                   "the ladder moves states by replica exchange, not by resampling")
            raise ConfigError(f"anneal.selection {self.selection} must be 0 with anneal.mode {self.mode} ({why}); "
                              "selection is for anneal.mode chains")
        if not (self.rungs - 1) * math.log(self.ladder_ratio) < math.log(1e30):
            raise ConfigError(f"anneal.ladder_ratio {self.ladder_ratio} ** (anneal.rungs {self.rungs} - 1) must stay "
                              "below 1e30, so that no temperature overflows float32")
        if self.mode in es.MODES and self.random_start:
            raise ConfigError(f"anneal.random_start {list(self.random_start)} needs one of the annealer's modes "
                              f"{list(anneal.MODES)}; an evosax strategy starts from one mean (anneal.mode={self.mode})")
        if self.mode in es.MODES and (self.population < 2 or (self.mode == "open_es" and self.population % 2)):
            raise ConfigError(f"anneal.population {self.population}: anneal.mode={self.mode} needs at least 2"
                              f"{' and an even number' if self.mode == 'open_es' else ''}")


class DevelopKnobs(NamedTuple):
    """Every number of a run that may change without changing a shape, as array leaves."""

    key: jax.Array  # from anneal.seed
    sa: anneal.SAParams
    w: jax.Array  # eq. 20's alpha + beta = w
    scales: objective.Scales
    control: ControlKnobs
    schedule: schedule.StageRow  # the per-iteration table, (total, ...)
    x0: jax.Array  # (n,) unit-space start point
    init_spread: jax.Array
    random_start: jax.Array  # (n,) 1 where each chain's start is uniform over the box (anneal.random_start)


class Development(NamedTuple):
    """What `make_run` returns: pure functions plus the static pieces the job loop needs."""

    init: Callable  # knobs -> state (SAState, or es.ESState for an evosax mode)
    chunk: Callable  # (state, knobs) -> (state, metrics of each iteration)
    space: Space
    schedule: schedule.Schedule
    strategy: anneal.Annealer | es.Strategy
    per_member: tuple[str, ...]  # the state's fields with one entry per member (sharded over the devices)
    steps_per_rollout: int
    rollouts_per_iteration: int  # the search's (P, or 2P when paired) plus the best's K re-evaluations


def sa_params(cfg: AnnealConfig) -> anneal.SAParams:
    f = jnp.float32
    return anneal.SAParams(t0=f(cfg.t0), cooling=f(cfg.cooling), t_min=f(cfg.t_min), sigma0=f(cfg.sigma0),
                           sigma_min=f(cfg.sigma_min), sigma_max=f(cfg.sigma_max),
                           target_accept=f(cfg.target_accept), adapt_rate=f(cfg.adapt_rate), reheat=f(cfg.reheat),
                           selection=f(cfg.selection), ess=f(cfg.ess))


def make_run(infant: Infant, space: Space, episode: EpisodeConfig, a: AnnealConfig, sched: schedule.Schedule,
             chunk_size: int, runs: int = 1) -> Development:
    """The pure programs of one developmental run; its numbers come in as `DevelopKnobs`. `runs`:
    how many runs the caller stacks on a leading axis (a sweep group), for the backend's buffers."""
    annealing = a.mode in anneal.MODES
    P, K = a.population, a.best_evals
    # an ES re-samples every member every generation: no current point to re-evaluate, no start spread
    paired, spread = annealing and a.noise == "paired", annealing and (a.init_spread > 0 or bool(a.random_start))
    run_one = rollout.make_rollout(infant, space, episode, worlds=max(P * (1 + paired), K) * runs)
    # jit: traced under one mesh (jobs.develop.run_group), init and chunk call it with the same types; the inner
    # jit traces the rollout once for every batch size (P or 2P members, the best's K re-evaluations).
    evaluate = jax.jit(jax.vmap(jax.jit(run_one), in_axes=(0, 0, None)))
    if annealing:
        strategy = anneal.Annealer(pop_size=P, num_dims=space.size, mode=a.mode, ladder_ratio=a.ladder_ratio,
                                   rungs=a.rungs)
        per_member = tuple(f for f in anneal.SAState._fields if f not in ("iteration", "key"))
    else:
        strategy, per_member = es.Strategy(mode=a.mode, pop_size=P, num_dims=space.size), es.PER_MEMBER
    steps = int(round(episode.seconds / (infant.model.opt.timestep * episode.control_substeps)))
    steps *= episode.control_substeps

    def keys_at(key, it, count):  # one rollout key per member: the initial-state noise of iteration `it`
        return jax.random.split(jax.random.fold_in(key, it), count)

    def evaluate_at(x, keys, point, kn: DevelopKnobs):
        g = kn.control._replace(reflex_extensor=kn.control.reflex_extensor * point.reflex,
                                reflex_flexor=kn.control.reflex_flexor * point.reflex)
        return evaluate(jax.vmap(space.from_unit)(x), keys, g).terms

    def weights_at(point, kn: DevelopKnobs):
        return objective.weights(point.alpha_fraction, point.eye, kn.w)

    def init(kn: DevelopKnobs):
        k_start, k_sa, k_eval = jax.random.split(kn.key, 3)
        point = schedule.lookup(kn.schedule, 0)
        if spread:  # static (experiment.static_signature): spread or not is a program's structure
            x = anneal.reflect(kn.x0 + kn.init_spread * jax.random.normal(k_start, (P, space.size)))
            uniform = jax.random.uniform(jax.random.fold_in(k_start, 1), (P, space.size))
            x = jnp.where(kn.random_start > 0, uniform, x)
            terms = evaluate_at(x, keys_at(k_eval, 0, P), point, kn)
        else:  # every chain starts at x0: one draw of its cost serves all (not P copies of one point)
            x = kn.x0
            # K rollouts: the batch size of the best's re-evaluation in `chunk`, so no third batch size to compile
            terms = evaluate_at(jnp.broadcast_to(kn.x0, (K, space.size)), keys_at(k_eval, 0, K), point, kn)
            terms = jax.tree.map(lambda t: jnp.broadcast_to(t[0], (P,) + t.shape[1:]), terms)
        f = objective.cost(terms, weights_at(point, kn), kn.scales)
        return strategy.init(k_sa, x, f, kn.sa, aux0=terms)

    def chunk(state, kn: DevelopKnobs):
        rollout_key = jax.random.fold_in(kn.key, 1)  # initial-state noise: fold_in(iteration)
        check_key = jax.random.fold_in(kn.key, 2)  # the best point's re-evaluations, independent of the search

        def step(state, _):
            it = state.iteration
            point = schedule.lookup(kn.schedule, it)
            wt = weights_at(point, kn)
            state, proposals = strategy.ask(state, kn.sa, point.mask)
            keys = keys_at(rollout_key, it, P)
            if paired:  # the current points and their proposals under the same keys, in one batch
                both = evaluate_at(jnp.concatenate([state.x, proposals]), jnp.concatenate([keys, keys]), point, kn)
                state = state._replace(aux=jax.tree.map(lambda t: t[:P], both))
                terms = jax.tree.map(lambda t: t[P:], both)
            else:
                terms = evaluate_at(proposals, keys, point, kn)
            state = strategy.recost(state, objective.cost(state.aux, wt, kn.scales),
                                    objective.cost(state.best_aux, wt, kn.scales))
            f_new = objective.cost(terms, wt, kn.scales)
            state = strategy.tell(state, proposals, f_new, kn.sa, reheat=point.stage_start & (kn.sa.reheat > 1.0),
                                  aux_new=terms)
            x_best, _ = strategy.best(state)
            check = evaluate_at(jnp.broadcast_to(x_best, (K, space.size)), keys_at(check_key, it, K), point, kn)
            return state, _metrics(it, point, wt, state, f_new, terms, objective.cost(check, wt, kn.scales))

        return jax.lax.scan(step, state, None, length=chunk_size)

    return Development(init=init, chunk=chunk, space=space, schedule=sched, strategy=strategy, per_member=per_member,
                       steps_per_rollout=steps, rollouts_per_iteration=P * (1 + paired) + K)


def _metrics(it, point, wt, sa, f_new, terms, f_check):
    """One iteration's row. For an evolution strategy (`es.ESState`) `temperature` and `acceptance`
    are NaN (no Metropolis test), `sigma` is its step size, and `current_U_mean` is the last
    generation's mean U."""
    best = anneal.Annealer.best_index(sa.best_f)
    if isinstance(sa, es.ESState):
        nan = jnp.float32(jnp.nan)
        search = {"temperature": nan, "sigma": es.Strategy.step_size(sa), "acceptance": nan}
    else:
        search = {"temperature": jnp.mean(sa.temperature), "sigma": jnp.mean(sa.sigma),
                  "acceptance": jnp.mean(sa.accepted.astype(jnp.float32))}
    out = {
        "iteration": it, "stage": point.stage, "alpha": wt.alpha, "beta": wt.beta, "eye_weight": wt.eye, **search,
        "best_U": sa.best_f[best], "best_x": sa.best_x[best], "best_chain": best,
        # the best point's U on fresh keys: unbiased, unlike best_U (the lowest of many noisy draws)
        "best_U_mean": jnp.mean(f_check), "best_U_std": jnp.std(f_check, ddof=1),
        "U_mean": jnp.mean(f_new), "U_min": jnp.min(f_new), "U_max": jnp.max(f_new), "U_std": jnp.std(f_new),
        "current_U_mean": jnp.mean(sa.f),
    }
    for name, leaf in zip(Terms._fields, terms):
        leaf = leaf.astype(jnp.float32)
        out[f"{name}_mean"] = jnp.mean(leaf)
        out[f"{name}_min"] = jnp.min(leaf)
        out[f"{name}_max"] = jnp.max(leaf)
    for name, leaf in zip(Terms._fields, sa.best_aux):
        out[f"best_{name}"] = leaf[best]  # the population's best point's terms, in their own dtypes
    return out
