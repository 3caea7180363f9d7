"""Touch sensing on MJX data, pure and jittable: per contact candidate and per limb, whether it
touches the floor and the normal force it feels.

Each candidate sphere collides only with the floor, and a sphere-plane pair yields one contact,
so the candidate of every contact slot is fixed when the model is built (`Touch.slots`). The normal
force of a pyramidal contact is the sum of its edge forces (as in `mj_contactForce`).

MJX's Warp backend has no fixed slots (one contact pool serves all worlds), nor has MuJoCo C, so
there the model carries a contact sensor per candidate (`body.TOUCH_DATA`: found, force, dist)
and `read` takes the same quantities from `sensordata` (`Touch.sensors`); any state with a
`sensordata` field will do (the C engine's).
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from mjx_infant.model import body
from mjx_infant.model.floor import EDGES


class Touch(NamedTuple):
    """Static gather indices, built once per model."""

    slots: np.ndarray | None  # (16,) contact slot of each candidate, CANDIDATES order (JAX backend)
    limb: np.ndarray  # (4, 16) 0/1 membership of each candidate in each limb
    sensors: np.ndarray | None = None  # (16,) sensordata address of each candidate's sensor (Warp)


class Reading(NamedTuple):
    contact: jax.Array  # (16,) bool, candidate penetrates the floor
    force: jax.Array  # (16,) normal force [N]
    limb_contact: jax.Array  # (4,) bool, any candidate of the limb in contact
    limb_force: jax.Array  # (4,) summed normal force per limb [N]


def make(model: mujoco.MjModel, mjx_model: mjx.Model, idx: body.Indices) -> Touch:
    """Finds each candidate's contact slot (JAX backend) or sensor (Warp). Slots depend only on
    the model, so one collision pass on a zero state reads them."""
    limb = np.zeros((len(body.LIMBS), len(idx.candidates)))
    limb[idx.candidate_limb, np.arange(len(idx.candidates))] = 1.0
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{n}_touch") for n, _, _ in body.CANDIDATES]
    if min(ids) >= 0:  # built for the Warp or the C engine
        return Touch(slots=None, limb=limb, sensors=np.asarray(model.sensor_adr[ids]))
    if mjx_model.impl == mjx.Impl.WARP:
        raise ValueError("the model lacks the touch sensors the Warp backend reads: build it with sim.impl=warp")
    geoms = np.asarray(jax.jit(lambda m: mjx.collision(m, mjx.make_data(m))._impl.contact.geom)(mjx_model))
    slot_of = {}
    for slot, (g1, g2) in enumerate(geoms):
        other = g2 if g1 == idx.floor else g1
        if idx.floor not in (g1, g2) or other in slot_of:
            raise ValueError(f"unexpected contact slot {slot} between geoms {g1} and {g2}: only the candidate "
                             "spheres may collide, and only with the floor")
        slot_of[int(other)] = slot
    missing = [n for (n, _, _), g in zip(body.CANDIDATES, idx.candidates) if int(g) not in slot_of]
    if missing:
        raise ValueError(f"no contact slot for candidates {missing}")
    return Touch(slots=np.asarray([slot_of[int(g)] for g in idx.candidates]), limb=limb)


def read(touch: Touch, data: mjx.Data) -> Reading:
    if touch.sensors is not None:  # found, force (normal first), dist
        s = data.sensordata
        contact = (s[touch.sensors] > 0) & (s[touch.sensors + 4] < 0)
        force = jnp.where(contact, s[touch.sensors + 1], 0.0)
    else:
        c = data._impl.contact
        dist = c.dist[touch.slots]
        edges = c.efc_address[touch.slots][:, None] + np.arange(EDGES)[None]
        force = jnp.where(dist < 0, data._impl.efc_force[edges].sum(-1), 0.0)
        contact = dist < 0
    return Reading(contact=contact, force=force, limb_contact=(touch.limb @ contact.astype(force.dtype)) > 0,
                   limb_force=touch.limb @ force)
