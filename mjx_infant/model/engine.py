"""What a physics engine provides to one closed-loop episode, whichever engine it is.

An `Engine` (made by `physics.make(infant, substeps, worlds)`) holds pure, jittable functions of
one simulation's state (vmap adds the population's axis):
- `init(qvel_noise)`: the crawl posture at rest, plus the noise on the joint velocities;
- `substeps(state, target, kp, kd, extra) -> (state, tracking, power, distance)`: `substeps`
  physics steps under the PD tones of eqs. 14-15 against targets held over them,
  tau = clip(clip(kp (target - q) - kd qd, +-limit) + extra, +-limit) at every physics step, with
  tracking = sum (q - target)^2 dt, power = sum effort(tau, qd) dt (`EFFORTS`) and distance =
  sum |v_xy| dt over them;
- `observe(state) -> Observation`: what the controller and the objective read;
- `healthy(state)`: the state is finite (and, on Warp, no buffer overflowed).
Both engines' states have `state.where(done, other)`, as `mjx.Data` has.

Engines: `mjx_engine` (MJX, `sim.impl` jax or warp; the state is `mjx.Data`) and `c_engine`
(MuJoCo C through `mujoco.batch`, `sim.impl=c`; the state is a small NamedTuple of arrays).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjx_infant.model.touch import Reading


class Observation(NamedTuple):
    touch: Reading
    qpos: jax.Array  # (nq,)
    qvel: jax.Array  # (nv,)
    roll: jax.Array  # upper-body roll [rad]
    eye_height: jax.Array  # [m]


class Engine(NamedTuple):
    init: Callable
    substeps: Callable
    observe: Callable
    healthy: Callable


def pd_torque(kp, kd, target, q, qd, extra, limit, xp=jnp):
    """Eqs. 14-15, T = K_P (target - q) - K_D qd saturated at +-limit, plus the reflex torque
    `extra`, saturated again. `xp`: jax.numpy or numpy (the C engine runs it on the host)."""
    return xp.clip(xp.clip(kp * (target - q) - kd * qd, -limit, limit) + extra, -limit, limit)


EFFORTS = ("abs_work", "positive_work", "torque_squared")


def effort(tau, qd, kind: str, xp=jnp):
    """The power term's integrand, summed over the joints (`episode.effort`): `abs_work` |tau qd|
    (eq. 19 with the absolute value: braking costs effort too), `positive_work` max(tau qd, 0)
    (only the work the actuators do; signed net work would pay for braking, Polet & Bertram 2019),
    `torque_squared` tau^2 (the torque cost of muscle-driven optimal-gait studies; N^2 m^2 per s)."""
    if kind == "abs_work":
        return xp.abs(tau * qd).sum(-1)
    if kind == "positive_work":
        return xp.maximum(tau * qd, 0.0).sum(-1)
    if kind == "torque_squared":
        return (tau * tau).sum(-1)
    raise ValueError(f"effort {kind!r}: one of {EFFORTS}")


def varying(tree, witness: jax.Array):
    """`tree` bit for bit, each leaf made to depend on `witness`: under vmap, a scan whose initial
    carry is batched in every leaf batches its body once, where a leaf that only becomes batched
    in the body costs a second pass at every level of nested scans (tracing time, not results).
    An engine's state merges through its own `where` (Warp's `mjx.Data` has unbatched fields)."""
    same = witness == witness  # False only for NaN, where both branches are the leaf anyway

    def state(a):
        return hasattr(a, "where") and not isinstance(a, jax.Array)

    return jax.tree.map(lambda a: a.where(same, a) if state(a) else jnp.where(same, a, a), tree, is_leaf=state)
