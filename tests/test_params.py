import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_infant import ConfigError
from mjx_infant.control import params
from mjx_infant.model import body, engine


@pytest.mark.parametrize("share, groups", [(True, 14), (False, 25)])
def test_unit_view_round_trips(share, groups):
    sp = params.space(params.ParamsConfig(share_left_right=share))
    assert len(sp.groups) == groups and sp.size == 2 * groups + 8
    u = jax.random.uniform(jax.random.key(0), (sp.size,))
    p = sp.from_unit(u)
    np.testing.assert_allclose(sp.to_unit(p), u, atol=1e-5)
    lo, hi = sp.config.kp_bounds
    assert np.all((np.asarray(p.kp) >= lo) & (np.asarray(p.kp) <= hi))
    kp, kd = sp.joint_gains(p)
    assert kp.shape == (28,) and kd.shape == (28,)
    waist = [i for i, j in enumerate(body.JOINTS) if j.group == "trunk"]
    np.testing.assert_allclose(np.asarray(kp)[waist], float(p.kpb))
    li, ri = body.JOINT_NAMES.index("l_knee"), body.JOINT_NAMES.index("r_knee")
    assert (kp[li] == kp[ri]) == share


def test_gains_are_log_scaled():
    sp = params.space()
    p = sp.from_unit(jnp.full(sp.size, 0.5))
    lo, hi = sp.config.kp_bounds
    np.testing.assert_allclose(p.kp, np.sqrt(lo * hi), rtol=1e-5)  # geometric mid-point
    lo, hi = sp.config.gamma_bounds
    np.testing.assert_allclose(p.gamma, (lo + hi) / 2, rtol=1e-5)


def test_json_round_trip_and_errors(tmp_path):
    sp = params.space()
    p = sp.load("configs/params/diagonal.json")
    back = sp.from_json(json.loads(json.dumps(sp.to_json(p))))
    for a, b in zip(p, back):
        np.testing.assert_allclose(a, b)
    bad = sp.to_json(p)
    bad["kp"]["knee"] = 1e4
    with pytest.raises(ConfigError, match="'kp'.*outside its bounds"):
        sp.from_json(bad, "x.json")
    bad = sp.to_json(p)
    del bad["kd"]["elbow"]
    with pytest.raises(ConfigError, match=r"'kd' missing \['elbow'\]"):
        sp.from_json(bad, "x.json")
    path = tmp_path / "broken.json"
    path.write_text("{not json")
    with pytest.raises(ConfigError, match="broken.json: not valid JSON"):
        sp.load(path)


def test_group_masks_select_their_joints():
    sp = params.space()
    g = len(sp.groups)
    neck = sp.group_mask(("gains:neck",))
    assert neck.sum() == 2 * 3 and all(sp.groups[i].startswith("neck") for i in np.flatnonzero(neck[:g]))
    assert sp.group_mask(("gains:trunk",)).sum() == 2  # K_PB, K_DB
    assert sp.group_mask(("gamma",)).sum() == 5 and sp.group_mask(("twist",)).sum() == 1
    every = sp.group_mask(tuple(f"gains:{k}" for k in ("neck", "trunk", "hips", "arms", "legs")) + ("gamma", "twist"))
    assert every.sum() == sp.size
    with pytest.raises(ConfigError, match="unknown parameter group"):
        sp.group_mask(("gains:tail",))


def test_pd_law_and_saturation():
    kp, kd, lim = jnp.array([10.0, 10.0, 10.0]), jnp.array([1.0, 1.0, 1.0]), jnp.array([2.0, 2.0, 2.0])
    target, q, qd = jnp.array([0.1, 1.0, -1.0]), jnp.zeros(3), jnp.array([0.5, 0.0, 0.0])
    zero = jnp.zeros(3)
    np.testing.assert_allclose(engine.pd_torque(kp, kd, target, q, qd, zero, lim), [10 * 0.1 - 0.5, 2.0, -2.0])
    # The reflex torque adds to the saturated tone and is saturated again, on either engine's arrays.
    extra = jnp.array([3.0, -1.0, -1.0])
    for xp in (jnp, np):
        args = [xp.asarray(a) for a in (kp, kd, target, q, qd, extra, lim)]
        np.testing.assert_allclose(engine.pd_torque(*args, xp=xp), [2.0, 1.0, -2.0], rtol=1e-6)
