"""What cheaper solver settings (larger timesteps, the Warp backend, the MuJoCo C engine) change in
the objective's terms, over many parameter sets.

    python benchmarks/solver_fidelity.py [--config configs/paper.yaml] [--set KEY=VALUE ...] [--sets 32]
        [--initial PARAMS.json --spread 0.05] [--only TEXT] [--out FILE]

Draws `--sets` parameter sets uniformly over the whole bounded space (what an annealer visits
first, most of them falling), or with `--initial` around one parameter set (Gaussian of
`--spread` in the normalised space: gaits that crawl, as a late annealer visits). Rolls each out
for the config's episode under the reference (the config with `--set`) and under each variant
(the reference plus the variant's settings), and reports per variant how far each term moves
(median and largest absolute change, as a share of the reference's standard deviation over the
sets) and how many sets change their fall verdict. The first row, the floor, is the reference
with the initial joint velocities scaled by 1 + 1e-4: what chaos alone changes, against which a
solver's change is small or not. Against MJX's JAX backend, pass `--set sim.impl=jax` (the
default, `auto`, is the C engine on a CPU host).
"""
from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant import experiment
from mjx_infant.jobs import simulate

from _table import Table, machine_line

TERMS = ("forward", "distance", "tracking", "power")
VARIANTS = {
    "Newton 4 / line search 4": ["sim.solver_iterations=4", "sim.ls_iterations=4"],
    "Newton 4 / line search 2": ["sim.solver_iterations=4", "sim.ls_iterations=2"],
    "Newton 2 / line search 4": ["sim.solver_iterations=2", "sim.ls_iterations=4"],
    "Newton 2 / line search 2": ["sim.solver_iterations=2", "sim.ls_iterations=2"],
    # Fewer steps per episode, the same control substeps: a change of model, for what it would save.
    "timestep 0.003 (1,000 steps in 3 s)": ["sim.timestep=0.003"],
    "timestep 0.004 (750 steps in 3 s)": ["sim.timestep=0.004"],
    # Another implementation of the same model: MuJoCo Warp (needs warp-lang; runs on CPU too).
    "MJX Warp backend": ["sim.impl=warp"],
    # The same rollout with the physics in MuJoCo C (float64, its own solver loop) through mujoco.batch.
    "MuJoCo C engine": ["sim.impl=c"],
}


def terms(config: str, overrides: list[str], u: jax.Array, keys: jax.Array) -> dict[str, np.ndarray]:
    sim = simulate.simulator(experiment.load(config, overrides), worlds=len(u))
    out, _ = sim.many(jax.vmap(sim.space.from_unit)(u), keys)
    return {k: out[k] for k in (*TERMS, "fell")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="configs/paper.yaml")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="config override of the reference (and so of every variant)")
    ap.add_argument("--sets", type=int, default=32)
    ap.add_argument("--initial", default=None, help="parameter JSON to draw the sets around")
    ap.add_argument("--spread", type=float, default=0.05, help="std of the sets around --initial (normalised space)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", default="", help="run only the variants whose name contains this text")
    ap.add_argument("--out", default=None, help="append the markdown table to this file")
    args = ap.parse_args()
    variants = {k: v for k, v in VARIANTS.items() if args.only in k}
    if not variants:
        raise SystemExit(f"--only {args.only!r}: no variant's name contains it; the variants are {list(VARIANTS)}")
    base = experiment.load(args.config, args.overrides)
    space = experiment.space(base)
    if args.initial is None:
        u, where = jax.random.uniform(jax.random.key(args.seed), (args.sets, space.size)), "uniform over the bounds"
    else:
        noise = args.spread * jax.random.normal(jax.random.key(args.seed), (args.sets, space.size))
        u = jnp.clip(space.to_unit(space.load(args.initial)) + noise, 0.0, 1.0)
        where = f"around {args.initial} (spread {args.spread:g})"
    keys = jax.random.split(jax.random.key(args.seed + 1), args.sets)
    ref = terms(args.config, args.overrides, u, keys)
    spread = {k: float(np.std(ref[k])) or 1.0 for k in TERMS}
    table = Table((f"{machine_line(args.config, args.overrides)}, {args.sets} parameter sets {where}, "
                   f"{base.episode.seconds:g} s episodes; reference: Newton {base.sim.solver_iterations} / line search "
                   f"{base.sim.ls_iterations}, of which {int(ref['fell'].sum())} sets fall."), "",
                  "Each cell: median / largest |change| over the sets, as a share of the reference's standard deviation over the sets.", "",
                  f"| variant | {' | '.join(TERMS)} | fall verdicts changed |", "|---|" + "---:|" * (len(TERMS) + 1))
    floor = {"floor (initial velocities x (1 + 1e-4))": [f"episode.init_noise={base.episode.init_noise * (1 + 1e-4)!r}"]}
    for name, overrides in {**floor, **variants}.items():
        got = terms(args.config, [*args.overrides, *overrides], u, keys)
        cells = []
        for k in TERMS:
            d = np.abs(got[k] - ref[k]) / spread[k]
            cells.append(f"{np.median(d):.2g} / {d.max():.2g}")
        table.row(f"| {name} | {' | '.join(cells)} | {int((got['fell'] != ref['fell']).sum())} of {args.sets} |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()
