"""MJX's Warp backend (`sim.impl=warp`), run on the CPU: the closed loop runs batched through the
job's programs, and without warp-lang the error says so. Warp against MuJoCo C, and its touch
sensors, are in test_mjx.py with the JAX backend's."""
import jax
import jax.numpy as jnp
import mujoco
import mujoco.mjx.warp
import numpy as np
import pytest

import mjx_infant
from mjx_infant import ConfigError, config, experiment
from mjx_infant.optim import programs, shard


def test_warp_job_programs_run_the_closed_loop():
    """Two runs of four chains through `optim.programs` (the develop loop's jitted init and chunk):
    every chain's terms are finite, none overflows a Warp buffer, and the annealer moves."""
    cfg = experiment.load(None, ["sim.impl=warp", "episode.seconds=0.2", "anneal.population=4"])
    run = experiment.make_run(cfg, mjx_infant.build(cfg), chunk=2, runs=2)
    kn = jax.tree.map(lambda *a: jnp.stack(a), *[experiment.knobs(config.replace(
        cfg, anneal=config.replace(cfg.anneal, seed=s)), run.space) for s in (0, 1)])
    mesh = shard.mesh(4)
    with jax.set_mesh(mesh):
        init, chunk, _, _ = programs.make(run, kn, 4, mesh)
        state, metrics = chunk(init(kn), kn)
    for name in ("forward", "power", "tracking"):
        assert np.all(np.isfinite(np.asarray(metrics[f"{name}_mean"])))
    assert not np.asarray(state.search.aux.nonfinite).any()
    assert np.asarray(metrics["iteration"]).tolist() == [[0, 1], [0, 1]]
    assert not np.array_equal(np.asarray(state.search.x[0]), np.asarray(state.search.x[1]))  # two seeds, two runs


def test_missing_warp_is_a_config_error(monkeypatch):
    monkeypatch.setattr(mujoco.mjx.warp, "WARP_INSTALLED", False)
    with pytest.raises(ConfigError, match=r"sim\.impl='warp'.*warp-lang is not installed.*\.\[warp\]"):
        mjx_infant.build(experiment.load(None, ["sim.impl=warp"]))
