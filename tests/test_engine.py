"""The C engine (`sim.impl=c`): its control step is MuJoCo C's own physics under the PD tones, bit
for bit, its state round-trips through JAX without loss, and its touch sensors read C's contacts."""
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from test_mjx import c_normal_forces

import mjx_infant
from mjx_infant import experiment
from mjx_infant.model import physics, touch
from mjx_infant.model.infant import settle


# what each `episode.effort` integrates, written out per joint as a plain loop would
EFFORT = {"abs_work": lambda tau, qd: np.abs(tau * qd).sum(),
          "positive_work": lambda tau, qd: sum(max(t * v, 0.0) for t, v in zip(tau, qd)),
          "torque_squared": lambda tau, qd: (tau ** 2).sum()}


@pytest.mark.parametrize("effort", list(EFFORT))
def test_c_engine_steps_exactly_as_a_mujoco_c_loop(effort):
    inf = mjx_infant.build(experiment.load(None, ["sim.impl=c"]))
    sub = 5
    eng = physics.make(inf, sub, effort=effort)
    m, idx = inf.model, inf.idx
    rng = np.random.default_rng(0)
    noise = 0.3 * rng.standard_normal((3, len(idx.dof))).astype(np.float32)
    target = (inf.qpos0[idx.qpos] + 0.2 * rng.standard_normal((3, len(idx.qpos)))).astype(np.float32)
    kp, kd = np.full((3, 28), 8.0, np.float32), np.full((3, 28), 0.2, np.float32)
    extra = np.zeros((3, 28), np.float32)
    extra[:, 0] = 0.5

    def two_steps(n, t, p, d, e):
        s = eng.init(n)
        s, *terms1 = eng.substeps(s, t, p, d, e)
        s, *terms2 = eng.substeps(s, t, p, d, e)
        return s, terms1, terms2

    s, terms1, terms2 = jax.jit(jax.vmap(two_steps))(noise, target, kp, kd, extra)
    qpos = np.asarray(s.bits).view(np.float64)[:, :m.nq]
    lim = m.actuator_ctrlrange[:, 1]
    data = mujoco.MjData(m)
    for i in range(3):  # the same control steps, one plain MjData
        data.qpos[:], data.qvel[:] = inf.qpos0, 0.0
        mujoco.mj_forward(m, data)
        data.qvel[idx.dof] += noise[i].astype(np.float64)
        for terms in (terms1, terms2):
            power = 0.0
            for _ in range(sub):
                q, qd = data.qpos[idx.qpos].copy(), data.qvel[idx.dof].copy()
                t64, e64 = target[i].astype(np.float64), extra[i].astype(np.float64)
                tau = np.clip(np.clip(8.0 * (t64 - q) - np.float64(np.float32(0.2)) * qd, -lim, lim) + e64, -lim, lim)
                data.ctrl[:] = tau
                mujoco.mj_step(m, data)
                power += EFFORT[effort](tau, qd) * m.opt.timestep
            np.testing.assert_allclose(float(terms[1][i]), power, rtol=1e-6)
        np.testing.assert_array_equal(qpos[i], data.qpos)  # bit for bit: float64 all the way
        # Observations are the derived fields of the last step, as after mj_step.
        np.testing.assert_array_equal(np.asarray(s.sensordata[i]), data.sensordata.astype(np.float32))
    assert np.asarray(jax.vmap(eng.observe)(s).touch.contact).any(axis=1).all()  # it rests on the floor


def test_frozen_state_is_kept_exactly():
    inf = mjx_infant.build(experiment.load(None, ["sim.impl=c"]))
    eng = physics.make(inf, 2)
    s0 = eng.init(jnp.zeros(len(inf.idx.dof)))
    s1, *_ = eng.substeps(s0, jnp.asarray(inf.qpos0[inf.idx.qpos], jnp.float32), jnp.ones(28), jnp.ones(28) * 0.1,
                          jnp.zeros(28))
    kept = s1.where(jnp.bool_(True), s0)
    for a, b in zip(kept, s0):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert not np.array_equal(np.asarray(s1.bits), np.asarray(s0.bits))


def test_c_touch_sensors_read_mujoco_c_contacts_on_the_settled_crawl():
    inf = mjx_infant.build(experiment.load(None, ["sim.impl=c"]))
    c = settle(inf)
    force = c_normal_forces(inf, c)  # mj_forward, then mj_contactForce per candidate
    assert (force > 0).sum() == 4  # hands and knees
    read = touch.read(inf.touch, c)  # the sensors, as the C engine's state carries them
    np.testing.assert_array_equal(np.asarray(read.contact), force > 0)
    np.testing.assert_allclose(np.asarray(read.force), force, rtol=1e-3, atol=1e-3)
