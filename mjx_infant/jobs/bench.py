"""Physics throughput of the infant body: batched MJX (jit + vmap + lax.scan) against MuJoCo C's
threaded `mujoco.rollout` on the same model, same start states and same open-loop controls; and
the closed loop on either engine.

Every rollout starts from the settled crawl posture with a small random joint velocity and applies
the settled hold torques open-loop, so the body stays on hands and knees (4 active contacts) for
the whole measurement. Compile time is reported apart from the steady-state rate.
"""
from __future__ import annotations

import dataclasses
import datetime
import os
import platform
import time
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx
from mujoco import rollout as mj_rollout

from mjx_infant import experiment
from mjx_infant.control import rollout
from mjx_infant.model.infant import Infant, settle


@dataclass
class Row:
    engine: str
    batch: int
    steps: int
    seconds: float  # steady state, best of the repeats
    compile_seconds: float  # first call minus a steady call (MJX only)

    @property
    def steps_per_second(self) -> float:
        return self.batch * self.steps / self.seconds


def start_states(infant: Infant, batch: int, seed: int = 0):
    """(qpos, qvel, ctrl) of `batch` settled crawl states with a small random joint velocity."""
    data = settle(infant)
    rng = np.random.default_rng(seed)
    qvel = np.tile(data.qvel, (batch, 1))
    qvel[:, infant.idx.dof] += 0.05 * rng.standard_normal((batch, len(infant.idx.dof)))
    return np.tile(data.qpos, (batch, 1)), qvel, np.asarray(data.ctrl).copy()


def _mjx_runner(mjx_model: mjx.Model, d0: mjx.Data, steps: int):
    def run(qpos: jax.Array, qvel: jax.Array) -> jax.Array:
        # The replace happens inside the vmap: Warp's shared contact pool must stay unbatched.
        with jax.default_matmul_precision("highest"):  # as in the rollout
            d, _ = jax.lax.scan(lambda d, _: (mjx.step(mjx_model, d), None), d0.replace(qpos=qpos, qvel=qvel), None,
                                length=steps)
        return d.qpos

    return jax.jit(jax.vmap(run))


def bench_mjx(infant: Infant, batch: int, steps: int, repeats: int = 3) -> Row:
    qpos, qvel, ctrl = start_states(infant, batch)
    d0 = infant.crawl_data(batch).replace(ctrl=jnp.asarray(ctrl))
    qpos, qvel = jnp.asarray(qpos), jnp.asarray(qvel)
    run = _mjx_runner(infant.mjx_model, d0, steps)
    out, first, best = _timed(run, repeats, qpos, qvel)
    if not np.all(np.isfinite(np.asarray(out))):
        raise FloatingPointError(f"MJX rollout at batch {batch} produced non-finite states")
    return Row("mjx", batch, steps, best, max(first - best, 0.0))


def _timed(f, repeats: int, *args):
    """(the first call's output, its seconds (compile included), the best of `repeats` more)."""
    t0 = time.perf_counter()
    out = jax.block_until_ready(f(*args))
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(f(*args))
        times.append(time.perf_counter() - t0)
    return out, first, min(times)


def bench_rollout(infant: Infant, cfg: experiment.Config, batch: int, steps: int, repeats: int = 3) -> Row:
    """Closed-loop rollouts (CPG + IK + PD + reflex + the infant's engine) of `batch` random parameter sets."""
    sub = cfg.episode.control_substeps
    episode = dataclasses.replace(cfg.episode, seconds=steps * infant.model.opt.timestep)
    space = experiment.space(cfg)
    run = rollout.make_rollout(infant, space, episode, worlds=batch)
    u = jax.random.uniform(jax.random.key(0), (batch, space.size), minval=0.3, maxval=0.7)
    p = jax.vmap(space.from_unit)(u)
    keys = jax.random.split(jax.random.key(1), batch)
    knobs = experiment.controller(cfg)
    f = jax.jit(jax.vmap(lambda p, k: run(p, k, knobs)))
    _, first, best = _timed(f, repeats, p, keys)
    return Row(f"closed loop ({'mujoco C' if infant.engine == 'c' else 'mjx'})", batch, (steps // sub) * sub, best,
               max(first - best, 0.0))


def bench_c(infant: Infant, batch: int, steps: int, nthread: int, repeats: int = 3) -> Row:
    qpos, qvel, ctrl = start_states(infant, batch)
    m = infant.model
    data = mujoco.MjData(m)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty((batch, mujoco.mj_stateSize(m, spec)))
    for i in range(batch):
        data.qpos[:], data.qvel[:] = qpos[i], qvel[i]
        mujoco.mj_getState(m, data, state[i], spec)
    control = np.broadcast_to(ctrl, (batch, steps, m.nu)).copy()
    datas = [mujoco.MjData(m) for _ in range(nthread)]
    times = []
    with mj_rollout.Rollout(nthread=nthread) as runner:
        for _ in range(repeats):
            t0 = time.perf_counter()
            out, _ = runner.rollout([m] * batch, datas, state, control, nstep=steps)
            times.append(time.perf_counter() - t0)
    if not np.all(np.isfinite(out)):
        raise FloatingPointError(f"MuJoCo C rollout at batch {batch} produced non-finite states")
    return Row(f"mujoco C ({nthread} threads)", batch, steps, min(times), 0.0)


def machine() -> str:
    dev = jax.devices()[0]
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{os.cpu_count()} x {cpu}; JAX {jax.__version__} on {dev.platform} ({dev.device_kind}); MuJoCo {mujoco.__version__}"


def table(rows: list[Row]) -> str:
    lines = ["| engine | batch | steps | steady s | steps/s | compile s |", "|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        comp = "-" if r.engine.startswith("mujoco C") else f"{r.compile_seconds:.1f}"
        lines.append(f"| {r.engine} | {r.batch} | {r.steps} | {r.seconds:.3f} | {r.steps_per_second:,.0f} | {comp} |")
    return "\n".join(lines)


def report(rows: list[Row], command: str, infant: Infant) -> str:
    m = infant.model
    sim = infant.sim
    return (f"### {datetime.date.today().isoformat()}: `{command}`\n\n"
            f"Machine: {machine()}.\n"
            f"Model: nq={m.nq}, nv={m.nv}, nu={m.nu}, {len(infant.idx.candidates)} contact candidates "
            f"(condim 3 pyramidal), timestep {m.opt.timestep}s, Newton {sim.solver_iterations} iterations / "
            f"{sim.ls_iterations} line search, joint limits {'on' if sim.joint_limits else 'off'}, "
            f"MJX backend {sim.impl}.\n\n"
            + table(rows) + "\n")


def run(config_path, overrides: list[str], batches: list[int], steps: int, repeats: int, closed_loop: list[int],
        c_threads: int, c_batches: list[int] | None, append: str | None, command: str) -> str:
    """`mjx-infant bench`: a row per engine and batch, printed as each finishes, then the report
    (appended to the file `append` when given); returns the report."""
    from mjx_infant import config

    cfg = experiment.load(config_path, overrides)
    # The MJX rows run the config's MJX backend (jax where it names auto or c); the C rows MuJoCo C.
    mjx_impl = cfg.sim.impl if cfg.sim.impl in ("jax", "warp") else "jax"
    inf = experiment.build(config.replace(cfg, sim=config.replace(cfg.sim, impl=mjx_impl)))
    print(f"machine: {machine()}", flush=True)
    rows = []

    def add(row: Row):
        rows.append(row)
        print(table([row]).splitlines()[-1], flush=True)

    for b in batches:
        add(bench_mjx(inf, b, steps, repeats))
    for b in closed_loop:
        add(bench_rollout(inf, cfg, b, steps, repeats))
    if c_threads != 0:
        threads = c_threads if c_threads > 0 else os.cpu_count()
        for b in c_batches or batches:
            add(bench_c(inf, b, steps, threads, repeats))
        c_inf = experiment.build(config.replace(cfg, sim=config.replace(cfg.sim, impl="c")))
        for b in closed_loop:  # the C engine's thread pool takes every core
            add(bench_rollout(c_inf, cfg, b, steps, repeats))
    text = report(rows, command, inf)
    print("\n" + text)
    if append:
        with open(append, "a") as f:
            f.write("\n" + text)
        print(f"appended to {append}")
    return text

