"""SA iterations per second of the developmental annealer at several population sizes.

    python benchmarks/sa_bench.py [--config configs/paper.yaml] [--set KEY=VALUE ...] [--population 256 1024 4096] [--out FILE]

It times the job's own programs (`optim.programs`): the chains sharded over every visible device
and a run axis of one, as in `mjx-infant develop`. For each
population: build the run of the config (its episode length and schedule), time
`init` (one population evaluation) and the first chunk (compile included), then the steady
chunks. One SA iteration = one closed-loop rollout of every chain plus the annealer's update.
"""
from __future__ import annotations

import argparse
import time

import jax

from mjx_infant import experiment
from mjx_infant.optim import programs, shard

from _table import Table, machine_line


def _timed(f, *args):
    """f(*args) once it has finished on the device, and the seconds it took."""
    t0 = time.perf_counter()
    out = jax.block_until_ready(f(*args))
    return out, time.perf_counter() - t0


def measure(config: str, overrides: list[str], population: int, chunk: int, repeats: int) -> dict:
    cfg = experiment.load(config, [*overrides, f"anneal.population={population}"])
    run = experiment.make_run(cfg, chunk=chunk)
    kn = jax.tree.map(lambda a: a[None], experiment.knobs(cfg, run.space))  # a group of one run, as in the job
    mesh = shard.mesh(population)  # the job's layout: the chains split over every device
    with jax.set_mesh(mesh):  # as in the job: chunk reuses the rollout that init traced
        init, step, _, _ = programs.make(run, kn, population, mesh)
        state, t_init = _timed(init, kn)
        (state, _), t_first = _timed(step, state, kn)
        times = []
        for _ in range(repeats):
            (state, _), t = _timed(step, state, kn)
            times.append(t)
        per_iter = min(times) / chunk
        return {"devices": len(mesh.devices.flat), "population": population, "episode_s": cfg.episode.seconds, "init_s": t_init,
                "first_chunk_s": t_first, "s_per_iteration": per_iter,
                "steps_per_s": run.rollouts_per_iteration * run.steps_per_rollout / per_iter}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="configs/paper.yaml")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="config override, as in `mjx-infant develop --set`")
    ap.add_argument("--population", type=int, nargs="+", default=[256, 1024, 4096])
    ap.add_argument("--chunk", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", default=None, help="append the markdown table to this file")
    args = ap.parse_args()
    table = Table(f"{machine_line(args.config, args.overrides)}.", "",
                  ("| devices | population | episode s | init s (compile + 1 eval) | first chunk s | s / SA iteration | "
                   "SA iterations/s | physics steps/s |"), "|---:|---:|---:|---:|---:|---:|---:|---:|")
    for p in args.population:
        r = measure(args.config, args.overrides, p, args.chunk, args.repeats)
        table.row(f"| {r['devices']} | {p} | {r['episode_s']:g} | {r['init_s']:.1f} | {r['first_chunk_s']:.1f} | "
                  f"{r['s_per_iteration']:.3f} | {1 / r['s_per_iteration']:.2f} | {r['steps_per_s']:,.0f} |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()
