"""Simulate parameter sets: the one recipe from a config to numpy results (build the body, jit the
rollout, bring the arrays back to the host). `mjx-infant simulate`, `analyze`, the study's
evaluation, the landscape and the benchmarks all run rollouts through it."""
from __future__ import annotations

from pathlib import Path
from typing import Callable, NamedTuple

import jax
import numpy as np

from mjx_infant import config, experiment
from mjx_infant.control import rollout
from mjx_infant.control.knobs import ControlKnobs
from mjx_infant.control.params import Params, Space
from mjx_infant.errors import UsageError
from mjx_infant.model.infant import Infant


class Simulator(NamedTuple):
    """Rollouts of one config. `one` and `many` compile on first use; simulators of configs that
    differ only in numbers share them (`simulator`'s `cache`)."""

    cfg: experiment.Config  # the config simulated, its episode length applied
    infant: Infant
    space: Space
    knobs: ControlKnobs  # the config's numbers, an argument of the compiled rollouts
    programs: tuple[Callable, Callable]  # jit(rollout), jit(vmap(rollout))

    def one(self, params: Params, seed: int = 0) -> tuple[dict, dict]:
        """(terms as Python scalars, traces as numpy arrays) of one rollout from key `seed`."""
        terms, traces = _on_host(self.programs[0](params, jax.random.key(seed), self.knobs))
        return {k: v.item() for k, v in terms.items()}, traces

    def many(self, params: Params, keys: jax.Array) -> tuple[dict, dict]:
        """(terms, traces) as numpy arrays with a leading batch axis: `params` stacked on one, one
        rollout key per entry."""
        return _on_host(self.programs[1](params, keys, self.knobs))


def _on_host(res: rollout.Result) -> tuple[dict, dict]:
    """A rollout's terms and traces ({} without traces) as dicts of numpy arrays."""
    return ({k: np.asarray(v) for k, v in res.terms._asdict().items()},
            {} if res.traces is None else {k: np.asarray(v) for k, v in res.traces._asdict().items()})


def simulator(cfg: experiment.Config, seconds: float | None = None, traces: bool = False, worlds: int = 1,
              cache: dict | None = None) -> Simulator:
    """A `Simulator` of `cfg` (made `seconds` long when given). `traces`: record the per-step
    traces. `worlds`: the most rollouts one `many` call runs (`rollout.make_rollout`: the Warp
    backend sizes its contact pool from it). `cache`: a dict kept between calls, so configs of one
    static signature compile once."""
    if seconds is not None:
        cfg = config.replace(cfg, episode=config.replace(cfg.episode, seconds=seconds))
    cache = {} if cache is None else cache
    signature = (experiment.static_signature(cfg), traces, worlds)
    if signature not in cache:
        inf, space = experiment.build(cfg), experiment.space(cfg)
        run = rollout.make_rollout(inf, space, cfg.episode, traces=traces, worlds=worlds)
        cache[signature] = (inf, space, (jax.jit(run), jax.jit(jax.vmap(run, in_axes=(0, 0, None)))))
    inf, space, programs = cache[signature]
    return Simulator(cfg, inf, space, experiment.controller(cfg), programs)


def stack(params: list[Params]) -> Params:
    """Parameter sets stacked on a leading axis, for `Simulator.many`."""
    return jax.tree.map(lambda *a: jax.numpy.stack(a), *params)


def simulate(config_path, overrides: list[str], params_path: str | None, seconds: float | None, seed: int,
             out: str | Path, force: bool) -> str:
    """`mjx-infant simulate`: one rollout of the params file (None: the middle of every bound)
    written to the folder `out` (terms.json, params.json, config.yaml, traces.npz); returns the
    line to print."""
    from mjx_infant.jobs import runfolder
    from mjx_infant.model.body import JOINT_NAMES, LIMBS

    overrides = list(overrides) + ([f"episode.seconds={seconds}"] if seconds is not None else [])
    cfg = experiment.resolve(experiment.load(config_path, overrides))  # terms.json's config names the engine
    folder = runfolder.SimFolder(out)
    if folder.path.exists() and any(folder.path.iterdir()) and not force:
        raise UsageError(f"{folder.path} exists and is not empty; pass --force to overwrite its files")
    sim = simulator(cfg, traces=True)
    p = sim.space.load(params_path) if params_path else sim.space.from_unit(jax.numpy.full(sim.space.size, 0.5))
    print(f"simulating {cfg.episode.seconds:g} s (compiling first, tens of seconds on CPU) ...", flush=True)
    terms, trace = sim.one(p, seed)
    written = folder.write(cfg, terms, sim.space.to_json(p),
                           dict(trace, joint_names=np.asarray(JOINT_NAMES), limb_names=np.asarray(LIMBS)))
    status = "fell at %.2f s" % terms["fall_time"] if terms["fell"] else "did not fall"
    if terms["nonfinite"]:
        status += ", state became non-finite at %.2f s" % terms["nonfinite_time"]
    return f"forward {terms['forward']:.3f} m, {status}; wrote {', '.join(written)} to {folder.path}"
