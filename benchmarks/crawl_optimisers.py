"""The optimisers on the crawl's own objective: U of the best point after the same number of
search rollouts, on `configs/paper.yaml`'s first stage (tones: alpha/w 0.9, the gain groups
unfrozen one after another, reflex off) from its untrained start, at a CPU size.

    python benchmarks/crawl_optimisers.py [--population 8] [--iterations 20] [--seconds 1] [--seeds 3]
                                          [--optimisers walkers chains chains+sel tempering cma_es snes open_es]

Each optimiser runs the develop program itself (`optim.programs`), as `mjx-infant develop` would:
the annealer's modes evaluate each chain twice per iteration (the paired noise protocol), an
evosax strategy once per member, so the strategies get twice the iterations and every optimiser
spends the same search rollouts. `MODE+sel` is the annealer mode with `anneal.selection: 1`. The
score is `best_U_mean`: the final best point's U re-evaluated on `anneal.best_evals` fresh keys
(unbiased, unlike the stored best). Median [IQR] over the seeds.
"""
from __future__ import annotations

import argparse
import time

import jax
import numpy as np

from mjx_infant import experiment
from mjx_infant.optim import anneal, programs, shard

from _table import Table, machine_line


def run_one(config: str, overrides: list[str], chunk: int):
    cfg = experiment.load(config, overrides)
    dev = experiment.make_run(cfg, chunk=chunk)
    kn = jax.tree.map(lambda a: a[None], experiment.knobs(cfg, dev.space))
    mesh = shard.mesh(cfg.anneal.population)
    with jax.set_mesh(mesh):
        progs = programs.make(dev, kn, cfg.anneal.population, mesh)
        state = progs.init(kn)
        _, m = jax.block_until_ready(progs.chunk(state, kn))
    return {k: np.asarray(v)[0] for k, v in m.items()}, dev


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="configs/paper.yaml")
    ap.add_argument("--population", type=int, default=8)
    ap.add_argument("--iterations", type=int, default=20, help="annealer iterations (strategies get twice as many)")
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--optimisers", nargs="+", default=["walkers", "chains", "chains+sel", "tempering", "cma_es",
                                                         "snes", "open_es"])
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    common = [f"anneal.population={args.population}", f"episode.seconds={args.seconds}", "schedule.order=[tones]",
              "anneal.reheat=1"]
    table = Table(f"{machine_line(args.config, common)}. {args.seeds} seeds; U of the final best re-evaluated "
                  "on fresh keys (best_U_mean), median [IQR]; tones stage weights.", "",
                  "| optimiser | iterations | search rollouts | best_U_mean | untrained start's U | seconds |",
                  "|---|---:|---:|---|---:|---:|")
    for opt in args.optimisers:
        mode, _, sel = opt.partition("+")
        sa = mode in anneal.MODES
        iters = args.iterations * (1 if sa else 2)
        finals, starts, t0 = [], [], time.perf_counter()
        for seed in range(args.seeds):
            over = common + [f"anneal.mode={mode}", f"anneal.seed={seed}", f"schedule.stages.tones.iterations={iters}",
                             f"anneal.selection={1.0 if sel else 0.0}"]
            m, _ = run_one(args.config, over, iters)
            finals.append(float(m["best_U_mean"][-1]))
            starts.append(float(m["best_U_mean"][0]))
        search = iters * (2 * args.population if sa else args.population)
        f = np.asarray(finals)
        table.row(f"| {opt} | {iters} | {search:,} | {np.median(f):.3f} [{np.percentile(f, 25):.3f}, "
                  f"{np.percentile(f, 75):.3f}] | {np.median(starts):.3f} | {time.perf_counter() - t0:.0f} |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()
