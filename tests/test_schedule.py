import jax
import jax.numpy as jnp
import numpy as np
import pytest

import mjx_infant
from mjx_infant import experiment
from mjx_infant.control import params, rollout
from mjx_infant.optim import objective, schedule

ROOT = __import__("pathlib").Path(__file__).parents[1]


@pytest.fixture(scope="module")
def quick():
    cfg = experiment.load(ROOT / "configs" / "quick.yaml", ["schedule.ramp=2"] + [
        f"schedule.stages.{s}.iterations=5" for s in schedule.STAGES])
    sp = params.space(cfg.params)
    return cfg, sp, schedule.make(cfg.schedule, sp)


def test_stages_at_their_breakpoints(quick):
    cfg, sp, s = quick
    assert s.total == cfg.schedule.total == 20  # the table's length is the config's count
    assert [int(s.at(i).stage) for i in (0, 4, 5, 9, 10, 14, 15, 19, 25)] == [0, 0, 1, 1, 2, 2, 3, 3, 3]
    starts = [i for i in range(20) if bool(s.at(i).stage_start)]
    assert starts == [0, 5, 10, 15]  # every stage restarts its temperature, the first too
    ramp = cfg.schedule.ramp
    alpha = [float(s.at(i).alpha_fraction) for i in (0, 4, 5, 5 + ramp, 10 + ramp, 15)]
    np.testing.assert_allclose(alpha, [0.9, 0.9, 0.9, 0.5, 0.1, 0.1], atol=1e-6)
    assert 0.5 < float(s.at(6).alpha_fraction) < 0.9  # inside the ramp
    assert [float(s.at(i).reflex) for i in (0, 5, 10, 15)] == [0.0, 1.0, 1.0, 1.0]
    assert [float(s.at(i).eye) for i in (0, 5, 10, 15)] == [0.0, 0.0, 0.0, 1.0]


@pytest.mark.parametrize("order, merging, expected", [
    ("[tones, primitive, efficient, bipedal]", "efficient", [10]),
    ("[tones, primitive, efficient, bipedal]", "tones", []),  # the run's first stage has nothing to merge
    ("[efficient, tones]", "efficient", []),
    ("[primitive, efficient, bipedal]", "bipedal", [10]),
])
@pytest.mark.parametrize("how", ["merge=true", "refine=0.125"])
def test_a_stage_merges_the_islands_at_its_start_only(order, merging, expected, how):
    """A refining stage merges too, and its `refine` stands in the table at its start alone."""
    cfg = experiment.load(ROOT / "configs" / "quick.yaml", [f"schedule.order={order}", *[
        f"schedule.stages.{s}.iterations=5" for s in schedule.STAGES], f"schedule.stages.{merging}.{how}"])
    table = schedule.make(cfg.schedule, params.space(cfg.params)).table
    assert np.flatnonzero(table.merge).tolist() == expected
    assert np.flatnonzero(table.refine).tolist() == (expected if how.startswith("refine") else [])
    assert np.all(table.refine[expected] == (0.125 if how.startswith("refine") else 0.0))
    default = schedule.make(experiment.load(ROOT / "configs" / "quick.yaml").schedule, params.space(cfg.params)).table
    assert not np.any(default.merge) and not np.any(default.refine)  # off by default


def test_tones_stage_unfreezes_neck_trunk_hips_arms_legs_in_turn(quick):
    _, sp, s = quick
    groups = ["neck", "trunk", "hips", "arms", "legs"]
    for i, g in enumerate(groups):  # 5 tones iterations, one more group each
        expected = sp.group_mask(tuple(f"gains:{x}" for x in groups[: i + 1]))
        np.testing.assert_array_equal(s.at(i).mask, expected)
    np.testing.assert_array_equal(s.at(5).mask, sp.group_mask(("gains:arms", "gamma", "twist")))
    assert float(s.at(12).mask.sum()) == sp.size


def test_reversed_order_is_a_config_change():
    cfg = experiment.load(ROOT / "configs" / "quick.yaml", ["schedule.order=[bipedal, efficient, primitive, tones]"])
    s = schedule.make(cfg.schedule, params.space(cfg.params))
    assert s.order == ("bipedal", "efficient", "primitive", "tones")
    short = experiment.load(ROOT / "configs" / "quick.yaml", ["schedule.order=[efficient, tones]"]).schedule
    assert short.total == short.stages.efficient.iterations + short.stages.tones.iterations  # the stages run only
    assert float(s.at(0).eye) == 1.0 and float(s.at(s.total - 1).alpha_fraction) == pytest.approx(0.9)


def test_cost_from_stored_terms_follows_the_weights():
    t = rollout.Terms(tracking=jnp.float32(0.5), forward=jnp.float32(0.2), distance=jnp.float32(0.3),
                      power=jnp.float32(50.0), eye_height=jnp.float32(0.3), fell=jnp.bool_(False),
                      fall_time=jnp.float32(1.0), nonfinite=jnp.bool_(False), nonfinite_time=jnp.float32(1.0))
    cfg = objective.ObjectiveConfig()
    sc = objective.scales(cfg, 1.0)
    early = objective.cost(t, objective.weights(0.9, 0.0, 1.0), sc)
    late = objective.cost(t, objective.weights(0.1, 0.0, 1.0), sc)
    # U = alpha * 0.5/0.5 - beta * 0.2/0.1 + 1 * 50/50
    np.testing.assert_allclose([early, late], [0.9 - 0.1 * 2 + 1, 0.1 - 0.9 * 2 + 1], rtol=1e-6)
    fallen = objective.cost(t._replace(fell=jnp.bool_(True)), objective.weights(0.9, 0.0, 1.0), sc)
    assert float(fallen - early) == pytest.approx(cfg.fall_penalty)


def test_the_guided_cost_grows_a_falls_penalty_with_the_time_spent_fallen_and_is_u_for_standing_rollouts():
    t = rollout.Terms(tracking=jnp.float32(0.5), forward=jnp.float32(0.2), distance=jnp.float32(0.3),
                      power=jnp.float32(50.0), eye_height=jnp.float32(0.3), fell=jnp.bool_(False),
                      fall_time=jnp.float32(5.0), nonfinite=jnp.bool_(False), nonfinite_time=jnp.float32(5.0))
    wt = objective.weights(0.1, 0.0, 1.0)
    plain, sloped = (objective.scales(objective.ObjectiveConfig(fall_slope=s), 5.0) for s in (0.0, 2.0))
    early, late = t._replace(fell=jnp.bool_(True), fall_time=jnp.float32(1.0)), t._replace(fell=jnp.bool_(True),
                                                                                          fall_time=jnp.float32(4.0))
    for terms in (t, early, late):  # the default slope: U itself, to the bit
        assert float(objective.guided(terms, wt, plain)) == float(objective.cost(terms, wt, plain))
    assert float(objective.guided(t, wt, sloped)) == float(objective.cost(t, wt, sloped))  # it stood: U
    # fell at 1 s of 5: 4/5 of the episode down, 5 * 2 * 0.8 = 8 more; at 4 s, 5 * 2 * 0.2 = 2
    extra = [float(objective.guided(x, wt, sloped) - objective.cost(x, wt, sloped)) for x in (early, late)]
    np.testing.assert_allclose(extra, [8.0, 2.0], rtol=1e-6)


def test_a_required_speed_caps_the_progress_reward_and_leaves_the_default_uncapped():
    t = rollout.Terms(tracking=jnp.float32(0.5), forward=jnp.float32(0.8), distance=jnp.float32(0.8),
                      power=jnp.float32(50.0), eye_height=jnp.float32(0.3), fell=jnp.bool_(False),
                      fall_time=jnp.float32(5.0), nonfinite=jnp.bool_(False), nonfinite_time=jnp.float32(5.0))
    wt = objective.weights(0.1, 0.0, 1.0)
    plain = objective.scales(objective.ObjectiveConfig(), 5.0)
    assert float(objective.cost(t, wt, plain)) == pytest.approx(0.1 - 0.9 * 8 + 1)  # displacement, uncapped
    need = objective.scales(objective.ObjectiveConfig(required_speed=0.1), 5.0)  # 0.5 m in 5 s
    fast, slow = objective.cost(t, wt, need), objective.cost(t._replace(forward=jnp.float32(0.3)), wt, need)
    # faster than required earns nothing more; slower loses its shortfall's reward
    assert float(fast) == pytest.approx(0.1 - 0.9 * 5 + 1) and float(slow) == pytest.approx(0.1 - 0.9 * 3 + 1)
    assert float(objective.cost(t._replace(forward=jnp.float32(0.6)), wt, need)) == pytest.approx(float(fast))


def test_chains_carry_their_terms_across_a_weight_change():
    overrides = ["anneal.population=3", "anneal.islands=[]", "episode.seconds=0.1", "schedule.ramp=1"] + [
        f"schedule.stages.{s}.iterations=1" for s in schedule.STAGES]
    cfg = experiment.load(ROOT / "configs" / "quick.yaml", overrides)
    run = experiment.make_run(cfg, mjx_infant.build(cfg), chunk=4)
    kn = experiment.knobs(cfg, run.space)
    state, m = jax.jit(run.chunk)(jax.jit(run.init)(kn), kn)
    assert len(set(np.round(np.asarray(m["alpha"]), 5))) > 1  # the weights changed within the chunk
    last = run.schedule.at(3)
    wt = objective.weights(last.alpha_fraction, last.eye, cfg.objective.w)
    # Every chain's current cost is its stored terms' cost under the latest weights (to float32
    # rounding: XLA fuses the in-loop sum differently); under the previous stage's weights it is not.
    sa = state.search
    np.testing.assert_allclose(sa.f, objective.cost(sa.aux, wt, kn.scales), rtol=1e-6)
    prev = run.schedule.at(1)
    old = objective.cost(sa.aux, objective.weights(prev.alpha_fraction, prev.eye, cfg.objective.w), kn.scales)
    assert np.all(np.abs(np.asarray(old) - np.asarray(sa.f)) > 1e-3)


def test_the_last_stage_converges_and_the_others_keep_their_floor(quick):
    """A developmental stage cools to `stage_cooling` of its start at the ESS share `ess`; the
    last cools geometrically to `final_cooling` over its length and on at `final_ess`, with no
    floor but t_min (`development.cooling_at`)."""
    from mjx_infant.optim import development
    sp = quick[1]
    cfg = experiment.load(ROOT / "configs" / "quick.yaml", ["schedule.ramp=2", "anneal.ess=0.8",
                          "anneal.final_ess=0.3", "anneal.stage_cooling=0.2", "anneal.final_cooling=1e-3"] + [
        f"schedule.stages.{st}.iterations=5" for st in schedule.STAGES])
    kn = experiment.knobs(cfg, sp)
    for it, (ess, target, floor) in {0: (0.8, 0.2, 0.2), 12: (0.8, 0.2, 0.2), 15: (0.3, 1e-3, 0.0),
                                     19: (0.3, 1e-3, 0.0)}.items():
        params, at = development.cooling_at(kn, schedule.lookup(kn.schedule, it))
        assert float(params.ess) == pytest.approx(ess), it
        assert float(params.cooling) ** 5 == pytest.approx(target, rel=1e-4), it  # 5 iterations a stage
        assert float(at) == pytest.approx(floor), it
