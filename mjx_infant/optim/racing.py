"""The run's best chosen on fresh rollouts, not on one lucky draw: a champion that challengers race.

Each member's stored best is the lowest of many single noisy draws, so the population's lowest
`best_f` is biased low (the winner's curse): a candidate that fell in most rollouts can hold it
with one draw that did not. Here the run's best is a *champion* whose cost is the mean of every
fresh rollout it has had, and which must be beaten on fresh rollouts:

- every iteration, the challenger (the member best with the lowest stored cost that has not been
  raced yet; with none left, the raced one with the lowest mean over its last race, so that a
  champion that won by luck keeps being challenged) and the champion are each simulated on the
  same K fresh keys (common random numbers, so the comparison is paired);
- the challenger takes over when its mean cost over those K keys is below the champion's over
  the same keys and below the champion's mean over all its rollouts, these included, so that a
  switch never reports a higher mean than holding would (with falls in the noise, a champion's
  unlucky round against a lucky challenger's otherwise crowns a point its own record is worse than);
  the champion's rollouts accumulate otherwise, so its mean and spread sharpen for as long as
  it holds;
- `stage` records in which stage the champion was crowned, so a study can tell a final best
  found after the first stage from one carried over from it.

Costs are linear in the rollout terms (`objective.coefficients`), so the champion keeps the sums
of its terms and of their outer products (`s1`, `s2`), and its mean and standard deviation are
exact under whatever weights the stage schedule has reached: a weight change never mixes two
objectives. The sums are taken about `shift`, the mean of the champion's first rollouts, so that
float32 keeps the spread of nearly equal rollouts instead of cancelling it. Pure
`init / update`, like an optax transformation.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from mjx_infant.control.rollout import Terms
from mjx_infant.optim import objective


class Race(NamedTuple):
    point: jax.Array  # (n,) the champion
    count: jax.Array  # () its fresh rollouts so far
    shift: jax.Array  # (m,) the mean terms of its first race, the origin of the sums
    s1: jax.Array  # (m,) the sums of its terms (`objective.term_vector`) minus shift
    s2: jax.Array  # (m, m) the sums of their outer products
    stage: jax.Array  # () int32: the stage index in which it was crowned
    crowned: jax.Array  # () int32: the iteration at which it was crowned (-1: the start point)
    raced: jax.Array  # (P, n) each member's best as last raced (a new best is raced again)
    raced_f: jax.Array  # (P,) its mean cost over that race's K rollouts (inf: never raced)


def _sums(terms: Terms, shift: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    v = objective.term_vector(terms) - shift  # (K, m)
    return jnp.asarray(v.shape[0], jnp.float32), jnp.sum(v, 0), v.T @ v


def init(x0: jax.Array, terms: Terms, pop_size: int) -> Race:
    """The start point as champion, with the terms of its K fresh rollouts ((K,) leaves)."""
    shift = jnp.mean(objective.term_vector(terms), 0)
    count, s1, s2 = _sums(terms, shift)
    return Race(point=x0, count=count, shift=shift, s1=s1, s2=s2, stage=jnp.zeros((), jnp.int32),
                crowned=jnp.full((), -1, jnp.int32), raced=jnp.broadcast_to(x0, (pop_size,) + x0.shape),
                raced_f=jnp.full((pop_size,), jnp.inf, jnp.float32))


def challenger(race: Race, best_x: jax.Array, best_f: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(member index or -1, the point to race): the lowest stored best not yet raced; else the
    raced best (not the champion) with the lowest mean in its last race; else the champion itself
    (whose rollouts then only accumulate)."""
    fresh = jnp.any(best_x != race.raced, axis=1) & ~jnp.isnan(best_f)
    again = jnp.any(best_x != race.point, axis=1) & jnp.isfinite(race.raced_f)
    i = jnp.where(jnp.any(fresh), jnp.argmin(jnp.where(fresh, best_f, jnp.inf)),
                  jnp.argmin(jnp.where(again, race.raced_f, jnp.inf)))
    found = jnp.any(fresh) | jnp.any(again)
    return jnp.where(found, i, -1), jnp.where(found, best_x[i], race.point)


def update(race: Race, index: jax.Array, x: jax.Array, challenger_terms: Terms, champion_terms: Terms,
           coef: jax.Array, stage: jax.Array, iteration: jax.Array) -> Race:
    """The race after one round: `challenger_terms` and `champion_terms` ((K,) leaves) are the
    two points' rollouts on the same K keys, `coef` the cost's coefficients of this iteration."""
    vc, vk = objective.term_vector(challenger_terms), objective.term_vector(champion_terms)
    mean_c = jnp.mean(vc @ coef)
    shift_c = jnp.mean(vc, 0)
    count_c, s1_c, s2_c = _sums(challenger_terms, shift_c)
    count_k, s1_k, s2_k = _sums(champion_terms, race.shift)
    held = race._replace(count=race.count + count_k, s1=race.s1 + s1_k, s2=race.s2 + s2_k)  # if it holds
    wins = (index >= 0) & (mean_c < jnp.mean(vk @ coef)) & (mean_c < mean(held, coef))
    slot = jnp.arange(race.raced.shape[0]) == index
    raced = jnp.where(slot[:, None], x, race.raced)
    return Race(point=jnp.where(wins, x, race.point),
                count=jnp.where(wins, count_c, held.count), shift=jnp.where(wins, shift_c, race.shift),
                s1=jnp.where(wins, s1_c, held.s1), s2=jnp.where(wins, s2_c, held.s2),
                stage=jnp.where(wins, stage, race.stage).astype(jnp.int32),
                crowned=jnp.where(wins, iteration, race.crowned).astype(jnp.int32), raced=raced,
                raced_f=jnp.where(slot, mean_c, race.raced_f))


def mean(race: Race, coef: jax.Array) -> jax.Array:
    """The champion's mean cost over its rollouts."""
    return (race.shift + race.s1 / race.count) @ coef


def stats(race: Race, coef: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The champion's mean cost and its standard deviation over its rollouts (ddof 1)."""
    d = race.s1 / race.count
    cov = (race.s2 - race.count * jnp.outer(d, d)) / jnp.maximum(race.count - 1.0, 1.0)
    return mean(race, coef), jnp.sqrt(jnp.maximum(coef @ cov @ coef, 0.0))


def mean_terms(race: Race) -> Terms:
    """The champion's mean terms (`fell` and `nonfinite` as the share of its rollouts)."""
    return objective.from_vector(race.shift + race.s1 / race.count)
