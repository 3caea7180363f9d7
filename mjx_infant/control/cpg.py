"""The pattern generator's oscillator network (paper section 4, eqs. 4-11), pure jnp, jit/vmap safe.

Each oscillator is a phase on the unit circle, z = exp(j phi) (eqs. 4-7); only the phase is kept.
Limbs are ordered left_arm, right_arm, left_leg, right_leg (subsystems 3..6, `body.LIMBS`).

    pacemaker (eq. 7):   d phi_pace / dt = omega
    limbs (eq. 8):       d phi_i / dt    = omega + K sin(phi_pace + gamma_i - phi_i)
    torso (eq. 9):       d phi_B / dt    = omega + K sin(phi_pace + gamma_B - phi_B)
    load (ours, below):  ... - sigma N_i sin(phi_i - pi duty) added to the limbs' eq. 8
    tips (eq. 10):       r_i = f_sp(phi_i) in the support stage, f_sw(phi_i) in the swing stage
    torso twist (eq. 11): theta^(2) = A_t sin(phi_B)

Beyond the paper:
- Eqs. 8-9 are algebraic, phi_i = phi_pace + gamma_i. We use the phase-locked relaxation above
  instead, which has eq. 8 as its stable fixed point and reaches it exactly as K -> inf. It is
  what gives the touch-down reset (section 4 text) an effect: the reset phase relaxes back to
  phi_pace + gamma_i at rate K rather than being overwritten by eq. 8 at the next step. Since the
  pacemaker moves at exactly omega, the phase error delta = phi_i - phi_pace - gamma_i obeys
  d delta/dt = -K sin(delta), whose exact flow tan(delta/2) -> tan(delta/2) exp(-K dt) is used,
  so any K dt is stable.
- Stages: phase in [0, 2 pi duty) is support, [2 pi duty, 2 pi) swing, duty = 1 - swing
  duration / period. The paper resets swing -> support "at the moment of contact, and vice
  versa": a support limb enters swing when its phase crosses 2 pi duty (lift-off), and a swing
  limb enters support at touch-down. Touch-down is a debounced contact late enough in the swing
  (`touchdown`), so grazes and bounces do not cut a swing short. (Our addition) a swing limb
  that completes its cycle without touching down enters support too, so a limb missing the
  floor is not stuck in swing.
  The relaxation never pulls a phase back out of its stage: a limb ahead of the rhythm (e.g.
  just reset by an early touch-down) waits at the start of its stage until the pacemaker
  catches up. So `stance` always agrees with the phase.
- Local load feedback (`load_feedback` sigma, 0: off, the paper's network). With the pacemaker
  pull K alone the body cannot move the relative phases: a touch-down reset decays in about 1/K.
  Owaki et al. 2013 (J. R. Soc. Interface 10:20120669) get interlimb coordination from decoupled
  oscillators with d phi_i/dt = omega - sigma N_i cos(phi_i), N_i the limb's load; in our phase
  convention (support on [0, 2 pi duty)) that is -sigma N_i sin(phi_i - pi duty): a loaded limb is
  drawn to mid-support and held there while sigma N_i > omega, at phi = pi duty +
  arcsin(omega / (sigma N_i)), and lifts off only once the other limbs take its load. N_i is the
  limb's vertical reaction in body weights. So the phases are set by the body and the floor, not
  only by gamma: with K = 0, gamma is only the start.
- f_sp, f_sw are not given in the paper; see `tip_target`. The paper's head oscillator is not
  modelled.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax.typing import ArrayLike

TWO_PI = 2.0 * jnp.pi


class CPGState(NamedTuple):
    pace: jax.Array  # () pacemaker phase [rad]
    limb: jax.Array  # (4,) limb phases, left_arm, right_arm, left_leg, right_leg
    torso: jax.Array  # () torso phase
    stance: jax.Array  # (4,) bool, True in the support stage


def wrap(phase: ArrayLike) -> jax.Array:
    """Phase in [0, 2 pi)."""
    r = jnp.mod(phase, TWO_PI)
    return jnp.where(r >= TWO_PI, 0.0, r)  # mod of a tiny negative rounds up to 2 pi


def duty_factor(period: ArrayLike, swing_duration: ArrayLike) -> jax.Array:
    """Share of the cycle spent in support."""
    return 1.0 - jnp.asarray(swing_duration) / period


def init(gamma: ArrayLike, gamma_b: ArrayLike, duty: ArrayLike) -> CPGState:
    """Pacemaker at 0, every oscillator on its eq. 8-9 phase."""
    limb = wrap(gamma)
    return CPGState(pace=jnp.zeros((), limb.dtype), limb=limb, torso=wrap(gamma_b), stance=limb < TWO_PI * duty)


def _relax(phase: jax.Array, target: jax.Array, coupling: ArrayLike, dt: ArrayLike) -> jax.Array:
    """Unwrapped increment of the phase error over dt under d delta/dt = -K sin(delta)."""
    delta = wrap(phase - target + jnp.pi) - jnp.pi
    new = 2.0 * jnp.arctan2(jnp.exp(-coupling * dt) * jnp.sin(delta / 2), jnp.cos(delta / 2))
    return new - delta


def step(state: CPGState, dt: ArrayLike, omega: ArrayLike, gamma: ArrayLike, gamma_b: ArrayLike,
         coupling: ArrayLike, touchdown: ArrayLike, duty: ArrayLike, load: ArrayLike = 0.0,
         feedback: ArrayLike = 0.0, liftoff: ArrayLike = False) -> CPGState:
    """Advance the network by dt.

    touchdown: (4,) bool, the moment each limb's tip lands (`touchdown`'s debounced contact), not
    the contact state: a tip still on the floor at the start of swing would otherwise be reset to
    support at once. A swing limb landing jumps to phase 0 (support); a support limb ignores it.
    load: (4,) each limb's vertical reaction [body weights]; feedback: sigma [rad/s per body
    weight] of the load term (explicit Euler over dt; 0 leaves eqs. 8-9 as they are).
    liftoff: (4,) bool, a support limb sent into swing now (phase 2 pi duty; the reflex's crossed
    reset); a swing limb ignores it.
    """
    gamma = jnp.asarray(gamma)
    limb_target, torso_target = state.pace + gamma, state.pace + gamma_b
    advance = omega * dt
    hold = -feedback * jnp.asarray(load) * jnp.sin(state.limb - jnp.pi * duty) * dt
    raw = state.limb + advance + hold + _relax(state.limb, limb_target, coupling, dt)
    threshold = TWO_PI * duty
    stage_start = jnp.where(state.stance, 0.0, threshold)
    stage_end = jnp.where(state.stance, threshold, TWO_PI)
    raw = jnp.maximum(raw, stage_start)
    landed = jnp.asarray(touchdown) & ~state.stance
    lifted = jnp.asarray(liftoff) & state.stance
    stance = jnp.where(landed, True, jnp.where(lifted, False, state.stance ^ (raw >= stage_end)))
    return CPGState(
        pace=wrap(state.pace + advance),
        limb=jnp.where(landed, 0.0, jnp.where(lifted, threshold, wrap(raw))),
        torso=wrap(state.torso + advance + _relax(state.torso, torso_target, coupling, dt)),
        stance=stance,
    )


def touchdown(held: jax.Array, contact: ArrayLike, state: CPGState, dt: ArrayLike, duty: ArrayLike,
              debounce: ArrayLike, min_swing: ArrayLike) -> tuple[jax.Array, jax.Array]:
    """Debounced touch-down: (held, touchdown), both (4,).

    held: how long each tip has touched the floor without a break [s], counting each control step
    whose reading finds it in contact as dt, 0 once it leaves. A touch-down is a real contact: one
    held for `debounce` (to the nearest control step) in a swing past the share `min_swing` of its
    stage. A graze or the bounce of a landing tip does not reset the oscillator, nor does a tip
    catching the floor just after lift-off; a tip that comes down early and stays counts once its
    swing reaches `min_swing`. A limb in support has no touch-down.
    """
    held = jnp.where(jnp.asarray(contact), held + dt, 0.0)
    late = swing_progress(state.limb, duty) >= min_swing
    return held, (held + 0.5 * dt >= debounce) & late & ~state.stance


def support_progress(phase: ArrayLike, duty: ArrayLike) -> jax.Array:
    """0 at touch-down, 1 at lift-off; clipped outside the support stage."""
    return jnp.clip(phase / (TWO_PI * duty), 0.0, 1.0)


def swing_progress(phase: ArrayLike, duty: ArrayLike) -> jax.Array:
    """0 at lift-off, 1 at the end of the cycle; clipped outside the swing stage."""
    return jnp.clip((phase - TWO_PI * duty) / (TWO_PI * (1.0 - duty)), 0.0, 1.0)


def tip_target(phase: ArrayLike, duty: ArrayLike, stride: ArrayLike, height: ArrayLike,
               neutral: ArrayLike) -> jax.Array:
    """Eq. 10: (..., 3) tip (hand or knee) target, `neutral` plus an offset (dx, 0, dz).

    Support (f_sp): dx runs linearly from +stride/2 to -stride/2, dz = 0. Swing (f_sw): dx returns
    along a cycloid, -stride/2 + stride (s - sin(2 pi s) / 2 pi), and dz = height sin(pi s), s the
    swing progress; the tip leaves and reaches the floor with zero forward speed. The offset is
    along x and z of the frame `neutral` is given in; dz = 0 is "on the floor" only if that frame
    is level (the crawl posture pitches the torso frame nose-up).
    """
    phase = jnp.asarray(phase)
    stride, height = jnp.asarray(stride), jnp.asarray(height)
    p, s = support_progress(phase, duty), swing_progress(phase, duty)
    in_support = phase < TWO_PI * duty
    dx = jnp.where(in_support, stride * (0.5 - p), stride * (s - jnp.sin(TWO_PI * s) / TWO_PI - 0.5))
    dz = jnp.where(in_support, 0.0, height * jnp.sin(jnp.pi * s))
    return jnp.asarray(neutral) + jnp.stack([dx, jnp.zeros_like(dx), dz], axis=-1)


def torso_twist(phase_b: ArrayLike, amplitude: ArrayLike) -> jax.Array:
    """Eq. 11: the waist twist target theta^(2) = A_t sin(phi_B)."""
    return amplitude * jnp.sin(phase_b)
