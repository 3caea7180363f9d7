"""Simulated annealing on the normalised box [0, 1]^n: `Annealer`, the machinery its modes share
(`walkers`, `chains`, `tempering`, one file each), as pure, jittable `init / ask / tell`.

    state = annealer.init(key, x0, f0, params)            # f0 = cost(x0), from the caller
    for it in range(iterations):
        step = Step(mask=mask, restart=it == 0)
        state, x_new = annealer.ask(state, params, step)  # (P, n) proposals in [0, 1]^n
        state = annealer.tell(state, x_new, cost(x_new), params, step)

A mode says how the members share their step-size signal, which temperature each runs at, and
how states move between members after the Metropolis test (resampling, replica exchange).
`islands` splits the members into that many equal islands, which share nothing but the stage's
start temperature: each resamples, restarts and cools within itself, so an island seeded on
another phase pattern tunes its own gains there instead of being resampled away while it is
still worse (`optim/islands.py`). docs/annealing.md derives the proposals, the acceptance, the
stage temperature, the cooling, the step-size control and the noise protocol.
"""
from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from mjx_infant.control.params import Space
from mjx_infant.errors import ConfigError
from mjx_infant.optim.strategy import Found, Step, Strategy, found, select


class SAParams(NamedTuple):
    """Tunable settings; every leaf is an array, so a sweep may vmap over any of them."""

    t0: jax.Array  # temperature before the first restart (base temperature of the ladder in "tempering")
    cooling: jax.Array  # geometric cooling factor of a `cool` step, e.g. 0.995
    t_min: jax.Array  # temperature floor
    sigma0: jax.Array  # initial proposal std, in unit-box coordinates (times step_scale)
    sigma_min: jax.Array  # step-size bounds of the adaptation
    sigma_max: jax.Array
    target_accept: jax.Array  # acceptance rate the step size adapts toward, e.g. 0.3
    adapt_rate: jax.Array  # step-size adaptation rate; 0 keeps sigma fixed
    stage_accept: jax.Array = 0.5  # a restart's T accepts the median uphill move with this probability
    max_fall: jax.Array = 1.0  # the step size shrinks while more steps than this from standing points fall
    sigma_fall_min: jax.Array = 1e-5  # the floor of that shrink (sigma_min bounds the acceptance's)
    selection: jax.Array = 0.0  # "chains": strength of the resampling after each Metropolis step; 0: none
    restart_rate: jax.Array = 0.2  # "chains": probability per iteration that a chain whose point fell restarts
    step_scale: jax.Array = 1.0  # () or (n,): each coordinate's step, relative to sigma
    jump: jax.Array = 0.0  # probability that a proposal is a gait-transition move (`Annealer.jumps`)
    ess: jax.Array = 0.0  # a temperature step may cool faster than `cooling`, as far as keeps this share of
    # the resampling weights' effective sample size (`ess_cooling`); 0: geometric only
    cool_limit: jax.Array = 0.0  # the ESS rule lowers T by at most this factor per step (0: no limit)
    migration: jax.Array = 0.0  # islands: > 0, at a stage's start the worst member of every other island
    # takes the best island's best gains, keeping its own phases (`Annealer._share_gains`)


class SAState(NamedTuple):
    x: jax.Array  # (P, n) current points in [0, 1]^n
    f: jax.Array  # (P,) their costs
    best_x: jax.Array  # (P, n) best point each member has held
    best_f: jax.Array  # (P,) its cost
    temperature: jax.Array  # (P,) temperature of each member
    t_start: jax.Array  # (P,) its temperature at the stage's start (the stage's floor is a share of it)
    sigma: jax.Array  # (P,) proposal std of each member
    accepted: jax.Array  # (P,) bool, whether the last Metropolis step accepted
    accept_rate: jax.Array  # (P,) exponential moving average of `accepted`
    iteration: jax.Array  # () int32, number of completed tells
    key: jax.Array  # typed PRNG key (`jax.random.key`)
    aux: Any = None  # optional (P, ...) PyTree that travels with each member's point (accept, exchange)
    best_aux: Any = None  # the aux of each member's best point


def reflect(y: ArrayLike) -> jax.Array:
    """Fold y into [0, 1] by mirror reflection at 0 and 1 (a triangle wave of period 2).

    Exact for y already in [0, 1]; steps of any length fold repeatedly (e.g. 2.3 -> 0.3, -1.7 -> 0.3).
    """
    y = jnp.asarray(y)
    once = jnp.where(y < 0.0, -y, jnp.where(y > 1.0, 2.0 - y, y))  # one fold, exact near the faces
    folded = 1.0 - jnp.abs(jnp.mod(y, 2.0) - 1.0)  # any number of folds; in [0, 1] even where mod rounds up to 2
    return jnp.where((y >= -1.0) & (y <= 2.0), once, folded)


def wrap(y: ArrayLike) -> jax.Array:
    """y mod 1, in [0, 1): an angle's unit coordinate (one cycle per unit)."""
    y = jnp.mod(jnp.asarray(y), 1.0)
    return jnp.where(y >= 1.0, 0.0, y)  # mod may round up to 1 for a tiny negative y


def _gap(f: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(finite mask, f - the lowest finite f, 0 where f is not finite): the exponent of Boltzmann
    resampling weights, safe when some costs are inf or NaN."""
    finite = jnp.isfinite(f)
    return finite, jnp.where(finite, f - jnp.min(jnp.where(finite, f, jnp.inf)), 0.0)


def _take(pick: jax.Array, x, f, sigma, aux):
    """Each member's state (point, cost, step size, aux) from member `pick`; its best stays its own."""
    return x[pick], f[pick], sigma[pick], None if aux is None else jax.tree.map(lambda a: a[pick], aux)


def _as_key(key: jax.Array) -> jax.Array:
    key = jnp.asarray(key) if not isinstance(key, jax.Array) else key
    if jnp.issubdtype(key.dtype, jax.dtypes.prng_key):
        return key
    return jax.random.wrap_key_data(key)  # a raw uint32 key from jax.random.PRNGKey


def stage_temperature(df: ArrayLike, accept: ArrayLike) -> jax.Array:
    """The temperature at which the median uphill difference of `df` (over its finite, positive
    entries) is accepted with probability `accept`: median / ln(1 / accept). NaN when there is no
    such entry (the caller keeps its temperature)."""
    df = jnp.asarray(df)
    up = jnp.isfinite(df) & (df > 0)
    typical = jnp.nanmedian(jnp.where(up, df, jnp.nan))
    return jnp.where(jnp.any(up), typical / -jnp.log(accept), jnp.nan)


def ess_cooling(f: jax.Array, ess: ArrayLike, iters: int = 40) -> jax.Array:
    """The rise of 1/T at which the Boltzmann resampling weights exp(-d (f_i - min f)) of the
    finite entries of `f` keep an effective sample size (sum w)^2 / sum w^2 of `ess` times their
    count (adaptive population annealing; Hukushima & Iba 2003, Machta 2010): bisection on log d.
    0 where fewer than two entries are finite or all are equal; where ties at the minimum alone
    hold that share, the largest rise tried (1e6 over the largest gap: the floor then decides)."""
    finite, gap = _gap(f)
    top = jnp.max(gap)
    count = jnp.sum(finite)
    target = jnp.asarray(ess, f.dtype) * count

    def kept(log_d):
        w = jnp.where(finite, jnp.exp(-jnp.exp(log_d) * gap), 0.0)
        return jnp.sum(w) ** 2 / jnp.maximum(jnp.sum(w * w), jnp.finfo(f.dtype).tiny) >= target

    scale = jnp.log(jnp.maximum(top, jnp.finfo(f.dtype).tiny))
    lo, hi = jnp.log(1e-6) - scale, jnp.log(1e6) - scale

    def halve(_, b):
        lo, hi = b
        mid = 0.5 * (lo + hi)
        ok = kept(mid)
        return jnp.where(ok, mid, lo), jnp.where(ok, hi, mid)

    lo, _ = jax.lax.fori_loop(0, iters, halve, (lo, hi))
    return jnp.where((count > 1) & (top > 0), jnp.exp(lo), 0.0)


def circle(sp: Space) -> tuple[tuple[int, ...], tuple[tuple[int, ...], ...]]:
    """(the phases' coordinates, the gait-transition moves) of a parameter space. The phases are
    angles when their bounds span one whole cycle (the default), and wrap; otherwise they are an
    interval and reflect, and no move shifts them by half a cycle. The moves shift the left arm with
    each other limb by half a cycle: with the arms, in phase <-> bound; with the left leg, <-> pace;
    with the right leg, <-> trot (the other pairs are these up to a common shift)."""
    lo, hi = sp.config.gamma_bounds
    if abs((hi - lo) - 2 * math.pi) > 1e-6:
        return (), ()
    phases = tuple(int(i) for i in np.flatnonzero(sp.group_mask(("gamma",)) > 0))
    limbs = phases[:4]  # gamma in LIMBS order, then gamma_b
    return phases, tuple((limbs[0], other) for other in limbs[1:])


def refuse_selection(cfg, why: str) -> None:
    """The ConfigError of `anneal.selection` > 0 in a mode that moves its states another way (`why`)."""
    if cfg.selection > 0:
        raise ConfigError(f"anneal.selection {cfg.selection} must be 0 with anneal.mode {cfg.mode} ({why}); "
                          "selection is for anneal.mode chains")


@dataclass(frozen=True)
class Annealer(Strategy):
    """Simulated annealing of `pop_size` members in [0, 1]^`num_dims`; static, hashable.

    `circular`: the coordinates that are angles (wrapped, one cycle per unit). `jumps`: sets of
    circular coordinates that a gait-transition move shifts together by half a cycle. `islands`:
    how many equal islands the members form (consecutive members; 1: one population). `refined`:
    the circular coordinates a refining stage start shifts by each island's offset (the legs)."""

    pop_size: int
    num_dims: int
    accept_decay: float = 0.95  # EMA factor of `accept_rate` (a window of about 20 iterations)
    circular: tuple[int, ...] = ()
    jumps: tuple[tuple[int, ...], ...] = ()
    islands: int = 1
    refined: tuple[int, ...] = ()

    per_member: ClassVar = tuple(f for f in SAState._fields if f not in ("iteration", "key"))
    has_current: ClassVar = True

    def __post_init__(self):
        if self.pop_size < 1 or self.num_dims < 1:
            raise ValueError(f"pop_size and num_dims must be >= 1, got {self.pop_size}, {self.num_dims}")
        if not 0.0 <= self.accept_decay < 1.0:
            raise ValueError(f"accept_decay must be in [0, 1), got {self.accept_decay}")
        if any(not 0 <= i < self.num_dims for i in self.circular):
            raise ValueError(f"circular coordinates {self.circular} must lie in [0, {self.num_dims})")
        if not set(self.refined) <= set(self.circular):
            raise ValueError(f"refined coordinates {self.refined} must be circular {self.circular}")
        if any(not move or not set(move) <= set(self.circular) for move in self.jumps):
            raise ValueError(f"every jump {self.jumps} must be a non-empty set of circular coordinates {self.circular}")
        if self.islands < 1 or self.pop_size % self.islands:
            raise ValueError(f"islands {self.islands} must divide pop_size {self.pop_size}")

    @classmethod
    def check(cls, cfg) -> None:
        if not cfg.sigma_fall_min <= cfg.sigma_min:
            raise ConfigError(f"anneal.sigma_fall_min {cfg.sigma_fall_min} must not exceed anneal.sigma_min "
                              f"{cfg.sigma_min} (the falls' floor lies below the acceptance's)")
        if not cfg.sigma_min <= cfg.sigma0 <= cfg.sigma_max:
            raise ConfigError(f"anneal.sigma0 {cfg.sigma0} must lie in [anneal.sigma_min {cfg.sigma_min}, "
                              f"anneal.sigma_max {cfg.sigma_max}]")
        islands = max(len(cfg.islands), 1)
        if cfg.population % islands:
            raise ConfigError(f"anneal.population {cfg.population} must be a multiple of the {islands} anneal.islands "
                              f"{list(cfg.islands)}")

    @classmethod
    def build(cls, cfg, space: Space) -> Annealer:
        circular, jumps = circle(space)
        # islands hold their patterns: a move between gaits would take an island into another's
        # basin before its own gains are tuned (the pattern an island leaves is better only then)
        return cls(pop_size=cfg.population, num_dims=space.size, circular=circular,
                   jumps=() if cfg.islands else jumps, islands=max(len(cfg.islands), 1),
                   refined=circular[2:4] if cfg.islands and circular else ())  # the legs (LIMBS order)

    @staticmethod
    def default_params() -> SAParams:
        return SAParams(t0=jnp.asarray(1.0), cooling=jnp.asarray(0.995), t_min=jnp.asarray(1e-6),
                        sigma0=jnp.asarray(0.1), sigma_min=jnp.asarray(1e-4), sigma_max=jnp.asarray(0.5),
                        target_accept=jnp.asarray(0.3), adapt_rate=jnp.asarray(0.05),
                        stage_accept=jnp.asarray(0.5), max_fall=jnp.asarray(1.0),
                        sigma_fall_min=jnp.asarray(1e-5), selection=jnp.asarray(0.0), step_scale=jnp.asarray(1.0),
                        jump=jnp.asarray(0.0), restart_rate=jnp.asarray(0.2), ess=jnp.asarray(0.0),
                        cool_limit=jnp.asarray(0.0), migration=jnp.asarray(0.0))

    # --- islands ------------------------------------------------------------------------------

    def grouped(self, a):
        """(P, ...) -> (islands, P / islands, ...)."""
        return jnp.reshape(a, (self.islands, self.pop_size // self.islands) + jnp.shape(a)[1:])

    def ungrouped(self, a):
        """(islands, P / islands, ...) -> (P, ...)."""
        return jnp.reshape(a, (self.pop_size,) + jnp.shape(a)[2:])

    def _per_island(self, pick_fn, key, *arrays) -> jax.Array:
        """(P,) member indices from `pick_fn(key, *island_arrays) -> (m,)` indices within each island."""
        m = self.pop_size // self.islands
        keys = jax.random.split(key, self.islands) if self.islands > 1 else key[None]
        local = jax.vmap(pick_fn)(keys, *(self.grouped(a) for a in arrays))
        return self.ungrouped(local + (jnp.arange(self.islands) * m)[:, None])

    def _each(self, per_island: jax.Array) -> jax.Array:
        """(P,) each member's entry of an (islands,) array."""
        return jnp.repeat(per_island, self.pop_size // self.islands)

    def _island_mean(self, a: jax.Array) -> jax.Array:
        """(P,) each member's island's mean of `a`."""
        return self._each(jnp.mean(self.grouped(a), axis=1))

    def _migrate(self, down: jax.Array, f: jax.Array, merge: jax.Array) -> jax.Array:
        """(P,) the member whose state each member takes at a stage's start: an island whose every
        current point fell (every island, where `merge`) takes, member for member, the states of
        the island whose best current point is lowest among those with one standing (none moves
        where every island fell)."""
        m = self.pop_size // self.islands
        dead = jnp.all(self.grouped(down), axis=1)  # (I,)
        score = jnp.min(jnp.where(self.grouped(down) | ~jnp.isfinite(self.grouped(f)), jnp.inf, self.grouped(f)), axis=1)
        donor = jnp.argmin(score)
        source = jnp.where((dead | merge) & ~jnp.all(dead), donor, jnp.arange(self.islands))
        return self.ungrouped(source[:, None] * m + jnp.arange(m)[None, :])

    def _refine(self, x: jax.Array, f: jax.Array, shift: jax.Array) -> tuple[jax.Array, jax.Array]:
        """(x, f) with island k's `refined` coordinates (the legs' footfalls) landing c_k * `shift`
        cycles later, c = 0, 1, -1, 2, -2, ...: after a merge, the winning pattern and its
        neighbours (a coarse-to-fine search along the pattern's line, each neighbour starting from
        the winner's gains). A moved point's cost is unknown until it is evaluated: +inf, as in
        `_share_gains`; island 0, and every island where `shift` is 0, is left as it was."""
        c = np.asarray([(-1) ** (k + 1) * ((k + 1) // 2) for k in range(self.islands)], np.float32)
        s = self._each(jnp.asarray(c, x.dtype) * shift)  # (P,)
        legs = jnp.asarray(self.refined, int)
        moved = s != 0
        shifted = x.at[:, legs].set(wrap(x[:, legs] - s[:, None]))  # a footfall s later: the coordinate s lower
        return jnp.where(moved[:, None], shifted, x), jnp.where(moved, jnp.inf, f)

    def _share_gains(self, x: jax.Array, f: jax.Array) -> tuple[jax.Array, jax.Array]:
        """(x, f) after the gains' migration: the worst current point of every island but the best
        (the one holding the lowest current cost) takes that island's best point's non-circular
        coordinates (the gains and the twist) and keeps its own phases, so that gains that carry
        one pattern can be tried on the others without moving any island off its pattern. Its cost
        is unknown until it is evaluated: +inf, which the paired protocol's re-evaluation replaces
        before the next Metropolis test (and under stored noise, any finite proposal does)."""
        m = self.pop_size // self.islands
        known = jnp.where(jnp.isfinite(f), f, jnp.inf)
        donor = jnp.argmin(known)
        worst = jnp.arange(self.islands) * m + jnp.argmax(jnp.where(jnp.isfinite(self.grouped(f)), self.grouped(f),
                                                                    jnp.inf), axis=1)
        takes = jnp.zeros(self.pop_size, bool).at[worst].set(True) & (jnp.arange(self.pop_size) // m != donor // m)
        genes = jnp.ones(self.num_dims, bool).at[jnp.asarray(self.circular, int)].set(False) if self.circular \
            else jnp.ones(self.num_dims, bool)
        x = jnp.where(takes[:, None] & genes[None, :], x[donor][None, :], x)
        return x, jnp.where(takes, jnp.inf, f)

    # --- what a mode decides ------------------------------------------------------------------

    def _ladder(self, dtype) -> jax.Array:
        """(P,) each member's temperature over the schedule's (tempering's rungs); ones by default."""
        return jnp.ones(self.pop_size, dtype)

    def _exchange(self, key, x, f, aux, temperature, iteration) -> tuple[jax.Array, jax.Array, Any]:
        """(x, f, aux) after the states' exchange between members (tempering's); none by default."""
        return x, f, aux

    def _shares(self, accepted: jax.Array, fell: jax.Array, stood: jax.Array) -> tuple[jax.Array, jax.Array]:
        """(P,) the acceptance and fall signals each member's step size adapts on; its own by default."""
        return accepted, fell

    def _rescue(self, key, down: jax.Array, params: SAParams) -> jax.Array | None:
        """(P,) the member whose state each member takes when `down` ((P,) bool) marks the current
        points that fell (chains' restarts), or None: none by default."""
        return None

    @abc.abstractmethod
    def _resample_scale(self, params: SAParams, t_old: jax.Array, t_new: jax.Array) -> jax.Array | None:
        """The scale of the Boltzmann resampling after the Metropolis test (`_resample`), or None: none."""

    # --- the strategy -------------------------------------------------------------------------

    def _restart(self, state: SAState, df, params: SAParams, restart) -> SAState:
        """A stage's start: T from this iteration's uphill differences `df` (the top rung's, the
        ladder below it), the step sizes back at sigma0. Where no proposal went uphill, T stays."""
        dtype = state.x.dtype
        t = stage_temperature(df, params.stage_accept).astype(dtype)
        top = jnp.where(jnp.isnan(t), state.temperature[0] / self._ladder(dtype)[0], t)
        temperature = jnp.maximum(top * self._ladder(dtype), params.t_min).astype(dtype)
        restart = jnp.asarray(restart, bool)
        temperature = jnp.where(restart, temperature, state.temperature)
        return state._replace(temperature=temperature, t_start=jnp.where(restart, temperature, state.t_start),
                              sigma=jnp.where(restart, jnp.full_like(state.sigma, params.sigma0), state.sigma))

    def init(self, key: jax.Array, x0: ArrayLike, f0: ArrayLike, params: SAParams, aux0: Any = None) -> SAState:
        """Start from x0 ((P, n), or (n,) for all members) with its costs f0 ((P,) or scalar).
        `aux0`, a (P, ...) PyTree (e.g. the objective's terms), then follows every point."""
        P, n = self.pop_size, self.num_dims
        x0 = jnp.asarray(x0)
        x0 = jnp.broadcast_to(x0.astype(jnp.result_type(x0, float)), (P, n))
        f0 = jnp.broadcast_to(jnp.asarray(f0, x0.dtype), (P,))
        t0 = jnp.asarray(params.t0, x0.dtype)
        temperature = jnp.maximum(t0 * self._ladder(x0.dtype), jnp.asarray(params.t_min, x0.dtype))
        return SAState(
            x=x0, f=f0, best_x=x0, best_f=f0, temperature=temperature, t_start=temperature,
            sigma=jnp.full((P,), params.sigma0, x0.dtype),
            accepted=jnp.zeros((P,), bool),
            accept_rate=jnp.full((P,), params.target_accept, x0.dtype),
            iteration=jnp.zeros((), jnp.int32),
            key=_as_key(key),
            aux=aux0, best_aux=aux0,
        )

    def ask(self, state: SAState, params: SAParams, step: Step = Step()) -> tuple[SAState, jax.Array]:
        """(state with a fresh key, proposals (P, n)): Gaussian steps on the masked entries
        (wrapped on the circular ones, reflected on the others), or gait-transition moves.

        `step.mask` is (n,) (or (P, n)) of 0/1 or bool; entries where it is 0 are copied exactly.
        `step.restart`: this iteration starts a stage, so its steps are drawn at sigma0 (the step
        size `tell` restarts with).
        """
        mask, restart = step.mask, step.restart
        P, n = state.x.shape
        key, sub, k_jump, k_which = jax.random.split(state.key, 4)
        sigma = jnp.where(jnp.asarray(restart, bool), jnp.full_like(state.sigma, params.sigma0), state.sigma)
        scale = jnp.broadcast_to(jnp.asarray(params.step_scale, state.x.dtype), (n,))
        y = state.x + jax.random.normal(sub, state.x.shape, state.x.dtype) * sigma[:, None] * scale
        circ = jnp.zeros(n, bool).at[jnp.asarray(self.circular, int)].set(True) if self.circular else jnp.zeros(n, bool)
        proposals = jnp.where(circ, wrap(y), reflect(y))
        mask = jnp.ones(state.x.shape, bool) if mask is None else jnp.broadcast_to(jnp.asarray(mask) != 0, state.x.shape)
        proposals = jnp.where(mask, proposals, state.x)
        if self.jumps:
            sets = jnp.zeros((len(self.jumps), n), bool)
            for j, move in enumerate(self.jumps):
                sets = sets.at[j, jnp.asarray(move)].set(True)
            which = sets[jax.random.randint(k_which, (P,), 0, len(self.jumps))]  # (P, n)
            allowed = jnp.all(jnp.where(which, mask, True), axis=1)
            jumped = (jax.random.uniform(k_jump, (P,), state.x.dtype) < params.jump) & allowed
            shifted = jnp.where(which, wrap(state.x + 0.5), state.x)
            proposals = jnp.where(jumped[:, None], shifted, proposals)
        return state._replace(key=key), proposals

    def tell(self, state: SAState, proposals: ArrayLike, result: Found | ArrayLike, params: SAParams,
             step: Step = Step()) -> SAState:
        """Restart (a stage's start temperature and step size), Metropolis step, the mode's
        exchange, best update, step-size adaptation, cooling, the islands' migration and the
        mode's resampling.

        `step.restart`: set T from this iteration's uphill moves `result.df` ((P,); None: f - the
        current f) before the Metropolis test, and let every island whose current points all fell
        (every island, with `step.merge`) take the best island's states after it (after the run's
        first iteration), and with `step.refine` > 0 shift island k's legs by its offset after that
        (`_refine`). `step.cool`: a temperature step after it, by `params.cooling` or, with
        `params.ess`, as far as `ess_cooling` allows, down to `step.floor` of the stage's start
        temperature.
        `result.valid` ((P,) bool; None: all): the proposals that did not fall;
        `result.standing` ((P,) bool; None: all): the current points that did not fall, so that a
        proposal that is not valid from a standing point counts as a step that fell.
        """
        result = found(result)
        restart, cool, aux_new = step.restart, step.cool, result.aux
        valid, standing, df = result.valid, result.standing, result.df
        dtype = state.x.dtype
        proposals = jnp.asarray(proposals, dtype)
        f_new = jnp.asarray(result.f, dtype)
        state = self._restart(state, f_new - state.f if df is None else jnp.asarray(df, dtype), params, restart)
        key, k_accept, k_swap = jax.random.split(state.key, 3)

        # Metropolis: log u < -(f' - f) / T; non-finite f' never, finite f' over a non-finite f always
        log_alpha = jnp.where(jnp.isfinite(state.f), -(f_new - state.f) / state.temperature, jnp.inf)
        log_u = jnp.log(jax.random.uniform(k_accept, (self.pop_size,), dtype))
        accepted = jnp.isfinite(f_new) & (log_u < log_alpha)
        x = jnp.where(accepted[:, None], proposals, state.x)
        f = jnp.where(accepted, f_new, state.f)
        aux = None if state.aux is None else select(accepted, aux_new, state.aux)
        valid = jnp.ones_like(accepted) if valid is None else jnp.asarray(valid, bool)
        standing = jnp.ones_like(accepted) if standing is None else jnp.asarray(standing, bool)
        down = jnp.where(accepted, ~valid, ~standing)  # the current points that fell, before any exchange
        x, f, aux = self._exchange(k_swap, x, f, aux, state.temperature, state.iteration)

        better = (f < state.best_f) | (jnp.isnan(state.best_f) & ~jnp.isnan(f))
        best_x = jnp.where(better[:, None], x, state.best_x)
        best_f = jnp.where(better, f, state.best_f)
        best_aux = None if aux is None else select(better, aux, state.best_aux)

        acc = accepted.astype(dtype)
        fell, stood = (~valid).astype(dtype), standing.astype(dtype)
        acc, fell = self._shares(acc, fell * stood, stood)
        # falls shrink the step in proportion to their share, down to their own floor; the
        # acceptance's rule never takes it below sigma_min, nor lifts it there at once
        falling = fell > params.max_fall
        signal = jnp.where(falling, -fell / jnp.maximum(params.max_fall, 1e-6), acc - params.target_accept)
        sigma = state.sigma * jnp.exp(params.adapt_rate * signal)
        floor = jnp.where(falling, params.sigma_fall_min, jnp.minimum(params.sigma_min, state.sigma))
        sigma = jnp.clip(sigma, floor, params.sigma_max).astype(dtype)
        accept_rate = self.accept_decay * state.accept_rate + (1.0 - self.accept_decay) * accepted.astype(dtype)
        temperature = jnp.where(jnp.asarray(cool, bool), self._cooled(state, f, params, step.floor),
                                state.temperature).astype(dtype)
        later_start = jnp.asarray(restart, bool) & (state.iteration > 0)  # where the islands meet: not the run's start
        if self.islands > 1:
            moved = self._migrate(down, f, jnp.asarray(step.merge, bool))
            moved = jnp.where(later_start, moved, jnp.arange(self.pop_size))
            x, f, sigma, aux = _take(moved, x, f, sigma, aux)
            down = down[moved]
        rescue = self._rescue(jax.random.fold_in(k_swap, 1), down, params)
        if rescue is not None:
            x, f, sigma, aux = _take(rescue, x, f, sigma, aux)
        scale = self._resample_scale(params, state.temperature, temperature)
        if scale is not None:
            x, f, sigma, aux = _take(self._resample(k_swap, f, scale), x, f, sigma, aux)
        if self.islands > 1:  # after the resampling, which would drop a point of unknown cost at once
            shared = self._share_gains(x, f)
            share = later_start & (params.migration > 0)
            x, f = jnp.where(share, shared[0], x), jnp.where(share, shared[1], f)
            if self.refined:
                x, f = self._refine(x, f, jnp.where(later_start, jnp.asarray(step.refine, dtype), 0.0))

        return SAState(x=x, f=f, best_x=best_x, best_f=best_f, temperature=temperature, t_start=state.t_start,
                       sigma=sigma, accepted=accepted, accept_rate=accept_rate.astype(dtype),
                       iteration=state.iteration + 1, key=key, aux=aux, best_aux=best_aux)

    def _cooled(self, state: SAState, f: jax.Array, params: SAParams, floor) -> jax.Array:
        """(P,) the temperatures after a temperature step: each island's lower by `params.cooling`,
        or further, to where its resampling weights keep `params.ess` of their effective sample
        size (its hottest member sets the rise of 1/T, so a ladder keeps its ratios) but by no more
        than `params.cool_limit`, and never below `floor` times the stage's start temperature nor
        below t_min. The limit is for ties: members tied at the lowest cost (copies that rejected
        their proposals) keep their share of the ESS at any cooling, and the rule would then drop T
        to the floor in one step and end the resampling."""
        t_top = self._each(jnp.max(self.grouped(state.temperature), axis=1))
        rise = self._each(jax.vmap(lambda fi: ess_cooling(fi, params.ess))(self.grouped(f)))
        ess = jnp.maximum(1.0 / (1.0 + rise * t_top), params.cool_limit)  # T_top / (1 / (1 / T_top + rise))
        factor = jnp.where(params.ess > 0, jnp.minimum(params.cooling, ess), params.cooling)
        t = state.temperature * factor
        return jnp.maximum(jnp.maximum(t, state.t_start * jnp.asarray(floor, f.dtype)), params.t_min)

    def _resample(self, key, f, scale):
        """(P,) source member of each member's state after selection within its island
        (systematic resampling of the weights exp(-scale (f - min f)), `scale` () or (P,)); the
        identity in an island where every scale is 0 or no cost is finite."""
        def island(k, fi, si):
            m = fi.shape[0]
            finite, gap = _gap(fi)
            logw = jnp.where(finite, -si * gap, -jnp.inf)
            cum = jnp.cumsum(jax.nn.softmax(logw))
            u = (jnp.arange(m, dtype=fi.dtype) + jax.random.uniform(k, (), fi.dtype)) / m
            pick = jnp.minimum(jnp.searchsorted(cum, u * cum[-1]), m - 1)
            return jnp.where(jnp.any(si > 0) & jnp.any(finite), pick, jnp.arange(m))

        return self._per_island(island, key, f, jnp.broadcast_to(scale, f.shape))

    def recost(self, state: SAState, f: ArrayLike, best_f: ArrayLike, restart: ArrayLike = False) -> SAState:
        """Replace the current and best costs after the objective's weights changed: `f` is the cost
        of `state.x` and `best_f` that of `state.best_x` under the new objective. `restart` (a
        stage's start): each member's best restarts at its current point (the stage's own bests)."""
        f = jnp.broadcast_to(jnp.asarray(f, state.f.dtype), state.f.shape)
        best_f = jnp.broadcast_to(jnp.asarray(best_f, state.f.dtype), state.f.shape)
        restart = jnp.asarray(restart, bool)
        return state._replace(f=f, best_x=jnp.where(restart, state.x, state.best_x),
                              best_f=jnp.where(restart, f, best_f),
                              best_aux=jax.tree.map(lambda b, c: jnp.where(restart, c, b), state.best_aux, state.aux))

    def metrics(self, state: SAState, params: SAParams, groups: dict[str, np.ndarray]) -> dict[str, jax.Array]:
        """The mean temperature, step size and acceptance, and each group's mean step (unit coordinates)."""
        steps = jnp.mean(state.sigma)[None] * jnp.broadcast_to(params.step_scale, (self.num_dims,))
        return {"temperature": jnp.mean(state.temperature), "sigma": jnp.mean(state.sigma),
                "acceptance": jnp.mean(state.accepted.astype(jnp.float32)),
                **{f"sigma_{g}": jnp.mean(steps[np.flatnonzero(m)]) for g, m in groups.items()}}
