"""Simulated annealing on the normalised box [0, 1]^n, as pure, jittable `init / ask / tell`.

Written like an evosax strategy: `Annealer` holds only static things (population size, number of
dimensions, mode), `SAState` and `SAParams` are PyTrees, and every method is a pure function of
them, so `jax.jit(annealer.tell)` works and a sweep can `jax.vmap` over `SAParams` leaves. The
caller evaluates the objective; this module never sees it:

    state = annealer.init(key, x0, f0, params)            # f0 = cost(x0), from the caller
    for _ in range(iterations):
        state, x_new = annealer.ask(state, params, mask)  # (P, n) proposals in [0, 1]^n
        state = annealer.tell(state, x_new, cost(x_new), params)

One iteration, for each of the P members of the population:

- Propose `x' = reflect(x + sigma * N(0, I))` on the entries where `mask` is 1; frozen entries
  are copied bit for bit. `reflect` folds a point back into [0, 1] like a triangle wave, so steps
  longer than the box fold repeatedly. Reflection (not clipping) keeps the proposal kernel
  symmetric, q(x -> x') = q(x' -> x) (it is a sum of mirror-image Gaussians), so the plain
  Metropolis rule below is exact and no probability piles up on the faces of the box. The mask
  freezes parameter groups (a developmental stage tunes some and keeps the rest); a mask that
  cycles one-hot through the coordinates gives coordinate-wise moves, which on multimodal,
  nearly separable costs find the global basin far more often than isotropic steps (see the
  5-D Rastrigin test).
- Metropolis: accept with probability min(1, exp(-(f' - f) / T)). A non-finite f' is never
  accepted; a finite f' always replaces a non-finite current cost.
- Keep the best point seen (`best_x`, `best_f`, per member).
- Selection (`params.selection` = s > 0; 0, the default, turns it off): resample the population's
  current states in proportion to exp(-s (f_j - min f) / T_j), by systematic resampling (member i
  takes the state of the member whose cumulative weight first exceeds (i + u) / P, one uniform u
  for all), so P chains become a population that follows its winners ("go with the winners";
  population annealing resamples with such Boltzmann weights). A state moves with its point,
  cost, `aux`, temperature and step size (so step sizes that work spread with the points); each
  member's best stays its own. At T of the order of the cost's spread it keeps diversity; as T
  cools it concentrates the search around the best states, which on smooth costs multiplies the
  chains' progress per evaluation (docs/benchmarks.md). The chains are then no longer independent
  restarts. Used in "chains" only (the other modes ignore it, and the config refuses it there):
  "walkers" resample by their own temperature step, and "tempering"'s ladder keeps each rung's
  distribution by exchange instead.
- Cool: geometrically in "chains" and "tempering", T <- max(T * cooling, t_min), adaptively in
  "walkers" (below); `tell(..., reheat=True)` multiplies T by `params.reheat` first.
- Adapt the step size multiplicatively toward the target acceptance rate,
  sigma <- clip(sigma * exp(adapt_rate * (accepted - target_accept)), sigma_min, sigma_max).
  In expectation log sigma drifts by adapt_rate * (P(accept) - target_accept), so it settles
  where the acceptance rate is `target_accept`; `adapt_rate = 0` keeps sigma fixed.

Modes (`Annealer.mode`):

- "walkers" (default): population annealing (Hukushima & Iba 2003; Machta 2010), with the
  temperature steps chosen by the population (as adaptive-tempering SMC samplers choose them). P
  walkers share one temperature and one step size, adapted on the population's mean acceptance
  (a P times less noisy estimate than one chain's flag). After each Metropolis step the inverse
  temperature rises by the largest step d beta whose reweighting exp(-d beta (f_i - min f)) keeps
  an effective sample size (sum w)^2 / sum w^2 of `params.ess` * P (0.5 P by default), but never
  by less than the cooling schedule's step and never so much that T more than halves; then the
  walkers are resampled with those weights (systematic resampling, as in selection above). So T
  falls as fast as the population's spread of costs allows and no faster: a population whose
  costs are spread over 10 cools slowly, one whose costs differ by 0.01 (a flat landscape, or a
  population that has converged) cools fast, whatever the objective's units. With resampling the
  walkers follow their winners, which makes the population's descent much faster than that of
  independent chains (docs/benchmarks.md: on a 36-D sphere at 16 members, 1,440 evaluations to
  1 % of the start against CMA-ES's 976 and independent chains' 11,344). The members are then
  not independent restarts, and each member's `best_x` is its slot's best, not one lineage's.
- "chains": P independent annealing chains, each with its own temperature and step size (they
  start equal and stay equal unless reheated separately: `reheat` may be a (P,) mask). Each
  chain's Metropolis test compares a proposal with that chain's own current cost, and the chains'
  spread over the box is the population's spread for free: P independent restarts, with no extra
  evaluations, that show whether the runs agree on an optimum. The stage-order study uses them
  for that reason (configs/study/base.yaml).
- "tempering": parallel tempering (replica exchange) on a bounded ladder that hangs below the
  annealing temperature. The population is split into replicas of `rungs` consecutive members;
  member i sits on rung r = i mod rungs and runs at max(T / ladder_ratio**r, t_min), so each
  replica spans T down to T / ladder_ratio**(rungs - 1) whatever the population size (a ladder
  over all P members would overflow float32 from a few hundred members on). T, the hottest rung,
  cools geometrically (never below t_min) and the ladder follows it; the colder rungs sample now
  what the schedule would reach only later. Step sizes adapt per member. After each Metropolis
  step, neighbouring rungs (r, r+1) of the same replica propose to exchange states, pairs
  starting at even members on even iterations and at odd ones on odd iterations, accepted with
  probability min(1, exp((f_i - f_j) (1/T_i - 1/T_j))), which keeps every rung's Boltzmann
  distribution. States (x and f) move; temperatures stay with the rungs. `best_x`/`best_f` are
  kept per member and updated after the exchange, so best_f <= f after every tell, and the
  population's best (`Annealer.best`) is unaffected by the exchange.

When the objective's weights change between stages, `recost` replaces the current (and best)
costs with ones the caller recomputes from stored terms, so the next Metropolis test compares
proposals with costs on the new scale.

A noisy objective (every evaluation draws its own noise, e.g. a rollout's random initial state)
needs one more step, because a Metropolis test against the *stored* cost of the current point
compares a fresh draw with a draw that survived selection: a lucky draw holds the chain (acceptance
collapses) and the stored best is biased low. The noise-aware protocol is common random numbers:
at every iteration the caller evaluates the current points and their proposals under the same
noise (member i's key of that iteration for both) and `recost`s the current costs with the fresh
values before `tell`, so each test compares two points under one draw of the noise. It costs a
second evaluation per member and iteration:

    state, x_new = annealer.ask(state, params, mask)
    keys = split(fold_in(key, iteration), P)
    state = annealer.recost(state, cost(state.x, keys), state.best_f)
    state = annealer.tell(state, x_new, cost(x_new, keys), params)

`best_f` is then still one draw per point, so the population's best (`Annealer.best`) should be
reported with its cost re-evaluated on fresh keys (the develop program does, every iteration).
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

    t0: jax.Array  # initial temperature (base temperature of the ladder in "tempering")
    cooling: jax.Array  # geometric cooling factor per iteration, e.g. 0.995
    t_min: jax.Array  # temperature floor
    sigma0: jax.Array  # initial proposal std, in unit-box coordinates
    sigma_min: jax.Array  # step-size bounds of the adaptation
    sigma_max: jax.Array
    target_accept: jax.Array  # acceptance rate the step size adapts toward, e.g. 0.3
    adapt_rate: jax.Array  # step-size adaptation rate; 0 keeps sigma fixed
    reheat: jax.Array  # temperature multiplier applied by `tell(..., reheat=True)`
    selection: jax.Array = 0.0  # strength of the resampling after each Metropolis step; 0: none
    ess: jax.Array = 0.5  # "walkers": the effective sample size each temperature step keeps, over P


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


@dataclass(frozen=True)
class Annealer:
    """Simulated annealing of `pop_size` members in [0, 1]^`num_dims`; static, hashable."""

    pop_size: int
    num_dims: int
    mode: str = "walkers"
    ladder_ratio: float = 1.5  # "tempering": rung r runs at T / ladder_ratio**r
    rungs: int = 8  # "tempering": rungs per replica of the ladder
    accept_decay: float = 0.95  # EMA factor of `accept_rate` (a window of about 20 iterations)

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

    @staticmethod
    def default_params() -> SAParams:
        return SAParams(t0=jnp.asarray(1.0), cooling=jnp.asarray(0.995), t_min=jnp.asarray(1e-6),
                        sigma0=jnp.asarray(0.1), sigma_min=jnp.asarray(1e-4), sigma_max=jnp.asarray(0.5),
                        target_accept=jnp.asarray(0.3), adapt_rate=jnp.asarray(0.05),
                        reheat=jnp.asarray(5.0), selection=jnp.asarray(0.0), ess=jnp.asarray(0.5))

    # --- temperatures -------------------------------------------------------------------------

    def _ladder(self, dtype) -> jax.Array:
        """(P,) rung factors: ladder_ratio**-(i mod rungs) in "tempering", ones otherwise."""
        if self.mode != "tempering":
            return jnp.ones(self.pop_size, dtype)
        return jnp.asarray(self.ladder_ratio, dtype) ** -jnp.mod(jnp.arange(self.pop_size), self.rungs).astype(dtype)

    def _cool(self, temperature, params: SAParams, reheat) -> jax.Array:
        """The next temperatures of "chains" and "tempering": geometric cooling, reheat first."""
        reheat = jnp.broadcast_to(jnp.asarray(reheat, bool), (self.pop_size,))
        if self.mode == "chains":
            t = jnp.where(reheat, temperature * params.reheat, temperature)
            return jnp.maximum(t * params.cooling, params.t_min).astype(temperature.dtype)
        # the ladder's top rung (member 0, factor 1) carries the schedule; every rung stays >= t_min
        top = jnp.where(jnp.any(reheat), temperature[0] * params.reheat, temperature[0])
        top = jnp.maximum(top * params.cooling, params.t_min)
        return jnp.maximum(top * self._ladder(temperature.dtype), params.t_min).astype(temperature.dtype)

    def _population_step(self, f, temperature, params: SAParams, reheat):
        """"walkers": (next temperatures (P,), the reweighting's inverse-temperature step).

        The step d beta is the largest in [beta (1/cooling - 1), beta] (never slower than the
        cooling schedule, at most halving T) whose weights exp(-d beta (f - min f)) keep an
        effective sample size (sum w)^2 / sum w^2 of at least `params.ess` * P; T never drops below
        t_min. The ESS falls as d beta grows, so a bisection on log d beta finds it.
        """
        dtype = temperature.dtype
        t = jnp.where(jnp.any(jnp.asarray(reheat, bool)), temperature[0] * params.reheat, temperature[0])
        beta = 1.0 / t
        finite, gap = _gap(f)

        def keeps(db):  # whether the step db keeps the target ESS
            w = jax.nn.softmax(jnp.where(finite, -db * gap, -jnp.inf))
            return 1.0 / jnp.sum(w ** 2) >= params.ess * self.pop_size

        def halve(_, bounds):  # bisection on log(db / beta) in [-30, 0]
            lo, hi = bounds
            mid = 0.5 * (lo + hi)
            ok = keeps(beta * jnp.exp(mid))
            return jnp.where(ok, mid, lo), jnp.where(ok, hi, mid)

        lo, _ = jax.lax.fori_loop(0, 30, halve, (jnp.asarray(-30.0, dtype), jnp.asarray(0.0, dtype)))
        db = jnp.where(keeps(beta), beta, beta * jnp.exp(lo))
        db = jnp.where(jnp.any(finite), jnp.maximum(db, beta * (1.0 / params.cooling - 1.0)), 0.0)
        new_t = jnp.maximum(1.0 / (beta + db), params.t_min)
        db = jnp.maximum(1.0 / new_t - beta, 0.0)  # the step actually taken (t_min may shorten it)
        return jnp.full((self.pop_size,), new_t, dtype), db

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

    def ask(self, state: SAState, params: SAParams, mask: ArrayLike | None = None) -> tuple[SAState, jax.Array]:
        """(state with a fresh key, proposals (P, n)): reflected Gaussian steps on the masked entries.

        `mask` is (n,) (or (P, n)) of 0/1 or bool; entries where it is 0 are copied exactly.
        """
        del params  # the step size lives in the state
        key, sub = jax.random.split(state.key)
        step = jax.random.normal(sub, state.x.shape, state.x.dtype) * state.sigma[:, None]
        proposals = reflect(state.x + step)
        if mask is not None:
            mask = jnp.broadcast_to(jnp.asarray(mask) != 0, state.x.shape)
            proposals = jnp.where(mask, proposals, state.x)
        return state._replace(key=key), proposals

    def tell(self, state: SAState, proposals: ArrayLike, f_new: ArrayLike, params: SAParams,
             reheat: ArrayLike = False, aux_new: Any = None) -> SAState:
        """Metropolis step, best update, replica exchange ("tempering"), cooling, step-size adaptation.

        `reheat` (bool, or a (P,) mask in "chains"; any True reheats all in the other modes)
        multiplies the temperature by `params.reheat` before this iteration's cooling.
        """
        dtype = state.x.dtype
        proposals = jnp.asarray(proposals, dtype)
        f_new = jnp.asarray(f_new, dtype)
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
        if self.mode == "walkers":
            acc = jnp.broadcast_to(jnp.mean(acc), acc.shape)
        sigma = state.sigma * jnp.exp(params.adapt_rate * (acc - params.target_accept))
        sigma = jnp.clip(sigma, params.sigma_min, params.sigma_max).astype(dtype)
        accept_rate = self.accept_decay * state.accept_rate + (1.0 - self.accept_decay) * accepted.astype(dtype)
        temperature = state.temperature
        if self.mode == "walkers":  # population annealing: reweight by the temperature step
            temperature, scale = self._population_step(f, temperature, params, reheat)
        else:
            scale = params.selection / temperature
        if self.mode != "tempering":
            pick = self._resample(k_swap, f, scale)
            x, f, sigma, temperature = x[pick], f[pick], sigma[pick], temperature[pick]
            aux = None if aux is None else jax.tree.map(lambda a: a[pick], aux)
        if self.mode != "walkers":
            temperature = self._cool(temperature, params, reheat)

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
        Without `best_f` the old best costs are on another scale, so each member's best is reset
        to its current point.
        """
        f = jnp.broadcast_to(jnp.asarray(f, state.f.dtype), state.f.shape)
        if best_f is None:
            return state._replace(f=f, best_x=state.x, best_f=f)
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
