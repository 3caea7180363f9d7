"""The hand-set crawl (`configs/params/diagonal.json`) and the untrained start, 10 s closed loop
on the default engine: the phenomena of the paper's figures, measured the way `analyze` does."""
import jax
import numpy as np
import pytest

from mjx_infant import experiment
from mjx_infant.analysis import gait, steps
from mjx_infant.jobs import simulate
from mjx_infant.model.body import LIMBS

SECONDS = 10.0


@pytest.fixture(scope="module")
def crawl():
    cfg = experiment.resolve(experiment.load(None, [f"episode.seconds={SECONDS}"]))
    sim = simulate.simulator(cfg, traces=True)
    space = sim.space
    stiff = space.load("configs/params/untrained_stiff.json")
    sets = {"hand-set": space.load("configs/params/diagonal.json"),
            "untrained": space.from_unit(jax.numpy.full(space.size, 0.5)),
            "stiff": stiff, "stiff in phase": stiff._replace(gamma=jax.numpy.zeros(4))}
    out = {name: sim.one(p) for name, p in sets.items()}
    return cfg, sim.infant, out


def test_knees_step(crawl):
    """Each knee is off the floor for at least 70 % of its nominal swing, at least 15 mm up, lands
    ahead of where it lifted and slides at most 20 % of the stride while it supports."""
    cfg, inf, out = crawl
    knees = steps.Knees(inf.model, cfg.cpg.swing_duration, cfg.body.contact_radius)
    s = gait.summarize(out["hand-set"][1], cfg.analysis, knees=knees)  # strides after the 2 s transient
    for knee in steps.KNEES:
        assert s["knee_strides"][knee] >= 6, knee
        assert s["knee_air_per_swing"][knee]["min"] >= 0.7, knee
        assert s["knee_clearance_mm"][knee]["min"] >= 15.0, knee
        assert s["knee_ahead_mm"][knee]["min"] > 0.0, knee
        assert s["knee_slip_percent"][knee]["max"] <= 20.0, knee
        assert s["knee_flights_per_cycle"][knee] == pytest.approx(1.0), knee  # no bounce, no double touch-down
    assert s["reasons"]["knee_air_per_swing"] == {}


def test_hand_set_crawl_is_a_trot_with_a_roll_limit_cycle(crawl):
    cfg, _, out = crawl
    terms, tr = out["hand-set"]
    s = gait.summarize(tr, cfg.analysis, fell=bool(terms["fell"]))
    assert not terms["fell"]
    assert s["gait"] == "trot" and s["diagonal_in_phase"], s["reasons"]["gait"]
    assert 40.0 <= s["diagonality_percent"] <= 60.0
    for limb in LIMBS:
        assert 0.5 <= s["duty_factor"][limb] <= 0.9, limb
        assert s["stride_period_cv"][limb] < 0.1, limb
    assert s["limit_cycle"] == "limit cycle", s["reasons"]["limit_cycle"]


def test_hand_set_crawl_goes_forward_and_the_untrained_start_falls(crawl):
    out = crawl[2]
    tr = out["hand-set"][1]
    k5 = int(np.searchsorted(tr["time"], 5.0 - 1e-9))
    assert tr["base"][k5, 0] - tr["base"][0, 0] >= 0.2
    terms, tr = out["untrained"]
    assert terms["fell"] and terms["fall_time"] < SECONDS
    # Not told that it fell, the analysis still finds no cycle in the body lying on the floor.
    assert gait.summarize(tr, crawl[0].analysis, fell=False)["limit_cycle"] == "no cycle"


def test_study_criteria_tell_the_crawl_from_the_fall(crawl):
    from mjx_infant.analysis import evaluation

    cfg, inf, out = crawl
    mass = inf.mass
    assert mass == pytest.approx(9.46)  # Table 1's
    crawls = evaluation.measure(*out["hand-set"], cfg.analysis, mass)
    assert crawls["crawls"] and crawls["gait"] == "trot" and crawls["limit_cycle"] == "limit cycle"
    assert 0 < crawls["cost_of_transport"] < 100 and crawls["speed_m_per_s"] > 0.1
    falls = evaluation.measure(*out["untrained"], cfg.analysis, mass)
    assert not falls["crawls"] and falls["fell"] and falls["limit_cycle"] == "no cycle"


def test_stiff_untrained_start_falls_by_its_phases(crawl):
    """The paper's untrained robot falls from "inappropriate phase differences of the oscillators,
    and too much actuator stiffness": configs/params/untrained_stiff.json (K_P 40, K_PB 60, paced
    limbs) falls within 2 s, while the same stiff gains with the limbs in phase still stand at 5 s."""
    out = crawl[2]
    terms = out["stiff"][0]
    assert terms["fell"] and terms["fall_time"] < 2.0
    assert out["stiff in phase"][0]["fall_time"] >= 5.0
