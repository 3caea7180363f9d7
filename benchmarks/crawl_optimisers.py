"""The optimisers on the crawl's own objective: U of the best point after the same number of
search rollouts, on `configs/paper.yaml`'s first stage (tones: alpha/w 0.9, the gain groups
unfrozen one after another, reflex off) from its untrained start, at a CPU size.

    python benchmarks/crawl_optimisers.py [--population 8] [--iterations 20] [--seconds 1] [--seeds 3]
                                          [--optimisers walkers chains chains+sel tempering cma_es snes open_es]

Each optimiser runs the develop program itself (`optim.programs`), as `mjx-infant develop` would,
and every rollout counts: the annealer's modes spend 2P + 2K per iteration (the paired noise
protocol, and the race for the best on K = `anneal.best_evals` fresh keys each for challenger and
champion), an evosax strategy P + 2K, so the strategies get as many more iterations as make the
same total. `MODE+sel` is the annealer mode with `anneal.selection: 1`. The score is
`best_U_mean`: the race's champion's mean U over its fresh rollouts (unbiased, unlike the lowest
stored draw). Median [IQR] over the seeds.
"""
from __future__ import annotations

import argparse
import time

import jax
import numpy as np

from mjx_infant import experiment
from mjx_infant.optim import programs, shard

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
    ap.add_argument("--iterations", type=int, default=20,
                    help="iterations of the first optimiser; the others get the same rollouts in all")
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--optimisers", nargs="+", default=["walkers", "chains", "chains+sel", "tempering", "cma_es",
                                                         "snes", "open_es"])
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    common = [f"anneal.population={args.population}", f"episode.seconds={args.seconds}", "schedule.order=[tones]"]
    table = Table(f"{machine_line(args.config, common)}. {args.seeds} seeds; U of the final best re-evaluated "
                  "on fresh keys (best_U_mean), median [IQR]; tones stage weights.", "",
                  "| optimiser | iterations | rollouts (all) | best_U_mean | untrained start's U | seconds |",
                  "|---|---:|---:|---|---:|---:|")
    budget = None  # every rollout of the first annealer mode's run, which the others match
    for opt in args.optimisers:
        mode, _, sel = opt.partition("+")
        cfg = experiment.load(args.config, common + [f"anneal.mode={mode}"])
        per_iteration = experiment.make_run(cfg, chunk=1).rollouts_per_iteration
        budget = budget or per_iteration * args.iterations
        iters = max(1, round(budget / per_iteration))
        finals, starts, t0 = [], [], time.perf_counter()
        for seed in range(args.seeds):
            over = common + [f"anneal.mode={mode}", f"anneal.seed={seed}", f"schedule.stages.tones.iterations={iters}",
                             f"anneal.selection={1.0 if sel else 0.0}"]
            m, _ = run_one(args.config, over, iters)
            finals.append(float(m["best_U_mean"][-1]))
            starts.append(float(m["best_U_mean"][0]))
        f = np.asarray(finals)
        table.row(f"| {opt} | {iters} | {iters * per_iteration:,} | {np.median(f):.3f} [{np.percentile(f, 25):.3f}, "
                  f"{np.percentile(f, 75):.3f}] | {np.median(starts):.3f} | {time.perf_counter() - t0:.0f} |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()
