"""The annealer's modes against evosax's strategies on standard functions in [0, 1]^36, at equal evaluations.

    python benchmarks/optimisers.py [--dims 36] [--population 16 256] [--iterations 700] [--seeds 5]
                                    [--functions sphere rosenbrock rastrigin ackley noisy_sphere] [--stage-cooling 1e-4]
                                    [--optimisers walkers walkers+gentle walkers+geometric chains chains+sel tempering
                                                 SA CMA_ES SNES OpenES] [--out FILE]

Every optimiser starts from the centre of the normalised box with the same initial step
(`configs/paper.yaml`'s sigma0, 0.08) and sees the same box (evosax's points are clipped into it
before evaluation; the annealer reflects). The annealer runs the whole run as one stage, as
`optim/development.py` drives its last stage (`development.cooling_at`): its first iteration
restarts (T from the median uphill move), then T falls at least geometrically to `--stage-cooling`
of that by the last iteration, and further as the ESS rule at `anneal.final_ess` allows, with no
floor but `t_min`; `AnnealConfig`'s defaults for the rest. `walkers+gentle` is the walkers at the
developmental stages' ESS share (`anneal.ess`, 0.9), `walkers+geometric` at none (geometric
cooling alone); `chains+sel` is `chains` with `anneal.selection` 1 (resampling toward the
winners). Each function has its optimum at an interior point c off the centre,
x -> z = L (x - c) with L the usual domain's width. `noisy_sphere` is the sphere whose optimum each
evaluation displaces by N(0, (0.01)^2 I) in unit coordinates (like a rollout's random initial
state); there the annealer runs its noise-aware protocol (the current points re-evaluated under
their proposals' keys, 2 evaluations per member and iteration), so the evosax strategies get twice
the iterations, and every result is the *true* value (the mean over the noise) of the point the
optimiser reports as its best. Every evaluation counts (the column `evals / it`); the crawl's
develop program spends 2P + 2K rollouts per iteration (pairing and the race for the best), which
this benchmark's oracle best (its true value) does not need; the column "develop's count" gives
the evaluations to 1 % at that count for the annealer (2P + 2 x 4 per iteration at
the default `best_evals`), the search's own for evosax's strategies.

Per optimiser, function and population: the median and interquartile range over the seeds of the
final best's value, and the evaluations the best-so-far needed to reach 1 % of the start value
(median; "-" where fewer than half the seeds got there).
"""
from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax

from mjx_infant.jobs import bench
from mjx_infant.optim import anneal
from mjx_infant.optim.development import AnnealConfig, rollouts_per_iteration, sa_params
from mjx_infant.optim.modes import MODES
from mjx_infant.optim.strategy import Step

from _table import Table

NOISE = 0.01  # noisy_sphere's displacement of the optimum, unit coordinates


def _centre(n):
    return 0.5 + 0.15 * jnp.sin(1.0 + jnp.arange(n))  # the optimum's position in the box


def sphere(z):
    return jnp.sum(z ** 2, -1)


def rosenbrock(z):
    z = z + 1.0  # optimum at z = 0 like the others
    return jnp.sum(100.0 * (z[..., 1:] - z[..., :-1] ** 2) ** 2 + (1.0 - z[..., :-1]) ** 2, -1)


def rastrigin(z):
    return 10.0 * z.shape[-1] + jnp.sum(z ** 2 - 10.0 * jnp.cos(2 * jnp.pi * z), -1)


def ackley(z):
    n = z.shape[-1]
    return (-20.0 * jnp.exp(-0.2 * jnp.sqrt(jnp.sum(z ** 2, -1) / n))
            - jnp.exp(jnp.sum(jnp.cos(2 * jnp.pi * z), -1) / n) + 20.0 + jnp.e)


# name -> (f of z, L: the domain's width, noisy)
FUNCTIONS = {"sphere": (sphere, 10.0, False), "rosenbrock": (rosenbrock, 4.0, False),
             "rastrigin": (rastrigin, 10.24, False), "ackley": (ackley, 65.536, False),
             "noisy_sphere": (sphere, 10.0, True)}


def objective(name, n):
    """(cost(x (B, n), keys (B,)) -> (B,), true(x) -> (B,)): one noisy draw per key, and the mean."""
    f, width, noisy = FUNCTIONS[name]
    c = _centre(n)
    true = (lambda x: f(width * (x - c)) + n * (width * NOISE) ** 2) if noisy else (lambda x: f(width * (x - c)))
    if not noisy:
        return (lambda x, keys: true(x)), true
    def cost(x, keys):
        shift = jax.vmap(lambda k: jax.random.normal(k, (n,)))(keys) * NOISE
        return f(width * (x - c - shift))
    return cost, true


def annealer_run(optimiser, name, n, P, iters, stage_cooling=1e-4):
    """(jit(seeds -> the best's true value after each iteration), evaluations per iteration).
    `optimiser`: an annealer mode, or chains+sel for `chains` with `anneal.selection` 1."""
    mode, _, variant = optimiser.partition("+")
    share = {"geometric": {"final_ess": 0.0}, "gentle": {"final_ess": AnnealConfig().ess}}.get(variant, {})
    a = AnnealConfig(population=P, mode=mode, sigma0=0.08, selection=1.0 if variant == "sel" else 0.0, **share)
    annealer = MODES[mode](pop_size=P, num_dims=n)  # tempering's ladder at its defaults, AnnealConfig's
    # the develop program's last stage: its ESS share, its geometric factor and its floor
    params = sa_params(a)._replace(cooling=jnp.float32(stage_cooling ** (1.0 / iters)), ess=jnp.float32(a.final_ess))
    cost, true = objective(name, n)
    paired = FUNCTIONS[name][2]

    def run(seed):
        key = jax.random.key(seed)
        k_sa, k_eval = jax.random.split(key)
        x0 = jnp.full((P, n), 0.5)
        f0 = jnp.broadcast_to(cost(x0[:1], jax.random.split(k_eval, 1)), (P,))  # the start point evaluated once
        state = annealer.init(k_sa, x0, f0, params)

        def step(state, it):
            keys = jax.random.split(jax.random.fold_in(k_eval, it), P)
            at = Step(restart=it == 1)  # the last stage has no floor but t_min
            state, x_new = annealer.ask(state, params, at)
            if paired:
                state = annealer.recost(state, cost(state.x, keys), state.best_f)
            state = annealer.tell(state, x_new, cost(x_new, keys), params, at)
            return state, true(annealer.best(state)[0][None])[0]

        return jax.lax.scan(step, state, jnp.arange(1, iters + 1))[1]

    return jax.jit(jax.vmap(run)), P * (1 + paired)


def evosax_run(strategy_name, name, n, P, iters, stage_cooling=None):
    del stage_cooling  # the strategies' own settings
    from evosax import algorithms
    cost, true = objective(name, n)
    noisy = FUNCTIONS[name][2]
    iters = iters * (2 if noisy else 1)  # equal evaluations with the annealer's paired protocol
    solution = jnp.zeros(n)
    std = optax.constant_schedule(0.08)
    strategy = {"CMA_ES": lambda: algorithms.CMA_ES(population_size=P, solution=solution),
                "SNES": lambda: algorithms.SNES(population_size=P, solution=solution),
                "OpenES": lambda: algorithms.Open_ES(population_size=P, solution=solution, std_schedule=std),
                "SA": lambda: algorithms.SimulatedAnnealing(population_size=P, solution=solution, std_schedule=std),
                }[strategy_name]()
    params = strategy.default_params
    if hasattr(params, "std_init"):
        params = params.replace(std_init=0.08)

    def run(seed):
        key = jax.random.key(seed)
        k_init, k_run = jax.random.split(key)
        state = strategy.init(k_init, jnp.full(n, 0.5), params)

        def step(state, it):
            k = jax.random.fold_in(k_run, it)
            k_ask, k_tell, k_eval = jax.random.split(k, 3)
            x, state = strategy.ask(k_ask, state, params)
            fit = cost(jnp.clip(x, 0.0, 1.0), jax.random.split(k_eval, P))
            state, _ = strategy.tell(k_tell, x, fit, state, params)
            return state, true(jnp.clip(state.best_solution, 0.0, 1.0)[None])[0]

        return jax.lax.scan(step, state, jnp.arange(iters))[1]

    return jax.jit(jax.vmap(run)), P


def summarise(curves, evals_per_iter, start):
    """(median, q25, q75 of the final value, median evaluations to 1 % of the start or None)."""
    curves = np.minimum.accumulate(np.asarray(curves, np.float64), axis=1)  # best so far (SA's reported best can rise)
    final = curves[:, -1]
    hit = curves <= 0.01 * start
    reached = [evals_per_iter * (int(np.argmax(h)) + 1) if h.any() else None for h in hit]
    ok = sorted(r for r in reached if r is not None)
    to_1pc = float(np.median([r if r is not None else np.inf for r in reached])) if len(ok) * 2 > len(reached) else None
    return float(np.median(final)), float(np.percentile(final, 25)), float(np.percentile(final, 75)), to_1pc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dims", type=int, default=36)
    ap.add_argument("--population", type=int, nargs="+", default=[16, 256])
    ap.add_argument("--iterations", type=int, default=700)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--functions", nargs="+", default=list(FUNCTIONS), choices=list(FUNCTIONS))
    ap.add_argument("--optimisers", nargs="+", default=["walkers", "walkers+gentle", "walkers+geometric", "chains",
                                                         "chains+sel",
                                                         "tempering", "SA", "CMA_ES", "SNES", "OpenES"])
    ap.add_argument("--stage-cooling", type=float, default=1e-4,
                    help="the annealer's final temperature over its start temperature")
    ap.add_argument("--out", default=None, help="append the markdown table to this file")
    args = ap.parse_args()
    n = args.dims
    table = Table(f"Machine: {bench.machine()}. {n} dimensions, {args.iterations} annealer iterations (one stage "
                  f"cooling to {args.stage_cooling:g} of its start), {args.seeds} "
                  "seeds: median [IQR] of the final best's true value; median evaluations to 1 % of the start value.",
                  "", "| function | population | optimiser | evals / it | final best | evaluations to 1 % | "
                  "develop's count | seconds |", "|---|---:|---|---:|---|---:|---:|---:|")
    seeds = jnp.arange(args.seeds)
    for name in args.functions:
        start = float(objective(name, n)[1](jnp.full((1, n), 0.5))[0])
        for P in args.population:
            for opt in args.optimisers:
                mode = opt.partition("+")[0]
                make = annealer_run if issubclass(MODES.get(mode, object), anneal.Annealer) else evosax_run
                run, evals = make(opt, name, n, P, args.iterations, args.stage_cooling)
                t0 = time.perf_counter()
                curves = jax.block_until_ready(run(seeds))
                med, q1, q3, to_1pc = summarise(curves, evals, start)
                # the develop program's count: 2P (paired) + 2 x best_evals (the race) per iteration
                develop = evals if make is evosax_run else rollouts_per_iteration(AnnealConfig(population=P, mode=mode))
                fmt = lambda e: "-" if to_1pc is None else f"{to_1pc / evals * e:,.0f}"  # noqa: E731
                table.row(f"| {name} | {P} | {opt} | {evals} | {med:.3g} [{q1:.3g}, {q3:.3g}] | "
                          f"{fmt(evals)} | {fmt(develop)} | {time.perf_counter() - t0:.1f} |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()
