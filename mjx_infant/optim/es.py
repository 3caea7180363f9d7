"""evosax 0.3.2's evolution strategies (CMA-ES, SNES, OpenAI-ES) behind the annealer's
`init / ask / tell / recost / best`, so the develop program drives either with one step function.

`Strategy` is static and hashable (mode, population size, dimensions); `ESState` is a PyTree that
holds evosax's own state (mean, step size, covariance or per-coordinate stds, optimiser state)
beside what the develop program keeps for every optimiser: the best point, cost and objective
terms of each population slot, and the last generation's costs and terms. One generation:

- `ask`: evosax samples P points around its mean; each is folded into [0, 1]^n by
  `anneal.reflect`, and the coordinates the stage freezes take the mean's values, bit for bit,
  in the points that are evaluated.
- `tell`: evosax hears the reflected samples *as drawn* (frozen coordinates included) with the
  costs of the evaluated points. To the strategy a frozen coordinate is one the cost does not
  depend on, so CMA-ES's sigma and covariance stay put there in expectation; told the points
  pinned at the mean instead, its path-length control would see fewer moving coordinates than
  it expects, and sigma would collapse while a group waits for its stage (tests/test_es.py).
  After the update the mean is folded into the box (SNES and OpenAI-ES take gradient steps that
  may leave it) and, like SNES's per-coordinate stds, put back on the frozen coordinates, so a
  stage leaves the groups it does not tune as they were.
- each slot keeps the best evaluated point it has held, as the annealer's members do, so
  `Annealer.best_index` and everything downstream read the same fields.

The strategy's mean starts at the start point with initial std `sigma0` (of `SAParams`; CMA-ES's
sigma, SNES's per-coordinate std, OpenAI-ES's fixed std). OpenAI-ES keeps evosax's defaults
otherwise (antithetic sampling, SGD at learning rate 1e-3 on centred ranks), so its mean moves
slowly: it is here as a baseline. There is no temperature and no Metropolis test, and an ES
re-samples every member every generation, so no current point is re-evaluated (the annealer's
`anneal.noise` does not apply).

evosax is imported only when an ES mode is used (`require`, which `experiment.check` calls, and the
first strategy built).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

from mjx_infant.errors import UsageError
from mjx_infant.optim import anneal

# mode -> evosax.algorithms class
MODES = {"cma_es": "CMA_ES", "snes": "SNES", "open_es": "Open_ES"}
# ESState's fields with one entry per population slot (sharded over the devices; `shard`)
PER_MEMBER = ("asked", "f", "aux", "best_x", "best_f", "best_aux")


class ESState(NamedTuple):
    es: Any  # evosax's state (a flax struct): mean (n,), std, C (n, n), ... (its best_* record the told samples;
    # the run's bests are best_x / best_f)
    asked: jax.Array  # (P, n) the last generation's reflected samples, as told to evosax
    mask: jax.Array  # (n,) the last generation's mask
    f: jax.Array  # (P,) the last generation's costs
    best_x: jax.Array  # (P, n) the best point each slot has evaluated
    best_f: jax.Array  # (P,) its cost
    iteration: jax.Array  # () int32, completed tells
    key: jax.Array  # typed PRNG key
    aux: Any = None  # (P, ...) the last generation's objective terms
    best_aux: Any = None  # those of each slot's best


def require(mode: str) -> None:
    """A one-line UsageError, naming the install extra, when evosax is missing."""
    try:
        import evosax  # noqa: F401
    except ImportError:
        raise UsageError(f"anneal.mode={mode} needs evosax: pip install -e \".[evosax]\"") from None


@functools.cache
def _evosax(mode: str, pop_size: int, num_dims: int):
    require(mode)
    import optax
    from evosax import algorithms

    cls = getattr(algorithms, MODES[mode])
    # concrete constants even when first built inside a trace, so the cached object holds no tracer
    with jax.ensure_compile_time_eval():
        solution = jnp.zeros(num_dims)
        if mode == "open_es":  # its std comes from a schedule; `Strategy` holds it at sigma0 in the state instead
            return cls(population_size=pop_size, solution=solution, std_schedule=optax.constant_schedule(1.0))
        return cls(population_size=pop_size, solution=solution)


def _whole(x: jax.Array) -> jax.Array:
    """x replicated on every device of the mesh in use (if any). The update then runs on whole
    arrays, as on one device: summed over a sharded population, CMA-ES's covariance would round
    differently per device count, and its eigenvectors, where eigenvalues are (nearly) equal, would
    turn, so that the same seed would sample other points on another device count."""
    if jax.sharding.get_abstract_mesh().empty:
        return x
    return jax.lax.with_sharding_constraint(x, jax.sharding.PartitionSpec())


@dataclass(frozen=True)
class Strategy:
    """An evosax strategy of `pop_size` members in [0, 1]^`num_dims`; static, hashable."""

    mode: str
    pop_size: int
    num_dims: int

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {tuple(MODES)}, got {self.mode!r}")
        if self.pop_size < 2 or (self.mode == "open_es" and self.pop_size % 2):
            raise ValueError(f"{self.mode} needs a population of at least 2{' and even' * (self.mode == 'open_es')},"
                             f" got {self.pop_size}")

    @property
    def _es(self):
        return _evosax(self.mode, self.pop_size, self.num_dims)

    def _params(self, params: anneal.SAParams):
        p = self._es.default_params
        return p.replace(std_init=params.sigma0) if hasattr(p, "std_init") else p

    def init(self, key: jax.Array, x0: ArrayLike, f0: ArrayLike, params: anneal.SAParams, aux0: Any = None) -> ESState:
        """Start the mean at x0 (n,) with std `params.sigma0`; every slot's best is x0 with cost f0
        (scalar or (P,)) and terms aux0 ((P, ...))."""
        P, n = self.pop_size, self.num_dims
        x0 = jnp.asarray(x0, jnp.float32)
        if x0.shape != (n,):
            raise ValueError(f"an evolution strategy starts from one point of shape ({n},), got {x0.shape}")
        k_init, key = jax.random.split(key)
        es = self._es.init(k_init, x0, self._params(params))
        # evosax starts some leaves weakly typed (inf, nan); `tell` returns them strongly typed, and
        # a chunk whose input and output types differ would compile twice
        es = jax.tree.map(lambda leaf: jnp.asarray(leaf, leaf.dtype), es)
        if self.mode == "open_es":
            es = es.replace(std=jnp.asarray(params.sigma0, jnp.float32))
        f0 = jnp.broadcast_to(jnp.asarray(f0, jnp.float32), (P,))
        xs = jnp.broadcast_to(x0, (P, n))
        return ESState(es=es, asked=xs, mask=jnp.ones(n, jnp.float32), f=f0, best_x=xs, best_f=f0,
                       iteration=jnp.zeros((), jnp.int32), key=key, aux=aux0, best_aux=aux0)

    def ask(self, state: ESState, params: anneal.SAParams, mask: ArrayLike | None = None,
            restart: ArrayLike = False) -> tuple[ESState, jax.Array]:
        """(state, the (P, n) points to evaluate): reflected samples, the mean's values where `mask` is 0.
        `restart` is the annealer's (a stage's start) and has no meaning here."""
        del restart
        key, sub = jax.random.split(state.key)
        samples, es = self._es.ask(sub, state.es, self._params(params))
        asked = anneal.reflect(samples)
        mask = jnp.ones(self.num_dims, jnp.float32) if mask is None else jnp.asarray(mask, jnp.float32)
        points = jnp.where(mask != 0, asked, es.mean)
        return state._replace(es=es, asked=asked, mask=mask, key=key), points

    def tell(self, state: ESState, proposals: ArrayLike, f_new: ArrayLike, params: anneal.SAParams,
             restart: ArrayLike = False, cool: ArrayLike = True, aux_new: Any = None,
             valid: ArrayLike | None = None, standing: ArrayLike | None = None,
             df: ArrayLike | None = None) -> ESState:
        """Update evosax with the asked samples and the costs of `proposals` (the points `ask`
        returned), and each slot's best. `restart`, `cool`, `valid`, `standing` and `df` are the
        annealer's (its temperature and step-size control) and have no meaning here."""
        del restart, cool, valid, standing, df
        proposals = jnp.asarray(proposals, jnp.float32)
        f_new = jnp.asarray(f_new, jnp.float32)
        key, sub = jax.random.split(state.key)
        es, _ = self._es.tell(sub, _whole(state.asked), _whole(f_new), state.es, self._params(params))
        tuned = state.mask != 0
        es = es.replace(mean=jnp.where(tuned, anneal.reflect(es.mean), state.es.mean))
        if self.mode == "open_es":  # evosax sets it from the schedule; it stays sigma0
            es = es.replace(std=state.es.std)
        elif es.std.ndim:  # SNES's per-coordinate stds: the frozen ones wait as they were
            es = es.replace(std=jnp.where(tuned, es.std, state.es.std))
        better = (f_new < state.best_f) | (jnp.isnan(state.best_f) & ~jnp.isnan(f_new))
        best_aux = None if aux_new is None else anneal._select(better, aux_new, state.best_aux)
        return state._replace(es=es, f=f_new, aux=aux_new, best_x=jnp.where(better[:, None], proposals, state.best_x),
                              best_f=jnp.where(better, f_new, state.best_f), best_aux=best_aux,
                              iteration=state.iteration + 1, key=key)

    @staticmethod
    def recost(state: ESState, f: ArrayLike, best_f: ArrayLike) -> ESState:
        """Replace the last generation's and the bests' costs after the objective's weights changed
        (evosax ranks each generation afresh, so its own state needs no change)."""
        return state._replace(f=jnp.broadcast_to(jnp.asarray(f, state.f.dtype), state.f.shape),
                              best_f=jnp.broadcast_to(jnp.asarray(best_f, state.f.dtype), state.f.shape))

    @staticmethod
    def best(state: ESState) -> tuple[jax.Array, jax.Array]:
        """The population's best point (n,) and its cost (); NaN costs never win."""
        i = anneal.Annealer.best_index(state.best_f)
        return state.best_x[i], state.best_f[i]

    @staticmethod
    def step_size(state: ESState) -> jax.Array:
        """CMA-ES's sigma; the mean of SNES's per-coordinate stds; OpenAI-ES's std."""
        return jnp.mean(state.es.std)
