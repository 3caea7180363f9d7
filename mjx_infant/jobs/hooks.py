"""The develop loop's hooks: the metrics log, checkpoints with the run's results, the progress
bar, the stop signal, and the judge of runs that have failed (a population that is all
non-finite). Only the primary process writes text files and draws the bar; every process takes
part in each checkpoint (its shards)."""
from __future__ import annotations

import json
import math
import os
import signal
import sys

import jax
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from mjx_infant import config, experiment
from mjx_infant.control.rollout import Terms
from mjx_infant.errors import UsageError
from mjx_infant.jobs import interrupts, lock, processes, stage_bests
from mjx_infant.jobs.checkpoint import Checkpoints
from mjx_infant.jobs.loop import Chunk
from mjx_infant.jobs.runfolder import LOCK, RunFolder


class FolderGuard:
    """Stops the job before the hooks after it write anything, once a run folder was deleted or
    replaced under it (its lock file is gone or another file): a checkpoint and results written
    there would belong to no run, and its resume would find no run folder."""

    def __init__(self, folders: list[RunFolder]):
        self._folders = folders

    def after_chunk(self, c: Chunk) -> None:
        gone = [f.path for f in self._folders if processes.is_primary() and lock.replaced(f.lock_file)]
        if processes.any_process(bool(gone)):
            where = ", ".join(map(str, gone)) or "a run folder (on the primary process)"
            raise UsageError(f"{where} was deleted or replaced while this job ran (its {LOCK} is gone or another "
                             f"file); the job stopped at iteration {c.iteration} and wrote nothing more there: "
                             "resume the run where its folder is now, if it was moved, or start it again with "
                             "`mjx-infant develop CONFIG --run-dir ... --overwrite`")


class MetricsLog:
    """Appends each iteration's row to every run's `metrics.jsonl`."""

    def __init__(self, folders: list[RunFolder]):
        self._folders = folders
        self._files = [open(f.metrics_file, "a") for f in folders] if processes.is_primary() else []

    def after_chunk(self, c: Chunk) -> None:
        for folder, f, run_rows in zip(self._folders, self._files, c.rows):
            try:
                f.write("".join(json.dumps(row) + "\n" for row in run_rows))
                f.flush()
            except OSError as e:  # a line cut short here is dropped on resume (RunFolder.truncate_metrics)
                raise UsageError(f"could not append to {folder.metrics_file}: {e.strerror or e}; the run resumes "
                                 "from its last checkpoint once the disk has room") from None

    def close(self) -> None:
        for f in self._files:
            try:
                f.close()
            except OSError:  # the flush of a full disk fails again; after_chunk has said so
                pass


def save(ckpts: list[Checkpoints], state, it: int, wall: float) -> None:
    """Each run's slice of the stacked state, with the iteration and the wall time so far."""
    for r, c in enumerate(ckpts):
        c.save(it, jax.tree.map(lambda a: a[r], state), {"iteration": it, "wall_seconds": wall})


class Checkpointing:
    """Saves every `every` iterations, at the end and when the loop stops, and then writes each
    run's results (`write_results`)."""

    def __init__(self, folders: list[RunFolder], ckpts: list[Checkpoints], orders: list, every: int, space):
        self.folders, self.ckpts, self.orders, self.every, self.space = folders, ckpts, orders, every, space

    def after_chunk(self, c: Chunk) -> None:
        if c.iteration % self.every and c.iteration < c.total and not c.last:
            return
        save(self.ckpts, c.state, c.iteration, c.wall)
        write_results(self.folders, self.orders, [run_rows[-1] for run_rows in c.rows], c.failures, c.iteration,
                      c.total, c.wall, c.state, self.space)


def write_results(folders: list[RunFolder], orders: list, rows: list[dict], failures, iteration: int, total: int,
                  wall: float, state, space) -> None:
    """Each run's `summary.json` and `best_params.json` from its last metrics row `rows[r]` (the
    population's best so far is in every row), and `chains_best.npz`, gathered from the state;
    `space`: the runs' parameter space, for their starts (drawn per seed under anneal.untrained random)."""
    search = state.search
    chains_x, chains_u = processes.gather(search.best_x), processes.gather(search.best_f)  # all processes
    if not processes.is_primary():
        return
    starts = [space.to_json(space.from_unit(jnp.asarray(x))) for x in np.asarray(state.start)]
    for r, (folder, order, row, failure) in enumerate(zip(folders, orders, rows, failures)):
        finished = iteration >= total and failure is None
        summary = {"status": "failed" if failure else "done" if finished else "stopped",
                   "iterations_done": iteration, "iterations_total": total,
                   "finished": finished, "wall_seconds": wall,
                   "best_U_mean": row["best_U_mean"], "best_U_std": row["best_U_std"],
                   "best_count": row["best_count"], "best_stage": row["best_stage_name"],
                   "best_terms": {k: row[f"best_{k}"] for k in Terms._fields},
                   "best_params": row["best_params"], "draw_best_U": row["draw_best_U"],
                   "start_params": starts[r],
                   "stages": list(order), "stage_bests": stage_bests.summarize(folder.metrics())}
        if failure:
            summary["reason"] = failure
        try:
            folder.write_results(summary, row["best_params"])
            folder.write_chains_best(chains_x[r], chains_u[r])
        except OSError as e:  # the old files stay whole (written atomically)
            raise UsageError(f"could not write the results in {folder.path}: {e.strerror or e}; the "
                             f"checkpoint of iteration {iteration} is saved, so `mjx-infant resume` "
                             "rewrites them once the disk has room") from None


class Progress:
    """The progress bar: stage, best U (the champion's mean), acceptance and temperature (an evolution strategy's step
    size instead, which has neither) and physics steps per second."""

    def __init__(self, total: int, initial: int, steps_per_chunk: int, orders: list, desc: str):
        self.steps_per_chunk, self.orders = steps_per_chunk, orders
        self.bar = tqdm(total=total, initial=initial, unit="it", dynamic_ncols=True, desc=desc,
                        disable=not processes.is_primary())
        self._done = initial

    def after_chunk(self, c: Chunk) -> None:
        m = c.metrics
        self.bar.update(c.iteration - self._done)
        self._done = c.iteration
        names = {order[int(s)] for order, s in zip(self.orders, m["stage"][:, -1])}
        t = float(np.mean(m["temperature"][:, -1]))
        search = (f"acc {float(np.mean(m['acceptance'][:, -1])):.2f} | T {t:.3g}" if math.isfinite(t)
                  else f"sigma {float(np.mean(m['sigma'][:, -1])):.3g}")
        self.bar.set_postfix_str(f"stage {'/'.join(sorted(names))} | best U {float(np.min(m['best_U_mean'][:, -1])):.3f} | "
                                 f"{search} | {self.steps_per_chunk / c.seconds:,.0f} steps/s")

    def close(self) -> None:
        self.bar.close()


class StopSignal:
    """Turns SIGINT/SIGTERM into a request to stop at the next chunk boundary (on every process
    when any process got one); a second signal stops the process at once, as kill -9 would."""

    def __init__(self):
        self.signal = None
        self._old = {}

    def __enter__(self):
        sys.stderr.flush()
        self._terminal = os.dup(2)
        for s in (signal.SIGINT, signal.SIGTERM):
            self._old[s] = signal.signal(s, self._handle)
        if interrupts.received:  # a Ctrl-C while the job was starting, which a callback may have swallowed
            self.signal = interrupts.received[-1]
            tqdm.write("mjx-infant: got SIGINT while starting; saving at the end of the first chunk")
        return self

    def _handle(self, signum, _frame):
        if self.signal is not None:  # at once, as a kill would: a KeyboardInterrupt could land inside a callback
            # to the terminal itself: a checkpoint save may be capturing stderr (jobs/checkpoint.py)
            os.write(self._terminal, f"\nmjx-infant: a second {signal.Signals(signum).name}; stopping now without "
                     "saving (`mjx-infant resume` goes on from the last checkpoint)\n".encode())
            os._exit(128 + signum)
        self.signal = signum
        tqdm.write(f"mjx-infant: got {signal.Signals(signum).name}; saving at the end of this chunk")

    def requested(self) -> bool:
        return processes.any_process(self.signal is not None)

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
        os.close(self._terminal)


# Config sections whose keys can make the physics blow up, and those that set the gains.
_PHYSICS = ("floor", "sim", "body", "posture", "episode")
_GAINS = ("params", "tones")


def _changed(cfg: experiment.Config, sections: tuple[str, ...]) -> list[str]:
    """`key=value` of every key of `sections` that differs from the defaults."""
    def flat(d, prefix):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from flat(v, f"{prefix}{k}.")
            else:
                yield f"{prefix}{k}", v

    ours, base = config.to_dict(cfg), config.to_dict(experiment.Config())
    mine, theirs = dict(flat({s: ours[s] for s in sections}, "")), dict(flat({s: base[s] for s in sections}, ""))
    return [f"{k}={v}" for k, v in mine.items() if v != theirs[k]]


class NonfiniteGuard:
    """The loop's judge: a run fails once every rollout of its population has gone non-finite for
    `limit` iterations in a row (annealing cannot rank candidates that all score the non-finite
    penalty, so running on only wastes the budget). The failure stays; its reason says when the
    state went non-finite, which other terms did, and which config keys to suspect."""

    def __init__(self, cfgs: list[experiment.Config], limit: int, control_dt: float):
        self.cfgs, self.limit, self.control_dt = cfgs, limit, control_dt
        self._streak = [[] for _ in cfgs]  # rows of the current all-non-finite streak
        self.failures: list[str | None] = [None] * len(cfgs)

    def __call__(self, rows: list[list[dict]]) -> tuple:
        for r, run_rows in enumerate(rows):
            for row in run_rows:
                if self.failures[r] is not None:
                    break
                self._streak[r] = self._streak[r] + [row] if row["nonfinite_min"] >= 1.0 else []
                if len(self._streak[r]) >= self.limit:
                    self.failures[r] = self._reason(self.cfgs[r], self._streak[r])
        return tuple(self.failures)

    def _reason(self, cfg: experiment.Config, streak: list[dict]) -> str:
        first = streak[0]
        bad = [k[:-5] for k, v in first.items()
               if k.endswith("_mean") and k != "nonfinite_mean" and isinstance(v, float) and not math.isfinite(v)]
        early = first["nonfinite_time_max"] <= 2 * self.control_dt * (1 + 1e-5)  # times are float32
        physics = "floor.*, sim.*, body.* (the physics)"
        gains = "params.*_bounds, tones.stiffness_scale (the gains)"
        changed = _changed(cfg, _PHYSICS + _GAINS)
        t0, t1 = first["nonfinite_time_min"], first["nonfinite_time_max"]
        when = f"at {t0:.3g} s" if f"{t0:.3g}" == f"{t1:.3g}" else f"{t0:.3g}-{t1:.3g} s"
        return (f"every rollout of the population went non-finite for {len(streak)} iterations in a row "
                f"(iterations {streak[0]['iteration']}-{streak[-1]['iteration']}); the physics state went "
                f"non-finite first, {when} into the episode at iteration {first['iteration']}"
                + (f", and so did {', '.join(bad)}" if bad else ", every other term stayed finite")
                + f"; suspect keys: {physics + ', then ' + gains if early else gains + ', then ' + physics}"
                + (f"; changed from the defaults: {', '.join(changed)}" if changed else ""))
