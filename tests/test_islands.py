"""Islands seeded on phase patterns (`optim/islands.py`, `anneal.islands`): the search that crosses
phase basins. The known answer: a cost with two phase basins, where the other basin is better only
once its gains are re-tuned, found from the worse one."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_infant import experiment
from mjx_infant.control import patterns
from mjx_infant.optim import anneal, development, islands

P = 8


def _lags(x, limbs):
    """(..., 3) the footfall lags [cycles] of RA, LL, RL after LA of unit points `x`."""
    u = np.asarray(x)[..., limbs]
    return np.mod(u[..., :1] - u[..., 1:], 1.0)


def _near(lags, pattern, tol=0.1):
    d = np.abs(np.mod(lags - np.asarray(patterns.footfalls(*patterns.lags(pattern))[1:]) + 0.5, 1.0) - 0.5)
    return np.all(d < tol, axis=-1)


TWO_BASINS = {"pronk": (1.0, 0.5), "trot": (0.0, 0.85)}


def _basins(space, basins=TWO_BASINS, tol=0.1):
    """make_rollout's stand-in: pattern `name` stands within `tol` cycles of its lags with tracking
    offset + 10 |g - centre|^2 over the first four gains g, `basins[name] = (offset, centre)`; every
    other pattern falls (tracking 8). The start's gains are 0.5. By default (two basins) the start's
    in-phase pattern (pronk) is tuned (1 at its best) and the trot is better (0) only near its own
    gains (4.9 at the start's): a trot reached with the start's gains is worse by 3.9, and its basin
    is better by 1 once tuned."""
    from mjx_infant.control.rollout import Result, Terms

    limbs = np.asarray(anneal.circle(space)[0][:4])

    def make(infant, sp, episode, worlds=1):
        def rollout(p, key, g):
            x = sp.to_unit(p)
            u = x[limbs]
            lags = jnp.mod(u[0] - u[1:], 1.0)
            gains = x[:4]
            tracking, stands = jnp.float32(8.0), jnp.zeros((), bool)
            for name, (offset, centre) in basins.items():
                target = jnp.asarray(patterns.footfalls(*patterns.lags(name))[1:])
                here = jnp.all(jnp.abs(jnp.mod(lags - target + 0.5, 1.0) - 0.5) < tol)
                tracking = jnp.where(here, offset + 10 * jnp.sum((gains - centre) ** 2), tracking)
                stands = stands | here
            zero = jnp.zeros((), jnp.float32)
            return Result(Terms(tracking=tracking, forward=zero, distance=zero, power=zero, eye_height=zero,
                                fell=~stands, fall_time=zero, nonfinite=jnp.zeros((), bool),
                                nonfinite_time=zero), None)
        return rollout
    return make


def _develop(group, infant, chunk):
    """(final state, metrics) of the configs `group`, one seed each, as one vmapped program of one chunk."""
    dev = experiment.make_run(group[0], infant, chunk=chunk)
    kn = jax.tree.map(lambda *leaves: jnp.stack(leaves), *[experiment.knobs(c, dev.space) for c in group])
    return jax.jit(jax.vmap(dev.chunk))(jax.jit(jax.vmap(dev.init))(kn), kn)


def test_seeding_sets_each_islands_limb_phases_and_keeps_the_rest():
    cfg = experiment.load(None, [f"anneal.population={P}"])
    sp = experiment.space(cfg)
    limbs = np.asarray(anneal.circle(sp)[0][:4])
    x = jax.random.uniform(jax.random.key(0), (P, sp.size))
    names = ("start", "trot", "ls_walk", "pronk")
    out = np.asarray(islands.seed(x, sp, names))
    assert patterns.lags("d50") == patterns.GAITS["trot"] and patterns.lags("d25") == patterns.GAITS["ls_walk"]
    assert patterns.lags("d75") == patterns.GAITS["ds_walk"] and patterns.lags("d0") == patterns.GAITS["pace"]
    assert patterns.lags("d37.5") == (0.5, 0.125) and patterns.lags("d100") is None and patterns.lags("dx") is None
    others = np.setdiff1d(np.arange(sp.size), limbs[1:])
    np.testing.assert_array_equal(out[:, others], np.asarray(x)[:, others])  # gains, LA, torso phase, twist
    np.testing.assert_array_equal(out[:2], np.asarray(x)[:2])  # "start" keeps its own phases
    for k, name in enumerate(names[1:], start=1):
        assert np.all(_near(_lags(out[2 * k:2 * k + 2], limbs), name, tol=1e-5)), name
    with pytest.raises(Exception, match="unknown pattern 'gallop'"):
        experiment.load(None, ["anneal.islands=[start, gallop]"])
    with pytest.raises(Exception, match="anneal.population 6 must be a multiple"):
        experiment.load(None, ["anneal.population=6", "anneal.islands=[start, trot, pace, bound]"])


def test_islands_find_the_basin_that_is_better_only_once_tuned(infant, monkeypatch):
    """From the worse basin (all members at the start's tuned pronk), the islands [start, trot]
    end with their champion on the trot below the pronk's best; the same search without islands
    never leaves the pronk (its moves to the trot, `anneal.jump` included, land with the pronk's
    gains, worse by 3.9, and are rejected). 4 seeds each, one vmapped program."""
    base = [f"anneal.population={P}", "anneal.best_evals=2", "schedule.order=[efficient]",
            "schedule.stages.efficient.iterations=80", "anneal.jump=0.1"]
    cfgs = {name: [experiment.load(None, [*base, f"anneal.seed={s}", *extra]) for s in range(4)]
            for name, extra in (("islands", ["anneal.islands=[start, trot]"]), ("none", []))}
    sp = experiment.space(cfgs["none"][0])
    limbs = np.asarray(anneal.circle(sp)[0][:4])
    monkeypatch.setattr(development.rollout, "make_rollout", _basins(sp))
    best = {}
    for name, group in cfgs.items():
        state, m = _develop(group, infant, 80)
        best[name] = (np.asarray(state.race.point), np.asarray(m["best_tracking"])[:, -1])
    point, tracking = best["islands"]
    assert np.all(_near(_lags(point, limbs), "trot")) and np.all(tracking < 0.9), (tracking, _lags(point, limbs))
    point, tracking = best["none"]
    assert np.all(_near(_lags(point, limbs), "pronk")) and np.all(tracking >= 1.0), (tracking, _lags(point, limbs))


def test_a_seeded_basin_survives_only_on_its_own_island():
    """The isolation: half the walkers seeded on the other basin (coordinate 0 at 1/2, with the
    start's gains, worse by 3.9) tune their way below the start's basin on an island of their
    own; in one population the same seeds are resampled away while they are still worse, and its
    moves between the basins land with the other basin's gains."""
    from mjx_infant.optim.strategy import Found, Step
    from mjx_infant.optim.walkers import Walkers

    def cost(x):
        phase = jnp.abs(jnp.mod(x[:, 0] + 0.5, 1.0) - 0.5)  # distance to 0 on the circle
        gains = x[:, 1:]
        a = 1.0 + 10 * jnp.sum((gains - 0.5) ** 2, -1)
        b = 10 * jnp.sum((gains - 0.85) ** 2, -1)
        fell = (phase > 0.1) & (phase < 0.4)
        return jnp.where(phase <= 0.1, a, jnp.where(fell, 8.0, b)), ~fell

    def run(count, seed):
        # as `Annealer.build` makes them: islands hold their patterns; one population jumps between them
        annealer = Walkers(pop_size=P, num_dims=5, circular=(0,), jumps=() if count > 1 else ((0,),), islands=count)
        params = annealer.default_params()._replace(sigma0=jnp.float32(0.08), sigma_max=jnp.float32(0.15),
                                                    ess=jnp.float32(0.9), jump=jnp.float32(0.1),
                                                    adapt_rate=jnp.float32(0.3), sigma_min=jnp.float32(0.002))
        x0 = jnp.full((P, 5), 0.5).at[:, 0].set(0.0).at[P // 2:, 0].set(0.5)
        f0, _ = cost(x0)
        iters = 80
        params = params._replace(cooling=jnp.float32(1e-3 ** (1 / iters)))

        def step(state, it):
            at = Step(restart=it == 0, floor=1e-3)
            state, x = annealer.ask(state, params, at)
            f, valid = cost(x)
            df = jnp.where(valid, f - state.f, jnp.nan)
            return annealer.tell(state, x, Found(f, valid=valid, df=df), params, at), None

        state = annealer.init(jax.random.key(seed), x0, f0, params)
        state = jax.lax.scan(step, state, jnp.arange(iters))[0]
        return jnp.min(state.best_f)

    best = {count: np.asarray(jax.jit(jax.vmap(lambda s: run(count, s)))(jnp.arange(4))) for count in (2, 1)}
    assert np.all(best[2] < 0.9), best
    assert np.all(best[1] >= 1.0), best


def _falls_at(time_of):
    """make_rollout's stand-in whose point falls at `time_of(unit point)` seconds, tracking 1."""
    from mjx_infant.control.rollout import Result, Terms

    def make(infant, sp, episode, worlds=1):
        def rollout(p, key, g):
            x = sp.to_unit(p)
            zero = jnp.zeros((), jnp.float32)
            return Result(Terms(tracking=jnp.ones(()), forward=zero, distance=zero, power=zero, eye_height=zero,
                                fell=jnp.ones((), bool), fall_time=time_of(x), nonfinite=jnp.zeros((), bool),
                                nonfinite_time=zero), None)
        return rollout
    return make


@pytest.mark.parametrize("limit, soonest", [(2.0, None), (0.5, 3.5)])
def test_a_random_untrained_start_is_stiff_out_of_phase_and_falls_in_time(infant, monkeypatch, limit, soonest):
    """Each seed draws its own start: phases anywhere on the cycle, gains in the top half of their
    bounds, the twist the given start's, and one that falls within the limit. Here a point falls at
    6 (1 - g) s, g its first gain's unit coordinate, so 2 s needs g >= 2/3 (two in three draws).
    Where no candidate can fall in time (3 + g s against 0.5 s), the start is the soonest of all 8
    draws: near 3.5 s (g >= 1/2)."""
    time_of = (lambda x: 6.0 * (1.0 - x[0])) if soonest is None else (lambda x: 3.0 + x[0])
    cfgs = [experiment.load(None, [f"anneal.population={P}", "anneal.untrained=random", f"anneal.seed={s}",
                                   f"anneal.untrained_fall_s={limit}", "schedule.order=[efficient]",
                                   "schedule.stages.efficient.iterations=2"]) for s in range(4)]
    sp = experiment.space(cfgs[0])
    monkeypatch.setattr(development.rollout, "make_rollout", _falls_at(time_of))
    dev = experiment.make_run(cfgs[0], infant, chunk=2)
    kn = jax.tree.map(lambda *leaves: jnp.stack(leaves), *[experiment.knobs(c, dev.space) for c in cfgs])
    start = np.asarray(jax.jit(jax.vmap(dev.init))(kn).start)
    gains = sp.group_mask(tuple(f"gains:{g}" for g in development.DEV_GROUPS)) > 0
    phases = sp.group_mask(("gamma",)) > 0
    assert np.all(start[:, gains] >= 0.5) and np.all(start[:, sp.group_mask(("twist",)) > 0] == 0.5)
    assert np.unique(start[:, phases]).size == start[:, phases].size  # every seed its own phases
    falls = np.asarray([float(time_of(jnp.asarray(x))) for x in start])
    if soonest is None:
        assert np.all(falls <= limit), falls
    else:
        assert np.all((falls >= soonest) & (falls < soonest + 0.05)), falls  # the best of 64 candidates


def test_migration_gives_each_islands_worst_member_the_best_gains_and_keeps_its_phases():
    from mjx_infant.optim.strategy import Found, Step
    from mjx_infant.optim.walkers import Walkers

    annealer = Walkers(pop_size=6, num_dims=3, circular=(0,), islands=3)
    params = annealer.default_params()._replace(migration=jnp.float32(1.0))
    x0 = jnp.asarray([[0.1, 0.2, 0.2], [0.1, 0.3, 0.3], [0.5, 0.4, 0.4], [0.5, 0.5, 0.5], [0.7, 0.6, 0.6],
                      [0.7, 0.7, 0.7]])
    f0 = jnp.asarray([1.0, 2.0, 0.5, 3.0, 4.0, 5.0])  # member 2 (island 1) holds the lowest cost
    state = annealer.init(jax.random.key(0), x0, f0, params)._replace(iteration=jnp.asarray(5, jnp.int32))
    never = Found(jnp.full(6, jnp.inf))  # every proposal rejected: only the migration moves points
    for restart, on in ((True, True), (False, False)):
        s, x = annealer.ask(state, params)
        out = annealer.tell(s, x, never, params, Step(restart=restart, cool=False))
        x_out, f_out = np.asarray(out.x), np.asarray(out.f)
        if on:  # islands 0 and 2: their worst members (1 and 5) take member 2's gains, keep their phases
            np.testing.assert_array_equal(x_out[[1, 5]], np.asarray([[0.1, 0.4, 0.4], [0.7, 0.4, 0.4]], np.float32))
            assert np.all(np.isinf(f_out[[1, 5]]))
            np.testing.assert_array_equal(x_out[[0, 2, 3, 4]], np.asarray(x0)[[0, 2, 3, 4]])
        else:
            np.testing.assert_array_equal(x_out, np.asarray(x0))
    first = annealer.tell(*annealer.ask(state._replace(iteration=jnp.asarray(0, jnp.int32)), params), never, params,
                          Step(restart=True, cool=False))
    np.testing.assert_array_equal(np.asarray(first.x), np.asarray(x0))  # not at the run's first stage


def test_a_merging_stage_gives_every_island_the_best_islands_states():
    """At a merging stage's start (`Step.merge`) every island takes, member for member, the states
    of the island holding the lowest standing current cost (its best stays its own); where every
    island fell none moves, and a restart without merge moves only an island that fell."""
    from mjx_infant.optim.strategy import Found, Step
    from mjx_infant.optim.walkers import Walkers

    annealer = Walkers(pop_size=6, num_dims=2, circular=(0,), islands=3)
    params = annealer.default_params()
    x0 = jnp.asarray([[0.1, 0.2], [0.1, 0.3], [0.5, 0.4], [0.5, 0.5], [0.7, 0.6], [0.7, 0.7]])
    f0 = jnp.asarray([1.0, 2.0, 0.5, 3.0, 0.2, 5.0])  # member 4 (island 2) is lowest, but it fell
    standing = jnp.asarray([True, True, True, True, False, False])
    state = annealer.init(jax.random.key(0), x0, f0, params)._replace(iteration=jnp.asarray(5, jnp.int32))
    never = Found(jnp.full(6, jnp.inf), standing=standing)  # every proposal rejected
    s, x = annealer.ask(state, params)
    merged = annealer.tell(s, x, never, params, Step(restart=True, cool=False, merge=True))
    np.testing.assert_array_equal(np.asarray(merged.x), np.asarray(x0)[[2, 3, 2, 3, 2, 3]])
    np.testing.assert_array_equal(np.asarray(merged.f), np.asarray(f0)[[2, 3, 2, 3, 2, 3]])
    np.testing.assert_array_equal(np.asarray(merged.best_x), np.asarray(x0))
    rescued = annealer.tell(s, x, never, params, Step(restart=True, cool=False))
    np.testing.assert_array_equal(np.asarray(rescued.x), np.asarray(x0)[[0, 1, 2, 3, 2, 3]])  # island 2 fell
    fallen = annealer.tell(s, x, never._replace(standing=jnp.zeros(6, bool)), params,
                           Step(restart=True, cool=False, merge=True))
    np.testing.assert_array_equal(np.asarray(fallen.x), np.asarray(x0))
    first = annealer.tell(*annealer.ask(state._replace(iteration=jnp.asarray(0, jnp.int32)), params), never, params,
                          Step(restart=True, cool=False, merge=True))
    np.testing.assert_array_equal(np.asarray(first.x), np.asarray(x0))  # not at the run's first iteration


def test_merged_islands_all_tune_the_winning_pattern(infant, monkeypatch):
    """On the two-basin cost, islands [start, trot] merged at the second stage's start end with
    every member on the trot (the better basin once tuned) and below the pronk's best; unmerged,
    the start's island keeps its members on the pronk. 4 seeds each, one vmapped program."""
    base = [f"anneal.population={P}", "anneal.best_evals=2", "schedule.order=[efficient, bipedal]",
            "schedule.stages.efficient.iterations=60", "schedule.stages.bipedal.iterations=20",
            "schedule.stages.bipedal.eye=0", "anneal.islands=[start, trot]"]
    sp = experiment.space(experiment.load(None, base))
    limbs = np.asarray(anneal.circle(sp)[0][:4])
    monkeypatch.setattr(development.rollout, "make_rollout", _basins(sp))
    out = {}
    for merge in (True, False):
        group = [experiment.load(None, [*base, f"anneal.seed={s}", f"schedule.stages.bipedal.merge={merge}"])
                 for s in range(4)]
        state, _ = _develop(group, infant, 80)
        out[merge] = np.asarray(state.search.x), np.asarray(state.search.f)
    x, f = out[True]
    assert np.all(_near(_lags(x, limbs), "trot")) and np.all(f < 0.9), (f, _lags(x, limbs))
    x, _ = out[False]
    assert np.all(_near(_lags(x[:, :P // 2], limbs), "pronk")), _lags(x, limbs)


def test_a_refining_stage_moves_each_islands_legs_by_its_offset_from_the_winner():
    """At a refining stage's start (`Step.refine`) the islands merge, then island k's legs (the
    `refined` coordinates) land c_k * refine cycles later than the winner's, c = 0, 1, -1, 2: the
    coordinate is that much lower, wrapped; the arms and gains stay the winner's, a moved point's
    cost is unknown (+inf), and nothing moves at the run's first iteration or with refine 0."""
    from mjx_infant.optim.strategy import Found, Step
    from mjx_infant.optim.walkers import Walkers

    annealer = Walkers(pop_size=8, num_dims=5, circular=(0, 1, 2, 3), islands=4, refined=(2, 3))
    params = annealer.default_params()
    x0 = jnp.tile(jnp.asarray([[0.1, 0.6, 0.05, 0.6, 0.3]]), (8, 1)).at[:, 4].set(jnp.linspace(0.1, 0.8, 8))
    f0 = jnp.asarray([3.0, 4.0, 1.0, 2.0, 5.0, 6.0, 7.0, 8.0])  # island 1 (members 2, 3) is lowest
    state = annealer.init(jax.random.key(0), x0, f0, params)._replace(iteration=jnp.asarray(5, jnp.int32))
    never = Found(jnp.full(8, jnp.inf))  # every proposal rejected
    s, x = annealer.ask(state, params)
    out = annealer.tell(s, x, never, params, Step(restart=True, cool=False, merge=True, refine=0.125))
    winner = np.asarray(x0)[[2, 3]]
    for k, c in enumerate((0, 1, -1, 2)):
        got = np.asarray(out.x)[2 * k:2 * k + 2]
        np.testing.assert_array_equal(got[:, [0, 1, 4]], winner[:, [0, 1, 4]])
        np.testing.assert_allclose(got[:, 2:4], np.mod(winner[:, 2:4] - c * 0.125, 1.0), atol=1e-6)
        assert np.all(np.isinf(np.asarray(out.f)[2 * k:2 * k + 2]) == (c != 0))
    merged = annealer.tell(s, x, never, params, Step(restart=True, cool=False, merge=True))
    plain = annealer.tell(s, x, never, params, Step(restart=True, cool=False, merge=True, refine=0.0))
    np.testing.assert_array_equal(np.asarray(plain.x), np.asarray(merged.x))
    first = annealer.tell(*annealer.ask(state._replace(iteration=jnp.asarray(0, jnp.int32)), params), never, params,
                          Step(restart=True, cool=False, merge=True, refine=0.125))
    np.testing.assert_array_equal(np.asarray(first.x), np.asarray(x0))


def test_refined_islands_reach_the_pattern_between_their_seeds(infant, monkeypatch):
    """A cost whose best pattern lies between the islands' seeds: the pronk (the start) stands at
    1 + 10 |g - 0.5|^2, the trot at 0.5 + 10 |g - 0.5|^2 (so it wins the first stage with the
    start's gains) and D 37.5, 1/8 cycle from the trot, at 10 |g - 0.65|^2 (0.9 with the trot's
    gains, 0 once tuned); within 0.04 cycle of each, everything else falls. Islands [start, trot]
    whose second stage refines by 1/8 end with the run's champion on D 37.5 below the trot's best;
    merged without refining (the control) the champion stays on the trot. 4 seeds each."""
    basins = {"pronk": (1.0, 0.5), "trot": (0.5, 0.5), "d37.5": (0.0, 0.65)}
    base = [f"anneal.population={P}", "anneal.best_evals=2", "schedule.order=[efficient, bipedal]",
            "schedule.stages.efficient.iterations=30", "schedule.stages.bipedal.iterations=90",
            "schedule.stages.bipedal.eye=0", "schedule.stages.bipedal.merge=true", "anneal.islands=[start, trot]"]
    sp = experiment.space(experiment.load(None, base))
    limbs = np.asarray(anneal.circle(sp)[0][:4])
    monkeypatch.setattr(development.rollout, "make_rollout", _basins(sp, basins, tol=0.04))
    out = {}
    for refine in (0.125, 0.0):
        group = [experiment.load(None, [*base, f"anneal.seed={s}", f"schedule.stages.bipedal.refine={refine}"])
                 for s in range(4)]
        state, m = _develop(group, infant, 120)
        out[refine] = np.asarray(state.race.point), np.asarray(m["best_tracking"])[:, -1]
    point, tracking = out[0.125]
    assert np.all(_near(_lags(point, limbs), "d37.5", tol=0.04)) and np.all(tracking < 0.5), (tracking, _lags(point, limbs))
    point, tracking = out[0.0]
    assert np.all(_near(_lags(point, limbs), "trot", tol=0.04)) and np.all(tracking >= 0.5), (tracking, _lags(point, limbs))
