"""How knife-edged a parameter set is: the share of rollouts that fall when its unit-box vector is
moved by N(0, sigma^2 I), for a few sigma, one fresh initial-state key per rollout.

    python benchmarks/perturb_best.py RUN_DIR [--sigma 0 0.002 0.008 0.03] [--samples 32]
    python benchmarks/perturb_best.py --params configs/params/diagonal.json --config configs/study/base.yaml

A run folder's `best_params.json` is rolled out under the run's own config.
"""
from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant import experiment
from mjx_infant.jobs import simulate
from mjx_infant.jobs.runfolder import RunFolder


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", nargs="?")
    ap.add_argument("--params", help="a params JSON instead of a run folder's best")
    ap.add_argument("--config", default="configs/study/base.yaml", help="with --params: the config to roll out under")
    ap.add_argument("--sigma", type=float, nargs="+", default=[0.0, 0.002, 0.008, 0.03])
    ap.add_argument("--samples", type=int, default=32)
    args = ap.parse_args()
    if args.run_dir:
        run = RunFolder(args.run_dir)
        cfg, source = run.load_config(), run.best_params_file
    else:
        cfg, source = experiment.resolve(experiment.load(args.config)), args.params
    n = args.samples
    sim = simulate.simulator(cfg, worlds=n)
    sp = sim.space
    x = sp.to_unit(sp.load(source))
    keys = jax.random.split(jax.random.key(5), n)
    print(f"{source}, {cfg.episode.seconds:g} s episodes, {n} rollouts per sigma")
    print("| sigma (unit box) | fell | forward m, mean |\n|---:|---:|---:|")
    for sigma in args.sigma:
        xs = jnp.clip(x + sigma * jax.random.normal(jax.random.key(1), (n, sp.size)), 0.0, 1.0)
        t, _ = sim.many(jax.vmap(sp.from_unit)(xs), keys)
        print(f"| {sigma:g} | {float(np.mean(t['fell'])):.2f} | {float(np.mean(t['forward'])):.3f} |")


if __name__ == "__main__":
    main()
