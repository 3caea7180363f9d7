"""Simulated annealing on the normalised box [0, 1]^n, as pure, jittable `init / ask / tell`.

Written like an evosax strategy: `Annealer` holds only static things (population size, number of
dimensions, mode, which coordinates are angles, the gait-transition moves), `SAState` and
`SAParams` are PyTrees, and every method is a pure function of them, so `jax.jit(annealer.tell)`
works and a sweep can `jax.vmap` over `SAParams` leaves. The caller evaluates the objective; this
module never sees it:

    state = annealer.init(key, x0, f0, params)            # f0 = cost(x0), from the caller
    for it in range(iterations):
        state, x_new = annealer.ask(state, params, mask)  # (P, n) proposals in [0, 1]^n
        state = annealer.tell(state, x_new, cost(x_new), params, restart=it == 0)

One iteration, for each of the P members of the population:

- Propose `x' = x + sigma * step_scale * N(0, I)` on the entries where `mask` is 1; frozen entries
  are copied bit for bit. `step_scale` ((n,) or scalar, in `SAParams`) gives each parameter group
  its own step in its own units (a phase's unit coordinate is one cycle, a gain's one log-span of
  its bounds). Coordinates in `Annealer.circular` are angles: they wrap (mod 1), since a phase of
  0.99 cycle is next to 0.01. The others are folded back into [0, 1] by `reflect`, a triangle
  wave. Both keep the proposal kernel symmetric, q(x -> x') = q(x' -> x), so the plain Metropolis
  rule below is exact.
- A gait-transition move, with probability `params.jump` per member: instead of the Gaussian
  step, one of `Annealer.jumps` (a set of circular coordinates, e.g. the phases of a pair of
  limbs) is shifted by half a cycle. These are the moves between the primary gaits (in phase <->
  bound, pace, trot), which a small step never makes across the falls between them. A shift by
  half a cycle is its own inverse, so the kernel stays symmetric; a move whose coordinates the
  mask freezes is not made.
- Metropolis: accept with probability min(1, exp(-(f' - f) / T)). A non-finite f' is never
  accepted; a finite f' always replaces a non-finite current cost.
- Keep the best point seen (`best_x`, `best_f`, per member).
- Selection (`params.selection` = s > 0, "chains" only; 0, the default, turns it off): resample
  the chains' states in proportion to exp(-s (f_j - min f) / T_j) by systematic resampling ("go
  with the winners"). A state moves with its point, cost, `aux`, temperature and step size; each
  member's best stays its own.
- Temperature: `tell(..., restart=True)` (the caller does it at the first iteration of every
  developmental stage) sets T from the landscape: the median uphill difference d of this
  iteration's proposals (`df`, by default f' - f; the develop program leaves the fall penalty
  out, so that d measures the landscape's relief and not the barrier of a fall) gives
  T = d / ln(1 / stage_accept), so that a typical uphill move is accepted with probability
  `params.stage_accept`, whatever the objective's units and whatever T was before. The step sizes
  return to `sigma0`, so that the groups a stage unfreezes start searching at full stride. The
  Metropolis test of that iteration runs at the new T. `tell(..., cool=True)` then lowers T
  geometrically, T <- max(T * cooling, t_min); the caller chooses `cooling` so that a stage
  ends at a set fraction of its start temperature (`develop`), which ties the floor to the
  barriers, not to the noise. A restart is absolute, so stage changes never compound (a
  multiplicative reheat r against n iterations of cooling c raises T stage after stage whenever
  r > 1/c^n).
- Adapt the step size multiplicatively toward the target acceptance rate, and away from steps
  that fall: sigma <- clip(sigma * exp(adapt_rate * s), sigma_min, sigma_max) with
  s = accepted - target_accept, or -1 (the full rate) where fell > max_fall; `fell`
  is the share (a walker's: the population's; a chain's: 0 or 1) of proposals that fell
  from current points that stand (the caller's `valid` and `standing`; a proposal from a
  fallen point says nothing about the step). In expectation log sigma settles where the
  acceptance rate is `target_accept` and no more than `max_fall` of the steps from standing
  points fall (a proposal that falls is a rollout wasted, and near a fall boundary the
  acceptance target alone shrinks the step too slowly); `adapt_rate = 0` keeps sigma fixed.

Modes (`Annealer.mode`):

- "walkers" (default): population annealing (Hukushima & Iba 2003; Machta 2010). P walkers share
  one temperature and one step size, adapted on the population's mean acceptance. Every time T
  falls (a `cool` step; the caller may hold T for several Metropolis sweeps in between), the
  walkers are resampled with the weights exp(-(1/T_new - 1/T_old) (f_i - min f)), so the
  population follows the Boltzmann distribution down the schedule. The schedule is fixed by the
  stage's start temperature, not chosen from the population's effective sample size: under
  common random numbers, resampled copies differ only by rollout noise, so an ESS rule cools to
  the noise level at any population size. Each member's `best_x` is its slot's best.
- "chains": P independent annealing chains, each with its own step size (the temperature is
  common: every chain restarts at the same stage temperature). Each chain's Metropolis test
  compares a proposal with that chain's own current cost: P independent restarts, with no extra
  evaluations, that show whether the runs agree on an optimum.
- "tempering": parallel tempering (replica exchange) on a bounded ladder that hangs below the
  annealing temperature. The population is split into replicas of `rungs` consecutive members;
  member i sits on rung r = i mod rungs and runs at max(T / ladder_ratio**r, t_min). T, the
  hottest rung, follows the schedule and the ladder follows it. Step sizes adapt per member. After
  each Metropolis step, neighbouring rungs (r, r+1) of the same replica propose to exchange
  states (pairs starting at even members on even iterations, odd on odd), accepted with
  probability min(1, exp((f_i - f_j) (1/T_i - 1/T_j))), which keeps every rung's Boltzmann
  distribution. `best_x`/`best_f` are updated after the exchange.

When the objective's weights change between stages, `recost` replaces the current (and best)
costs with ones the caller recomputes from stored terms, so the next Metropolis test compares
proposals with costs on the new scale.

A noisy objective (every evaluation draws its own noise, e.g. a rollout's random initial state)
needs one more step, because a Metropolis test against the *stored* cost of the current point
compares a fresh draw with a draw that survived selection: a lucky draw holds the chain and the
stored best is biased low. The noise-aware protocol is common random numbers: at every iteration
the caller evaluates the current points and their proposals under the same noise (member i's key
of that iteration for both) and `recost`s the current costs with the fresh values before `tell`,
so each test compares two points under one draw of the noise. It costs a second evaluation per
member and iteration. `best_f` is then still one draw per point (the lowest of many, so biased
low): the develop program chooses its bests on the mean of fresh rollouts instead (`racing`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

MODES = ("walkers", "chains", "tempering")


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
    selection: jax.Array = 0.0  # "chains": strength of the resampling after each Metropolis step; 0: none
    step_scale: jax.Array = 1.0  # () or (n,): each coordinate's step, relative to sigma
    jump: jax.Array = 0.0  # probability that a proposal is a gait-transition move (`Annealer.jumps`)


class SAState(NamedTuple):
    x: jax.Array  # (P, n) current points in [0, 1]^n
    f: jax.Array  # (P,) their costs
    best_x: jax.Array  # (P, n) best point each member has held
    best_f: jax.Array  # (P,) its cost
    temperature: jax.Array  # (P,) temperature of each member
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


def _select(mask: jax.Array, a: Any, b: Any) -> Any:
    """Per member: a where mask, else b (leaves of shape (P, ...))."""
    return jax.tree.map(lambda u, v: jnp.where(mask.reshape(mask.shape + (1,) * (u.ndim - 1)), u, v), a, b)


def _gap(f: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(finite mask, f - the lowest finite f, 0 where f is not finite): the exponent of Boltzmann
    resampling weights, safe when some costs are inf or NaN."""
    finite = jnp.isfinite(f)
    return finite, jnp.where(finite, f - jnp.min(jnp.where(finite, f, jnp.inf)), 0.0)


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


@dataclass(frozen=True)
class Annealer:
    """Simulated annealing of `pop_size` members in [0, 1]^`num_dims`; static, hashable.

    `circular`: the coordinates that are angles (wrapped, one cycle per unit). `jumps`: sets of
    circular coordinates that a gait-transition move shifts together by half a cycle."""

    pop_size: int
    num_dims: int
    mode: str = "walkers"
    ladder_ratio: float = 1.5  # "tempering": rung r runs at T / ladder_ratio**r
    rungs: int = 8  # "tempering": rungs per replica of the ladder
    accept_decay: float = 0.95  # EMA factor of `accept_rate` (a window of about 20 iterations)
    circular: tuple[int, ...] = ()
    jumps: tuple[tuple[int, ...], ...] = ()

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.pop_size < 1 or self.num_dims < 1:
            raise ValueError(f"pop_size and num_dims must be >= 1, got {self.pop_size}, {self.num_dims}")
        if not self.ladder_ratio > 0:
            raise ValueError(f"ladder_ratio must be > 0, got {self.ladder_ratio}")
        if self.rungs < 1 or not (self.rungs - 1) * math.log(self.ladder_ratio) < math.log(jnp.finfo(jnp.float32).max):
            raise ValueError(f"ladder_ratio**(rungs - 1) must be finite in float32 with rungs >= 1, "
                             f"got {self.ladder_ratio}**({self.rungs} - 1)")
        if not 0.0 <= self.accept_decay < 1.0:
            raise ValueError(f"accept_decay must be in [0, 1), got {self.accept_decay}")
        if any(not 0 <= i < self.num_dims for i in self.circular):
            raise ValueError(f"circular coordinates {self.circular} must lie in [0, {self.num_dims})")
        if any(not move or not set(move) <= set(self.circular) for move in self.jumps):
            raise ValueError(f"every jump {self.jumps} must be a non-empty set of circular coordinates {self.circular}")

    @staticmethod
    def default_params() -> SAParams:
        return SAParams(t0=jnp.asarray(1.0), cooling=jnp.asarray(0.995), t_min=jnp.asarray(1e-6),
                        sigma0=jnp.asarray(0.1), sigma_min=jnp.asarray(1e-4), sigma_max=jnp.asarray(0.5),
                        target_accept=jnp.asarray(0.3), adapt_rate=jnp.asarray(0.05),
                        stage_accept=jnp.asarray(0.5), max_fall=jnp.asarray(1.0), selection=jnp.asarray(0.0),
                        step_scale=jnp.asarray(1.0),
                        jump=jnp.asarray(0.0))

    # --- temperatures -------------------------------------------------------------------------

    def _ladder(self, dtype) -> jax.Array:
        """(P,) rung factors: ladder_ratio**-(i mod rungs) in "tempering", ones otherwise."""
        if self.mode != "tempering":
            return jnp.ones(self.pop_size, dtype)
        return jnp.asarray(self.ladder_ratio, dtype) ** -jnp.mod(jnp.arange(self.pop_size), self.rungs).astype(dtype)

    def _restart(self, state: SAState, df, params: SAParams, restart) -> SAState:
        """A stage's start: T from this iteration's uphill differences `df` (the top rung's in
        "tempering", the ladder below it), the step sizes back at sigma0. Where no proposal went
        uphill, T stays."""
        dtype = state.x.dtype
        t = stage_temperature(df, params.stage_accept).astype(dtype)
        top = jnp.where(jnp.isnan(t), state.temperature[0] / self._ladder(dtype)[0], t)
        temperature = jnp.maximum(top * self._ladder(dtype), params.t_min).astype(dtype)
        restart = jnp.asarray(restart, bool)
        return state._replace(temperature=jnp.where(restart, temperature, state.temperature),
                              sigma=jnp.where(restart, jnp.full_like(state.sigma, params.sigma0), state.sigma))

    # --- the strategy -------------------------------------------------------------------------

    def init(self, key: jax.Array, x0: ArrayLike, f0: ArrayLike, params: SAParams, aux0: Any = None) -> SAState:
        """Start from x0 ((P, n), or (n,) for all members) with its costs f0 ((P,) or scalar).
        `aux0`, a (P, ...) PyTree (e.g. the objective's terms), then follows every point."""
        P, n = self.pop_size, self.num_dims
        x0 = jnp.asarray(x0)
        x0 = jnp.broadcast_to(x0.astype(jnp.result_type(x0, float)), (P, n))
        f0 = jnp.broadcast_to(jnp.asarray(f0, x0.dtype), (P,))
        t0 = jnp.asarray(params.t0, x0.dtype)
        return SAState(
            x=x0, f=f0, best_x=x0, best_f=f0,
            temperature=jnp.maximum(t0 * self._ladder(x0.dtype), jnp.asarray(params.t_min, x0.dtype)),
            sigma=jnp.full((P,), params.sigma0, x0.dtype),
            accepted=jnp.zeros((P,), bool),
            accept_rate=jnp.full((P,), params.target_accept, x0.dtype),
            iteration=jnp.zeros((), jnp.int32),
            key=_as_key(key),
            aux=aux0, best_aux=aux0,
        )

    def ask(self, state: SAState, params: SAParams, mask: ArrayLike | None = None,
            restart: ArrayLike = False) -> tuple[SAState, jax.Array]:
        """(state with a fresh key, proposals (P, n)): Gaussian steps on the masked entries
        (wrapped on the circular ones, reflected on the others), or gait-transition moves.

        `mask` is (n,) (or (P, n)) of 0/1 or bool; entries where it is 0 are copied exactly.
        `restart`: this iteration starts a stage, so its steps are drawn at sigma0 (the step
        size `tell` restarts with).
        """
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

    def tell(self, state: SAState, proposals: ArrayLike, f_new: ArrayLike, params: SAParams,
             restart: ArrayLike = False, cool: ArrayLike = True, aux_new: Any = None,
             valid: ArrayLike | None = None, standing: ArrayLike | None = None,
             df: ArrayLike | None = None) -> SAState:
        """Restart (a stage's start temperature and step size), Metropolis step, best update,
        replica exchange ("tempering"), selection ("chains"), cooling with the walkers'
        resampling, step-size adaptation.

        `restart`: set T from this iteration's uphill moves `df` ((P,); None: f_new - f) before
        the Metropolis test. `cool`: lower T by `params.cooling` after it. `valid` ((P,) bool;
        None: all): the proposals that did not fall; `standing` ((P,) bool; None: all): the
        current points that did not fall, so that a proposal that is not `valid` from a
        standing point counts as a step that fell.
        """
        dtype = state.x.dtype
        proposals = jnp.asarray(proposals, dtype)
        f_new = jnp.asarray(f_new, dtype)
        state = self._restart(state, f_new - state.f if df is None else jnp.asarray(df, dtype), params, restart)
        key, k_accept, k_swap = jax.random.split(state.key, 3)

        # Metropolis: log u < -(f' - f) / T; non-finite f' never, finite f' over a non-finite f always
        log_alpha = jnp.where(jnp.isfinite(state.f), -(f_new - state.f) / state.temperature, jnp.inf)
        log_u = jnp.log(jax.random.uniform(k_accept, (self.pop_size,), dtype))
        accepted = jnp.isfinite(f_new) & (log_u < log_alpha)
        x = jnp.where(accepted[:, None], proposals, state.x)
        f = jnp.where(accepted, f_new, state.f)
        aux = None if state.aux is None else _select(accepted, aux_new, state.aux)

        if self.mode == "tempering" and self.pop_size > 1:
            swap, partner = self._exchange(k_swap, f, state.temperature, state.iteration)
            x, f = jnp.where(swap[:, None], x[partner], x), jnp.where(swap, f[partner], f)
            if aux is not None:
                aux = _select(swap, jax.tree.map(lambda a: a[partner], aux), aux)

        better = (f < state.best_f) | (jnp.isnan(state.best_f) & ~jnp.isnan(f))
        best_x = jnp.where(better[:, None], x, state.best_x)
        best_f = jnp.where(better, f, state.best_f)
        best_aux = None if aux is None else _select(better, aux, state.best_aux)

        acc = accepted.astype(dtype)
        fell = jnp.zeros_like(acc) if valid is None else (~jnp.asarray(valid, bool)).astype(dtype)
        stood = jnp.ones_like(acc) if standing is None else jnp.asarray(standing, bool).astype(dtype)
        fell = fell * stood
        if self.mode == "walkers":  # shares over the population (the fall share over the standing members)
            acc = jnp.broadcast_to(jnp.mean(acc), acc.shape)
            fell = jnp.broadcast_to(jnp.sum(fell) / jnp.maximum(jnp.sum(stood), 1.0), fell.shape)
        signal = jnp.where(fell > params.max_fall, -1.0, acc - params.target_accept)
        sigma = state.sigma * jnp.exp(params.adapt_rate * signal)
        sigma = jnp.clip(sigma, params.sigma_min, params.sigma_max).astype(dtype)
        accept_rate = self.accept_decay * state.accept_rate + (1.0 - self.accept_decay) * accepted.astype(dtype)
        temperature = jnp.where(jnp.asarray(cool, bool), jnp.maximum(state.temperature * params.cooling,
                                                                     params.t_min), state.temperature).astype(dtype)
        if self.mode == "walkers":  # population annealing: reweight by the temperature step
            scale = jnp.maximum(1.0 / temperature[0] - 1.0 / state.temperature[0], 0.0)
        elif self.mode == "chains":
            scale = params.selection / state.temperature
        if self.mode != "tempering":
            pick = self._resample(k_swap, f, scale)
            x, f, sigma = x[pick], f[pick], sigma[pick]
            aux = None if aux is None else jax.tree.map(lambda a: a[pick], aux)

        return SAState(x=x, f=f, best_x=best_x, best_f=best_f, temperature=temperature, sigma=sigma,
                       accepted=accepted, accept_rate=accept_rate.astype(dtype),
                       iteration=state.iteration + 1, key=key, aux=aux, best_aux=best_aux)

    def _resample(self, key, f, scale):
        """(P,) source member of each member's state after selection (systematic resampling of
        the weights exp(-scale (f - min f)), `scale` () or (P,)); the identity where every scale is
        0 or no cost is finite."""
        P = self.pop_size
        finite, gap = _gap(f)
        logw = jnp.where(finite, -scale * gap, -jnp.inf)
        cum = jnp.cumsum(jax.nn.softmax(logw))
        u = (jnp.arange(P, dtype=f.dtype) + jax.random.uniform(key, (), f.dtype)) / P
        pick = jnp.minimum(jnp.searchsorted(cum, u * cum[-1]), P - 1)
        return jnp.where(jnp.any(scale > 0) & jnp.any(finite), pick, jnp.arange(P))

    def _exchange(self, key, f, temperature, iteration):
        """(swap, partner) of the replica exchange between neighbouring rungs of one replica;
        pairs start at even/odd i by iteration parity."""
        P = self.pop_size
        i = jnp.arange(P)
        parity = jnp.mod(iteration, 2)
        lower = jnp.mod(i - parity, 2) == 0  # i is the lower member of its pair
        partner = jnp.where(lower, i + 1, i - 1)
        valid = (partner >= 0) & (partner < P) & (partner // self.rungs == i // self.rungs)
        partner = jnp.clip(partner, 0, P - 1)
        lo = jnp.minimum(i, partner)  # one uniform per pair, drawn at its lower member
        hi = jnp.maximum(i, partner)
        log_a = (f[lo] - f[hi]) * (1.0 / temperature[lo] - 1.0 / temperature[hi])
        log_a = jnp.where(jnp.isnan(log_a), -jnp.inf, log_a)  # e.g. both costs infinite
        log_u = jnp.log(jax.random.uniform(key, (P,), f.dtype))[lo]
        return valid & (log_u < log_a), partner

    # --- helpers ------------------------------------------------------------------------------

    def recost(self, state: SAState, f: ArrayLike, best_f: ArrayLike | None = None) -> SAState:
        """Replace the current costs (and the best costs) after the objective's weights changed.

        `f` is the cost of `state.x` and `best_f` that of `state.best_x` under the new objective.
        Without `best_f` each member's best is reset to its current point (a stage's own bests).
        """
        f = jnp.broadcast_to(jnp.asarray(f, state.f.dtype), state.f.shape)
        if best_f is None:
            return state._replace(f=f, best_x=state.x, best_f=f, best_aux=state.aux)
        best_f = jnp.broadcast_to(jnp.asarray(best_f, state.f.dtype), state.f.shape)
        return state._replace(f=f, best_f=best_f)

    @staticmethod
    def best(state: SAState) -> tuple[jax.Array, jax.Array]:
        """The population's best point (n,) and its cost (). NaN costs never win (a member whose
        best is NaN is passed over); only an all-NaN population gives member 0 and NaN."""
        i = Annealer.best_index(state.best_f)
        return state.best_x[i], state.best_f[i]

    @staticmethod
    def best_index(best_f: ArrayLike) -> jax.Array:
        """The index of the lowest non-NaN cost (0 when all are NaN)."""
        best_f = jnp.asarray(best_f)
        return jnp.argmin(jnp.where(jnp.isnan(best_f), jnp.inf, best_f))
