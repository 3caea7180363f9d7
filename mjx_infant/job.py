"""The `develop` / `resume` batch job: run folder, progress bar, metrics log, checkpoints, signals.

Resumption is exact: the job only ever stops at a chunk boundary after saving (SIGINT/SIGTERM
finish the chunk in flight, save and exit), a hard kill loses at most the iterations since the last
checkpoint, and on resume the metrics log is cut back to the checkpoint's iteration before the
same chunks are replayed, so it neither repeats nor loses an iteration.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import yaml
from tqdm import tqdm

from mjx_infant import checkpoint, config as config_lib, develop, infant as infant_lib, rollout, shard
from mjx_infant.config import ConfigError


def _check(cfg, source: str) -> None:
    total = sum(getattr(cfg.schedule.stages, s).iterations for s in cfg.schedule.order)
    if cfg.run.checkpoint_every % cfg.run.chunk:
        raise ConfigError(f"'run.checkpoint_every' in {source}: {cfg.run.checkpoint_every} must be a multiple of "
                          f"run.chunk ({cfg.run.chunk})")
    if total % cfg.run.chunk:
        raise ConfigError(f"'schedule.stages.*.iterations' in {source}: the total over the stages ({total}) must be "
                          f"a multiple of run.chunk ({cfg.run.chunk})")
    if cfg.anneal.initial and not Path(cfg.anneal.initial).is_file():
        raise ConfigError(f"'anneal.initial' in {source}: {cfg.anneal.initial} does not exist")


def enable_compile_cache(path: str) -> None:
    if path:
        jax.config.update("jax_compilation_cache_dir", str(Path(path).expanduser()))
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


class _Stop:
    """Turns SIGINT/SIGTERM into a request to stop at the next chunk boundary."""

    def __init__(self):
        self.signal = None
        self._old = {}

    def __enter__(self):
        for s in (signal.SIGINT, signal.SIGTERM):
            self._old[s] = signal.signal(s, self._handle)
        return self

    def _handle(self, signum, _frame):
        if self.signal is not None:  # a second signal: stop now
            raise KeyboardInterrupt
        self.signal = signum
        tqdm.write(f"mjx-infant: got {signal.Signals(signum).name}; saving at the end of this chunk")

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)


def check_new(folder: Path, overwrite: bool, what: str) -> None:
    """An existing folder is never started again without `overwrite` (checked on every process
    before any writes one)."""
    exists = folder.exists() and any(folder.iterdir())
    shard.barrier(f"checked {folder}")
    if exists and not overwrite:
        raise ConfigError(f"{what} folder {folder} already exists; use `mjx-infant resume {folder}` to continue "
                          "it, or pass --overwrite to start it again from scratch")


def prepare(run_dir: Path, cfg) -> None:
    """Creates (or clears) a run folder holding the resolved `config.yaml` (after `check_new`)."""
    if run_dir.exists():
        for sub in ("metrics.jsonl", "summary.json", "best_params.json", "config.yaml"):
            (run_dir / sub).unlink(missing_ok=True)
        shutil.rmtree(run_dir / "checkpoints", ignore_errors=True)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(config_lib.to_dict(cfg), sort_keys=False))


def resolve(cfg, source: str):
    """Checks a loaded config and makes it independent of the working directory."""
    _check(cfg, source)
    if cfg.anneal.initial:  # the run folder's config must not depend on where resume is run from
        cfg = config_lib.replace(cfg, anneal=config_lib.replace(cfg.anneal, initial=str(Path(cfg.anneal.initial).resolve())))
    return cfg


def start(config_path, overrides: list[str], run_dir: str | None, overwrite: bool,
          max_iterations: int | None = None) -> int:
    cfg = resolve(infant_lib.load(config_path, overrides), str(config_path) if config_path else "defaults")
    name = Path(config_path).stem if config_path else "default"
    # Several processes need one name; without --run-dir the primary's clock picks it.
    stamp = shard.broadcast_text(time.strftime("%Y%m%d-%H%M%S"))
    run_dir = Path(run_dir) if run_dir else Path("runs") / f"{name}-{stamp}"
    check_new(run_dir, overwrite, "run")
    if shard.is_primary():
        prepare(run_dir, cfg)
    shard.barrier("prepared")
    return run_group([run_dir], fresh=True, max_iterations=max_iterations)


def load_run(run_dir: Path):
    path = run_dir / "config.yaml"
    if not path.is_file():
        raise ConfigError(f"{run_dir} is not a run folder (no config.yaml)")
    cfg = infant_lib.load(path)
    _check(cfg, str(path))
    return cfg


def resume(run_dir: str, max_iterations: int | None = None) -> int:
    return run_group([Path(run_dir)], fresh=False, max_iterations=max_iterations)


def _jsonable(v):
    v = np.asarray(v)
    return v.item() if v.ndim == 0 else v.tolist()


def _stack(trees: list):
    """PyTrees of the same structure, stacked on a new leading (run) axis."""
    return jax.tree.map(lambda *xs: jnp.stack(xs), *trees)


def _restore(ckpts: list[checkpoint.Checkpoints], target):
    """The newest step that every run of the group can read (a hard kill between two runs' saves
    leaves them one step apart); steps after it are dropped, since the replay saves them again."""
    common = set.intersection(*(set(c.steps()) for c in ckpts))
    for step in sorted(common, reverse=True):
        got = [c.restore(target, step=step) for c in ckpts]
        if all(g is not None for g in got):
            for c in ckpts:
                c.discard_after(step)
            return got
    return None


def run_group(run_dirs: list[Path], fresh: bool, max_iterations: int | None = None, desc: str = "develop") -> int:
    """Runs the runs in `run_dirs` (whose configs share a `develop.static_signature`) as one
    program, vmapped over a leading run axis, until the schedule ends, a signal arrives, or
    `max_iterations` more are done (rounded up to whole chunks). It always stops at a chunk
    boundary with a checkpoint in every run folder; each folder is a complete, resumable run."""
    cfgs = [load_run(d) for d in run_dirs]
    signature = develop.static_signature(cfgs[0])
    for d, c in zip(run_dirs[1:], cfgs[1:]):
        if develop.static_signature(c) != signature:
            raise ConfigError(f"{d}: its config differs from {run_dirs[0]}'s in a key outside develop.NUMERIC "
                              "(a shape or structure), so the two cannot run as one program")
    cfg = cfgs[0]
    enable_compile_cache(cfg.run.compile_cache)
    run = develop.make_run(infant_lib.build(cfg), cfg, cfg.run.chunk, runs=len(run_dirs))
    knobs = _stack([develop.knobs(c, run.space) for c in cfgs])
    ckpts = [checkpoint.Checkpoints(d / "checkpoints", keep=cfg.run.keep_checkpoints) for d in run_dirs]
    # Traced under the mesh, init and chunk see the same array types, so chunk reuses the rollout
    # that init traced (a second trace costs ~10 s of start-up on a CPU).
    mesh = shard.mesh(cfg.anneal.population)
    with jax.set_mesh(mesh):
        return _drive(_Group(run_dirs, cfgs, knobs, ckpts), run, mesh, fresh, max_iterations, desc)


class _Group(NamedTuple):
    """The runs of one program, in run-axis order."""

    dirs: list[Path]
    cfgs: list
    knobs: object  # their develop.knobs, stacked
    ckpts: list[checkpoint.Checkpoints]


class Programs(NamedTuple):
    init: Callable  # stacked knobs -> state, sharded over the chains
    chunk: Callable  # (state, knobs) -> (state, replicated metrics)
    state_sharding: object
    target: object  # one run's abstract state with its shardings: the restore target


def programs(run: develop.Run, knobs, population: int, mesh) -> Programs:
    """The job's jitted programs over a leading run axis (what `benchmarks/sa_bench.py` times too).
    Call and trace them under `jax.set_mesh(mesh)` (see `run_group`)."""

    def init_sharded(kn):  # the shardings follow from the output's shapes, so init is traced once
        state = jax.vmap(run.init)(kn)
        return jax.lax.with_sharding_constraint(state, shard.shardings(state, population, mesh, axis=1))

    init = jax.jit(init_sharded)
    abstract = init.eval_shape(knobs)
    state_sh = shard.shardings(abstract, population, mesh, axis=1)
    # One run's restore target (the stacked shapes without the run axis) carries the shardings,
    # so a checkpoint saved on another device count lands on this one's.
    one = jax.tree.map(lambda a: jax.ShapeDtypeStruct(a.shape[1:], a.dtype), abstract)
    target = jax.tree.map(lambda a, sh: jax.ShapeDtypeStruct(a.shape, a.dtype, sharding=sh), one,
                          shard.shardings(one, population, mesh))
    # Metrics come back replicated, so every process can read them (and results come from them).
    chunk = jax.jit(jax.vmap(run.chunk), in_shardings=(state_sh, None),
                    out_shardings=(state_sh, shard.replicated(mesh)))
    return Programs(init, chunk, state_sh, target)


def _drive(group: _Group, run: develop.Run, mesh, fresh: bool, max_iterations: int | None, desc: str) -> int:
    """`run_group`'s loop: init or restore, then chunks with metrics, checkpoints and stops."""
    run_dirs, cfgs, knobs, ckpts = group
    cfg, space, total, pop = cfgs[0], run.space, run.schedule.total, cfgs[0].anneal.population
    init, chunk, state_sh, target = programs(run, knobs, pop, mesh)
    primary = shard.is_primary()
    restored = None if fresh else _restore(ckpts, target)
    if restored is None:
        if not fresh:
            tqdm.write(f"mjx-infant: no checkpoint in {run_dirs[0] / 'checkpoints'}"
                       f"{' (or another run of the group)' if len(run_dirs) > 1 else ''}; starting from iteration 0")
        t0 = time.perf_counter()
        state = jax.block_until_ready(init(knobs))
        wall = time.perf_counter() - t0
        _save(ckpts, state, 0, wall)
        for d in run_dirs:
            if primary:
                (d / "metrics.jsonl").write_text("")
    else:
        wall = float(restored[0][1]["wall_seconds"])
        state = jax.device_put(_stack([s for s, _ in restored]), state_sh)
        for d in run_dirs:
            if primary:
                _truncate(d / "metrics.jsonl", int(state.iteration[0]))
    it = int(state.iteration[0])
    stop_at = total if max_iterations is None else min(total, it + max_iterations)
    steps_per_chunk = len(run_dirs) * pop * run.steps_per_rollout * cfg.run.chunk
    bar = tqdm(total=total, initial=it, unit="it", dynamic_ncols=True, desc=desc, disable=not primary)
    code = 0
    logs = [open(d / "metrics.jsonl", "a") if primary else None for d in run_dirs]
    with _Stop() as stop:
        while it < total:
            t0 = time.perf_counter()
            state, m = chunk(state, knobs)
            m = jax.device_get(m)
            dt = time.perf_counter() - t0
            wall += dt
            rows = [[_row(m, r, i, space, c.schedule.order) for i in range(cfg.run.chunk)] for r, c in enumerate(cfgs)]
            for log, run_rows in zip(logs, rows):
                if log is not None:
                    log.write("".join(json.dumps(row) + "\n" for row in run_rows))
                    log.flush()
            it = int(state.iteration[0])
            bar.update(cfg.run.chunk)
            best = float(np.min(m["best_U"][:, -1]))
            names = {c.schedule.order[int(s)] for c, s in zip(cfgs, m["stage"][:, -1])}
            bar.set_postfix_str(f"stage {'/'.join(sorted(names))} | best U {best:.3f} | "
                                f"acc {float(np.mean(m['acceptance'][:, -1])):.2f} | "
                                f"T {float(np.mean(m['temperature'][:, -1])):.3g} | {steps_per_chunk / dt:,.0f} steps/s")
            stopping = shard.any_process(stop.signal is not None)
            pause = stopping or it >= stop_at
            if it % cfg.run.checkpoint_every == 0 or it >= total or pause:
                _save(ckpts, state, it, wall)
                if primary:
                    for d, c, run_rows in zip(run_dirs, cfgs, rows):
                        _write_results(d, c.schedule.order, run_rows[-1], it, total, wall)
            if pause and it < total:
                where = run_dirs[0] if len(run_dirs) == 1 else "the sweep folder"
                tqdm.write(f"mjx-infant: stopped at iteration {it} of {total}; continue with `mjx-infant resume {where}`")
                code = 128 + (stop.signal or signal.SIGTERM) if stopping else 0
                break
    for log in logs:
        if log is not None:
            log.close()
    bar.close()
    for c in ckpts:
        c.close()
    if it >= total and len(run_dirs) == 1 and primary:
        print(f"done: {total} iterations in {wall:.1f} s; results in {run_dirs[0]}")
    return code


def _save(ckpts, state, it: int, wall: float) -> None:
    for r, c in enumerate(ckpts):
        c.save(it, jax.tree.map(lambda a: a[r], state), {"iteration": it, "wall_seconds": wall})


def _truncate(path: Path, iteration: int) -> None:
    """Keeps the metrics of iterations before `iteration` (what the checkpoint has done)."""
    if not path.exists():
        return
    keep = [line for line in path.read_text().splitlines() if line and json.loads(line)["iteration"] < iteration]
    path.write_text("".join(line + "\n" for line in keep))


def _row(m: dict, r: int, i: int, space, order) -> dict:
    """Run `r`'s metrics row of iteration `i` of a chunk, as JSON-ready values."""
    row = {k: _jsonable(v[r, i]) for k, v in m.items() if k != "best_x"}
    row["stage_name"] = order[row["stage"]]
    row["best_params"] = space.to_json(space.from_unit(jnp.asarray(m["best_x"][r, i])))
    return row


def _write_results(run_dir: Path, order, row: dict, it: int, total: int, wall: float) -> None:
    """summary.json and best_params.json from the last iteration's metrics row (the population's
    best so far is in every row, so no process needs the sharded state on its host)."""
    terms = {k: row[f"best_{k}"] for k in rollout.Terms._fields}
    (run_dir / "best_params.json").write_text(json.dumps(row["best_params"], indent=2) + "\n")
    summary = {"iterations_done": it, "iterations_total": total, "finished": it >= total,
               "wall_seconds": wall, "best_U": row["best_U"], "best_chain": row["best_chain"],
               "best_terms": terms, "best_params": row["best_params"], "stages": list(order)}
    tmp = run_dir / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    os.replace(tmp, run_dir / "summary.json")
