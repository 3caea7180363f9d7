"""The population across devices (and hosts): a 1-D mesh over the chain axis.

The runs of a sweep group are stacked on a leading axis (points x chains x ...); the mesh still
splits the chain axis, so every device holds its share of every point's chains.

The leaves of the state's per-member fields (points, costs, terms, bests, ...: named by the
optimiser, `Development.per_member`) are split along the population axis over the devices
(`NamedSharding(mesh, P("pop"))`); everything else (iteration, PRNG key, an evolution strategy's
mean and covariance, whatever their shapes) is replicated.
`jit` with these shardings lets XLA partition the vmapped rollouts, so each device simulates its
share of the chains. The axis is `Auto`: MJX's internals fail under the default explicit axes.

Several hosts: start one process per host with the same command and `--distributed` (see
docs/annealing.md), which calls `jax.distributed.initialize`. The mesh then spans every process's devices;
every process runs the same chunks on its share of the chains and takes part in each orbax
checkpoint (its shards; the folder must be shared), while only the primary process (index 0)
writes the run folder's text files and draws the progress bar. A stop request (SIGINT/SIGTERM) on
any process stops all of them at the same chunk boundary.
"""
from __future__ import annotations

import jax
import numpy as np
from jax.experimental import multihost_utils
from jax.sharding import NamedSharding, PartitionSpec

from mjx_infant.errors import UsageError


def initialize(coordinator: str | None = None, num_processes: int | None = None, process_id: int | None = None):
    """Joins a multi-process run (arguments left None are auto-detected: SLURM, Open MPI, ...)."""
    jax.distributed.initialize(coordinator_address=coordinator, num_processes=num_processes, process_id=process_id)


def is_primary() -> bool:
    return jax.process_index() == 0


def barrier(name: str) -> None:
    """Waits for every process (a no-op with one)."""
    if jax.process_count() > 1:
        multihost_utils.sync_global_devices(name)


def any_process(flag: bool) -> bool:
    """True on every process when `flag` is true on any of them."""
    if jax.process_count() == 1:
        return flag
    return bool(np.any(multihost_utils.process_allgather(np.asarray(flag, np.int32))))


def gather(x) -> np.ndarray:
    """The whole of a (possibly sharded) array as numpy, on every process."""
    if jax.process_count() == 1:
        return np.asarray(x)
    return np.asarray(multihost_utils.process_allgather(x, tiled=True))


def broadcast_text(text: str) -> str:
    """The primary process's `text`, on every process."""
    if jax.process_count() == 1:
        return text
    data = np.frombuffer(text.encode().ljust(64)[:64], np.uint8)
    return bytes(multihost_utils.broadcast_one_to_all(data)).decode().strip()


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
