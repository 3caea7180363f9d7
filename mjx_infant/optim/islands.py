"""Islands seeded on distinct phase patterns (`anneal.islands`), the search that crosses phase
basins.

Each phase pattern needs its own gains: once a population's gains fit one pattern, a move to
another lands with the old pattern's gains, falls, and is rejected, and a few members sent to
another pattern are resampled away while they are still worse. So the members are split into
islands, each started on its own pattern and tuning its own gains there (the annealer resamples,
restarts and cools within each island, `Annealer.islands`), and the islands meet only in the
race for the run's best, which takes whichever island's point is best on fresh rollouts, and at
stage starts, where an island whose every point fell takes the best island's states (every island
at a stage that merges or refines: `schedule.stages.*.merge`, `refine`, `Annealer._migrate`,
`Annealer._refine`, the latter then moving each island's legs to a neighbour of the winning
pattern). This is the island model of parallel evolutionary search (Whitley, Rana & Heckendorn
1999, J. Comput. Inf. Technol. 7:33) with niches seeded by hand on the primary gaits (Mahfoud
1995, niching), in place of moves between gaits that carry an inner gains search (each would
cost a search per move).

Island k's members start at the run's start point with the limbs' phases set to pattern
`names[k]` relative to the start's left arm ("start" keeps the start's own phases); the gains,
the torso's phase and the twist stay the start's.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant.control import patterns
from mjx_infant.control.params import Space
from mjx_infant.errors import ConfigError
from mjx_infant.optim import anneal

START = "start"


def check(names: tuple[str, ...]) -> None:
    for name in names:
        if name != START and patterns.lags(name) is None:
            raise ConfigError(f"anneal.islands: unknown pattern {name!r}; patterns are {START}, "
                              f"{', '.join(patterns.GAITS)} or d<D> (a symmetrical gait at diagonality D %, 0 <= D < 100)")


def seed(x: jax.Array, space: Space, names: tuple[str, ...]) -> jax.Array:
    """The (P, n) start points `x` with each island's limb phases set to its pattern (P / len(names)
    consecutive members an island); `x` itself where `names` is empty."""
    if not names:
        return x
    phases, _ = anneal.circle(space)
    if not phases:
        raise ConfigError("anneal.islands needs phases that span one whole cycle (params.gamma_bounds [0, 2 pi])")
    limbs = np.asarray(phases[:4])
    lags = np.asarray([patterns.footfalls(*patterns.lags(n)) if n != START else (0.0,) * 4 for n in names])
    keep = np.asarray([n == START for n in names])
    island = np.arange(x.shape[0]) // (x.shape[0] // len(names))
    own = x[:, limbs]
    # a footfall f cycles after the left arm's: the phase's unit coordinate (gamma / 2 pi) lies f below the left arm's
    seeded = anneal.wrap(own[:, :1] - jnp.asarray(lags[island], x.dtype))
    return x.at[:, limbs].set(jnp.where(jnp.asarray(keep[island])[:, None], own, seeded))
