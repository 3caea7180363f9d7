"""Independent annealing chains, `anneal.mode: chains`: each with its own step size, all at the
stage's temperature, each Metropolis test against the chain's own current cost. A chain whose
current point fell restarts from the state of a standing chain of its island drawn at random. With
`anneal.selection` s > 0 the chains' states are resampled toward the winners after each step,
with weights exp(-s (f_j - min f) / T) ("go with the winners"; docs/annealing.md)."""
from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from mjx_infant.optim.anneal import Annealer, SAParams


@dataclass(frozen=True)
class Chains(Annealer):
    modes = ("chains",)

    def _rescue(self, key, down, params):
        """A fallen chain takes a standing chain's state, drawn uniformly (none where none stands),
        with probability `restart_rate` per iteration: from a fallen point the falls of its steps
        carry no signal for the step size, and most changes of a fallen crawl fall alike, so the
        chain would random-walk among falls; but restarting every fallen chain at once sends them
        all to the first point that stood, however fragile, and no chain searches on."""
        def island(k, d):  # a donor of the chain's own island
            donor = jax.random.categorical(k, jnp.where(d, -jnp.inf, 0.0), shape=d.shape)
            return jnp.where(jnp.all(d), jnp.arange(d.shape[0]), donor)

        donor = self._per_island(island, key, down)
        now = jax.random.uniform(jax.random.fold_in(key, 1), down.shape) < params.restart_rate
        return jnp.where(down & now, donor, jnp.arange(self.pop_size))

    def _resample_scale(self, params: SAParams, t_old: jax.Array, t_new: jax.Array) -> jax.Array:
        return params.selection / t_old
