"""How closely each MJX backend follows MuJoCo C (float64, the reference implementation).

    python benchmarks/backend_vs_c.py [--batch 8] [--steps 500] [--out FILE]

Open loop from `bench.start_states` (the settled crawl posture with small random joint velocities,
hold torques applied): MuJoCo C's `mj_step`, MJX's JAX backend and MJX's Warp backend step the same
states; the first table gives the largest distance of the upper body's position from C's over the
batch, the second the largest difference from C's forces and accelerations in one forward pass.
"""
from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from mjx_infant import experiment
from mjx_infant.jobs import bench

from _table import Table


FIELDS = ("qfrc_bias", "qfrc_constraint", "qacc")


def _c_data(inf, qpos, qvel, ctrl) -> mujoco.MjData:
    d = mujoco.MjData(inf.model)
    d.qpos[:], d.qvel[:], d.ctrl[:] = qpos, qvel, ctrl
    return d


def c_positions(inf, qpos, qvel, ctrl, steps: int) -> np.ndarray:
    out = np.zeros((len(qpos), steps, 3))
    for b in range(len(qpos)):
        d = _c_data(inf, qpos[b], qvel[b], ctrl)
        for k in range(steps):
            mujoco.mj_step(inf.model, d)
            out[b, k] = d.qpos[:3]
    return out


def mjx_positions(inf, qpos, qvel, ctrl, steps: int) -> np.ndarray:
    d0 = inf.crawl_data(len(qpos)).replace(ctrl=jnp.asarray(ctrl))

    def run(q, v):
        step = lambda d, _: (lambda d: (d, d.qpos[:3]))(mjx.step(inf.mjx_model, d))  # noqa: E731
        return jax.lax.scan(step, d0.replace(qpos=q, qvel=v), None, length=steps)[1]

    return np.asarray(jax.jit(jax.vmap(run))(jnp.asarray(qpos), jnp.asarray(qvel)))


def forward_fields(inf, qpos, qvel, ctrl) -> dict[str, np.ndarray]:
    d0 = inf.crawl_data(len(qpos))
    fwd = jax.jit(jax.vmap(lambda q, v: mjx.forward(inf.mjx_model, d0.replace(qpos=q, qvel=v, ctrl=jnp.asarray(ctrl)))))
    d = fwd(jnp.asarray(qpos), jnp.asarray(qvel))
    return {f: np.asarray(getattr(d, f)) for f in FIELDS}


def c_forward_fields(inf, qpos, qvel, ctrl) -> dict[str, np.ndarray]:
    out = {f: [] for f in FIELDS}
    for q, v in zip(qpos, qvel):
        d = _c_data(inf, q, v, ctrl)
        mujoco.mj_forward(inf.model, d)
        for f in FIELDS:
            out[f].append(getattr(d, f).copy())
    return {f: np.asarray(x) for f, x in out.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--out", default=None, help="append the markdown table to this file")
    args = ap.parse_args()
    pos, fields = {}, {}
    for impl in ("jax", "warp"):
        inf = experiment.build(experiment.load(None, [f"sim.impl={impl}"]))
        qpos, qvel, ctrl = bench.start_states(inf, args.batch)
        if not pos:
            pos["C"] = c_positions(inf, qpos, qvel, ctrl, args.steps)
            fields["C"] = c_forward_fields(inf, qpos, qvel, ctrl)
        pos[impl] = mjx_positions(inf, qpos, qvel, ctrl, args.steps)
        fields[impl] = forward_fields(inf, qpos, qvel, ctrl)
    table = Table(f"Machine: {bench.machine()}. Default config, {args.batch} settled crawl states, hold torques.", "",
                  "| physics steps | JAX backend vs C [m] | Warp backend vs C [m] | Warp vs JAX [m] |",
                  "|---:|---:|---:|---:|")
    err = lambda a, b, k: np.abs(pos[a][:, k] - pos[b][:, k]).max()  # noqa: E731
    for k in sorted({min(n, args.steps) - 1 for n in (50, 100, 200, 500, args.steps)}):
        table.row(f"| {k + 1} | {err('jax', 'C', k):.2e} | {err('warp', 'C', k):.2e} | {err('warp', 'jax', k):.2e} |")
    table.row("")
    table.row("| one forward pass | largest |C| | JAX backend vs C | Warp backend vs C |")
    table.row("|---|---:|---:|---:|")
    for f in FIELDS:
        c = fields["C"][f]
        table.row(f"| {f} | {np.abs(c).max():.3g} | {np.abs(fields['jax'][f] - c).max():.2e} | "
                  f"{np.abs(fields['warp'][f] - c).max():.2e} |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()
