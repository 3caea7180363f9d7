"""The objective's reference scales measured on the untrained population: the config's start
point (`anneal.initial`, or the middle of every bound) and `--samples` proposals around it with
the annealer's first step size (`anneal.sigma0`), each rolled out once from its own initial-state
noise. Prints each term's median magnitude over the samples, the values to put into
`objective.*_ref` so that each term enters U at about 1 at the start, and so that alpha / w means
what it says at the first iteration.

    python benchmarks/calibrate_scales.py CONFIG [--samples 64] [--set KEY=VALUE ...]
"""
from __future__ import annotations

import argparse

import jax
import numpy as np

from mjx_infant import experiment
from mjx_infant.jobs import simulate
from mjx_infant.optim import anneal


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config")
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    cfg = experiment.resolve(experiment.load(args.config, args.overrides))
    sim = simulate.simulator(cfg, worlds=args.samples)
    space = sim.space
    x0 = space.to_unit(space.initial(cfg.anneal.initial))
    k_x, k_run = jax.random.split(jax.random.key(args.seed))
    x = anneal.reflect(x0 + cfg.anneal.sigma0 * jax.random.normal(k_x, (args.samples, space.size)))
    x = x.at[0].set(x0)
    t, _ = sim.many(jax.vmap(space.from_unit)(x), jax.random.split(k_run, args.samples))
    print(f"{args.samples} samples around {cfg.anneal.initial or 'the middle of every bound'} (sigma "
          f"{cfg.anneal.sigma0:g}), {cfg.episode.seconds:g} s episodes on sim.impl={cfg.sim.impl}; "
          f"fell: {t['fell'].mean():.0%}, non-finite: {t['nonfinite'].mean():.0%}")
    for key, term in (("tracking_ref", "tracking"), ("progress_ref", "forward"), ("power_ref", "power"),
                      ("eye_ref", "eye_height")):
        v = np.abs(t[term])
        print(f"objective.{key}: {np.median(v):.4g}   ({term}: median |.| {np.median(v):.4g}, "
              f"IQR [{np.percentile(v, 25):.4g}, {np.percentile(v, 75):.4g}], now {getattr(cfg.objective, key):g})")
    print(f"forward, signed: median {np.median(t['forward']):.4g} m, max {t['forward'].max():.4g} m")


if __name__ == "__main__":
    main()
