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
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import yaml
from tqdm import tqdm

from mjx_infant import checkpoint, config as config_lib, develop, infant as infant_lib, shard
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


def start(config_path, overrides: list[str], run_dir: str | None, overwrite: bool,
          max_iterations: int | None = None) -> int:
    cfg = infant_lib.load(config_path, overrides)
    source = str(config_path) if config_path else "defaults"
    _check(cfg, source)
    if cfg.anneal.initial:  # the run folder's config must not depend on where resume is run from
        cfg = config_lib.replace(cfg, anneal=config_lib.replace(cfg.anneal, initial=str(Path(cfg.anneal.initial).resolve())))
    name = Path(config_path).stem if config_path else "default"
    run_dir = Path(run_dir) if run_dir else Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if run_dir.exists() and any(run_dir.iterdir()):
        if not overwrite:
            raise ConfigError(f"run folder {run_dir} already exists; use `mjx-infant resume {run_dir}` to continue "
                              "it, or pass --overwrite to start it again from scratch")
        for sub in ("metrics.jsonl", "summary.json", "best_params.json", "config.yaml"):
            (run_dir / sub).unlink(missing_ok=True)
        shutil.rmtree(run_dir / "checkpoints", ignore_errors=True)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.yaml").write_text(yaml.safe_dump(config_lib.to_dict(cfg), sort_keys=False))
    return _loop(run_dir, cfg, fresh=True, max_iterations=max_iterations)


def resume(run_dir: str, max_iterations: int | None = None) -> int:
    run_dir = Path(run_dir)
    path = run_dir / "config.yaml"
    if not path.is_file():
        raise ConfigError(f"{run_dir} is not a run folder (no config.yaml)")
    cfg = infant_lib.load(path)
    _check(cfg, str(path))
    return _loop(run_dir, cfg, fresh=False, max_iterations=max_iterations)


def _jsonable(v):
    v = np.asarray(v)
    return v.item() if v.ndim == 0 else v.tolist()


def _loop(run_dir: Path, cfg, fresh: bool, max_iterations: int | None = None) -> int:
    """Runs chunks until the schedule ends, a signal arrives, or `max_iterations` more are done
    (rounded up to whole chunks); it always stops at a chunk boundary with a checkpoint."""
    enable_compile_cache(cfg.run.compile_cache)
    inf = infant_lib.build(cfg)
    space = develop.params_lib.space(cfg.params)
    x0 = np.asarray(space.to_unit(space.load(cfg.anneal.initial))) if cfg.anneal.initial else None
    run = develop.make_run(inf, cfg, cfg.run.chunk, x0)
    total = run.schedule.total
    ckpts = checkpoint.Checkpoints(run_dir / "checkpoints", keep=cfg.run.keep_checkpoints)
    key = jax.random.key(cfg.anneal.seed)
    mesh = shard.mesh(cfg.anneal.population)
    abstract = jax.eval_shape(run.init, key)
    state_sh = shard.shardings(abstract, cfg.anneal.population, mesh)
    # The restore target carries the shardings, so a checkpoint saved on another device count
    # lands on this one's.
    target = jax.tree.map(lambda a, sh: jax.ShapeDtypeStruct(a.shape, a.dtype, sharding=sh), abstract, state_sh)
    init = jax.jit(run.init, out_shardings=state_sh)
    chunk = jax.jit(run.chunk, in_shardings=(state_sh,), out_shardings=(state_sh, None))
    metrics_path = run_dir / "metrics.jsonl"
    restored = None if fresh else ckpts.restore(target)
    if restored is None:
        if not fresh:
            tqdm.write(f"mjx-infant: no checkpoint in {run_dir / 'checkpoints'}; starting from iteration 0")
        t0 = time.perf_counter()
        state = jax.block_until_ready(init(key))
        wall = time.perf_counter() - t0
        ckpts.save(0, state, {"iteration": 0, "wall_seconds": wall})
        metrics_path.write_text("")
    else:
        state, meta = restored
        wall = float(meta["wall_seconds"])
        _truncate(metrics_path, int(state.iteration))
    it = int(state.iteration)
    stop_at = total if max_iterations is None else min(total, it + max_iterations)
    order = run.schedule.order
    steps_per_iter = cfg.anneal.population * run.steps_per_rollout
    bar = tqdm(total=total, initial=it, unit="it", dynamic_ncols=True, desc="develop")
    code = 0
    with _Stop() as stop, open(metrics_path, "a") as log:
        while it < total:
            t0 = time.perf_counter()
            state, m = chunk(state)
            m = jax.device_get(m)
            dt = time.perf_counter() - t0
            wall += dt
            for i in range(cfg.run.chunk):
                row = {k: _jsonable(v[i]) for k, v in m.items() if k != "best_x"}
                row["stage_name"] = order[row["stage"]]
                row["best_params"] = space.to_json(space.from_unit(jnp.asarray(m["best_x"][i])))
                log.write(json.dumps(row) + "\n")
            log.flush()
            it = int(state.iteration)
            last = {k: float(np.asarray(v[-1])) for k, v in m.items() if k != "best_x"}
            bar.update(cfg.run.chunk)
            bar.set_postfix_str(f"stage {order[int(last['stage'])]} | best U {last['best_U']:.3f} | "
                                f"acc {last['acceptance']:.2f} | T {last['temperature']:.3g} | "
                                f"{steps_per_iter * cfg.run.chunk / dt:,.0f} steps/s")
            pause = stop.signal is not None or it >= stop_at
            if it % cfg.run.checkpoint_every == 0 or it >= total or pause:
                ckpts.save(it, state, {"iteration": it, "wall_seconds": wall})
                _write_results(run_dir, space, run, state, it, total, wall)
            if pause and it < total:
                tqdm.write(f"mjx-infant: stopped at iteration {it} of {total}; continue with "
                           f"`mjx-infant resume {run_dir}`")
                code = 128 + stop.signal if stop.signal is not None else 0
                break
    bar.close()
    ckpts.close()
    if it >= total:
        print(f"done: {total} iterations in {wall:.1f} s; results in {run_dir}")
    return code


def _truncate(path: Path, iteration: int) -> None:
    """Keeps the metrics of iterations before `iteration` (what the checkpoint has done)."""
    if not path.exists():
        return
    keep = [line for line in path.read_text().splitlines() if line and json.loads(line)["iteration"] < iteration]
    path.write_text("".join(line + "\n" for line in keep))


def _write_results(run_dir: Path, space, run, state, it: int, total: int, wall: float) -> None:
    sa = state
    best = int(np.argmin(np.asarray(sa.best_f)))
    params = space.to_json(space.from_unit(sa.best_x[best]))
    terms = {k: _jsonable(v[best]) for k, v in state.best_aux._asdict().items()}
    (run_dir / "best_params.json").write_text(json.dumps(params, indent=2) + "\n")
    summary = {"iterations_done": it, "iterations_total": total, "finished": it >= total,
               "wall_seconds": wall, "best_U": float(sa.best_f[best]), "best_chain": best,
               "best_terms": terms, "best_params": params, "stages": list(run.schedule.order)}
    tmp = run_dir / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    os.replace(tmp, run_dir / "summary.json")
