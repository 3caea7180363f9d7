"""The closed loop: population evaluation, behaviour, and blow-ups."""
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import mjx_infant
from mjx_infant import cli, experiment
from mjx_infant.control import params, rollout

ROOT = __import__("pathlib").Path(__file__).parents[1]


def _build(seconds, *overrides):
    cfg = experiment.load(None, [f"episode.seconds={seconds}", *overrides])
    inf = mjx_infant.build(cfg)
    sp = params.space(cfg.params)
    episode = rollout.make_rollout(inf, sp, cfg.episode)
    knobs = experiment.controller(cfg)
    return sp, lambda p, key: episode(p, key, knobs)


def _stack(*ps):
    return jax.tree.map(lambda *x: jnp.stack(x), *ps)


@pytest.mark.parametrize("engine", ["c", "jax"])
def test_vmap_equals_single_runs(engine):
    sp, run = _build(0.4, f"sim.impl={engine}")
    u = jax.random.uniform(jax.random.key(1), (8, sp.size), minval=0.2, maxval=0.8)
    batch = jax.vmap(sp.from_unit)(u)
    keys = jax.random.split(jax.random.key(2), 8)
    many = jax.jit(jax.vmap(run))(batch, keys).terms
    single = jax.jit(run)
    forward = np.asarray(many.forward)
    assert len(np.unique(np.round(forward, 6))) == 8  # 8 parameter sets, 8 different results
    assert len(np.unique(np.round(np.asarray(many.power), 4))) == 8
    for i in range(8):
        one = single(jax.tree.map(lambda x: x[i], batch), keys[i]).terms
        for name, a, b in zip(rollout.Terms._fields, one, many):
            # vmap batches the same float32 operations; XLA may fuse them differently, hence 1e-4.
            np.testing.assert_allclose(np.asarray(a), np.asarray(b)[i], rtol=1e-4, atol=1e-5, err_msg=name)


def test_default_line_search_changes_nothing_against_twice_as_many():
    # The default line search (4 iterations) rests on its giving the terms of 8 (every chain pays
    # for all of them under vmap); sets from all over the bounds, falls included.
    runs = [_build(1.0), _build(1.0, "sim.ls_iterations=8")]
    sp = runs[0][0]
    u = jax.random.uniform(jax.random.key(3), (6, sp.size))
    keys = jax.random.split(jax.random.key(4), 6)
    a, b = (jax.jit(jax.vmap(run))(jax.vmap(sp.from_unit)(u), keys).terms for _, run in runs)
    assert len(np.unique(np.round(np.asarray(a.power), 4))) == 6  # six different rollouts
    for name, x, y in zip(rollout.Terms._fields, a, b):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y), err_msg=name)


@pytest.mark.parametrize("engine", ["c", "jax"])
def test_diagonal_crawls_and_bad_sets_do_not(engine):
    sp, run = _build(5.0, f"sim.impl={engine}")
    good = sp.load(ROOT / "configs" / "params" / "diagonal.json")
    g = len(sp.groups)
    # All limbs in phase and every joint as stiff as the bounds allow, barely damped.
    bad = good._replace(kp=jnp.full(g, 80.0), kd=jnp.full(g, 0.05), kpb=jnp.float32(120.0),
                        gamma=jnp.zeros(4), gamma_b=jnp.float32(0.0))
    nan = good._replace(kd=good.kd.at[0].set(jnp.nan))  # a corrupt parameter set
    absurd = good._replace(kp=jnp.full(g, 1e38), kd=jnp.full(g, 1e38))  # gains far past any bound
    terms = jax.jit(jax.vmap(run))(_stack(good, bad, nan, absurd), jax.random.split(jax.random.key(0), 4)).terms
    fwd, fell, power = np.asarray(terms.forward), np.asarray(terms.fell), np.asarray(terms.power)
    # Hand-set diagonal sequence: about 0.7 m in 5 s on this body, on stepping knees; 0.15 m fails
    # a broken CPG, IK or contact sensing (standing still or sliding gives a few cm).
    assert fwd[0] > 0.15 and not fell[0]
    assert fwd[1] < 0.7 * fwd[0] and power[1] > 3 * power[0]
    assert bool(terms.nonfinite[2]) and 0 < float(terms.nonfinite_time[2]) <= 5.0
    assert bool(terms.fell[3]) and float(terms.fall_time[3]) < 5.0  # absurd gains throw it over
    for name, leaf in zip(rollout.Terms._fields, terms):
        assert np.all(np.isfinite(np.asarray(leaf, float))), name


def test_simulate_writes_terms_and_traces(tmp_path):
    out = tmp_path / "sim"
    rc = cli.main(["simulate", "--params", str(ROOT / "configs/params/diagonal.json"), "--seconds", "2",
                   "--out", str(out)])
    assert rc == 0
    terms = json.loads((out / "terms.json").read_text())
    assert set(terms) == set(rollout.Terms._fields) and terms["forward"] > 0.03
    tr = np.load(out / "traces.npz")
    n = len(tr["time"])
    assert n == 200 and tr["limb_contact"].shape == (n, 4) and tr["angle"].shape == (n, 28)
    # Phase reset in the loop: a swing limb enters support before its cycle ends only at a real
    # touch-down, its tip in contact at two readings in a row (the 0.02 s debounce at 0.01 s control
    # steps) past half its swing, and then at phase exactly 0.
    contact, stance, phase = tr["tip_contact"], tr["stance"], tr["phase_limb"]
    cpg = mjx_infant.load().cpg
    duty, step = 1 - cpg.swing_duration / cpg.period, 2 * np.pi / cpg.period * 0.01
    early = ~stance[:-1] & stance[1:] & (phase[:-1] < 2 * np.pi - 1.5 * step)
    assert early.any()
    np.testing.assert_array_equal(phase[1:][early], 0.0)
    assert np.all(contact[1:][early] & contact[:-1][early])
    assert np.all(phase[:-1][early] >= 2 * np.pi * (duty + cpg.min_swing_fraction * (1 - duty)) - step)
    assert cli.main(["simulate", "--seconds", "1", "--out", str(out)]) == 2  # refuses to overwrite
