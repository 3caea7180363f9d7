"""Parallel tempering (replica exchange) on a bounded ladder below the annealing temperature,
`anneal.mode: tempering`. The population is split into replicas of `rungs` consecutive members;
member i sits on rung r = i mod rungs at max(T / ladder_ratio**r, t_min), T (the top rung)
following the schedule. After each Metropolis step neighbouring rungs of one replica propose to
exchange states (docs/annealing.md)."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from mjx_infant.control.params import Space
from mjx_infant.errors import ConfigError
from mjx_infant.optim.anneal import Annealer, SAParams, refuse_selection
from mjx_infant.optim.strategy import select


@dataclass(frozen=True)
class Tempering(Annealer):
    ladder_ratio: float = 1.5  # rung r runs at T / ladder_ratio**r
    rungs: int = 8  # rungs per replica of the ladder

    modes = ("tempering",)

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        refuse_selection(cfg, "the ladder moves states by replica exchange, not by resampling")
        if cfg.islands:
            raise ConfigError(f"anneal.islands {list(cfg.islands)} must be empty with anneal.mode tempering (its "
                              "replicas are its islands; set anneal.islands=[]); islands are for walkers and chains")
        # with a margin below float32's largest number (3.4e38), in which the ladder is computed
        if not (cfg.rungs - 1) * math.log(cfg.ladder_ratio) < math.log(1e30):
            raise ConfigError(f"anneal.ladder_ratio {cfg.ladder_ratio} ** (anneal.rungs {cfg.rungs} - 1) must stay "
                              "below 1e30, so that no temperature overflows float32")

    @classmethod
    def build(cls, cfg, space: Space) -> Tempering:
        return dataclasses.replace(super().build(cfg, space), ladder_ratio=cfg.ladder_ratio, rungs=cfg.rungs)

    def _ladder(self, dtype) -> jax.Array:
        return jnp.asarray(self.ladder_ratio, dtype) ** -jnp.mod(jnp.arange(self.pop_size), self.rungs).astype(dtype)

    def _exchange(self, key, x, f, aux, temperature, iteration):
        """Neighbouring rungs (r, r+1) of one replica swap states with probability
        min(1, exp((f_i - f_j) (1/T_i - 1/T_j))); pairs start at even members on even iterations,
        odd on odd."""
        P = self.pop_size
        if P == 1:
            return x, f, aux
        i = jnp.arange(P)
        lower = jnp.mod(i - jnp.mod(iteration, 2), 2) == 0  # i is the lower member of its pair
        partner = jnp.where(lower, i + 1, i - 1)
        valid = (partner >= 0) & (partner < P) & (partner // self.rungs == i // self.rungs)
        partner = jnp.clip(partner, 0, P - 1)
        lo = jnp.minimum(i, partner)  # one uniform per pair, drawn at its lower member
        hi = jnp.maximum(i, partner)
        log_a = (f[lo] - f[hi]) * (1.0 / temperature[lo] - 1.0 / temperature[hi])
        log_a = jnp.where(jnp.isnan(log_a), -jnp.inf, log_a)  # e.g. both costs infinite
        log_u = jnp.log(jax.random.uniform(key, (P,), f.dtype))[lo]
        swap = valid & (log_u < log_a)
        x, f = jnp.where(swap[:, None], x[partner], x), jnp.where(swap, f[partner], f)
        return x, f, None if aux is None else select(swap, jax.tree.map(lambda a: a[partner], aux), aux)

    def _resample_scale(self, params: SAParams, t_old: jax.Array, t_new: jax.Array) -> None:
        return None
