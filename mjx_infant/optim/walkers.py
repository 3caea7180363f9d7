"""Population annealing (Hukushima & Iba 2003; Machta 2010), `anneal.mode: walkers`: P walkers
share one temperature and one step size, and every time T falls they are resampled with the
weights exp(-(1/T_new - 1/T_old) (f_i - min f)), so the population follows the Boltzmann
distribution down the schedule (docs/annealing.md). With islands, each island is such a
population of its own."""
from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from mjx_infant.optim.anneal import Annealer, SAParams, refuse_selection


@dataclass(frozen=True)
class Walkers(Annealer):
    modes = ("walkers",)

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        refuse_selection(cfg, "the walkers resample at their temperature steps")

    def _shares(self, accepted, fell, stood):
        """Each island's acceptance, and its fall share over its standing members."""
        return self._island_mean(accepted), self._island_mean(fell) / jnp.maximum(self._island_mean(stood),
                                                                                  1.0 / (self.pop_size // self.islands))

    def _resample_scale(self, params: SAParams, t_old: jax.Array, t_new: jax.Array) -> jax.Array:
        """The temperature step: 0 (no one moves) where T held."""
        return jnp.maximum(1.0 / t_new[0] - 1.0 / t_old[0], 0.0)
