"""What every optimiser of the develop program provides (`modes.MODES` maps `anneal.mode` to one).

As in evosax, a strategy object holds only static things (sizes, the box's geometry), so it is
hashable and jits as a static argument; its state is a PyTree and `init / ask / tell / recost`
are pure functions of it. Each strategy also validates its own config keys (`check`), says which
state fields are per member (sharded over the devices) and reports its own metrics.

    state, x = strategy.ask(state, params, step)
    state = strategy.tell(state, x, Found(f=cost(x), ...), params, step)

Two records carry everything else, so that a new mechanism adds a field, not a parameter on every
strategy: `Step`, where the schedule stands (what tunes, a stage's start, a temperature step), and
`Found`, what the evaluation of the asked points found. A strategy ignores the fields it has no use for.
"""
from __future__ import annotations

import abc
from typing import Any, ClassVar, NamedTuple, Protocol

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from mjx_infant.control.params import Space


class Step(NamedTuple):
    """Where the schedule stands at one iteration, as a strategy sees it."""

    mask: Any = None  # (n,) or (P, n) 0/1: the coordinates that move (None: all)
    restart: Any = False  # () bool: a stage starts at this iteration
    cool: Any = True  # () bool: a temperature step follows the Metropolis test
    floor: Any = 0.0  # () the lowest temperature of this stage, as a share of its start temperature
    merge: Any = False  # () bool: every island takes the best island's states (a stage's start; islands only)
    refine: Any = 0.0  # () cycles: after the merge, island k's legs land c_k times this later (`Annealer._refine`)


class Found(NamedTuple):
    """What evaluating the asked points found, one entry per member."""

    f: Any  # (P,) costs
    aux: Any = None  # (P, ...) the objective terms behind `f`, which travel with each point
    valid: Any = None  # (P,) bool: the proposals that did not fall (None: all)
    standing: Any = None  # (P,) bool: the current points that did not fall (None: all)
    df: Any = None  # (P,) the uphill differences a stage's temperature is set from (None: f - current f)


def found(value) -> Found:
    """`value` as a `Found`: a bare (P,) array of costs is one with nothing else known."""
    return value if isinstance(value, Found) else Found(f=value)


class State(Protocol):
    """The fields of a strategy's state that the develop program reads, one entry per member."""

    f: jax.Array  # (P,) the current points' costs (an ES: the last generation's)
    best_x: jax.Array  # (P, n) the best point each member has held
    best_f: jax.Array  # (P,) its cost
    iteration: jax.Array  # () int32, completed tells
    aux: Any  # (P, ...) the objective terms behind `f`
    best_aux: Any  # those behind `best_f`


class Strategy(abc.ABC):
    """P members in [0, 1]^n, asked for points and told their costs. `cfg` below is the config's
    `anneal` section, a `development.AnnealConfig` (not imported: that module imports the strategies)."""

    modes: ClassVar[tuple[str, ...]]  # the `anneal.mode` values it runs
    per_member: ClassVar[tuple[str, ...]]  # state fields with one entry per member (split over the devices)
    # the state's `x` holds each member's current point, which its proposal is compared with: the caller
    # may re-evaluate it (anneal.noise: paired) and start each member at its own (anneal.init_spread)
    has_current: ClassVar[bool]

    @classmethod
    @abc.abstractmethod
    def check(cls, cfg) -> None:
        """Raise ConfigError, naming the `anneal.*` key, where `cfg` does not suit this strategy."""

    @classmethod
    def require(cls, cfg) -> None:
        """Raise UsageError where a package this strategy needs is missing (before a run folder is made)."""

    @classmethod
    @abc.abstractmethod
    def build(cls, cfg, space: Space) -> Strategy:
        """The strategy `cfg` asks for, on the parameter space `space`."""

    @abc.abstractmethod
    def init(self, key: jax.Array, x0: ArrayLike, f0: ArrayLike, params: Any, aux0: Any = None) -> State:
        """Start from x0 ((n,), or (P, n) where `has_current`) with costs f0 and terms aux0."""

    @abc.abstractmethod
    def ask(self, state: State, params: Any, step: Step = Step()) -> tuple[State, jax.Array]:
        """(state, (P, n) points to evaluate); entries where `step.mask` is 0 do not move."""

    @abc.abstractmethod
    def tell(self, state: State, proposals: ArrayLike, result: Found | ArrayLike, params: Any,
             step: Step = Step()) -> State:
        """The state after the points `ask` gave `result` (a `Found`, or a bare array of costs)."""

    @abc.abstractmethod
    def recost(self, state: State, f: ArrayLike, best_f: ArrayLike, restart: ArrayLike = False) -> State:
        """The state with `f` and `best_f` recomputed under new weights; `restart` (a stage's start):
        a strategy whose bests are per stage resets them."""

    @abc.abstractmethod
    def metrics(self, state: State, params: Any, groups: dict[str, np.ndarray]) -> dict[str, jax.Array]:
        """This iteration's scalars of the search (`temperature`, `sigma`, `acceptance`, ...);
        `groups`: named (n,) coordinate masks to report step sizes on."""

    @staticmethod
    def best(state: State) -> tuple[jax.Array, jax.Array]:
        """The population's best point (n,) and its cost (); NaN costs never win."""
        i = best_index(state.best_f)
        return state.best_x[i], state.best_f[i]


def best_index(best_f: ArrayLike) -> jax.Array:
    """The index of the lowest non-NaN cost (0 when all are NaN)."""
    best_f = jnp.asarray(best_f)
    return jnp.argmin(jnp.where(jnp.isnan(best_f), jnp.inf, best_f))


def select(mask: jax.Array, a: Any, b: Any) -> Any:
    """Per member: a where mask, else b (PyTrees of leaves of shape (P, ...))."""
    return jax.tree.map(lambda u, v: jnp.where(mask.reshape(mask.shape + (1,) * (u.ndim - 1)), u, v), a, b)
