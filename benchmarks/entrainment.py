"""Does the oscillator network entrain? At fixed gains (a params file's), the limbs start from an
in-phase pattern, the params' own phases and random phases, and run for `--seconds`; the gait
analysis then names the pattern the contacts settle into after the transient. Each row is one
network: the pacemaker pull K (`cpg.coupling`), the load feedback sigma (`cpg.load_feedback`)
and whether the hand reflex has crossed inhibition (`reflex.crossed`).
Converged means the starts end on one contact pattern: the across-start circular spread of each
limb's contact phase relative to the left arm (0: identical, 1: uniform).

    python benchmarks/entrainment.py PARAMS_JSON [--config FILE] [--starts 6] [--seconds 10]
        [--network K:SIGMA[:x] ...] [--out FILE]
"""
from __future__ import annotations

import argparse
import math
from collections import Counter

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant import experiment
from mjx_infant.analysis import gait
from mjx_infant.jobs import simulate

from _table import Table, machine_line


def starts(params, n_random: int, seed: int):
    """(names, params stacked over starts): in phase, the params' own phases, and random ones."""
    rng = np.random.default_rng(seed)
    gammas = [np.zeros(4), np.asarray(params.gamma)] + [rng.uniform(0, 2 * math.pi, 4) for _ in range(n_random)]
    names = ["in phase", "params"] + [f"random {i}" for i in range(n_random)]
    stack = [params._replace(gamma=jnp.asarray(g, params.gamma.dtype)) for g in gammas]
    return names, simulate.stack(stack)


def spread(phases: np.ndarray) -> float:
    """The mean over limbs of 1 - |mean resultant| of the relative phases (cycles) across starts."""
    ok = np.all(np.isfinite(phases), axis=1)
    if ok.sum() < 2:
        return float("nan")
    z = np.exp(2j * np.pi * phases[ok])
    return float(np.mean(1 - np.abs(z.mean(axis=0))))


def parse_network(text: str) -> tuple[float, float, bool]:
    """K:SIGMA, or K:SIGMA:x with the reflex's crossed inhibition."""
    parts = text.split(":")
    if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] != "x"):
        raise SystemExit(f"--network {text!r}: expected K:SIGMA or K:SIGMA:x")
    return float(parts[0]), float(parts[1]), len(parts) == 3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("params")
    ap.add_argument("--config", default=None)
    ap.add_argument("--starts", type=int, default=6, help="random starts (beside in phase and the params' own)")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--network", action="append", default=None, metavar="K:SIGMA",
                    help="cpg.coupling:cpg.load_feedback, :x for reflex.crossed (default: 10:0 0:0 0:5 3:10 10:0:x 3:10:x)")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    networks = [parse_network(s) for s in (args.network or ["10:0", "0:0", "0:5", "3:10", "10:0:x", "3:10:x"])]
    sim = simulate.simulator(experiment.load(args.config), args.seconds, traces=True)
    cfg = sim.cfg
    names, stacked = starts(sim.space.load(args.params), args.starts, args.seed)
    keys = jax.random.split(jax.random.key(args.seed), len(names))
    table = Table(machine_line(args.config or "default", []), "",
                  f"contact patterns after {cfg.analysis.transient} s of {args.seconds} s from {len(names)} starts "
                  f"(in phase, {args.params}'s own, {args.starts} random), gains of {args.params}", "",
                  "| K [1/s] | sigma [rad/s/BW] | crossed reflex | fell | gaits (count) | diagonal in phase | D [%] median | "
                  "RA, LL, RL - LA [cycles] median | spread across starts |",
                  "|---:|---:|---|---:|---|---:|---:|---|---:|")
    for k, sigma, crossed in networks:
        g = sim.knobs._replace(coupling=jnp.float32(k), load_feedback=jnp.float32(sigma),
                               reflex_crossed=jnp.float32(crossed))
        terms, tr = sim._replace(knobs=g).many(stacked, keys)
        fell = terms["fell"]
        gaits, diag, ds, rel = Counter(), 0, [], []
        for i in range(len(names)):
            s = gait.summarize({f: v[i] for f, v in tr.items()}, cfg.analysis, fell=bool(fell[i]))
            gaits[s["gait"]] += 1
            diag += bool(s["diagonal_in_phase"])
            ds.append(s["diagonality_percent"])
            rel.append(np.asarray(s["phase"])[0, 1:])  # each limb's touch-down after the left arm's
        rel = np.asarray(rel)
        med = [f"{np.nanmedian(rel[:, j]):.2f}" for j in range(3)]
        table.row(f"| {k:g} | {sigma:g} | {'yes' if crossed else 'no'} | {int(fell.sum())}/{len(names)} | "
                  + ", ".join(f"{n} {c}" for n, c in gaits.most_common()) + f" | {diag}/{len(names)} | "
                  f"{np.nanmedian(ds):.0f} | {', '.join(med)} | {spread(rel):.2f} |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()
