"""evosax 0.3.2's evolution strategies (CMA-ES, SNES, OpenAI-ES), `anneal.mode: cma_es | snes |
open_es`, behind the develop program's strategy interface (`strategy.Strategy`).

`ESState` holds evosax's own state beside each population slot's best point, cost and terms and
the last generation's costs and terms. `ask` folds evosax's samples into [0, 1]^n and gives the
coordinates the stage freezes the mean's values; `tell` tells evosax the folded samples as drawn
(frozen coordinates included, so that CMA-ES's sigma does not collapse while a group waits) and
puts the mean and SNES's stds back on the frozen coordinates. There is no temperature and no
current point (docs/annealing.md). evosax is imported only when a strategy is first built.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from mjx_infant.control.params import Space
from mjx_infant.errors import ConfigError, UsageError
from mjx_infant.optim import anneal
from mjx_infant.optim.strategy import Found, Step, Strategy, found, select

ALGORITHMS = {"cma_es": "CMA_ES", "snes": "SNES", "open_es": "Open_ES"}  # mode -> evosax.algorithms class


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


def _require(mode: str) -> None:
    """A one-line UsageError, naming the install extra, when evosax is missing."""
    try:
        import evosax  # noqa: F401
    except ImportError:
        raise UsageError(f"anneal.mode={mode} needs evosax: pip install -e \".[evosax]\"") from None


@functools.cache
def _evosax(mode: str, pop_size: int, num_dims: int):
    _require(mode)
    import optax
    from evosax import algorithms

    cls = getattr(algorithms, ALGORITHMS[mode])
    # concrete constants even when first built inside a trace, so the cached object holds no tracer
    with jax.ensure_compile_time_eval():
        solution = jnp.zeros(num_dims)
        if mode == "open_es":  # its std comes from a schedule; the adapter holds it at sigma0 in its state instead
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
class EvolutionStrategy(Strategy):
    """An evosax strategy of `pop_size` members in [0, 1]^`num_dims`; static, hashable."""

    mode: str
    pop_size: int
    num_dims: int

    modes = tuple(ALGORITHMS)
    per_member = ("asked", "f", "aux", "best_x", "best_f", "best_aux")
    has_current = False  # a generation is sampled afresh around the mean

    def __post_init__(self):
        if self.mode not in ALGORITHMS:
            raise ValueError(f"mode must be one of {tuple(ALGORITHMS)}, got {self.mode!r}")

    @classmethod
    def check(cls, cfg) -> None:
        if cfg.random_start:
            raise ConfigError(f"anneal.random_start {list(cfg.random_start)} does not apply to anneal.mode={cfg.mode}: "
                              "an evolution strategy starts from one mean")
        if cfg.islands:
            raise ConfigError(f"anneal.islands {list(cfg.islands)} does not apply to anneal.mode={cfg.mode}: an "
                              "evolution strategy samples around one mean (set anneal.islands=[])")
        if cfg.mode == "open_es" and cfg.population % 2:  # antithetic pairs
            raise ConfigError(f"anneal.population {cfg.population}: anneal.mode=open_es needs an even number")

    @classmethod
    def require(cls, cfg) -> None:
        _require(cfg.mode)

    @classmethod
    def build(cls, cfg, space: Space) -> EvolutionStrategy:
        return cls(mode=cfg.mode, pop_size=cfg.population, num_dims=space.size)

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

    def ask(self, state: ESState, params: anneal.SAParams, step: Step = Step()) -> tuple[ESState, jax.Array]:
        """(state, the (P, n) points to evaluate): reflected samples, the mean's values where
        `step.mask` is 0. The step's other fields are the annealer's and have no meaning here."""
        mask = step.mask
        key, sub = jax.random.split(state.key)
        samples, es = self._es.ask(sub, state.es, self._params(params))
        asked = anneal.reflect(samples)
        mask = jnp.ones(self.num_dims, jnp.float32) if mask is None else jnp.asarray(mask, jnp.float32)
        points = jnp.where(mask != 0, asked, es.mean)
        return state._replace(es=es, asked=asked, mask=mask, key=key), points

    def tell(self, state: ESState, proposals: ArrayLike, result: Found | ArrayLike, params: anneal.SAParams,
             step: Step = Step()) -> ESState:
        """Update evosax with the asked samples and the costs of `proposals` (the points `ask`
        returned), and each slot's best. Of `result` only the costs and terms count here (falls and
        uphill differences feed the annealer's temperature and step-size control); `step` not at all."""
        del step
        result = found(result)
        aux_new = result.aux
        proposals = jnp.asarray(proposals, jnp.float32)
        f_new = jnp.asarray(result.f, jnp.float32)
        key, sub = jax.random.split(state.key)
        es, _ = self._es.tell(sub, _whole(state.asked), _whole(f_new), state.es, self._params(params))
        tuned = state.mask != 0
        es = es.replace(mean=jnp.where(tuned, anneal.reflect(es.mean), state.es.mean))
        if self.mode == "open_es":  # evosax sets it from the schedule; it stays sigma0
            es = es.replace(std=state.es.std)
        elif es.std.ndim:  # SNES's per-coordinate stds: the frozen ones wait as they were
            es = es.replace(std=jnp.where(tuned, es.std, state.es.std))
        better = (f_new < state.best_f) | (jnp.isnan(state.best_f) & ~jnp.isnan(f_new))
        best_aux = None if aux_new is None else select(better, aux_new, state.best_aux)
        return state._replace(es=es, f=f_new, aux=aux_new, best_x=jnp.where(better[:, None], proposals, state.best_x),
                              best_f=jnp.where(better, f_new, state.best_f), best_aux=best_aux,
                              iteration=state.iteration + 1, key=key)

    def recost(self, state: ESState, f: ArrayLike, best_f: ArrayLike, restart: ArrayLike = False) -> ESState:
        """Replace the last generation's and the bests' costs after the objective's weights changed
        (evosax ranks each generation afresh, so its own state needs no change). The bests are the
        run's, so a stage's start (`restart`) keeps them."""
        del restart
        return state._replace(f=jnp.broadcast_to(jnp.asarray(f, state.f.dtype), state.f.shape),
                              best_f=jnp.broadcast_to(jnp.asarray(best_f, state.f.dtype), state.f.shape))

    @staticmethod
    def step_size(state: ESState) -> jax.Array:
        """CMA-ES's sigma; the mean of SNES's per-coordinate stds; OpenAI-ES's std."""
        return jnp.mean(state.es.std)

    def metrics(self, state: ESState, params: anneal.SAParams, groups: dict[str, np.ndarray]) -> dict[str, jax.Array]:
        """The step size; temperature and acceptance NaN (no Metropolis test)."""
        nan = jnp.float32(jnp.nan)
        return {"temperature": nan, "sigma": self.step_size(state), "acceptance": nan}
