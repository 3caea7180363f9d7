"""The objective U of eq. 18 from a rollout's terms, under the stage's intension weights.

    U = alpha * tracking / tracking_ref - beta * forward / progress_ref + w * power / power_ref
        - eye * eye_height / eye_ref + fall_penalty * fell + nonfinite_penalty * nonfinite,
    alpha + beta = w  (eq. 20).

Interpretation. The paper writes the progress term as beta * integral of |r_B| dt; minimising that
would keep the robot still, so we read it as a reward: progress is the upper body's forward
displacement and enters with a minus sign, so that minimising U moves forward. Each term is divided
by a reference scale (config) so that the weights compare terms of similar size; the paper does not
give its scales. With `required_speed` set, progress is read as a required speed (Polet & Bertram
2019 compare gaits at a speed they require): the displacement counts up to the speed times the
episode's length, so a crawl at that speed or faster has only its tracking and power left to
lower. The eye term (the bipedal stage's "raise the eyes") is a reward in the same way.
A fall costs a finite penalty (so annealing can still rank fallen candidates by their other terms),
and a non-finite rollout a larger one; its terms are finite by construction (see `control.rollout`).

`guided` is the cost a search ranks its own points by: U, plus, with `fall_slope` > 0, a fall's
penalty grown by the share of the episode spent fallen. From a body that falls every rollout, U
ranks fallen candidates by how they lie on the floor; the slope leads the search toward standing
longer. Standing rollouts cost the same under both, and every score reported is U.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjx_infant.config import param
from mjx_infant.control.rollout import Terms


@dataclass(frozen=True)
class ObjectiveConfig:
    w: float = param(1.0, lo=0, lo_open=True, doc="eq. 20: alpha + beta = w, and the power weight")
    tracking_ref: float = param(0.5, lo=0, lo_open=True, doc="[rad^2 s] scale of the tracking term")
    progress_ref: float = param(0.1, lo=0, lo_open=True, doc="[m] scale of the forward displacement")
    power_ref: float = param(50.0, lo=0, lo_open=True,
                             doc="[J] scale of the actuator work (of episode.effort's integral, in its units)")
    required_speed: float = param(0.0, lo=0.0, hi=10.0,
                                  doc="[m/s] progress as a required speed: the forward displacement counts up to "
                                      "this speed times the episode's length; 0: displacement without a cap")
    eye_ref: float = param(0.3, lo=0, lo_open=True, doc="[m] scale of the eye height")
    fall_penalty: float = param(5.0, lo=0)
    nonfinite_penalty: float = param(50.0, lo=0)
    fall_slope: float = param(0.0, lo=0.0, doc="the search's own cost (`guided`): a fall's penalty times 1 + this "
                                               "times the share of the episode spent fallen; 0: U itself")


class Scales(NamedTuple):
    """ObjectiveConfig's numbers (except w, which goes into `Weights`) as array leaves, for sweeps;
    `required_speed` as the displacement it caps progress at (inf: no cap), and the episode's length,
    which `guided` measures the time spent fallen against."""

    tracking_ref: jax.Array
    progress_ref: jax.Array
    power_ref: jax.Array
    eye_ref: jax.Array
    fall_penalty: jax.Array
    nonfinite_penalty: jax.Array
    fall_slope: jax.Array
    progress_cap: jax.Array  # [m]
    seconds: jax.Array  # [s] the episode's length


def scales(cfg: ObjectiveConfig, seconds: float) -> Scales:
    """The scales for rollouts `seconds` long (the length sets the required speed's displacement)."""
    cap = cfg.required_speed * seconds if cfg.required_speed > 0 else math.inf
    return Scales(*(jnp.float32(getattr(cfg, f)) for f in Scales._fields[:-2]), progress_cap=jnp.float32(cap),
                  seconds=jnp.float32(seconds))


class Weights(NamedTuple):
    alpha: jax.Array
    beta: jax.Array
    w: jax.Array
    eye: jax.Array


def weights(alpha_fraction, eye, w) -> Weights:
    """alpha = fraction * w, beta = w - alpha (eq. 20)."""
    alpha = alpha_fraction * w
    return Weights(alpha=alpha, beta=w - alpha, w=jnp.asarray(w, jnp.float32), eye=jnp.asarray(eye, jnp.float32))


PARTS = ("tracking", "progress", "power", "eye", "fall", "nonfinite")


def parts(terms: Terms, wt: Weights, cfg: Scales) -> dict:
    """U's weighted parts (`PARTS`, each with its sign in U), whose sum is `cost`. `terms` may hold
    population means (a fall fraction in `fell`), e.g. to see what each part weighs in a stage."""
    dtype = jnp.result_type(terms.tracking, jnp.float32)
    return {"tracking": wt.alpha * terms.tracking / cfg.tracking_ref,
            "progress": -(wt.beta * jnp.minimum(terms.forward, cfg.progress_cap) / cfg.progress_ref),
            "power": wt.w * terms.power / cfg.power_ref,
            "eye": -(wt.eye * terms.eye_height / cfg.eye_ref),
            "fall": cfg.fall_penalty * jnp.asarray(terms.fell).astype(dtype),
            "nonfinite": cfg.nonfinite_penalty * jnp.asarray(terms.nonfinite).astype(dtype)}


def term_vector(terms: Terms) -> jax.Array:
    """(..., 9) the terms as float32 columns in `Terms` order (bools as 0/1)."""
    return jnp.stack([jnp.asarray(t).astype(jnp.float32) for t in terms], axis=-1)


def from_vector(v: jax.Array) -> Terms:
    """`term_vector`'s inverse, every field float32 (a mean's `fell` is a share)."""
    return Terms(*(v[..., i] for i in range(len(Terms._fields))))


def coefficients(wt: Weights, cfg: Scales) -> jax.Array:
    """(9,) U's coefficient of each term: U = term_vector(terms) @ coefficients wherever U is
    finite, since U is linear in the terms (`parts`)."""
    unit = Terms(*([jnp.float32(0.0)] * len(Terms._fields)))
    return jnp.stack([sum(parts(unit._replace(**{name: jnp.float32(1.0)}), wt, cfg).values())
                      for name in Terms._fields])


def cost(terms: Terms, wt: Weights, cfg: Scales) -> jax.Array:
    """U for one rollout's terms (broadcasts over leading axes)."""
    p = parts(terms, wt, cfg)
    u = p["tracking"] + p["progress"] + p["power"] + p["eye"]
    u = u + p["fall"] + p["nonfinite"]
    return jnp.where(jnp.isfinite(u), u, cfg.nonfinite_penalty * 10)


def guided(terms: Terms, wt: Weights, cfg: Scales) -> jax.Array:
    """The search's cost: U plus fall_penalty * fall_slope * the share of the episode spent fallen
    (0 for a rollout that stood, since its fall_time is the episode's length)."""
    down = jnp.clip(1.0 - jnp.asarray(terms.fall_time, jnp.float32) / cfg.seconds, 0.0, 1.0)
    return cost(terms, wt, cfg) + cfg.fall_penalty * cfg.fall_slope * down
