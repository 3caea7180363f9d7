"""The population across devices (and hosts): a 1-D mesh over the chain axis.

The runs of a sweep group are stacked on a leading axis (points x chains x ...); the mesh still
splits the chain axis, so every device holds its share of every point's chains.

The leaves of the state's per-member fields (points, costs, terms, bests, ...: named by the
strategy, `Strategy.per_member`) are split along the population axis over the devices
(`NamedSharding(mesh, P("pop"))`); everything else (iteration, PRNG key, an evolution strategy's
mean and covariance, whatever their shapes) is replicated.
`jit` with these shardings lets XLA partition the vmapped rollouts, so each device simulates its
share of the chains. The axis is `Auto`: MJX's internals fail under the default explicit axes.

Several hosts (`jobs.processes`): the mesh spans every process's devices.
"""
from __future__ import annotations

import jax
from jax.sharding import NamedSharding, PartitionSpec

from mjx_infant.errors import UsageError


def mesh(population: int, devices=None) -> jax.sharding.Mesh:
    devices = jax.devices() if devices is None else devices  # every process's devices
    if population % len(devices):
        raise UsageError(f"'anneal.population' = {population} must be a multiple of the {len(devices)} devices")
    return jax.make_mesh((len(devices),), ("pop",), axis_types=(jax.sharding.AxisType.Auto,), devices=devices)


def replicated(m: jax.sharding.Mesh) -> NamedSharding:
    return NamedSharding(m, PartitionSpec())


def shardings(state, population: int, m: jax.sharding.Mesh, per_member: tuple[str, ...], axis: int = 0):
    """A sharding per leaf of `state` (a NamedTuple of arrays or ShapeDtypeStructs): the leaves of
    its fields `per_member` split along the population axis, which is axis `axis` (1 for the runs
    of a sweep stacked on a leading axis); every other leaf replicated."""
    split = NamedSharding(m, PartitionSpec(*([None] * axis), "pop"))
    whole = replicated(m)

    def field(name, value):
        if hasattr(value, "_fields"):  # a nested state (the develop program's search and race)
            return shardings(value, population, m, per_member, axis)

        def pick(leaf):
            shape = getattr(leaf, "shape", ())
            return split if name in per_member and len(shape) > axis and shape[axis] == population else whole
        return jax.tree.map(pick, value)

    return type(state)(*(field(name, value) for name, value in zip(state._fields, state)))
