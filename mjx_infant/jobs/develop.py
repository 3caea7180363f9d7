"""The `develop` / `resume` job: a run folder (or the points of a sweep group) driven through the
stage schedule by the loop in `loop`, with the hooks of `hooks`.

Resumption is exact: the job only ever stops at a chunk boundary after saving (SIGINT/SIGTERM
finish the chunk in flight, save and exit), a hard kill loses at most the iterations since the last
checkpoint, and on resume the metrics log is cut back to the checkpoint's iteration before the
same chunks are replayed, so it neither repeats nor loses an iteration. A metrics log that holds
fewer rows than the newest checkpoint's iteration (damaged, cut or deleted) resumes from the
newest checkpoint it still reaches, which replays the missing rows exactly, or is refused. A
resume checks the folder's fingerprint first (`fingerprint`): a changed config or code is refused.
"""
from __future__ import annotations

import shutil
import signal
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from jax.experimental.compilation_cache import compilation_cache
from tqdm import tqdm

from mjx_infant import config, experiment
from mjx_infant.errors import ConfigError, UsageError
from mjx_infant.jobs import fingerprint, hooks, lock, loop, processes
from mjx_infant.jobs.checkpoint import Checkpoints
from mjx_infant.jobs.runfolder import RunFolder, check_new
from mjx_infant.optim import programs, shard


def enable_compile_cache(path: str) -> None:
    if path and jax.config.jax_compilation_cache_dir != str(Path(path).expanduser()):
        jax.config.update("jax_compilation_cache_dir", str(Path(path).expanduser()))
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
        # JAX decides at a process's first compile whether to use a cache, and keeps that: in a
        # process that compiled before (a notebook, a test), the new folder is used only after this
        compilation_cache.reset_cache()


def resolve(cfg: experiment.Config, source: str) -> experiment.Config:
    """Checks a loaded config and makes it independent of the working directory and of the host
    (`sim.impl=auto` becomes the engine it picks here, so a resume elsewhere runs the same one)."""
    experiment.check(cfg, source)
    cfg = experiment.resolve(cfg)
    if cfg.anneal.initial:  # the run folder's config must not depend on where resume is run from
        cfg = config.replace(cfg, anneal=config.replace(cfg.anneal, initial=str(Path(cfg.anneal.initial).resolve())))
    return cfg


def start(config_path, overrides: list[str], run_dir: str | None, overwrite: bool,
          max_iterations: int | None = None) -> int:
    cfg = resolve(experiment.load(config_path, overrides), str(config_path) if config_path else "defaults")
    name = Path(config_path).stem if config_path else "default"
    # Several processes need one name; without --run-dir the primary's clock picks it.
    stamp = processes.broadcast_text(time.strftime("%Y%m%d-%H%M%S"))
    folder = RunFolder(Path(run_dir) if run_dir else Path("runs") / f"{name}-{stamp}")
    new = not folder.path.exists()
    with lock.held([(folder.lock_file, folder.path)]):
        check_new(folder.path, overwrite, "run")
        if processes.is_primary():
            _writing(folder, folder.prepare, cfg)
        processes.barrier("prepared")
        try:
            return _run_group([folder], fresh=True, max_iterations=max_iterations, resume_with=None)
        except BaseException:
            # a run that stopped before it saved any step (out of memory, a population the devices
            # cannot split, a full disk at step 0) leaves nothing worth resuming: the folder it made
            # goes, so the retry needs no --overwrite. A saved step 0 is a start to resume from, and
            # a folder made again under the job (its lock gone) is not the job's.
            if new and processes.is_primary() and not folder.checkpoint_steps() and not lock.replaced(folder.lock_file):
                shutil.rmtree(folder.path, ignore_errors=True)
            raise


def resume(run_dir: str, max_iterations: int | None = None, accept_changes: bool = False) -> int:
    folder = RunFolder(run_dir)
    if folder.failed():
        raise UsageError(f"run {folder.path} failed: {folder.summary().get('reason', '?')}. Fix its config and start "
                         "it again with `mjx-infant develop CONFIG --run-dir ... --overwrite`")
    return run_group([folder.path], fresh=False, max_iterations=max_iterations, accept_changes=accept_changes)


def _writing(folder: RunFolder, write, *args):
    """`write(*args)`, with an unwritable folder or a full disk as a one-line UsageError."""
    try:
        return write(*args)
    except OSError as e:
        raise UsageError(f"cannot write to {folder.path}: {e.strerror or e}") from None


def _stack(trees: list):
    """PyTrees of the same structure, stacked on a new leading (run) axis."""
    return jax.tree.map(lambda *xs: jnp.stack(xs), *trees)


def _restore(ckpts: list[Checkpoints], target, limit: int):
    """The newest step at or before `limit` that every run of the group can read (a hard kill
    between two runs' saves leaves them one step apart); steps after it are dropped, since the
    replay saves them again."""
    common = set.intersection(*(set(c.steps()) for c in ckpts))
    for step in sorted((s for s in common if s <= limit), reverse=True):
        got = [c.restore(target, step=step) for c in ckpts]
        if all(g is not None for g in got):
            for c in ckpts:
                c.discard_after(step)
            return got
    return None


def _metrics_reach(folders: list[RunFolder], ckpts: list[Checkpoints]) -> tuple[int, list]:
    """(the last iteration every run's metrics log still reaches, each run's kept lines). Where a
    log ends before its newest checkpoint, the resume goes back to a checkpoint it reaches (said
    on the terminal), so that the replay writes the missing rows again."""
    reach, kept = None, []
    for f, c in zip(folders, ckpts):
        lines, why = f.metrics_prefix()
        newest = max(c.steps(), default=0)
        if len(lines) < newest and processes.is_primary():
            holds = {0: "no iteration", 1: "iteration 0"}.get(len(lines), f"iterations 0-{len(lines) - 1}")
            tqdm.write(f"mjx-infant: {why or f'{f.metrics_file} ends at row {len(lines)}'}: it holds {holds} "
                       f"while the newest checkpoint is at iteration {newest}; resuming from a checkpoint it "
                       "reaches, so the replay writes the rest again")
        reach = len(lines) if reach is None else min(reach, len(lines))
        kept.append(lines)
    return reach, kept


def _jsonable(v):
    v = np.asarray(v)
    return v.item() if v.ndim == 0 else v.tolist()


def _rows(m: dict, space, orders: list, chunk: int) -> list[list[dict]]:
    """Each run's metrics rows of one chunk, as JSON-ready values."""
    def row(r, i):
        out = {k: _jsonable(v[r, i]) for k, v in m.items() if k != "best_x"}
        out["stage_name"] = orders[r][out["stage"]]
        out["best_stage_name"] = orders[r][out["best_stage"]]
        out["best_params"] = space.to_json(space.from_unit(jnp.asarray(m["best_x"][r, i])))
        return out

    return [[row(r, i) for i in range(chunk)] for r in range(len(orders))]


def run_group(run_dirs: list[Path], fresh: bool, max_iterations: int | None = None, desc: str = "develop",
              accept_changes: bool = False, resume_with: str | None = None) -> int:
    """Runs the runs in `run_dirs` (whose configs share an `experiment.static_signature`) as one
    program, vmapped over a leading run axis, until the schedule ends, a signal arrives,
    `max_iterations` more are done (rounded up to whole chunks), or every run has failed
    (`hooks.NonfiniteGuard`). It always stops at a chunk boundary with a checkpoint in every run
    folder; each folder is a complete run, resumable unless it failed. The folders stay locked
    while it runs. A resume (`fresh` False) first checks each folder's fingerprint
    (`accept_changes`: go on under a changed config or code, recording it). `resume_with`: the
    command that continues the job, said when it stops (default: `mjx-infant resume` of the one
    folder). Returns the exit status: 0, 128 + the signal, or 1 when a run failed."""
    folders = [RunFolder(d) for d in run_dirs]
    with lock.held([(f.lock_file, f.path) for f in folders]):
        if not fresh and processes.is_primary():
            for f in folders:
                fp = fingerprint.check(f.fingerprint_file, f.load_config(), accept_changes, f.log)
                if fp is not None:
                    _writing(f, f.record_fingerprint, fp)
        processes.barrier("fingerprints checked")
        return _run_group(folders, fresh, max_iterations, desc,
                          resume_with or f"mjx-infant resume {folders[0].path}")


def _run_group(folders: list[RunFolder], fresh: bool, max_iterations: int | None, desc: str = "develop",
               resume_with: str | None = None) -> int:
    """`run_group` within the folders' locks; `resume_with` None: a run that `start` made, removed
    when it saved nothing (`Checkpoints`)."""
    cfgs = [f.load_config() for f in folders]
    signature = experiment.static_signature(cfgs[0])
    for f, c in zip(folders[1:], cfgs[1:]):
        if experiment.static_signature(c) != signature:
            raise ConfigError(f"{f.path}: its config differs from {folders[0].path}'s in a key outside "
                              "experiment.NUMERIC (a shape or structure), so the two cannot run as one program")
    cfg = cfgs[0]
    enable_compile_cache(cfg.run.compile_cache)
    pop = cfg.anneal.population
    mesh = shard.mesh(pop)
    dev, progs, knobs = _compiled(cfgs, signature, mesh)
    ckpts = [Checkpoints(f.checkpoints, f.broken_checkpoints, f.log_file, keep=cfg.run.keep_checkpoints,
                         resume_with=resume_with) for f in folders]
    judge = hooks.NonfiniteGuard(cfgs, cfg.run.max_nonfinite_iterations,
                                 cfg.sim.timestep * cfg.episode.control_substeps)
    log = bar = None
    try:
        with jax.set_mesh(mesh):
            state, wall = _start(folders, ckpts, progs, knobs, fresh)
            it, total = int(state.iteration[0]), dev.schedule.total
            orders = [c.schedule.order for c in cfgs]
            if it >= total and not all(f.finished() for f in folders):  # the results were lost after the end
                if processes.is_primary():
                    tqdm.write("mjx-infant: the run had ended at its last checkpoint; rewriting its results")
                rows = [f.metrics()[-1] for f in folders] if processes.is_primary() else [{}] * len(folders)
                _writing(folders[0], hooks.write_results, folders, orders, rows, (None,) * len(folders), it, total,
                         wall, state, dev.space)
            log = _writing(folders[0], hooks.MetricsLog, folders)
            steps = len(folders) * dev.rollouts_per_iteration * dev.steps_per_rollout * cfg.run.chunk
            bar = hooks.Progress(total, it, steps, orders, desc)
            with hooks.StopSignal() as stop:
                _, it, stopped, failures = loop.drive(
                    progs.chunk, state, knobs, total=total, wall=wall,
                    stop_at=total if max_iterations is None else min(total, it + max_iterations),
                    to_rows=lambda m: _rows(m, dev.space, orders, cfg.run.chunk), judge=judge,
                    hooks=[hooks.FolderGuard(folders), log,
                           hooks.Checkpointing(folders, ckpts, orders, cfg.run.checkpoint_every, dev.space), bar],
                    stop_requested=stop.requested)
                code = 128 + (stop.signal or signal.SIGTERM) if stopped and it < total else 0
    finally:
        for h in (log, bar):
            if h is not None:
                h.close()
        for c in ckpts:
            c.close()
    failed = [(f, why) for f, why in zip(folders, failures) if why is not None]
    if failed:
        if processes.is_primary():
            for f, why in failed:
                f.log(f"run failed at iteration {it}: {why}")
                tqdm.write(f"mjx-infant: error: run {f.path} failed at iteration {it}: {why}", file=sys.stderr)
        return code or 1
    if it < total:
        tqdm.write(f"mjx-infant: stopped at iteration {it} of {total}; continue with "
                   f"`{resume_with or f'mjx-infant resume {folders[0].path}'}`")
    elif len(folders) == 1 and processes.is_primary():
        print(f"done: {total} iterations in {folders[0].summary().get('wall_seconds', wall):.1f} s; "
              f"results in {folders[0].path}")
    return code


# The last few groups' programs, so that a job run again in one process (a notebook, a test, a
# sweep's groups) with the same static signature reuses them instead of building the body and
# compiling again (seconds on a CPU; the C engine's programs, which call back into MuJoCo, never
# reach JAX's persistent cache). Equal signatures already share one program within a sweep group.
_COMPILED: dict[tuple, tuple] = {}
_KEEP = 4


def _compiled(cfgs: list[experiment.Config], signature: str, mesh):
    """(Development, Programs, stacked knobs) of a group of configs with one static signature."""
    key = (signature, len(cfgs), mesh)
    dev, progs = _COMPILED.pop(key, (None, None))
    if dev is None:
        dev = experiment.make_run(cfgs[0], runs=len(cfgs))
    knobs = _stack([experiment.knobs(c, dev.space) for c in cfgs])
    if progs is None:
        with jax.set_mesh(mesh):
            progs = programs.make(dev, knobs, cfgs[0].anneal.population, mesh)
            progs = progs._replace(chunk=_fitting(progs, knobs, cfgs))
    while len(_COMPILED) >= _KEEP:
        _COMPILED.pop(next(iter(_COMPILED)))  # the least recently used
    _COMPILED[key] = dev, progs
    return dev, progs, knobs


def _fitting(progs: programs.Programs, knobs, cfgs: list[experiment.Config]):
    """The chunk program compiled before anything runs, refused (UsageError) where its buffers
    cannot fit in the devices' free memory: `init` would otherwise allocate the whole state first
    and the step-0 save copy it to the host (10.8 GB at anneal.population=10000000 on a CPU) before
    the chunk ran out of memory. The compiled chunk serves the job's calls (a jitted call would
    compile it again)."""
    compiled = progs.chunk.lower(jax.eval_shape(progs.init, knobs), knobs).compile()
    stats = compiled.memory_analysis()
    need = (stats.argument_size_in_bytes + stats.output_size_in_bytes + stats.temp_size_in_bytes
            - stats.alias_size_in_bytes) if stats is not None else 0
    free = _free_bytes()
    if processes.any_process(free is not None and need > free):
        points = f" x {len(cfgs)} points" if len(cfgs) > 1 else ""
        raise UsageError(f"anneal.population={cfgs[0].anneal.population}{points} needs {need / 1e9:.1f} GB per "
                         f"device for a chunk's buffers, and {free / 1e9 if free else 0:.1f} GB are free; lower "
                         "anneal.population, episode.seconds, run.chunk or the points per sweep group")
    return compiled


def _free_bytes() -> int | None:
    """The least free memory of this process's devices: an accelerator's own, or the host's share
    for CPU devices (which share it); None where it cannot be told."""
    devices = jax.local_devices()
    free = []
    for d in devices:
        stats = d.memory_stats()
        if stats and "bytes_limit" in stats:
            free.append(stats["bytes_limit"] - stats.get("bytes_in_use", 0))
    if free:
        return min(free)
    try:
        with open("/proc/meminfo") as f:
            available = next(int(line.split()[1]) * 1024 for line in f if line.startswith("MemAvailable:"))
    except (OSError, StopIteration, ValueError):
        return None
    return available // len(devices)


def _start(folders: list[RunFolder], ckpts: list[Checkpoints], progs: programs.Programs, knobs, fresh: bool):
    """The group's state and wall time so far: restored from the newest common checkpoint, or
    initialised (and saved as step 0) when there is none or `fresh`."""
    restored = None
    if not fresh:
        reach, kept = _metrics_reach(folders, ckpts)
        restored = _restore(ckpts, progs.target, reach)
    if restored is not None:
        state = jax.device_put(_stack([s for s, _ in restored]), progs.state_sharding)
        if processes.is_primary():
            for f, lines in zip(folders, kept):
                _writing(f, f.keep_metrics, lines[:int(state.iteration[0])])
        return state, float(restored[0][1]["wall_seconds"])
    if not fresh:
        saved = [c.steps() for c in ckpts]
        if any(saved):
            raise UsageError(f"cannot resume {', '.join(str(f.path) for f in folders)} without a gap: no checkpoint "
                             f"at or before iteration {reach} (what the metrics log reaches) is left (steps: "
                             f"{'; '.join(', '.join(map(str, s)) or 'none' for s in saved)}); start it again with "
                             "`mjx-infant develop CONFIG --run-dir ... --overwrite`")
        tqdm.write(f"mjx-infant: no checkpoint in {folders[0].checkpoints}"
                   f"{' (or another run of the group)' if len(folders) > 1 else ''}; starting from iteration 0")
    t0 = time.perf_counter()
    state = jax.block_until_ready(progs.init(knobs))
    wall = time.perf_counter() - t0
    hooks.save(ckpts, state, 0, wall)
    if processes.is_primary():
        for f in folders:
            _writing(f, f.metrics_file.write_text, "")
    return state, wall
