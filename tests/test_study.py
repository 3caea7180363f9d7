"""The stage-order study's statistics and its common final evaluation on a tiny sweep."""
import json
from pathlib import Path

import numpy as np
import pytest

from mjx_infant import cli
from mjx_infant.analysis import statistics

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("k, n, lo, hi", [(0, 8, 0.0, 0.3244), (8, 8, 0.6756, 1.0), (4, 8, 0.2152, 0.7848),
                                         (1, 10, 0.0179, 0.4042)])
def test_wilson_interval_known_values(k, n, lo, hi):
    got = statistics.wilson(k, n)
    assert got == pytest.approx((lo, hi), abs=1e-4)


def test_rank_test_separates_and_ties():
    a, b = np.arange(8.0), np.arange(8.0) + 100
    assert statistics.rank_test(a, b) < 0.01
    assert statistics.rank_test(a, a[::-1]) > 0.9
    assert np.isnan(statistics.rank_test(np.ones(4), np.ones(4)))


def test_paired_test_sees_a_shift_that_the_seeds_spread_hides():
    seeds = np.array([0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0])  # between-seed spread
    a, b = seeds + np.linspace(1.0, 1.7, 8), seeds  # every seed a little better in b
    assert statistics.rank_test(a, b) > 0.5  # unpaired, the spread hides it
    assert statistics.paired_test(a, b) == pytest.approx(2 / 2 ** 8)  # exact: all 8 signs agree
    assert np.isnan(statistics.paired_test(seeds, seeds)) and np.isnan(statistics.paired_test([1.0], [0.0]))


def test_study_of_a_tiny_sweep(tmp_path):
    (tmp_path / "base.yaml").write_text(
        "anneal: {population: 2, best_evals: 2}\n"
        "episode: {seconds: 0.2}\n"
        "run: {chunk: 2, checkpoint_every: 2}\n"
        "schedule:\n"
        "  ramp: 0\n"
        "  stages: {tones: {iterations: 1}, primitive: {iterations: 1}, efficient: {iterations: 1},\n"
        "           bipedal: {iterations: 1}}\n")
    sweep = tmp_path / "tiny.yaml"
    sweep.write_text(
        "base: base.yaml\n"
        "axes:\n"
        "  anneal.seed: [0, 1]\n"
        "  arm:\n"
        "    paper: {}\n"
        "    final-only: {schedule.order: [bipedal], schedule.stages.bipedal.iterations: 4}\n")
    out = tmp_path / "sweep"
    assert cli.main(["sweep", str(sweep), "--sweep-dir", str(out)]) == 0
    missing = tmp_path / "nowhere.json"
    assert cli.main(["study", str(out), "--seconds", "5", "--compare", str(missing)]) == 2
    assert not (out / "study.json").exists()  # refused before anything was simulated or written
    hand_set = ROOT / "configs" / "params" / "diagonal.json"
    assert cli.main(["study", str(out), "--seconds", "5", "--export", str(tmp_path / "results"),
                     "--compare", str(hand_set)]) == 0
    data = json.loads((out / "study.json").read_text())
    rows = data["rows"]
    assert len(rows) == 4 * (1 + 2) + 1  # each point's best and its two chains' bests, and the given set
    assert {r["arm"] for r in rows} == {"paper", "final-only", "diagonal.json"}
    given = next(r for r in rows if r["which"] == "given")
    assert given["forward_5s"] > 0.2 and given["crawls"]  # the hand-set crawl, measured on the same criteria
    assert given["speed_m_per_s"] > 0  # the gait metrics under their one name
    assert {"diagonality_percent", "stride_period_cv_max", "fall_time_s", "cost_of_transport"} <= set(given)
    assert {a["arm"] for a in data["arms"]} == {"paper", "final-only"}  # a given set is no arm
    scores = {(s["arm"], s["seed"]): s for s in data["scores"]}
    assert len(scores) == 5 and all(np.isfinite(s["score"]) and s["score_sd"] >= 0 for s in scores.values())
    arms = {a["arm"]: a for a in data["arms"]}
    assert arms["paper"]["seeds"] == 2 and arms["paper"]["chains"] == 4
    dev = data["development"]  # what the search moved, per arm, from each point's summary
    assert set(dev) == {"paper", "final-only"} and all(d["seeds"] == 2 for d in dev.values())
    assert dev["paper"]["stages"] == 2 * 3 and dev["final-only"]["stages"] == 0
    assert [s["stage"] for s in data["contributions"]["paper"]] == ["tones", "primitive", "efficient", "bipedal"]
    text = (out / "study.md").read_text()
    assert "| paper | " in text and "found after stage 1" in text and (out / "study_curves.png").stat().st_size > 0
    assert "| diagonal.json | given |" in text  # the given set's criteria and its common score
    exported = tmp_path / "results"
    assert (exported / "study.md").read_text() == text
    assert (exported / "points" / "seed-0_arm-paper" / "summary.json").is_file()
    assert not list(exported.rglob("checkpoints")) and not list(exported.rglob("metrics.jsonl"))
    assert cli.main(["study", str(tmp_path), "--seconds", "5"]) == 2  # not a sweep folder
