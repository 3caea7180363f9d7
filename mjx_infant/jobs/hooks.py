"""The develop loop's hooks: the metrics log, checkpoints with the run's results, the progress
bar, and the stop signal. Only the primary process writes text files and draws the bar; every
process takes part in each checkpoint (its shards)."""
from __future__ import annotations

import json
import signal

import jax
import numpy as np
from tqdm import tqdm

from mjx_infant.control.rollout import Terms
from mjx_infant.jobs.checkpoint import Checkpoints
from mjx_infant.jobs.loop import Chunk
from mjx_infant.jobs.runfolder import RunFolder
from mjx_infant.optim import shard


class MetricsLog:
    """Appends each iteration's row to every run's `metrics.jsonl`."""

    def __init__(self, folders: list[RunFolder]):
        self._files = [open(f.metrics_file, "a") for f in folders] if shard.is_primary() else []

    def after_chunk(self, c: Chunk) -> None:
        for f, run_rows in zip(self._files, c.rows):
            f.write("".join(json.dumps(row) + "\n" for row in run_rows))
            f.flush()

    def close(self) -> None:
        for f in self._files:
            f.close()


def save(ckpts: list[Checkpoints], state, it: int, wall: float) -> None:
    """Each run's slice of the stacked state, with the iteration and the wall time so far."""
    for r, c in enumerate(ckpts):
        c.save(it, jax.tree.map(lambda a: a[r], state), {"iteration": it, "wall_seconds": wall})


class Checkpointing:
    """Saves every `every` iterations, at the end and when the loop stops, and then writes each
    run's `summary.json` and `best_params.json` from its last metrics row (the population's best so
    far is in every row, so no process needs the sharded state on its host)."""

    def __init__(self, folders: list[RunFolder], ckpts: list[Checkpoints], orders: list, every: int):
        self.folders, self.ckpts, self.orders, self.every = folders, ckpts, orders, every

    def after_chunk(self, c: Chunk) -> None:
        if c.iteration % self.every and c.iteration < c.total and not c.last:
            return
        save(self.ckpts, c.state, c.iteration, c.wall)
        if shard.is_primary():
            for folder, order, run_rows in zip(self.folders, self.orders, c.rows):
                row = run_rows[-1]
                summary = {"iterations_done": c.iteration, "iterations_total": c.total,
                           "finished": c.iteration >= c.total, "wall_seconds": c.wall, "best_U": row["best_U"],
                           "best_U_mean": row["best_U_mean"], "best_U_std": row["best_U_std"],
                           "best_chain": row["best_chain"], "best_terms": {k: row[f"best_{k}"] for k in Terms._fields},
                           "best_params": row["best_params"], "stages": list(order)}
                folder.write_results(summary, row["best_params"])


class Progress:
    """The progress bar: stage, best U, acceptance, temperature and physics steps per second."""

    def __init__(self, total: int, initial: int, steps_per_chunk: int, orders: list, desc: str):
        self.steps_per_chunk, self.orders = steps_per_chunk, orders
        self.bar = tqdm(total=total, initial=initial, unit="it", dynamic_ncols=True, desc=desc,
                        disable=not shard.is_primary())
        self._done = initial

    def after_chunk(self, c: Chunk) -> None:
        m = c.metrics
        self.bar.update(c.iteration - self._done)
        self._done = c.iteration
        names = {order[int(s)] for order, s in zip(self.orders, m["stage"][:, -1])}
        self.bar.set_postfix_str(f"stage {'/'.join(sorted(names))} | best U {float(np.min(m['best_U'][:, -1])):.3f} | "
                                 f"acc {float(np.mean(m['acceptance'][:, -1])):.2f} | "
                                 f"T {float(np.mean(m['temperature'][:, -1])):.3g} | "
                                 f"{self.steps_per_chunk / c.seconds:,.0f} steps/s")

    def close(self) -> None:
        self.bar.close()


class StopSignal:
    """Turns SIGINT/SIGTERM into a request to stop at the next chunk boundary (on every process
    when any process got one); a second signal stops at once."""

    def __init__(self):
        self.signal = None
        self._old = {}

    def __enter__(self):
        for s in (signal.SIGINT, signal.SIGTERM):
            self._old[s] = signal.signal(s, self._handle)
        return self

    def _handle(self, signum, _frame):
        if self.signal is not None:
            raise KeyboardInterrupt
        self.signal = signum
        tqdm.write(f"mjx-infant: got {signal.Signals(signum).name}; saving at the end of this chunk")

    def requested(self) -> bool:
        return shard.any_process(self.signal is not None)

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
