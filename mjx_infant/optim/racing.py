"""The run's best chosen on fresh rollouts, not on one lucky draw: a champion that challengers race.

Each member's stored best is the lowest of many single noisy draws, so the population's lowest
`best_f` is biased low (the winner's curse): a candidate that fell in most rollouts can hold it
with one draw that did not. Here the run's best is a *champion* whose cost is the mean of every
fresh rollout it has had, and which must be beaten on fresh rollouts:

- every iteration, the challenger (the contender, if one is being raced; else the member best
  with the lowest stored cost that has not been raced yet; with none left, the raced one with the
  lowest mean over its last race, so that a champion that won by luck keeps being challenged) and
  the champion are each simulated on the same K fresh keys (common random numbers, so the
  comparison is paired; the develop program names the challenger from the bests before the
  iteration's evaluation, so that the race rides in the search's batch);
- a challenger is ahead while its mean cost over its rounds is below the champion's over the
  same keys and below the champion's mean over all its rollouts, these included, so that a
  switch never reports a higher mean than holding would; it stays the contender, raced again
  every iteration, until it has `crown` rollouts, and is crowned only if it is still ahead then
  (a sequential test: among the many nearly equal members of a converged population one stands
  in any single round, and a point that falls in a third of its rollouts stands in two with
  probability 0.44, in eight with 0.04); a contender that falls behind is dropped;
- the champion's rollouts accumulate while it holds, so its mean and spread sharpen;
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
    raced_f: jax.Array  # (P,) its mean cost over that race's rollouts (inf: never raced)
    contender: jax.Array  # (n,) the challenger still being raced
    contender_index: jax.Array  # () int32: its member (-1: none)
    c_count: jax.Array  # () its rollouts so far, and their sums as the champion's (about c_shift)
    c_shift: jax.Array  # (m,)
    c_s1: jax.Array  # (m,)
    c_s2: jax.Array  # (m, m)
    c_held: jax.Array  # (m,) the sums of the champion's terms (minus shift) on the contender's keys


def _sums(terms: Terms, shift: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    v = objective.term_vector(terms) - shift  # (K, m)
    return jnp.asarray(v.shape[0], jnp.float32), jnp.sum(v, 0), v.T @ v


def init(x0: jax.Array, terms: Terms, pop_size: int) -> Race:
    """The start point as champion, with the terms of its K fresh rollouts ((K,) leaves)."""
    shift = jnp.mean(objective.term_vector(terms), 0)
    count, s1, s2 = _sums(terms, shift)
    return Race(point=x0, count=count, shift=shift, s1=s1, s2=s2, stage=jnp.zeros((), jnp.int32),
                crowned=jnp.full((), -1, jnp.int32), raced=jnp.broadcast_to(x0, (pop_size,) + x0.shape),
                raced_f=jnp.full((pop_size,), jnp.inf, jnp.float32), contender=x0,
                contender_index=jnp.full((), -1, jnp.int32), c_count=jnp.zeros_like(count),
                c_shift=jnp.zeros_like(shift), c_s1=jnp.zeros_like(s1), c_s2=jnp.zeros_like(s2),
                c_held=jnp.zeros_like(s1))


def challenger(race: Race, best_x: jax.Array, best_f: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(member index or -1, the point to race): the contender while there is one; else the lowest
    stored best not yet raced; else the raced best (not the champion) with the lowest mean in its
    last race; else the champion itself (whose rollouts then only accumulate)."""
    fresh = jnp.any(best_x != race.raced, axis=1) & ~jnp.isnan(best_f)
    again = jnp.any(best_x != race.point, axis=1) & jnp.isfinite(race.raced_f)
    i = jnp.where(jnp.any(fresh), jnp.argmin(jnp.where(fresh, best_f, jnp.inf)),
                  jnp.argmin(jnp.where(again, race.raced_f, jnp.inf)))
    found = jnp.any(fresh) | jnp.any(again)
    racing_on = race.contender_index >= 0
    return (jnp.where(racing_on, race.contender_index, jnp.where(found, i, -1)),
            jnp.where(racing_on, race.contender, jnp.where(found, best_x[i], race.point)))


def update(race: Race, index: jax.Array, x: jax.Array, challenger_terms: Terms, champion_terms: Terms,
           coef: jax.Array, stage: jax.Array, iteration: jax.Array, crown: jax.Array) -> Race:
    """The race after one round: `challenger_terms` and `champion_terms` ((K,) leaves) are the
    two points' rollouts on the same K keys, `coef` the cost's coefficients of this iteration,
    `crown` the rollouts a challenger needs before it is crowned (at most K: crowned on one round)."""
    vc = objective.term_vector(challenger_terms)
    going = race.contender_index >= 0  # `x` is the contender, raced again
    keep = lambda a, b: jnp.where(going, a, b)  # noqa: E731
    shift_c = keep(race.c_shift, jnp.mean(vc, 0))
    count_c, s1_c, s2_c = _sums(challenger_terms, shift_c)
    count_k, s1_k, s2_k = _sums(champion_terms, race.shift)
    tally = race._replace(count=keep(race.c_count, 0.0) + count_c, shift=shift_c,
                          s1=keep(race.c_s1, 0.0) + s1_c, s2=keep(race.c_s2, 0.0) + s2_c)  # the challenger's
    beside = keep(race.c_held, 0.0) + s1_k  # the champion's sums on the same keys
    held = race._replace(count=race.count + count_k, s1=race.s1 + s1_k, s2=race.s2 + s2_k)  # if it holds
    mean_c = mean(tally, coef)
    ahead = (index >= 0) & (mean_c < (race.shift + beside / tally.count) @ coef) & (mean_c < mean(held, coef))
    wins = ahead & (tally.count >= crown)
    stays = ahead & ~wins
    slot = jnp.arange(race.raced.shape[0]) == index
    raced = jnp.where(slot[:, None], x, race.raced)
    pick = lambda a, b: jnp.where(wins, a, b)  # noqa: E731
    return Race(point=pick(x, race.point), count=pick(tally.count, held.count), shift=pick(shift_c, race.shift),
                s1=pick(tally.s1, held.s1), s2=pick(tally.s2, held.s2),
                stage=pick(stage, race.stage).astype(jnp.int32),
                crowned=pick(iteration, race.crowned).astype(jnp.int32), raced=raced,
                raced_f=jnp.where(slot, mean_c, race.raced_f), contender=jnp.where(stays, x, race.contender),
                contender_index=jnp.where(stays, index, -1).astype(jnp.int32),
                c_count=jnp.where(stays, tally.count, 0.0), c_shift=jnp.where(stays, shift_c, 0.0),
                c_s1=jnp.where(stays, tally.s1, 0.0), c_s2=jnp.where(stays, tally.s2, 0.0),
                c_held=jnp.where(stays, beside, 0.0))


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
