"""Independent annealing chains, `anneal.mode: chains`: each with its own step size, all at the
stage's temperature, each Metropolis test against the chain's own current cost. With
`anneal.selection` s > 0 the chains' states are resampled toward the winners after each step,
with weights exp(-s (f_j - min f) / T) ("go with the winners"; docs/annealing.md)."""
from __future__ import annotations

from dataclasses import dataclass

import jax

from mjx_infant.optim.anneal import Annealer, SAParams


@dataclass(frozen=True)
class Chains(Annealer):
    modes = ("chains",)

    def _resample_scale(self, params: SAParams, t_old: jax.Array, t_new: jax.Array) -> jax.Array:
        return params.selection / t_old
