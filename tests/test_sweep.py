"""Sweeps: expansion and grouping, numeric keys that really are data, a sweep run that stops and
resumes bit for bit, and its points against the same configs run alone."""
import csv
import json
from pathlib import Path

import jax
import pytest

import mjx_infant
from mjx_infant import UsageError, ConfigError, experiment
from mjx_infant.analysis import results, sweep_summary
from mjx_infant.jobs import develop, sweep
from mjx_infant.jobs.runfolder import RunFolder

ROOT = Path(__file__).parents[1]
TINY = {"anneal.population": 2, "anneal.islands": ["start", "trot"], "episode.seconds": 0.2, "run.chunk": 2, "run.checkpoint_every": 2,
        "schedule.ramp": 1, **{f"schedule.stages.{s}.iterations": 1 for s in ("tones", "primitive", "efficient", "bipedal")}}
REVERSED = ["bipedal", "efficient", "primitive", "tones"]


def _write(tmp_path, spec) -> Path:
    path = tmp_path / "sweep.yaml"
    path.write_text(json.dumps(spec))  # JSON is YAML
    return path


def _spec(**extra):
    return {"base": str(ROOT / "configs/quick.yaml"), "set": dict(TINY), **extra}


def test_axes_expand_as_a_grid_or_a_list(tmp_path):
    axes = {"anneal.seed": [0, 1, 2], "order": {"paper": {}, "reversed": {"schedule.order": REVERSED}, "x": None}}
    _, _, points, _ = sweep.read(_write(tmp_path, _spec(axes=axes)))
    assert [p.name for p in points][:4] == ["seed-0_order-paper", "seed-0_order-reversed", "seed-0_order-x",
                                            "seed-1_order-paper"]
    assert len(points) == 9
    assert points[1].overrides == ("anneal.seed=0", f"schedule.order={json.dumps(REVERSED)}")
    _, _, zipped, _ = sweep.read(_write(tmp_path, _spec(combine="zip", axes={"anneal.seed": [0, 1],
                                                                            "anneal.t0": [0.1, 0.2]})))
    assert [p.overrides for p in zipped] == [("anneal.seed=0", "anneal.t0=0.1"), ("anneal.seed=1", "anneal.t0=0.2")]


@pytest.mark.parametrize("spec, message", [
    ({"axes": {"anneal.seed": [0]}}, "'base'"),
    (_spec(axes={"anneal.seed": [0]}, oops=1), "'oops'"),
    (_spec(axes={}), "'axes'"),
    (_spec(axes={"anneal.seed": []}), "'axes.anneal.seed'"),
    (_spec(combine="zip", axes={"anneal.seed": [0, 1], "anneal.t0": [0.1]}), "equal length"),
    (_spec(combine="shuffle", axes={"anneal.seed": [0]}), "'combine'"),
    (dict(_spec(axes={"anneal.seed": [0]}), base="missing.yaml"), "does not exist"),
])
def test_bad_sweep_files_name_the_problem(tmp_path, spec, message):
    with pytest.raises(ConfigError, match=message):
        sweep.read(_write(tmp_path, spec))


def test_a_sweep_extends_another_sweep_file(tmp_path):
    """A variant names the study it extends: its `set` is laid over the other's, its axes replace
    the other's only where it gives them, and the spec it records names the run config itself."""
    axes = {"anneal.seed": [0, 1], "arm": {"a": {}, "b": {"anneal.t0": 0.2}}}
    (tmp_path / "study.yaml").write_text(json.dumps(_spec(axes=axes)))
    (tmp_path / "variant.yaml").write_text(json.dumps(
        {"base": "study.yaml", "set": {"cpg.period": 0.5, "anneal.population": 4}}))
    flat = dict(_spec(axes=axes), set={**TINY, "anneal.population": 4, "cpg.period": 0.5})
    base, common, points, spec = sweep.read(tmp_path / "variant.yaml")
    fbase, fcommon, fpoints, _ = sweep.read(_write(tmp_path, flat))
    assert base == fbase == ROOT / "configs/quick.yaml" and spec["base"] == base and spec["axes"] == axes
    assert points == fpoints and sorted(common) == sorted(fcommon)
    cfgs = sweep.configs(base, common, points)
    assert cfgs == sweep.configs(fbase, fcommon, fpoints)
    assert {c.anneal.population for c in cfgs} == {4} and {c.cpg.period for c in cfgs} == {0.5}
    (tmp_path / "seeds.yaml").write_text(json.dumps({"base": "variant.yaml", "axes": {"anneal.seed": [5, 6, 7]}}))
    _, common, points, _ = sweep.read(tmp_path / "seeds.yaml")
    assert [p.name for p in points] == ["seed-5", "seed-6", "seed-7"] and "cpg.period=0.5" in common


def test_sweep_files_that_extend_each_other_in_a_cycle_are_refused(tmp_path):
    (tmp_path / "a.yaml").write_text(json.dumps({"base": "b.yaml", "axes": {"anneal.seed": [0]}}))
    (tmp_path / "b.yaml").write_text(json.dumps({"base": "a.yaml", "set": {"anneal.seed": 1}}))
    with pytest.raises(ConfigError, match=r"'base' in .*b.yaml: .*a.yaml leads back to this file"):
        sweep.read(tmp_path / "a.yaml")
    (tmp_path / "self.yaml").write_text(json.dumps({"base": "self.yaml", "axes": {"anneal.seed": [0]}}))
    with pytest.raises(ConfigError, match="cycle"):
        sweep.read(tmp_path / "self.yaml")


def test_a_bad_point_names_the_point_and_the_key(tmp_path):
    base, common, points, _ = sweep.read(_write(tmp_path, _spec(axes={"anneal.stage_cooling": [0.9, 1.5]})))
    with pytest.raises(ConfigError, match=r"point stage_cooling-1.5: 'anneal.stage_cooling' .*must be <= 1.0"):
        sweep.configs(base, common, points)


def test_numbers_share_a_group_and_shapes_split_it(tmp_path):
    axes = {"anneal.seed": [0, 1], "order": {"paper": {}, "reversed": {"schedule.order": REVERSED},
                                            "none": {"schedule.order": ["efficient"],
                                                     "schedule.stages.efficient.iterations": 4}}}
    base, common, points, _ = sweep.read(_write(tmp_path, _spec(axes=axes)))
    assert sweep.groups(sweep.configs(base, common, points)) == [list(range(6))]
    axes = {"anneal.population": [2, 4], "reflex.extensor": [1.0, 2.0], "episode.seconds": [0.2, 0.4]}
    base, common, points, _ = sweep.read(_write(tmp_path, _spec(axes=axes)))
    groups = sweep.groups(sweep.configs(base, common, points))
    assert len(groups) == 4 and all(len(g) == 2 for g in groups)  # population x episode split; reflex does not
    for g in groups:
        assert {points[i].labels["reflex.extensor"] for i in g} == {"1.0", "2.0"}


@pytest.mark.parametrize("path", [p for p in sorted((ROOT / "configs/study").glob("*.yaml")) if p.name != "base.yaml"],
                         ids=lambda p: p.name)
def test_a_committed_study_is_one_program_of_arms_by_at_least_8_seeds(path):
    base, common, points, _ = sweep.read(path)
    cfgs = sweep.configs(base, common, points)
    assert len({experiment.static_signature(c) for c in cfgs}) == 1  # all points run as one vmapped program
    arms = {p.labels["arm"] for p in points}
    seeds = {arm: {p.labels["anneal.seed"] for p in points if p.labels["arm"] == arm} for arm in arms}
    assert all(len(s) >= 8 for s in seeds.values()) and len(set(map(frozenset, seeds.values()))) == 1
    assert len({c.anneal.population * sum(getattr(c.schedule.stages, st).iterations for st in c.schedule.order)
                for c in cfgs}) == 1  # every arm the same budget
    # every arm starts from one untrained robot: the middle of every bound, or a committed untrained start
    assert len({c.anneal.initial for c in cfgs}) == 1
    assert all(not c.anneal.initial or Path(c.anneal.initial).name.startswith("untrained") for c in cfgs)


def test_numeric_keys_do_not_change_the_program():
    """A config that differs from another in every NUMERIC key compiles to the same program:
    make_run bakes none of those numbers in (they all arrive through Knobs)."""
    tiny = [f"{k}={json.dumps(v)}" for k, v in TINY.items()]
    a = mjx_infant.load(ROOT / "configs/quick.yaml", tiny + ["anneal.init_spread=0.05"])  # spread in both
    b = mjx_infant.load(ROOT / "configs/quick.yaml", tiny + [
        "anneal.seed=3", "anneal.t0=0.2", "anneal.stage_cooling=0.3", "anneal.t_min=0.01", "anneal.sigma0=0.1",
        "anneal.sigma_min=0.01", "anneal.sigma_max=0.2", "anneal.target_accept=0.4", "anneal.adapt_rate=0.1",
        "anneal.stage_accept=0.3", "anneal.sweeps=2", "anneal.phase_step=0.3", "anneal.twist_step=2.0",
        "anneal.jump=0.2", "anneal.initial=''", "anneal.init_spread=0.1", "anneal.random_start=[gamma, twist]",
        "objective.w=2.0",
        "objective.fall_penalty=1.0", "objective.power_ref=20.0", f"schedule.order={json.dumps(REVERSED)}",
        "schedule.ramp=0", "schedule.stages.tones.alpha=0.7", "cpg.period=0.8", "cpg.arm_stride=0.05",
        "cpg.coupling=5.0", "reflex.extensor=3.0", "reflex.enabled=false", "tones.stiffness_scale=2.0"])
    assert experiment.static_signature(a) == experiment.static_signature(b)
    inf = mjx_infant.build(a)
    runs = [experiment.make_run(c, inf, chunk=1) for c in (a, b)]
    kn = experiment.knobs(b, runs[0].space)
    state = jax.eval_shape(runs[0].init, kn)
    jaxprs = [jax.make_jaxpr(r.chunk)(state, kn) for r in runs]
    assert str(jaxprs[0].jaxpr) == str(jaxprs[1].jaxpr)
    assert len(jaxprs[0].consts) == len(jaxprs[1].consts)
    for x, y in zip(jaxprs[0].consts, jaxprs[1].consts):
        assert (jax.numpy.asarray(x) == jax.numpy.asarray(y)).all()
    assert experiment.static_signature(mjx_infant.load(ROOT / "configs/quick.yaml", tiny + ["episode.seconds=0.4"])) \
        != experiment.static_signature(a)


def _metrics(run_dir):
    return RunFolder(run_dir).metrics()


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The same 4-point sweep run straight through, and stopped after 2 iterations then resumed."""
    tmp = tmp_path_factory.mktemp("sweep")
    spec = _spec(axes={"anneal.seed": [0, 1], "order": {"paper": {}, "reversed": {"schedule.order": REVERSED}}})
    spec["set"]["run.compile_cache"] = str(tmp / "cache")
    path = _write(tmp, spec)
    summary = dict(after_group=sweep_summary.write)
    assert sweep.start(path, str(tmp / "straight"), overwrite=False, **summary) == 0
    assert sweep.start(path, str(tmp / "stopped"), overwrite=False, max_iterations=2, **summary) == 0
    return path, tmp / "straight", tmp / "stopped"


def test_a_stopped_sweep_is_resumable_and_says_how_far_it_got(swept):
    path, straight, stopped = swept
    rows = list(csv.DictReader(open(stopped / "summary.csv")))
    assert [r["iterations_done"] for r in rows] == ["2"] * 4 and {r["finished"] for r in rows} == {"False"}
    with pytest.raises(UsageError, match="already exists"):
        sweep.start(path, str(stopped), overwrite=False)
    assert sweep.resume(stopped, after_group=sweep_summary.write) == 0
    for name in ("seed-0_order-paper", "seed-1_order-reversed"):
        a, b = straight / "points" / name, stopped / "points" / name
        assert [m["iteration"] for m in _metrics(b)] == list(range(4))
        assert _metrics(a) == _metrics(b)  # bit for bit: the same program, replayed from the checkpoint
        assert (a / "best_params.json").read_text() == (b / "best_params.json").read_text()


def test_the_summary_and_figure_cover_every_point(swept):
    _, straight, _ = swept
    rows = list(csv.DictReader(open(straight / "summary.csv")))
    assert [r["point"] for r in rows] == ["seed-0_order-paper", "seed-0_order-reversed", "seed-1_order-paper",
                                          "seed-1_order-reversed"]
    for r in rows:
        summary = json.loads((straight / r["run_dir"] / "summary.json").read_text())
        assert float(r["best_U"]) == summary["best_U_mean"] and r["finished"] == "True"
        assert float(r["best_forward"]) == summary["best_terms"]["forward"]
    assert (straight / "comparison.png").stat().st_size > 10_000
    # the two orders really ran different schedules
    paper, rev = (_metrics(straight / "points" / n) for n in ("seed-0_order-paper", "seed-0_order-reversed"))
    assert [m["stage_name"] for m in paper] == ["tones", "primitive", "efficient", "bipedal"]
    assert [m["stage_name"] for m in rev] == REVERSED


def test_a_point_is_a_normal_run_folder_and_matches_its_config_run_alone(swept, tmp_path):
    _, straight, _ = swept
    point = straight / "points" / "seed-1_order-reversed"
    assert results.load(point).space.size > 0  # analyze reads it
    solo = tmp_path / "solo"
    RunFolder(solo).prepare(RunFolder(point).load_config())
    assert develop.run_group([solo], fresh=True) == 0
    # Same decisions; numbers equal to float32 rounding (XLA fuses a 4-run batch differently from
    # a single run, so sums may round differently).
    for x, y in zip(_metrics(point), _metrics(solo)):
        assert x["acceptance"] == y["acceptance"] and x["stage"] == y["stage"]
        for k, v in x.items():
            if isinstance(v, float):
                assert v == pytest.approx(y[k], rel=1e-4, abs=1e-6), k
