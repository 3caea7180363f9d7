"""The race for the run's best (`optim.racing`): exact statistics under any weights, and a champion
that a lucky single draw cannot hold."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_infant.control.rollout import Terms
from mjx_infant.optim import objective, racing

SCALES = objective.scales(objective.ObjectiveConfig(), 5.0)  # tracking 0.5, progress 0.1, power 50, eye 0.3; no cap


def _terms(key, k, tracking, spread=0.1, fall_rate=0.0):
    """K rollouts' terms: tracking, forward and power around given means, falls at a given rate."""
    a, b, c, d = jax.random.split(key, 4)
    return Terms(tracking=tracking + spread * jax.random.normal(a, (k,)),
                 forward=0.3 + 0.05 * jax.random.normal(b, (k,)), distance=jnp.zeros(k),
                 power=40.0 + 5.0 * jax.random.normal(c, (k,)), eye_height=jnp.full(k, 0.2),
                 fell=jax.random.uniform(d, (k,)) < fall_rate, fall_time=jnp.zeros(k),
                 nonfinite=jnp.zeros(k, bool), nonfinite_time=jnp.zeros(k))


def test_coefficients_are_the_cost_and_statistics_are_exact_under_any_weights():
    terms = _terms(jax.random.key(0), 64, 1.0, fall_rate=0.3)
    race = racing.init(jnp.zeros(3), terms, pop_size=2)
    for alpha, eye in ((0.9, 0.0), (0.1, 1.0)):
        wt = objective.weights(jnp.float32(alpha), jnp.float32(eye), jnp.float32(1.0))
        coef = objective.coefficients(wt, SCALES)
        u = np.asarray(objective.cost(terms, wt, SCALES), np.float64)
        np.testing.assert_allclose(np.asarray(objective.term_vector(terms) @ coef), u, rtol=1e-5, atol=1e-6)
        mean, std = racing.stats(race, coef)
        assert float(mean) == pytest.approx(u.mean(), rel=1e-5)
        assert float(std) == pytest.approx(u.std(ddof=1), rel=1e-3)
    np.testing.assert_allclose(float(racing.mean_terms(race).fell), np.mean(np.asarray(terms.fell)), rtol=1e-6)


def test_a_challenger_is_raced_once_and_wins_only_on_fresh_rollouts():
    """With `crown` at K a challenger ahead after one round is crowned at once."""
    P, n, K = 3, 2, 4
    race = racing.init(jnp.zeros(n), _terms(jax.random.key(1), K, 1.0), P)
    best_x = jnp.array([[0.1, 0.1], [0.2, 0.2], [0.3, 0.3]])
    best_f = jnp.array([5.0, -1.0, 2.0])
    i, x = racing.challenger(race, best_x, best_f)
    assert int(i) == 1 and np.array_equal(np.asarray(x), np.asarray(best_x[1]))  # the lowest stored best first
    wt = objective.weights(jnp.float32(0.9), jnp.float32(0.0), jnp.float32(1.0))
    coef = objective.coefficients(wt, SCALES)
    key = jax.random.key(2)
    worse, same = _terms(key, K, 3.0), _terms(key, K, 1.0)  # the challenger tracks worse on the same keys
    lost = racing.update(race, i, x, worse, same, coef, jnp.int32(1), jnp.int32(7), K)
    assert np.array_equal(np.asarray(lost.point), np.zeros(n)) and float(lost.count) == 2 * K  # rollouts accumulate
    assert int(lost.crowned) == -1 and int(lost.stage) == 0
    i, x = racing.challenger(lost, best_x, best_f)
    assert int(i) == 2  # member 1 was raced: next is the lowest not yet raced
    won = racing.update(lost, i, x, same, worse, coef, jnp.int32(1), jnp.int32(8), K)
    assert np.array_equal(np.asarray(won.point), np.asarray(best_x[2])) and float(won.count) == K
    assert int(won.crowned) == 8 and int(won.stage) == 1
    # every member raced: the raced one with the lowest mean in its race challenges again
    better = _terms(key, K, 2.0)
    done = racing.update(won, jnp.int32(0), best_x[0], better, same, coef, jnp.int32(1), jnp.int32(9), K)
    i, _ = racing.challenger(done, best_x, best_f)
    assert int(i) == 0  # member 0's race (tracking 2) beat member 1's (tracking 3), both lost
    # every member's best is the champion: it races itself and only gathers rollouts
    same_best = jnp.broadcast_to(best_x[0], (P, n))
    i, x = racing.challenger(done._replace(point=best_x[0], raced=same_best), same_best, best_f)
    assert int(i) == -1 and np.array_equal(np.asarray(x), np.asarray(best_x[0]))
    # a new best of a member is raced again
    i, _ = racing.challenger(won._replace(raced=best_x), best_x.at[0].set(0.9), best_f)
    assert int(i) == 0


def test_a_switch_never_reports_worse_than_holding():
    """A champion with a long steady record falls in both of a round's rollouts; the challenger
    on the same keys stands but tracks far worse than the champion's record. Beating the
    champion on those keys alone would crown a point worse than the one held: it holds, and its
    mean takes the round in. A challenger better than the record too takes over."""
    K = 2
    wt = objective.weights(jnp.float32(0.9), jnp.float32(0.0), jnp.float32(1.0))
    coef = objective.coefficients(wt, SCALES)
    race = racing.init(jnp.zeros(2), _terms(jax.random.key(7), 40, 1.0), 2)
    record = float(racing.stats(race, coef)[0])
    key = jax.random.key(8)
    unlucky = _terms(key, K, 1.0, fall_rate=1.0)
    poor, good = _terms(key, K, 3.0), _terms(key, K, 0.5)
    u = lambda t: float(jnp.mean(objective.term_vector(t) @ coef))  # noqa: E731
    assert u(poor) < u(unlucky) and u(poor) > record and u(good) < record  # the case as described
    held = racing.update(race, jnp.int32(0), jnp.ones(2), poor, unlucky, coef, jnp.int32(1), jnp.int32(3), K)
    assert np.array_equal(np.asarray(held.point), np.zeros(2)) and float(held.count) == 40 + K
    assert record < float(racing.stats(held, coef)[0]) < u(poor)
    won = racing.update(race, jnp.int32(0), jnp.ones(2), good, unlucky, coef, jnp.int32(1), jnp.int32(3), K)
    assert np.array_equal(np.asarray(won.point), np.ones(2)) and int(won.crowned) == 3


@pytest.mark.parametrize("crown", [2, 8])
def test_the_champion_is_not_a_winners_curse(crown):
    """The crawl's winner's curse: 31 candidates that fall in 70 % of their rollouts but track a
    little better when they do not, and one (member 17) that never falls. Each member's stored
    best is one draw, so the lowest of them is a faller's lucky draw, whose true mean is worse by
    about the fall penalty. After the race (K = 2 paired rollouts per round, as in the study) the
    champion is member 17, with its mean within 3 standard errors of its true cost."""
    P, K, rounds, sd = 32, 2, 100, 0.05
    wt = objective.weights(jnp.float32(1.0), jnp.float32(0.0), jnp.float32(1.0))
    coef = objective.coefficients(wt, SCALES)
    steady = jnp.arange(P) == 17
    tracking, falls = jnp.where(steady, 1.0, 0.8), jnp.where(steady, 0.0, 0.7)
    best_x = jnp.stack([jnp.full(2, i / P) for i in range(P)])
    draws = [_terms(jax.random.fold_in(jax.random.key(3), i), 1, tracking[i], sd, falls[i]) for i in range(P)]
    best_f = jnp.concatenate([objective.cost(t, wt, SCALES) for t in draws])
    truth = jnp.stack([objective.cost(_terms(jax.random.key(4), 4000, tracking[i], sd, falls[i]), wt, SCALES).mean()
                       for i in range(P)])
    drawn = int(jnp.argmin(best_f))
    assert drawn != 17 and float(truth[drawn] - best_f[drawn]) > 2.0  # the lowest draw is a lucky faller

    def member(x):
        return int(jnp.argmin(jnp.sum(jnp.abs(best_x - x), 1)))

    race = racing.init(jnp.full(2, 0.99), _terms(jax.random.key(5), K, 2.0, sd), P)  # a poor start point
    for r in range(rounds):
        i, x = racing.challenger(race, best_x, best_f)
        key = jax.random.fold_in(jax.random.key(6), r)  # the same keys for both: paired
        champ = race.point
        t_c = _terms(key, K, tracking[member(x)], sd, falls[member(x)])
        t_k = (_terms(key, K, 2.0, sd) if bool(jnp.all(champ == 0.99)) else
               _terms(key, K, tracking[member(champ)], sd, falls[member(champ)]))
        race = racing.update(race, i, x, t_c, t_k, coef, jnp.int32(0), jnp.int32(r), crown)
    assert member(race.point) == 17
    mean, std = racing.stats(race, coef)
    assert abs(float(mean) - float(truth[17])) < 3 * float(std) / np.sqrt(float(race.count))


def _knife_edge_race(crown, rounds=300):
    """(the share of rounds after the first 100 whose champion is a faller, the final race): member 0
    never falls and tracks at 1.0; members 1-15 track at 0.8 but fall in a third of their rollouts
    (their true cost is worse by a third of the fall penalty). K = 2 paired rollouts a round, the
    study's; the race starts from a poor point (tracking 2.0) with 2 rollouts."""
    P, K, sd = 16, 2, 0.05
    wt = objective.weights(jnp.float32(1.0), jnp.float32(0.0), jnp.float32(1.0))
    coef = objective.coefficients(wt, SCALES)
    tracking = jnp.where(jnp.arange(P) == 0, 1.0, 0.8)
    falls = jnp.where(jnp.arange(P) == 0, 0.0, 1.0 / 3.0)
    best_x = jnp.stack([jnp.full(2, i / P) for i in range(P)])
    best_f = jnp.where(jnp.arange(P) == 0, 1.0, 0.8)  # each member's one stored draw: a standing one
    start = jnp.full(2, 0.99)
    race = racing.init(start, _terms(jax.random.key(11), K, 2.0, sd), P)

    @jax.jit
    def round_(race, r):
        i, x = racing.challenger(race, best_x, best_f)
        key = jax.random.fold_in(jax.random.key(12), r)
        m = jnp.argmin(jnp.sum(jnp.abs(best_x - x), 1))
        k = jnp.argmin(jnp.sum(jnp.abs(best_x - race.point), 1))
        at_start = jnp.all(race.point == start)
        t_c = _terms(key, K, tracking[m], sd, falls[m])
        t_k = _terms(key, K, jnp.where(at_start, 2.0, tracking[k]), sd, jnp.where(at_start, 0.0, falls[k]))
        race = racing.update(race, i, x, t_c, t_k, coef, jnp.int32(0), r, jnp.float32(crown))
        return race, ~at_start & (k != 0)

    race, faller = jax.lax.scan(round_, race, jnp.arange(rounds))
    return float(jnp.mean(faller[100:])), race


def test_a_knife_edge_challenger_must_stand_a_sequential_test():
    """Crowned after one round (`crown` = K = 2), a challenger that falls in a third of its
    rollouts takes over whenever it stands twice (probability 0.44): fallers hold the title in
    42 % of the rounds. Needing 8 rollouts ahead (4 rounds: 0.04 a try), they hold it in 13 %, and
    the steady member's record grows while it holds."""
    once, _ = _knife_edge_race(2)
    sequential, race = _knife_edge_race(8)
    assert once > 0.3, once
    assert sequential < 0.2, sequential
    assert float(race.count) > 40
