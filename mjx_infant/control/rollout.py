"""One closed-loop episode: CPG + tones + reflex + physics, as a pure function of the params.

`make_rollout(infant, space, episode, knobs)` returns `rollout(params, key, knobs) -> Result`, a
`lax.scan` over control steps, each running `control_substeps` physics steps in the engine
(`model.physics.make`: MJX, or MuJoCo C; the PD law runs at the physics rate against targets held over
the control step). `jax.jit(jax.vmap(rollout))` evaluates a
population. Its matmuls are traced at full float32 precision: TF32 on GPUs changes the dynamics
enough to break CPU/GPU comparisons.

The objective's terms, integrated over the episode:
- tracking: integral of sum_j (theta_j - target_j)^2 dt over the 28 joints (squared: eq. 18's
  signed sum would let errors of opposite sign cancel);
- forward: x displacement of the upper body; distance: integral of its horizontal speed;
- power: integral of sum_j |T_j dtheta_j| dt (eq. 19 with the absolute value, because negative
  work is not recovered by the infant's muscles: braking costs effort too), or of the positive
  work or the squared torque (`episode.effort`, `model.engine.effort`);
- eye_height: time average of the eyes' height;
- fell / fall_time: the upper body dropped below `fall_height` or rolled past `fall_roll`, or
  the torso or head touched the floor (`touch.Reading.body_down`);
- nonfinite / nonfinite_time: the state became NaN or infinite (or, on the Warp backend, a
  contact or constraint buffer overflowed, which the sizes `crawl_data` sets rule out). From then
  on the physics state is frozen at its last finite value, so every term stays finite (one bad
  candidate never turns a population's statistics into NaN).
Traces, on request only, are per control step.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp

from mjx_infant.config import param
from mjx_infant.control import cpg, reflex, targets
from mjx_infant.control.knobs import ControlKnobs
from mjx_infant.control.params import Params, Space
from mjx_infant.model import engine, physics
from mjx_infant.model.infant import Infant


@dataclass(frozen=True)
class EpisodeConfig:
    seconds: float = param(3.0, lo=0.01, hi=600.0)
    control_substeps: int = param(5, lo=1, hi=100, doc="physics steps per control step")
    init_noise: float = param(0.02, lo=0.0, hi=1.0, doc="std of the initial joint velocities [rad/s]")
    fall_height: float = param(0.10, lo=0.0, hi=1.0, doc="upper-body height below which it has fallen [m]")
    fall_roll: float = param(1.0, lo=0.1, hi=3.2, doc="upper-body roll beyond which it has fallen [rad]")
    effort: str = param("abs_work", choices=engine.EFFORTS,
                        doc="what the power term integrates: abs_work |T dtheta| (eq. 19, absolute), positive_work "
                            "max(T dtheta, 0), torque_squared T^2 (give objective.power_ref in its units)")


class Terms(NamedTuple):
    tracking: jax.Array
    forward: jax.Array
    distance: jax.Array
    power: jax.Array
    eye_height: jax.Array
    fell: jax.Array
    fall_time: jax.Array
    nonfinite: jax.Array
    nonfinite_time: jax.Array


class Traces(NamedTuple):
    """Per control step. Shapes below are for one rollout; vmap adds a leading axis."""

    time: jax.Array  # (T,) [s]
    limb_contact: jax.Array  # (T, 4) bool, any candidate of the limb touches, LIMBS order
    tip_contact: jax.Array  # (T, 4) bool, the limb's tip (hand, knee) touches: the CPG's input, before debouncing
    limb_force: jax.Array  # (T, 4) vertical reaction force per limb [N]
    roll: jax.Array  # (T,) upper-body roll [rad]
    roll_rate: jax.Array  # (T,) angular rate about the upper body's x axis [rad/s]
    phase_pace: jax.Array  # (T,)
    phase_limb: jax.Array  # (T, 4)
    phase_torso: jax.Array  # (T,)
    stance: jax.Array  # (T, 4) bool, CPG stage
    target: jax.Array  # (T, 28) joint targets
    angle: jax.Array  # (T, 28) joint angles
    base: jax.Array  # (T, 3) upper-body position
    quat: jax.Array  # (T, 4) upper-body orientation (for rendering)
    qpos: jax.Array  # (T, nq) full configuration (for rendering)



class Result(NamedTuple):
    terms: Terms
    traces: Traces | None


def control_steps(infant: Infant, episode: EpisodeConfig) -> int:
    """Control steps in one episode (at least one)."""
    return max(1, int(round(episode.seconds / (float(infant.model.opt.timestep) * episode.control_substeps))))


def make_rollout(infant: Infant, space: Space, episode: EpisodeConfig, traces: bool = False,
                 worlds: int = 1) -> Callable:
    """Builds the pure `rollout(params, key, knobs)`. `worlds`: the most rollouts one batched call
    runs (the Warp backend sizes its shared contact pool from it; the others ignore it)."""
    dt = float(infant.model.opt.timestep)
    dt_ctrl = dt * episode.control_substeps
    n_ctrl = control_steps(infant, episode)
    tmap = targets.make_targets(infant.body, infant.posture)
    qidx, didx, tips = infant.idx.qpos, infant.idx.dof, infant.idx.tips
    eng = physics.make(infant, episode.control_substeps, worlds, episode.effort)

    def rollout(p: Params, key: jax.Array, g: ControlKnobs) -> Result:
        with jax.default_matmul_precision("highest"):
            return _episode(p, key, g)

    def _episode(p: Params, key: jax.Array, g: ControlKnobs) -> Result:
        kp, kd = space.joint_gains(p)
        kp, kd = kp * g.stiffness, kd * g.stiffness
        noise = episode.init_noise * jax.random.normal(key, (len(didx),))
        d0 = eng.init(noise)
        x0 = eng.observe(d0).qpos[0]
        c0 = cpg.init(p.gamma, p.gamma_b, g.duty)
        zero = jnp.zeros((), jnp.float32)
        acc0 = Terms(tracking=zero, forward=zero, distance=zero, power=zero, eye_height=zero,
                     fell=jnp.bool_(False), fall_time=jnp.float32(episode.seconds), nonfinite=jnp.bool_(False),
                     nonfinite_time=jnp.float32(episode.seconds))
        held0 = jnp.where(eng.observe(d0).touch.contact[tips], dt_ctrl, 0.0)  # the start posture's touch

        def control_step(carry, k):
            d, c, held, activation, acc = carry
            reading = eng.observe(d).touch
            tip = reading.contact[tips]
            rising = tip & (held == 0)  # the reflex is immediate; the CPG waits for a real touch-down
            held, landed = cpg.touchdown(held, tip, c, dt_ctrl, g.duty, g.debounce, g.min_swing)
            activation, lift = reflex.update(activation, rising[:2], reading.limb_force[:2], dt_ctrl, g)
            c = cpg.step(c, dt_ctrl, g.omega, p.gamma, p.gamma_b, g.coupling, landed, g.duty,
                         reading.limb_force / infant.weight, g.load_feedback, jnp.concatenate([lift, jnp.zeros(2, bool)]))
            target = targets.joint_targets(tmap, c, g, p.twist)
            extra = reflex.torque(tmap, activation, g)
            d_new, track, power, dist = eng.substeps(d, target, kp, kd, extra)
            ok = eng.healthy(d_new) & jnp.isfinite(track + power)
            dead = acc.nonfinite | ~ok
            d = d_new.where(dead, d)
            obs = eng.observe(d)
            live = (~dead).astype(jnp.float32)
            t_end = (k + 1) * dt_ctrl
            z, roll = obs.qpos[2], obs.roll
            fallen_now = (z < episode.fall_height) | (jnp.abs(roll) > episode.fall_roll) | obs.touch.body_down
            acc = Terms(
                tracking=acc.tracking + live * track, forward=obs.qpos[0] - x0, distance=acc.distance + live * dist,
                power=acc.power + live * power, eye_height=acc.eye_height + obs.eye_height * dt_ctrl,
                fell=acc.fell | fallen_now,
                fall_time=jnp.where(~acc.fell & fallen_now, t_end, acc.fall_time),
                nonfinite=dead, nonfinite_time=jnp.where(~acc.nonfinite & dead, t_end, acc.nonfinite_time))
            out = None
            if traces:
                out = Traces(time=t_end, limb_contact=reading.limb_contact, tip_contact=tip, limb_force=reading.limb_force,
                             roll=roll, roll_rate=obs.qvel[3], phase_pace=c.pace, phase_limb=c.limb,
                             phase_torso=c.torso, stance=c.stance, target=target, angle=obs.qpos[qidx],
                             base=obs.qpos[:3], quat=obs.qpos[3:7], qpos=obs.qpos)
            return (d, c, held, activation, acc), out

        carry = engine.varying((d0, c0, held0, jnp.zeros(2, jnp.float32), acc0), noise[0])
        (_, _, _, _, acc), tr = jax.lax.scan(control_step, carry, jnp.arange(n_ctrl))
        acc = acc._replace(eye_height=acc.eye_height / (n_ctrl * dt_ctrl))
        return Result(terms=acc, traces=tr)

    return rollout
