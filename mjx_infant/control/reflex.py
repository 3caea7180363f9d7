"""The hand reflex. The tones beside it (PD feedback, eqs. 14-15) are the physics engine's, at
every physics step (`model.engine.pd_torque`).

Reflex (the paper's "asymmetric reflex on antagonistic actuators" at hand contact; the form is
ours): when a hand touches down, an activation r for that arm jumps to 1 and decays with time
constant tau. The loaded arm's elbow gets an extensor torque -g_ext r (support), the other arm's
elbow a flexor torque +g_flex r (it unloads and lifts for its swing). Elbow flexion is positive.

With the hands in phase both land together, and each elbow gets the symmetric g_flex - g_ext: the
reflex cannot alternate them. `reflex.crossed` adds crossed inhibition (ours): a hand's reflex does
not fire while the other arm's is active (r > 1/2), and of two hands landing in one control step
only the more loaded one fires; and a firing reflex sends the other arm's oscillator from
support into swing (a crossed phase reset, `cpg.step`'s `liftoff`). Then the first hand down
takes the support and the other lifts, so an asymmetry of a few milliseconds becomes a
difference of phase that the next touch-downs can keep.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp

from mjx_infant.control.knobs import ControlKnobs
from mjx_infant.control.targets import Targets


def update(activation: jax.Array, hand_touchdown: jax.Array, hand_load: jax.Array, dt,
                  g: ControlKnobs) -> tuple[jax.Array, jax.Array]:
    """(activation, lift): the (2,) arm activations, 1 at a hand's touch-down (under crossed
    inhibition: one the other arm does not inhibit; `hand_load` (2,) breaks a tie), then
    exponential decay; and (2,) bool, the arms whose oscillator the other's reflex sends into
    swing (crossed inhibition only)."""
    decayed = activation * jnp.exp(-dt / g.reflex_tau)
    first = (decayed[::-1] <= 0.5) & (~hand_touchdown[::-1] | (hand_load >= hand_load[::-1]))
    crossed = g.reflex_crossed != 0
    fire = hand_touchdown & (~crossed | first)
    return jnp.where(fire, 1.0, decayed), fire[::-1] & crossed


def torque(t: Targets, activation: jax.Array, g: ControlKnobs) -> jax.Array:
    """(28,) reflex torques: extensor on the loaded elbow, flexor on the other."""
    elbow = -g.reflex_extensor * activation + g.reflex_flexor * activation[::-1]
    return jnp.zeros(len(t.posture), activation.dtype).at[t.elbows].set(elbow)
