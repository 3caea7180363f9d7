"""The processes of a multi-host run (`--distributed`, `jax.distributed`): one per host, each
running the same chunks on its share of the chains (`optim.shard`'s mesh spans every process's
devices). Every process takes part in each orbax checkpoint (its shards; the folder must be
shared), while only the primary process (index 0) writes the run folder's text files and draws
the progress bar. A stop request (SIGINT/SIGTERM) on any process stops all of them at the same
chunk boundary (docs/annealing.md)."""
from __future__ import annotations

import jax
import numpy as np
from jax.experimental import multihost_utils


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
