"""MJX's Warp backend (`sim.impl=warp`), run on the CPU: its touch sensors read what MuJoCo C reads,
the closed loop runs batched through the job's programs, and without warp-lang the error says so."""
import jax
import jax.numpy as jnp
import mujoco
import mujoco.mjx.warp
import numpy as np
import pytest
from mujoco import mjx

import mjx_infant
from mjx_infant import config as config_lib, develop, infant as infant_lib, job, shard, touch


@pytest.fixture(scope="module")
def warp_infant():
    return mjx_infant.build(infant_lib.load(None, ["sim.impl=warp"]))


def test_touch_sensors_read_mujoco_c(infant, warp_infant):
    """On the settled crawl state, the Warp reading (contact sensors) equals MuJoCo C's contacts
    and `mj_contactForce`, candidate by candidate."""
    data = infant_lib.settle(infant)
    mujoco.mj_forward(infant.model, data)
    force = np.zeros(len(infant.idx.candidates))
    f6 = np.zeros(6)
    for i, c in enumerate(data.contact[: data.ncon]):
        if c.dist < 0:
            mujoco.mj_contactForce(infant.model, data, i, f6)
            force[list(infant.idx.candidates).index(c.geom[1] if c.geom[0] == infant.idx.floor else c.geom[0])] = f6[0]
    assert (force > 0).sum() == 4  # hands and knees, as the posture intends

    d0 = warp_infant.crawl_data(1)
    read = jax.jit(jax.vmap(lambda q, v, u: touch.read(warp_infant.touch, mjx.forward(
        warp_infant.mjx_model, d0.replace(qpos=q, qvel=v, ctrl=u)))))
    got = read(*(jnp.asarray(x)[None] for x in (data.qpos, data.qvel, data.ctrl)))
    np.testing.assert_array_equal(np.asarray(got.contact[0]), force > 0)
    np.testing.assert_allclose(np.asarray(got.force[0]), force, rtol=1e-3, atol=1e-3)


def test_warp_job_programs_run_the_closed_loop():
    """Two runs of four chains through `job.programs` (the develop loop's jitted init and chunk):
    every chain's terms are finite, none overflows a Warp buffer, and the annealer moves."""
    cfg = infant_lib.load(None, ["sim.impl=warp", "episode.seconds=0.2", "anneal.population=4"])
    run = develop.make_run(mjx_infant.build(cfg), cfg, chunk_size=2, runs=2)
    kn = jax.tree.map(lambda *a: jnp.stack(a), *[develop.knobs(config_lib.replace(
        cfg, anneal=config_lib.replace(cfg.anneal, seed=s)), run.space) for s in (0, 1)])
    mesh = shard.mesh(4)
    with jax.set_mesh(mesh):
        init, chunk, _, _ = job.programs(run, kn, 4, mesh)
        state, metrics = chunk(init(kn), kn)
    for name in ("forward", "power", "tracking"):
        assert np.all(np.isfinite(np.asarray(metrics[f"{name}_mean"])))
    assert not np.asarray(state.aux.nonfinite).any()
    assert np.asarray(metrics["iteration"]).tolist() == [[0, 1], [0, 1]]
    assert not np.array_equal(np.asarray(state.x[0]), np.asarray(state.x[1]))  # two seeds, two runs


def test_missing_warp_is_a_config_error(monkeypatch):
    monkeypatch.setattr(mujoco.mjx.warp, "WARP_INSTALLED", False)
    with pytest.raises(config_lib.ConfigError, match=r"sim\.impl='warp'.*warp-lang is not installed.*\.\[warp\]"):
        mjx_infant.build(infant_lib.load(None, ["sim.impl=warp"]))
