"""What bounds the MuJoCo C engine (`sim.impl=c`): its physics alone, its callback, or the rest of
the closed loop around the callback.

    python benchmarks/c_engine_bound.py [--config configs/paper.yaml] [--population 16 64 256] [--control-steps 100] [--out FILE]

For each population, three timings of the same number of control steps (each of
`episode.control_substeps` physics steps), from the settled crawl state:
- physics: `Batch.step(nstep=control_substeps)` under fixed controls (MuJoCo C alone, on its
  thread pool);
- callback: the engine's host function, which sets the state, recomputes the PD tones in numpy
  before every physics step, steps, and reads the state and observations back;
- closed loop: the whole jitted rollout (`mjx-infant bench --closed-loop`'s measurement), which
  adds the CPG, IK, reflex and objective in JAX and the callback's round trip.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from _table import Table, machine_line

from mjx_infant import experiment
from mjx_infant.jobs import bench
from mjx_infant.model import c_engine
from mjx_infant.model.infant import settle


def _best(f, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="configs/paper.yaml")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--population", type=int, nargs="+", default=[16, 64, 256])
    ap.add_argument("--control-steps", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", default=None, help="append the markdown table to this file")
    args = ap.parse_args()
    cfg = experiment.load(args.config, [*args.overrides, "sim.impl=c"])
    inf = experiment.build(cfg)
    sub, k = cfg.episode.control_substeps, args.control_steps
    phys = c_engine.Physics(inf, sub)
    rest = settle(inf)
    table = Table(f"{machine_line(args.config, args.overrides)}; {k} control steps of {sub} physics steps.", "",
                  "| population | physics ms / control step | callback ms / control step | closed loop ms / control step | "
                  "closed-loop physics steps/s |", "|---:|---:|---:|---:|---:|")
    for n in args.population:
        b, qpos, qvel, _, ctrl = phys.batch(n)[:5]

        def physics(b=b, qpos=qpos, qvel=qvel, ctrl=ctrl):
            qpos[:], qvel[:], ctrl[:] = rest.qpos, rest.qvel, rest.ctrl
            for _ in range(k):
                b.step(nstep=sub)

        bits = np.tile(np.concatenate([rest.qpos, rest.qvel, rest.qacc_warmstart]).view(np.uint32), (n, 1))
        target = np.tile(inf.qpos0[inf.idx.qpos], (n, 1)).astype(np.float32)
        gains = (target, np.full_like(target, 8.0), np.full_like(target, 0.2), np.zeros_like(target))

        def callback(s=bits, gains=gains):
            for _ in range(k):
                s = phys.step(s, *gains)[0]

        t_phys, t_cb = _best(physics, args.repeats), _best(callback, args.repeats)
        loop = bench.bench_rollout(inf, cfg, n, k * sub, args.repeats)
        table.row(f"| {n} | {1e3 * t_phys / k:.2f} | {1e3 * t_cb / k:.2f} | {1e3 * loop.seconds / (loop.steps // sub):.2f} | "
                  f"{loop.steps_per_second:,.0f} |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()
