"""Touch sensing on MJX data, pure and jittable: per contact candidate and per limb, whether it
touches the floor and the normal force it feels; and whether the body itself (torso or head,
`body.BODY_GEOMS`) lies on the floor, which is a fall.

Each candidate or body sphere collides only with the floor, and a sphere-plane pair yields one
contact, so the sphere of every contact slot is fixed when the model is built (`Touch.slots`,
`Touch.body_slots`). The normal force of a pyramidal contact is the sum of its edge forces (as in
`mj_contactForce`).

MJX's Warp backend has no fixed slots (one contact pool serves all worlds), nor has MuJoCo C, so
there the model carries a contact sensor per sphere (`body.TOUCH_DATA`: found, force, dist) and
`read` takes the same quantities from `sensordata` (`Touch.sensors`, `Touch.body_sensors`); any
state with a `sensordata` field will do (the C engine's).
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from mjx_infant.model import body
from mjx_infant.model.indices import Indices
from mjx_infant.model.floor import EDGES


class Touch(NamedTuple):
    """Static gather indices, built once per model."""

    slots: np.ndarray | None  # (16,) contact slot of each candidate, CANDIDATES order (JAX backend)
    limb: np.ndarray  # (4, 16) 0/1 membership of each candidate in each limb
    body_slots: np.ndarray | None = None  # (4,) contact slot of each of BODY_GEOMS (JAX backend)
    sensors: np.ndarray | None = None  # (16,) sensordata address of each candidate's sensor (Warp, C)
    body_sensors: np.ndarray | None = None  # (4,) sensordata address of each body sphere's sensor


class Reading(NamedTuple):
    contact: jax.Array  # (16,) bool, candidate penetrates the floor
    force: jax.Array  # (16,) normal force [N]
    limb_contact: jax.Array  # (4,) bool, any candidate of the limb in contact
    limb_force: jax.Array  # (4,) summed normal force per limb [N]
    body_down: jax.Array  # () bool, the torso or the head touches the floor (a fall)


def make(model: mujoco.MjModel, mjx_model: mjx.Model, idx: Indices) -> Touch:
    """Finds each candidate's contact slot (JAX backend) or sensor (Warp). Slots depend only on
    the model, so one collision pass on a zero state reads them."""
    limb = np.zeros((len(body.LIMBS), len(idx.candidates)))
    limb[idx.candidate_limb, np.arange(len(idx.candidates))] = 1.0
    names = [n for n, _, _ in body.CANDIDATES] + list(body.BODY_GEOMS)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"{n}_touch") for n in names]
    if min(ids) >= 0:  # built for the Warp or the C engine
        adr = np.asarray(model.sensor_adr[ids])
        ncand = len(body.CANDIDATES)
        return Touch(slots=None, limb=limb, sensors=adr[:ncand], body_sensors=adr[ncand:])
    if mjx_model.impl == mjx.Impl.WARP:
        raise ValueError("the model lacks the touch sensors the Warp backend reads: build it with sim.impl=warp")
    geoms = np.asarray(jax.jit(lambda m: mjx.collision(m, mjx.make_data(m))._impl.contact.geom)(mjx_model))
    spheres = {int(g): n for (n, _, _), g in zip(body.CANDIDATES, idx.candidates)}
    spheres |= {int(g): n for n, g in zip(body.BODY_GEOMS, idx.body_geoms)}
    slot_of = {}
    for slot, (g1, g2) in enumerate(geoms):
        other = int(g2 if g1 == idx.floor else g1)
        if idx.floor not in (g1, g2) or other not in spheres or other in slot_of:
            raise ValueError(f"unexpected contact slot {slot} between geoms {g1} and {g2}: only the candidate "
                             "and body spheres may collide, and only with the floor")
        slot_of[other] = slot
    missing = [n for g, n in spheres.items() if g not in slot_of]
    if missing:
        raise ValueError(f"no contact slot for {missing}")
    return Touch(slots=np.asarray([slot_of[int(g)] for g in idx.candidates]), limb=limb,
                 body_slots=np.asarray([slot_of[int(g)] for g in idx.body_geoms], int))


def read(touch: Touch, data: mjx.Data) -> Reading:
    if touch.sensors is not None:  # found, force (normal first), dist
        s = data.sensordata
        contact = (s[touch.sensors] > 0) & (s[touch.sensors + 4] < 0)
        force = jnp.where(contact, s[touch.sensors + 1], 0.0)
        down = jnp.any((s[touch.body_sensors] > 0) & (s[touch.body_sensors + 4] < 0))
    else:
        c = data._impl.contact
        dist = c.dist[touch.slots]
        edges = c.efc_address[touch.slots][:, None] + np.arange(EDGES)[None]
        force = jnp.where(dist < 0, data._impl.efc_force[edges].sum(-1), 0.0)
        contact = dist < 0
        down = jnp.any(c.dist[touch.body_slots] < 0)
    return Reading(contact=contact, force=force, limb_contact=(touch.limb @ contact.astype(force.dtype)) > 0,
                   limb_force=touch.limb @ force, body_down=down)
