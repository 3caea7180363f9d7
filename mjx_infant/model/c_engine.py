"""MuJoCo C physics (`sim.impl=c`) behind the `engine.Engine` interface, for CPU hosts.

The physics of one control step is a `jax.pure_callback` into a `mujoco.batch.Batch`: vmap hands
the callback the whole population at once (`vmap_method="broadcast_all"`), which steps every
simulation on MuJoCo's C thread pool, bit-identical at any thread count. Under a population
sharded over several devices the develop program calls it per device (`shard_map`,
`optim.development`), so with several processes (`--distributed`) each host steps its own
share of the chains on its own cores. The PD tones are
computed in the callback at every physics step (`engine.pd_torque`, in float64), as the MJX
engine computes them in JAX.

The state passes in and out of the callback, so the function stays pure: qpos, qvel and
qacc_warmstart, which with the controls the callback sets are all of MuJoCo's integration state
for this model (`mjSTATE_INTEGRATION`; time, actuator activations, applied forces and mocap are
unused), held as the bits of their float64 values (JAX runs in float32), plus the float32
quantities the controller observes. As with `mj_step`, the derived ones (touch, roll, eye
height) are one physics step behind qpos, exactly as in `mjx.step`'s data.
"""
from __future__ import annotations

import copy
import threading
from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import batch as mj_batch

from mjx_infant.model import touch
from mjx_infant.model.engine import Engine, Observation, effort, pd_torque
from mjx_infant.model.infant import Infant


class State(NamedTuple):
    bits: jax.Array  # (2 (nq + 2 nv),) uint32: float64 qpos, qvel, qacc_warmstart
    qpos: jax.Array  # (nq,) float32
    qvel: jax.Array  # (nv,) float32
    sensordata: jax.Array  # (nsensordata,) float32: the touch sensors
    roll: jax.Array  # upper-body roll [rad]
    eye_height: jax.Array
    finite: jax.Array  # bool: every float64 qpos and qvel is finite

    def where(self, done: jax.Array, other: State) -> State:
        """`other` where `done`, else this state (as `mjx.Data.where`)."""
        return State(*jax.tree.map(lambda x, y: jnp.where(done, y, x), tuple(self), tuple(other)))


class Physics:
    """The host side: one Batch per population size, the PD law and the terms, in float64."""

    def __init__(self, infant: Infant, substeps: int, effort: str = "abs_work"):
        self.model = model = copy.copy(infant.model)
        # A blown-up simulation must stay blown up (the rollout freezes it and flags it), not be
        # reset to the model's qpos0 with a warning.
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.substeps, self.dt, self.effort = substeps, float(model.opt.timestep), effort
        self.limit = model.actuator_ctrlrange[:, 1].copy()
        self.qidx, self.didx = np.asarray(infant.idx.qpos), np.asarray(infant.idx.dof)
        self.upper, self.eyes = model.body("upper_body").id, int(infant.idx.eyes_site)
        self.nq, self.nv = model.nq, model.nv
        self._batches: dict[int, tuple] = {}
        # XLA calls the callback from several threads at once (one per device's share of the
        # chains); a Batch serves one caller at a time.
        self._lock = threading.Lock()

    def batch(self, n: int):
        if n not in self._batches:
            b = mj_batch.Batch(self.model, n)
            self._batches[n] = (b, b.bind("qpos"), b.bind("qvel"), b.bind("qacc_warmstart"), b.bind("ctrl"),
                                b.bind("sensordata"), b.bind("xmat"), b.bind("site_xpos"))
        return self._batches[n]

    def split(self, bits: np.ndarray):
        x = np.ascontiguousarray(bits).view(np.float64)
        return x[..., :self.nq], x[..., self.nq:self.nq + self.nv], x[..., self.nq + self.nv:]

    def outputs(self, qpos, qvel, warm, sensordata, xmat, site_xpos, bad=None):
        """The State's leaves (numpy) from float64 state and derived fields."""
        bits = np.concatenate([qpos, qvel, warm], -1).view(np.uint32)
        r = xmat[..., self.upper, :]
        finite = np.isfinite(qpos).all(-1) & np.isfinite(qvel).all(-1)
        if bad is not None:
            finite &= ~bad
        return (bits, qpos.astype(np.float32), qvel.astype(np.float32), sensordata.astype(np.float32),
                np.arctan2(r[..., 7], r[..., 8]).astype(np.float32), site_xpos[..., self.eyes, 2].astype(np.float32),
                finite)

    def step(self, bits, target, kp, kd, extra):
        with self._lock:
            return self._step(bits, target, kp, kd, extra)

    def _step(self, bits, target, kp, kd, extra):
        lead = bits.shape[:-1]
        n = int(np.prod(lead))
        b, qpos, qvel, warm, ctrl, sens, xmat, site = self.batch(n)
        q0, v0, w0 = self.split(bits.reshape(n, -1))
        qpos[:], qvel[:], warm[:] = q0, v0, w0
        target, kp, kd, extra = (np.asarray(a, np.float64).reshape(n, -1) for a in (target, kp, kd, extra))
        track, power, dist = np.zeros(n), np.zeros(n), np.zeros(n)
        bad = np.zeros(n, bool)
        with np.errstate(invalid="ignore", over="ignore"):  # blow-ups are flagged, not warned about
            for _ in range(self.substeps):
                q, qd = qpos[:, self.qidx], qvel[:, self.didx]
                tau = pd_torque(kp, kd, target, q, qd, extra, self.limit, xp=np)
                ctrl[:] = np.where(np.isfinite(tau), tau, 0.0)  # MuJoCo would zero them, with a warning
                try:
                    b.step()
                except mj_batch.SimulationError as e:  # those simulations kept their state
                    bad[e.ids] = True
                track += ((q - target) ** 2).sum(-1) * self.dt
                power += effort(tau, qd, self.effort, xp=np) * self.dt
                dist += np.hypot(qvel[:, 0], qvel[:, 1]) * self.dt
            out = self.outputs(qpos, qvel, warm, sens, xmat, site, bad)
        terms = (track.astype(np.float32), power.astype(np.float32), dist.astype(np.float32))
        return tuple(a.reshape(lead + a.shape[1:]) for a in out + terms)


def make(infant: Infant, substeps: int, effort: str = "abs_work") -> Engine:
    phys = Physics(infant, substeps, effort)
    m = phys.model
    data = mujoco.MjData(m)
    data.qpos[:] = infant.qpos0
    mujoco.mj_forward(m, data)
    start = phys.outputs(data.qpos.copy(), data.qvel.copy(), data.qacc_warmstart.copy(), data.sensordata,
                         data.xmat, data.site_xpos)
    shapes = State(*(jax.ShapeDtypeStruct(a.shape, a.dtype) for a in start))
    f32 = jax.ShapeDtypeStruct((), jnp.float32)

    def with_noise(noise):
        """The start state with `noise` added to the joint velocities, in float64."""
        noise = np.asarray(noise, np.float64)
        qvel = np.broadcast_to(data.qvel, (*noise.shape[:-1], m.nv)).copy()
        qvel[..., phys.didx] += noise
        q = np.broadcast_to(data.qpos, (*noise.shape[:-1], m.nq))
        w = np.broadcast_to(data.qacc_warmstart, qvel.shape)
        bits = np.concatenate([q, qvel, w], -1).view(np.uint32)
        lead = noise.shape[:-1]
        return (bits, np.broadcast_to(start[1], (*lead, m.nq)).copy(), qvel.astype(np.float32),
                *(np.broadcast_to(a, (*lead, *np.shape(a))).copy() for a in start[3:]))

    def init(qvel_noise: jax.Array) -> State:
        return State(*jax.pure_callback(with_noise, tuple(shapes), qvel_noise, vmap_method="broadcast_all"))

    def step(s: State, target, kp, kd, extra):
        out = jax.pure_callback(phys.step, (*shapes, f32, f32, f32), s.bits, target, kp, kd, extra,
                                vmap_method="broadcast_all")
        return State(*out[:7]), *out[7:]

    def observe(s: State) -> Observation:
        return Observation(touch=touch.read(infant.touch, s), qpos=s.qpos, qvel=s.qvel, roll=s.roll,
                           eye_height=s.eye_height)

    def healthy(s: State) -> jax.Array:
        return s.finite

    return Engine(init=init, substeps=step, observe=observe, healthy=healthy)
