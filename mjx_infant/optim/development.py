"""Developmental annealing as pure functions: `make(...)` gives `init(knobs)` and `chunk(state, knobs)`,
a `lax.scan` over iterations that evaluates the whole population and the race for the run's best
with one `vmap(rollout)` per iteration (one engine call for every control step) under the stage
schedule, for the strategy `anneal.mode` names (`modes.MODES`).

`make` bakes in only what fixes shapes and structure; every other number arrives as
`DevelopKnobs`, so one compiled program serves every config that differs only in those numbers
(`experiment.static_signature`). docs/annealing.md describes the protocol: re-costing from stored
terms, each stage's fresh start, the paired noise and the race for the run's best.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import PartitionSpec

from mjx_infant.config import param
from mjx_infant.control import rollout
from mjx_infant.control.knobs import ControlKnobs
from mjx_infant.control.params import DEV_GROUPS, Space
from mjx_infant.control.rollout import EpisodeConfig, Terms
from mjx_infant.model.infant import Infant
from mjx_infant.optim import anneal, islands, objective, racing, schedule
from mjx_infant.optim.modes import MODES
from mjx_infant.optim.strategy import Found, State, Step, Strategy, best_index


@dataclass(frozen=True)
class AnnealConfig:
    population: int = param(64, lo=2, doc="SA chains (or walkers, or tempering rungs, or an ES's samples); every mode compares members")
    mode: str = param("walkers", choices=tuple(MODES), doc="the annealer's modes, or an evosax strategy (optim/es.py)")
    seed: int = param(0, lo=0)
    t0: float = param(1.0, lo=0, lo_open=True, doc="temperature where a stage's start finds no uphill move "
                                                   "to set it from (in units of U)")
    stage_accept: float = param(0.5, lo=0.0, lo_open=True, hi=0.99,
                                doc="a stage starts at the T that accepts its median uphill move with this "
                                    "probability (moves that fall left out)")
    stage_cooling: float = param(0.1, lo=0.0, lo_open=True, hi=1.0,
                                 doc="the floor of T in every stage but the last, over T at the stage's start "
                                     "(a developmental stage ends there, so that it hands the next stage a "
                                     "population still spread over its basin)")
    final_cooling: float = param(1e-4, lo=0.0, lo_open=True, hi=1.0,
                                 doc="the last stage cools at least geometrically to this share of its start T, "
                                     "and on where final_ess allows, down to t_min (it converges)")
    ess: float = param(0.9, lo=0.0, hi=0.99,
                       doc="in every stage but the last, a temperature step cools as far as keeps this share of "
                           "the resampling weights' effective sample size (adaptive annealing), and at least "
                           "geometrically to the stage's floor by its end; 0: geometric only")
    final_ess: float = param(0.2, lo=0.0, hi=0.99,
                             doc="the same in the last stage, which converges: each temperature step selects "
                                 "about this share of the walkers (0: geometric only)")
    cool_limit: float = param(0.5, lo=0.0, hi=1.0,
                              doc="the ESS rule lowers T by at most this factor per temperature step (members "
                                  "tied at the lowest cost would otherwise let it drop T to the floor at once)")
    sweeps: int = param(1, lo=1, doc="Metropolis iterations per temperature step (walkers resample at each step)")
    t_min: float = param(1e-5, lo=0, lo_open=True, doc="temperature floor (the stages' own floor is stage_cooling)")
    sigma0: float = param(0.08, lo=0, lo_open=True, hi=1.0, doc="initial proposal std (unit coordinates)")
    sigma_min: float = param(0.002, lo=0, lo_open=True, hi=1.0, doc="the step floor of the acceptance's rule")
    sigma_fall_min: float = param(0.0002, lo=0, lo_open=True, hi=1.0,
                                  doc="the step floor while more than max_fall of the steps fall (a grown crawl "
                                      "can be knife-edged at sigma_min)")
    sigma_max: float = param(0.15, lo=0, lo_open=True, hi=1.0)
    target_accept: float = param(0.3, lo=0.01, hi=0.99)
    max_fall: float = param(0.3, lo=0.0, hi=1.0, doc="the step size shrinks while more than this share of the "
                                                     "proposals from standing points fall (1: off)")
    adapt_rate: float = param(0.3, lo=0.0, hi=1.0, doc="step-size adaptation rate (0: fixed)")
    phase_step: float = param(0.5, lo=0.0, lo_open=True, hi=10.0,
                              doc="the phases' step over the gains' (a phase's unit is one cycle)")
    twist_step: float = param(1.0, lo=0.0, lo_open=True, hi=10.0, doc="the twist amplitude's step over the gains'")
    jump: float = param(0.05, lo=0.0, hi=1.0, doc="probability that a proposal shifts a pair of limbs' phases by "
                                                  "half a cycle (the moves between gaits; annealer modes)")
    selection: float = param(0.0, lo=0.0, hi=100.0,
                             doc="resample the chains toward their winners after each step, with weights "
                                 "exp(-selection (U - min U) / T) (0: independent chains; chains only)")
    restart_rate: float = param(0.2, lo=0.0, lo_open=True, hi=1.0,
                                doc="chains: probability per iteration that a chain whose current point fell "
                                    "restarts from a standing chain's state")
    ladder_ratio: float = param(1.5, lo=1.0, doc="tempering: temperature ratio between rungs")
    rungs: int = param(8, lo=1, doc="tempering: rungs per replica (the ladder spans ladder_ratio**(rungs-1))")
    noise: str = param("paired", choices=("paired", "stored"),
                       doc="paired: re-evaluate the current points under their proposals' keys; stored: not "
                           "(the annealer's modes only)")
    best_evals: int = param(4, lo=2, doc="fresh rollouts of the challenger and of the champion at every "
                                         "iteration, on the same keys (racing: 2 x best_evals rollouts)")
    crown_evals: int = param(8, lo=1, doc="fresh rollouts a challenger needs, ahead of the champion in every "
                                          "round it is raced, before it is crowned (best_evals or fewer: one round)")
    initial: str = param("", doc="params JSON to start every chain from ('': the middle of the bounds)")
    init_spread: float = param(0.0, lo=0.0, hi=1.0, doc="std of the chains' start around it (unit coords; "
                                                        "the annealer's modes only)")
    random_start: tuple[str, ...] = param((), doc="parameter groups (as in schedule.stages.*.groups) whose start "
                                          "each chain draws uniformly over their bounds (the annealer's modes only)")
    islands: tuple[str, ...] = param((), doc="phase patterns the members are split over, one island each (start, "
                                     "pronk, bound, pace, trot, ls_walk, ds_walk, or d<D>: the symmetrical gait at "
                                     "diagonality D %; optim/islands.py); (): one population (walkers and chains)")
    migration: float = param(0.0, lo=0.0, hi=1.0,
                             doc="islands: > 0, at every stage's start after the first the worst member of "
                                 "every island but the best takes the best island's best gains, keeping its "
                                 "own phases (0: off)")
    untrained: str = param("given", choices=("given", "random"),
                           doc="given: start from anneal.initial; random: each seed draws its own untrained start "
                               "(phases uniform, gains in the top untrained_gains of their bounds), redrawn "
                               "until it falls within untrained_fall_s")
    untrained_gains: float = param(0.5, lo=0.0, lo_open=True, hi=1.0,
                                   doc="random untrained start: the gains' share of their (log) bounds, from the top")
    untrained_fall_s: float = param(2.0, lo=0.0, lo_open=True,
                                    doc="random untrained start: it must fall within this many seconds")

    def check(self):
        MODES[self.mode].check(self)
        islands.check(self.islands)


class DevelopKnobs(NamedTuple):
    """Every number of a run that may change without changing a shape, as array leaves."""

    key: jax.Array  # from anneal.seed
    sa: anneal.SAParams
    stage_cooling: jax.Array
    final_cooling: jax.Array
    final_ess: jax.Array
    crown_evals: jax.Array
    sweeps: jax.Array
    w: jax.Array  # eq. 20's alpha + beta = w
    scales: objective.Scales
    control: ControlKnobs
    schedule: schedule.StageRow  # the per-iteration table, (total, ...)
    x0: jax.Array  # (n,) unit-space start point
    init_spread: jax.Array
    random_start: jax.Array  # (n,) 1 where each chain's start is uniform over the box (anneal.random_start)
    untrained_random: jax.Array  # () bool: anneal.untrained is random
    untrained_gains: jax.Array
    untrained_fall_s: jax.Array


class RunState(NamedTuple):
    """The develop program's state: the optimiser's, the race for the run's best, and the start."""

    search: State
    race: racing.Race
    start: jax.Array  # (n,) the untrained start (anneal.initial, or the seed's own draw)

    @property
    def iteration(self) -> jax.Array:
        return self.search.iteration


class Development(NamedTuple):
    """What `make` returns: pure functions plus the static pieces the job loop needs."""

    init: Callable  # knobs -> RunState
    chunk: Callable  # (state, knobs) -> (state, metrics of each iteration)
    space: Space
    schedule: schedule.Schedule
    strategy: Strategy  # its `per_member` fields are sharded over the devices
    steps_per_rollout: int
    rollouts_per_iteration: int  # the search's (P, or 2P when paired) plus the race's 2K


def sa_params(cfg: AnnealConfig, sp: Space | None = None) -> anneal.SAParams:
    """The annealer's settings of `cfg`; without a parameter space (a test function) every
    coordinate takes the same step."""
    f = jnp.float32
    scale = np.ones(sp.size if sp else 1, np.float32)
    if sp:
        groups = _groups(sp)
        scale[groups["phases"]] = cfg.phase_step
        scale[groups["twist"]] = cfg.twist_step
    return anneal.SAParams(t0=f(cfg.t0), cooling=f(1.0), t_min=f(cfg.t_min), sigma0=f(cfg.sigma0),
                           sigma_min=f(cfg.sigma_min), sigma_max=f(cfg.sigma_max),
                           target_accept=f(cfg.target_accept), adapt_rate=f(cfg.adapt_rate),
                           stage_accept=f(cfg.stage_accept), max_fall=f(cfg.max_fall),
                           sigma_fall_min=f(cfg.sigma_fall_min), selection=f(cfg.selection),
                           restart_rate=f(cfg.restart_rate), step_scale=jnp.asarray(scale), jump=f(cfg.jump),
                           ess=f(cfg.ess), cool_limit=f(cfg.cool_limit), migration=f(cfg.migration))


def spread(a: AnnealConfig) -> bool:
    """Whether the members start at points of their own (each evaluated), not all at one: a
    program's structure (`experiment.static_signature`)."""
    return MODES[a.mode].has_current and (a.init_spread > 0 or bool(a.random_start) or bool(a.islands))


def is_paired(a: AnnealConfig) -> bool:
    """Whether the current points are re-evaluated beside their proposals (`anneal.noise: paired`):
    an ES samples afresh and has none."""
    return MODES[a.mode].has_current and a.noise == "paired"


def rollouts_per_iteration(a: AnnealConfig) -> int:
    """The rollouts one iteration spends: the search's P (2P paired) and the race's 2K."""
    return a.population * (1 + is_paired(a)) + 2 * a.best_evals


def _groups(sp: Space) -> dict[str, np.ndarray]:
    """The parameter groups the metrics report on: every gain, the phases, the twist."""
    gains = sp.group_mask(tuple(f"gains:{g}" for g in DEV_GROUPS)) > 0
    return {"gains": gains, "phases": sp.group_mask(("gamma",)) > 0, "twist": sp.group_mask(("twist",)) > 0}


def moved(x: jax.Array, x0: jax.Array, sp: Space) -> dict[str, jax.Array]:
    """How far a point has moved from the start, per group: the largest change of a gain in
    unit coordinates (a share of its bounds' log-span); the largest change of a phase *relative
    to the left arm's* (limbs and torso), in cycles, wrapped to [0, 0.5] (a common shift of all
    phases moves no gait); the twist amplitude's change in radians."""
    g = _groups(sp)
    phases = np.flatnonzero(g["phases"])
    rel = lambda u: u[phases[1:]] - u[phases[0]]  # noqa: E731
    d = jnp.mod(rel(x) - rel(x0), 1.0)
    lo, hi = sp.config.twist_bounds
    return {"gains": jnp.max(jnp.abs(x - x0)[np.flatnonzero(g["gains"])]),
            "phases": jnp.max(jnp.minimum(d, 1.0 - d)),
            "twist": jnp.abs(x - x0)[np.flatnonzero(g["twist"])[0]] * (hi - lo)}


def make(infant: Infant, space: Space, episode: EpisodeConfig, a: AnnealConfig, sched: schedule.Schedule,
         chunk_size: int, runs: int = 1) -> Development:
    """The pure programs of one developmental run; its numbers come in as `DevelopKnobs`. `runs`:
    how many runs the caller stacks on a leading axis (a sweep group), for the backend's buffers."""
    strategy = MODES[a.mode].build(a, space)
    P, K = a.population, a.best_evals
    paired = is_paired(a)
    spread_out = spread(a)
    run_one = rollout.make_rollout(infant, space, episode, worlds=rollouts_per_iteration(a) * runs)
    # jit: traced under one mesh (jobs.develop.run_group), init and chunk call it with the same types; the inner
    # jit traces the rollout once for every batch size (an iteration's, the start's P members and 2K race keys).
    evaluate = _per_device(jax.jit(jax.vmap(jax.jit(run_one), in_axes=(0, 0, None))), infant.engine == "c")
    steps = rollout.control_steps(infant, episode) * episode.control_substeps
    groups = _groups(space)

    def keys_at(key, it, count):  # one rollout key per member: the initial-state noise of iteration `it`
        return jax.random.split(jax.random.fold_in(key, it), count)

    def evaluate_at(x, keys, point, kn: DevelopKnobs):
        g = kn.control._replace(reflex_extensor=kn.control.reflex_extensor * point.reflex,
                                reflex_flexor=kn.control.reflex_flexor * point.reflex)
        return evaluate(jax.vmap(space.from_unit)(x), keys, g).terms

    def weights_at(point, kn: DevelopKnobs):
        return objective.weights(point.alpha_fraction, point.eye, kn.w)

    def evaluate_parts(parts, point, kn: DevelopKnobs) -> list[Terms]:
        """Each (points, keys) part's terms, every part in one batch: an engine call for all of them
        at each control step, whose fixed cost on MuJoCo C outweighs a few more simulations."""
        terms = evaluate_at(jnp.concatenate([x for x, _ in parts]), jnp.concatenate([k for _, k in parts]), point, kn)
        ends = np.cumsum([0] + [x.shape[0] for x, _ in parts])
        return [jax.tree.map(lambda t, a=a, b=b: t[a:b], terms) for a, b in zip(ends[:-1], ends[1:])]

    def race_parts(x_a, x_b, key, it):  # both points on the same K fresh keys
        keys = keys_at(key, it, K)
        return [(jnp.broadcast_to(x_a, (K, space.size)), keys), (jnp.broadcast_to(x_b, (K, space.size)), keys)]

    def untrained(key, point, kn: DevelopKnobs):
        """The seed's own untrained start: phases uniform, gains in the top `untrained_gains` of
        their bounds, the twist the given start's; P candidates a draw, each simulated once, until a
        draw's soonest fall comes within `untrained_fall_s` (at most 8 draws): the soonest to fall."""
        def draw(k):
            u = jax.random.uniform(k, (P, space.size))
            x = jnp.where(groups["gains"], 1.0 - kn.untrained_gains * u, u)
            x = jnp.where(groups["twist"], kn.x0, x)
            terms = evaluate_at(x, keys_at(k, 0, P), point, kn)
            soon = jnp.where(terms.fell, terms.fall_time, jnp.inf)
            return x, soon

        def body(carry):
            i, best, soonest = carry
            x, soon = draw(jax.random.fold_in(key, i))
            j = jnp.argmin(soon)
            better = soon[j] < soonest
            return i + 1, jnp.where(better, x[j], best), jnp.where(better, soon[j], soonest)

        def going(carry):
            i, _, soonest = carry
            return (i < 8) & ~(soonest <= kn.untrained_fall_s)

        _, x0, _ = jax.lax.while_loop(going, body, (0, kn.x0, jnp.asarray(jnp.inf, jnp.float32)))
        return x0

    def init(kn: DevelopKnobs):
        k_start, k_sa, k_eval = jax.random.split(kn.key, 3)
        point = schedule.lookup(kn.schedule, 0)
        # a number, not a program's structure, so that a study's arms from either start run as one program
        x0 = jax.lax.cond(kn.untrained_random, lambda: untrained(jax.random.fold_in(k_start, 2), point, kn),
                          lambda: kn.x0)
        # the start point on the race's 2K keys: its first record as the champion
        start_a, start_b = evaluate_parts(race_parts(x0, x0, k_eval, 0), point, kn)
        start = jax.tree.map(lambda u, v: jnp.concatenate([u, v]), start_a, start_b)
        race = racing.init(x0, start, P)
        if spread_out:  # static (experiment.static_signature): spread or not is a program's structure
            x = anneal.reflect(x0 + kn.init_spread * jax.random.normal(k_start, (P, space.size)))
            uniform = jax.random.uniform(jax.random.fold_in(k_start, 1), (P, space.size))
            x = islands.seed(jnp.where(kn.random_start > 0, uniform, x), space, a.islands)
            terms = evaluate_at(x, keys_at(k_eval, 1, P), point, kn)
        else:  # every chain starts at x0: one draw of its cost serves all (not P copies of one point)
            x = x0
            terms = jax.tree.map(lambda t: jnp.broadcast_to(t[0], (P,) + t.shape[1:]), start)
        f = objective.guided(terms, weights_at(point, kn), kn.scales)
        return RunState(search=strategy.init(k_sa, x, f, kn.sa, aux0=terms), race=race, start=x0)

    def chunk(state: RunState, kn: DevelopKnobs):
        rollout_key = jax.random.fold_in(kn.key, 1)  # initial-state noise: fold_in(iteration)
        race_key = jax.random.fold_in(kn.key, 2)  # the race's rollouts, independent of the search

        def step(run: RunState, _):
            sa, race, x0 = run
            it = sa.iteration
            point = schedule.lookup(kn.schedule, it)
            wt = weights_at(point, kn)
            sa_params, floor = cooling_at(kn, point)
            cool = jnp.mod(point.stage_iteration + 1, kn.sweeps) == 0
            at = Step(mask=point.mask, restart=point.stage_start, cool=cool, floor=floor, merge=point.merge,
                      refine=point.refine)
            sa, proposals = strategy.ask(sa, sa_params, at)
            keys = keys_at(rollout_key, it, P)
            # the race rides in the search's batch, so its challenger is the one the bests before this
            # iteration's name: a best is raced from the iteration after it is found
            index, challenger = racing.challenger(race, sa.best_x, sa.best_f)
            race_in = race_parts(challenger, race.point, race_key, it)
            if paired:  # the current points and their proposals under the same keys
                current, terms, t_challenger, t_champion = evaluate_parts(
                    [(sa.x, keys), (proposals, keys), *race_in], point, kn)
                sa = sa._replace(aux=current)
            else:
                terms, t_challenger, t_champion = evaluate_parts([(proposals, keys), *race_in], point, kn)
            # the search ranks by its guided cost (objective.guided), the race and every report by U
            sa = strategy.recost(sa, objective.guided(sa.aux, wt, kn.scales),
                                 objective.guided(sa.best_aux, wt, kn.scales),
                                 restart=point.stage_start)  # an annealer's bests are the stage's; the race's the run's
            f_new = objective.guided(terms, wt, kn.scales)
            valid = ~terms.fell & ~terms.nonfinite
            standing = ~sa.aux.fell & ~sa.aux.nonfinite  # the current points' terms: fresh (paired) or stored
            # a stage's temperature from the relief of its moves: U without the fall and blow-up penalties
            def bare(t):
                return objective.cost(t._replace(fell=jnp.zeros_like(t.fell), nonfinite=jnp.zeros_like(t.nonfinite)),
                                      wt, kn.scales)

            df = bare(terms) - bare(sa.aux)
            sa = strategy.tell(sa, proposals, Found(f=f_new, aux=terms, valid=valid, standing=standing, df=df),
                               sa_params, at)
            coef = objective.coefficients(wt, kn.scales)
            race = racing.update(race, index, challenger, t_challenger, t_champion, coef, point.stage, it,
                                 kn.crown_evals)
            row = _metrics(it, point, wt, strategy.metrics(sa, sa_params, groups), sa,
                           objective.cost(terms, wt, kn.scales), terms, race, coef, x0, space)
            return RunState(sa, race, x0), row

        return jax.lax.scan(step, state, None, length=chunk_size)

    return Development(init=init, chunk=chunk, space=space, schedule=sched, strategy=strategy,
                       steps_per_rollout=steps, rollouts_per_iteration=rollouts_per_iteration(a))


def cooling_at(kn: DevelopKnobs, point: schedule.StageRow) -> tuple[anneal.SAParams, jax.Array]:
    """(the annealer's settings, the floor of T over the stage's start T) at one iteration. A stage
    cools at least geometrically in its temperature steps, one every `sweeps` iterations, to
    `stage_cooling` of its start, its floor, keeping `ess` of the walkers' ESS: it hands the next
    stage a spread population. The last stage converges: geometrically to `final_cooling` and on,
    as far as the strong selection of `final_ess` takes it, with no floor but `t_min`."""
    last = point.stage == kn.schedule.stage[-1]
    n_steps = jnp.maximum(point.stage_length // kn.sweeps, 1).astype(jnp.float32)
    target = jnp.where(last, kn.final_cooling, kn.stage_cooling)
    params = kn.sa._replace(cooling=target ** (1.0 / n_steps), ess=jnp.where(last, kn.final_ess, kn.sa.ess))
    return params, jnp.where(last, 0.0, kn.stage_cooling)


def _per_device(evaluate: Callable, split: bool) -> Callable:
    """`evaluate(params, keys, knobs)` with each device's share of the members in a call of its own
    where `split` (the MuJoCo C engine): XLA runs a callback under automatic sharding once, on the
    first device, with the whole population, so one host would step every simulation of a run over
    several. Unchanged where the mesh (traced under `jax.set_mesh`) is one device or does not
    divide the batch."""
    if not split:
        return evaluate

    def call(params, keys, kn):
        mesh = jax.sharding.get_abstract_mesh()
        if mesh.empty or mesh.size == 1 or keys.shape[0] % mesh.size:
            return evaluate(params, keys, kn)
        member, whole = PartitionSpec(mesh.axis_names), PartitionSpec()
        return jax.shard_map(evaluate, in_specs=(member, member, whole), out_specs=member,
                             check_vma=False)(params, keys, kn)
    return call


def _metrics(it, point, wt, search, sa, u_new, terms, race, coef, x0, space):
    """One iteration's row: the strategy's `search` metrics among the rest. `best_*` is the race's
    champion (means over its fresh rollouts); `draw_best_*` the population's lowest single draw;
    `current_U_mean` the current points' (an ES: the last generation's) mean cost, the search's own
    (`objective.guided`: U where `objective.fall_slope` is 0)."""
    draw = best_index(sa.best_f)
    mean, std = racing.stats(race, coef)
    out = {
        "iteration": it, "stage": point.stage, "alpha": wt.alpha, "beta": wt.beta, "eye_weight": wt.eye, **search,
        "best_U_mean": mean, "best_U_std": std, "best_count": race.count, "best_stage": race.stage,
        "best_crowned": race.crowned, "best_x": race.point,
        **{f"moved_{g}": v for g, v in moved(race.point, x0, space).items()},
        "draw_best_U": sa.best_f[draw], "draw_best_chain": draw,
        "U_mean": jnp.mean(u_new), "U_min": jnp.min(u_new), "U_max": jnp.max(u_new), "U_std": jnp.std(u_new),
        "current_U_mean": jnp.nanmean(jnp.where(jnp.isfinite(sa.f), sa.f, jnp.nan)),  # the known costs
    }
    for name, leaf in zip(Terms._fields, terms):
        leaf = leaf.astype(jnp.float32)
        out[f"{name}_mean"] = jnp.mean(leaf)
        out[f"{name}_min"] = jnp.min(leaf)
        out[f"{name}_max"] = jnp.max(leaf)
    for name, leaf in zip(Terms._fields, racing.mean_terms(race)):
        out[f"best_{name}"] = leaf  # the champion's mean terms (fell, nonfinite: shares of its rollouts)
    return out
