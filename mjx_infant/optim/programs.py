"""The jitted programs a developmental run executes: `init` and `chunk` of `development.make`,
vmapped over a leading run axis (the points of a sweep group), with the chains sharded over the
device mesh. The job runs them; `benchmarks/sa_bench.py` times exactly these."""
from __future__ import annotations

from typing import Callable, NamedTuple

import jax

from mjx_infant.optim import shard
from mjx_infant.optim.development import Development


class Programs(NamedTuple):
    init: Callable  # stacked knobs -> state, sharded over the chains
    chunk: Callable  # (state, knobs) -> (state, replicated metrics)
    state_sharding: object
    target: object  # one run's abstract state with its shardings: the restore target


def make(dev: Development, knobs, population: int, mesh) -> Programs:
    """Call and trace the programs under `jax.set_mesh(mesh)`: traced under the mesh, init and
    chunk see the same array types, so chunk reuses the rollout that init traced (a second trace
    costs ~10 s of start-up on a CPU)."""
    fields = dev.strategy.per_member

    def init_sharded(kn):  # the shardings follow from the output's shapes, so init is traced once
        state = jax.vmap(dev.init)(kn)
        return jax.lax.with_sharding_constraint(state, shard.shardings(state, population, mesh, fields, axis=1))

    init = jax.jit(init_sharded)
    abstract = init.eval_shape(knobs)
    state_sh = shard.shardings(abstract, population, mesh, fields, axis=1)
    # One run's restore target (the stacked shapes without the run axis) carries the shardings,
    # so a checkpoint saved on another device count lands on this one's.
    one = jax.tree.map(lambda a: jax.ShapeDtypeStruct(a.shape[1:], a.dtype), abstract)
    target = jax.tree.map(lambda a, sh: jax.ShapeDtypeStruct(a.shape, a.dtype, sharding=sh), one,
                          shard.shardings(one, population, mesh, fields))
    # Metrics come back replicated, so every process can read them (and results come from them).
    chunk = jax.jit(jax.vmap(dev.chunk), in_shardings=(state_sh, None),
                    out_shardings=(state_sh, shard.replicated(mesh)))
    return Programs(init, chunk, state_sh, target)
