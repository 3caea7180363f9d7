"""MJX against MuJoCo C, and touch sensing under jit + vmap."""
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from mjx_infant import infant as infant_lib, touch

STEPS = 200


def test_mjx_matches_mujoco_c(infant):
    m = infant.model
    c = infant_lib.settle(infant, seconds=0.5)
    rng = np.random.default_rng(0)
    c.qvel[infant.idx.dof] += 0.2 * rng.standard_normal(m.nu)  # excite the joints
    ctrl = c.ctrl + 0.3 * rng.standard_normal(m.nu)  # the same controls for both, held for 200 steps
    c.ctrl[:] = ctrl
    d0 = mjx.put_data(m, c)

    @jax.jit
    def run(d):
        d, _ = jax.lax.scan(lambda d, _: (mjx.step(infant.mjx_model, d), None), d, None, length=STEPS)
        return d.qpos, d.qvel

    qpos, qvel = (np.asarray(x) for x in run(d0))
    for _ in range(STEPS):
        mujoco.mj_step(m, c)
    # 0.4 s of contact dynamics: MJX's Newton solver differs from C's in its line search and
    # summation order, so the two drift apart; 1 mm / 1e-2 rad and 2 cm/s / 0.2 rad/s are far below
    # a real modelling difference (a missing contact moves the base by centimetres).
    assert np.abs(qpos[:3] - c.qpos[:3]).max() < 1e-3
    assert np.abs(qpos[infant.idx.qpos] - c.qpos[infant.idx.qpos]).max() < 1e-2
    assert np.abs(qvel[:3] - c.qvel[:3]).max() < 2e-2
    assert np.abs(qvel[infant.idx.dof] - c.qvel[infant.idx.dof]).max() < 0.2


def test_touch_under_jit_vmap(infant):
    m = infant.model
    lifted = infant.qpos0.copy()
    lifted[2] -= 0.002  # all supports pressed in by 2 mm
    up = lifted.copy()
    shoulder = m.jnt_qposadr[m.joint("l_shoulder_pitch").id]
    up[shoulder] -= 0.5  # swing the left arm forward: the hand rises about 4 cm
    base = mjx.make_data(infant.mjx_model)
    states = jax.vmap(lambda q: base.replace(qpos=q))(jnp.asarray(np.stack([lifted, up])))
    read = jax.jit(jax.vmap(lambda d: touch.read(infant.touch, mjx.forward(infant.mjx_model, d))))(states)
    limb = np.asarray(read.limb_contact)
    np.testing.assert_array_equal(limb[0], [True, True, True, True])
    np.testing.assert_array_equal(limb[1], [False, True, True, True])  # left arm lifted
    force = np.asarray(read.limb_force)
    assert force[1, 0] == 0.0 and np.all(force[0] > 0)
    tips = np.asarray(read.contact)[:, infant.idx.tips]
    np.testing.assert_array_equal(tips, limb)
    # The normal forces are MuJoCo C's own (mj_contactForce) for the same states.
    c = mujoco.MjData(m)
    wrench = np.zeros(6)
    for k, q in enumerate((lifted, up)):
        c.qpos[:] = q
        mujoco.mj_forward(m, c)
        per_geom = {}
        for i, con in enumerate(c.contact[: c.ncon]):
            mujoco.mj_contactForce(m, c, i, wrench)
            per_geom[int(con.geom[1])] = wrench[0]
        expected = [per_geom.get(int(g), 0.0) for g in infant.idx.candidates]
        np.testing.assert_allclose(np.asarray(read.force)[k], expected, rtol=2e-3, atol=1e-3)
