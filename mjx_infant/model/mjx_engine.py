"""MJX physics (`sim.impl` jax or warp) behind the `engine.Engine` interface: the state is `mjx.Data`."""
from __future__ import annotations

import jax
import jax.numpy as jnp
from mujoco import mjx

from mjx_infant.model import touch
from mjx_infant.model.engine import Engine, Observation, effort, pd_torque
from mjx_infant.model.infant import Infant


def make(infant: Infant, substeps: int, worlds: int = 1, kind: str = "abs_work") -> Engine:
    m, mx, idx = infant.model, infant.mjx_model, infant.idx
    dt = float(m.opt.timestep)
    limit = jnp.asarray(m.actuator_ctrlrange[:, 1], jnp.float32)
    qidx, didx = idx.qpos, idx.dof
    upper, eyes = m.body("upper_body").id, idx.eyes_site
    d_init = infant.crawl_data(worlds)

    def init(qvel_noise: jax.Array) -> mjx.Data:
        return d_init.replace(qvel=d_init.qvel.at[didx].add(qvel_noise))

    def step(d: mjx.Data, target, kp, kd, extra):
        zero = jnp.zeros((), jnp.float32)

        def physics_step(inner, _):
            d, track, power, dist = inner
            q, qd = d.qpos[qidx], d.qvel[didx]
            tau = pd_torque(kp, kd, target, q, qd, extra, limit)
            d = mjx.step(mx, d.replace(ctrl=tau))
            track = track + jnp.sum((q - target) ** 2) * dt
            power = power + effort(tau, qd, kind) * dt
            dist = dist + jnp.linalg.norm(d.qvel[:2]) * dt
            return (d, track, power, dist), None

        (d, track, power, dist), _ = jax.lax.scan(physics_step, (d, zero, zero, zero), None, length=substeps)
        return d, track, power, dist

    def observe(d: mjx.Data) -> Observation:
        r = d.xmat[upper]
        return Observation(touch=touch.read(infant.touch, d), qpos=d.qpos, qvel=d.qvel,
                           roll=jnp.arctan2(r[2, 1], r[2, 2]), eye_height=d.site_xpos[eyes, 2])

    def healthy(d: mjx.Data) -> jax.Array:
        ok = jnp.isfinite(d.qpos).all() & jnp.isfinite(d.qvel).all()
        if infant.warp:  # a full Warp buffer drops contacts or rows: the state is no longer trustworthy
            ok = ok & (d._impl.overflow == 0)
        return ok

    return Engine(init=init, substeps=step, observe=observe, healthy=healthy)
