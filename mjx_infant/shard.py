"""The population across devices: a 1-D mesh over the chain axis.

The runs of a sweep group are stacked on a leading axis (points x chains x ...); the mesh still
splits the chain axis, so every device holds its share of every point's chains.

Every state leaf whose leading axis is the population is split over the local devices
(`NamedSharding(mesh, P("pop"))`); everything else (iteration, PRNG key, scalars) is replicated.
`jit` with these shardings lets XLA partition the vmapped rollouts, so each device simulates its
share of the chains. The axis is `Auto`: MJX's internals fail under the default explicit axes.
"""
from __future__ import annotations

import jax
from jax.sharding import NamedSharding, PartitionSpec

from mjx_infant.config import ConfigError


def mesh(population: int, devices=None) -> jax.sharding.Mesh:
    devices = jax.local_devices() if devices is None else devices
    if population % len(devices):
        raise ConfigError(f"'anneal.population' = {population} must be a multiple of the {len(devices)} devices")
    return jax.make_mesh((len(devices),), ("pop",), axis_types=(jax.sharding.AxisType.Auto,), devices=devices)


def shardings(tree, population: int, m: jax.sharding.Mesh, axis: int = 0):
    """A sharding per leaf of `tree` (arrays or ShapeDtypeStructs): split along the population
    axis, which is axis `axis` (1 for the runs of a sweep stacked on a leading axis)."""
    split = NamedSharding(m, PartitionSpec(*([None] * axis), "pop"))
    whole = NamedSharding(m, PartitionSpec())

    def pick(leaf):
        shape = getattr(leaf, "shape", ())
        return split if len(shape) > axis and shape[axis] == population else whole

    return jax.tree.map(pick, tree)
