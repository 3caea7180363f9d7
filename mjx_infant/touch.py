"""Touch sensing on MJX data, pure and jittable: per contact candidate and per limb, whether it
touches the floor and the normal force it feels.

Each candidate sphere collides only with the floor, and a sphere-plane pair yields one contact,
so the candidate of every contact slot is fixed when the model is built (`Touch.slots`). The normal
force of a pyramidal contact is the sum of its edge forces (as in `mj_contactForce`).
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx

from mjx_infant import body as body_lib
from mjx_infant.floor import EDGES


class Touch(NamedTuple):
    """Static gather indices, built once per model."""

    slots: np.ndarray  # (16,) contact slot of each candidate, CANDIDATES order
    limb: np.ndarray  # (4, 16) 0/1 membership of each candidate in each limb


class Reading(NamedTuple):
    contact: jax.Array  # (16,) bool, candidate penetrates the floor
    force: jax.Array  # (16,) normal force [N]
    limb_contact: jax.Array  # (4,) bool, any candidate of the limb in contact
    limb_force: jax.Array  # (4,) summed normal force per limb [N]


def make(mjx_model: mjx.Model, idx: body_lib.Indices) -> Touch:
    """Finds each candidate's contact slot. Slots depend only on the model, so one collision
    pass on a zero state reads them."""
    geoms = np.asarray(jax.jit(lambda m: mjx.collision(m, mjx.make_data(m))._impl.contact.geom)(mjx_model))
    slot_of = {}
    for slot, (g1, g2) in enumerate(geoms):
        other = g2 if g1 == idx.floor else g1
        if idx.floor not in (g1, g2) or other in slot_of:
            raise ValueError(f"unexpected contact slot {slot} between geoms {g1} and {g2}: only the candidate "
                             "spheres may collide, and only with the floor")
        slot_of[int(other)] = slot
    missing = [n for (n, _, _), g in zip(body_lib.CANDIDATES, idx.candidates) if int(g) not in slot_of]
    if missing:
        raise ValueError(f"no contact slot for candidates {missing}")
    limb = np.zeros((len(body_lib.LIMBS), len(idx.candidates)))
    limb[idx.candidate_limb, np.arange(len(idx.candidates))] = 1.0
    return Touch(slots=np.asarray([slot_of[int(g)] for g in idx.candidates]), limb=limb)


def read(touch: Touch, data: mjx.Data) -> Reading:
    c = data._impl.contact
    dist = c.dist[touch.slots]
    edges = c.efc_address[touch.slots][:, None] + np.arange(EDGES)[None]
    force = jnp.where(dist < 0, data._impl.efc_force[edges].sum(-1), 0.0)
    contact = dist < 0
    return Reading(contact=contact, force=force, limb_contact=(touch.limb @ contact.astype(force.dtype)) > 0,
                   limb_force=touch.limb @ force)
