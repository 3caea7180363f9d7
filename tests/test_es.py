"""evosax's strategies as develop optimisers (`anneal.mode: cma_es | snes | open_es`): the adapter on
a sphere in the unit box, its masks and step size, its state's types and sharding, and the develop
job end to end (frozen groups, re-costing at a stage change, resume, 4 devices)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_infant import ConfigError, UsageError, cli, experiment
from mjx_infant.optim.strategy import Step
from mjx_infant.control.rollout import Terms
from mjx_infant.jobs.runfolder import RunFolder
from mjx_infant.optim import anneal, development, es, objective, schedule, shard

ROOT = Path(__file__).parents[1]
MODES = tuple(es.ALGORITHMS)
N, P = 36, 8
PARAMS = anneal.Annealer.default_params()._replace(sigma0=jnp.float32(0.08))
# 4 members, 0.3 s episodes, two stages of 2 iterations, a chunk (and a checkpoint) every 2. Primitive
# (alpha 0.5) before tones (0.9): the change raises every cost, so a best left on the old weights
# would stay the lowest and show in best_U. From the hand-set crawl, where 4 generations find better points.
TINY = ["anneal.population=4", "anneal.best_evals=2", "episode.seconds=0.3", "schedule.order=[primitive, tones]",
        "schedule.stages.tones.iterations=2", "schedule.stages.primitive.iterations=2", "schedule.ramp=1",
        "run.chunk=2", "run.checkpoint_every=2", f"anneal.initial={ROOT / 'configs/params/diagonal.json'}",
        "anneal.islands=[]"]  # quick.yaml's islands are the annealer's; an ES samples around one mean


def _sphere(x):
    c = 0.5 + 0.15 * jnp.sin(1.0 + jnp.arange(N))  # the optimum, off the centre
    return jnp.sum((10.0 * (x - c)) ** 2, -1)


def _run(strategy, generations, mask):
    """(final state, every generation's evaluated points) from the box's centre."""
    x0 = jnp.full(N, 0.5)

    def step(state, _):
        state, x = strategy.ask(state, PARAMS, Step(mask=mask))
        return strategy.tell(state, x, _sphere(x), PARAMS), x

    state = strategy.init(jax.random.key(0), x0, _sphere(x0), PARAMS)
    return jax.jit(lambda s: jax.lax.scan(step, s, None, length=generations))(state)


def test_cma_es_descends_a_sphere_in_the_box():
    state, xs = _run(es.EvolutionStrategy("cma_es", P, N), 40, None)
    start = float(_sphere(jnp.full(N, 0.5)))
    assert float(es.EvolutionStrategy.best(state)[1]) < 0.5 * start
    assert float(_sphere(state.es.mean)) < 0.5 * start  # the distribution moved, not one lucky sample
    assert bool(jnp.all((xs >= 0.0) & (xs <= 1.0)))


@pytest.mark.parametrize("mode", MODES)
def test_masked_coordinates_stay_at_their_start_bit_for_bit(mode):
    mask = (jnp.arange(N) % 3 == 0).astype(jnp.float32)
    state, xs = _run(es.EvolutionStrategy(mode, P, N), 12, mask)
    frozen = mask == 0
    assert bool(jnp.all(xs[:, :, frozen] == 0.5)) and bool(jnp.all(state.best_x[:, frozen] == 0.5))
    assert bool(jnp.all(state.es.mean[frozen] == 0.5))
    assert bool(jnp.all(jnp.any(xs[:, :, ~frozen] != 0.5, axis=(0, 1))))  # every tuned coordinate moved


def test_cma_es_keeps_its_step_size_while_most_coordinates_wait():
    """9 of 36 coordinates tuned for 60 generations (a stage that tunes one group): sigma stays of
    the order of sigma0. Told the evaluated points (frozen coordinates pinned at the mean), CMA-ES's
    path-length control sees 9 moving coordinates where it expects 36 and sigma falls to ~0.0012."""
    strategy = es.EvolutionStrategy("cma_es", P, N)
    mask = (jnp.arange(N) < 9).astype(jnp.float32)

    def sigma_after(key):
        state = strategy.init(key, jnp.full(N, 0.5), _sphere(jnp.full(N, 0.5)), PARAMS)

        def step(state, _):
            state, x = strategy.ask(state, PARAMS, Step(mask=mask))
            return strategy.tell(state, x, _sphere(x), PARAMS), None

        return es.EvolutionStrategy.step_size(jax.lax.scan(step, state, None, length=60)[0])

    sigmas = jax.jit(jax.vmap(sigma_after))(jax.random.split(jax.random.key(1), 4))
    assert float(jnp.median(sigmas)) > 0.2 * float(PARAMS.sigma0)


@pytest.mark.parametrize("mode", MODES)
def test_a_generation_keeps_the_state_types(mode):
    """tell returns the types init gave (weak types included), so the develop chunk compiles once."""
    strategy = es.EvolutionStrategy(mode, P, N)

    def generation(state):
        state, x = strategy.ask(state, PARAMS)
        return strategy.tell(state, x, _sphere(x), PARAMS)

    start = jax.eval_shape(lambda: strategy.init(jax.random.key(0), jnp.full(N, 0.5), jnp.float32(1.0), PARAMS))
    after = jax.eval_shape(generation, start)
    assert jax.tree.structure(after) == jax.tree.structure(start)
    assert [(a.shape, a.dtype, a.weak_type) for a in jax.tree.leaves(after)] == \
        [(a.shape, a.dtype, a.weak_type) for a in jax.tree.leaves(start)]


def test_an_es_state_shards_only_its_per_member_fields():
    """With as many dimensions as members, the mean (n,) and covariance (n, n) stay whole."""
    strategy = es.EvolutionStrategy("cma_es", N, N)
    state = jax.eval_shape(lambda: strategy.init(jax.random.key(0), jnp.full(N, 0.5), 1.0, PARAMS,
                                                 aux0={"t": jnp.zeros(N)}))
    sh = shard.shardings(state, N, shard.mesh(N, jax.devices()[:1]), es.EvolutionStrategy.per_member)
    split = jax.sharding.PartitionSpec("pop")
    assert sh.best_x.spec == split and sh.best_f.spec == split and sh.aux["t"].spec == split
    assert sh.es.mean.spec == jax.sharding.PartitionSpec() and sh.es.C.spec == jax.sharding.PartitionSpec()


def test_a_bad_mode_names_the_key_and_the_choices():
    with pytest.raises(ConfigError, match=r"'anneal.mode'.*'cmaes' is not one of .*'chains'.*'cma_es', 'snes', "
                                          r"'open_es'"):
        experiment.load(None, ["anneal.mode=cmaes"])
    with pytest.raises(ConfigError, match=r"anneal.population 3: anneal.mode=open_es needs .*even"):
        experiment.load(None, ["anneal.mode=open_es", "anneal.population=3"])


def test_a_missing_evosax_names_the_install_extra_before_any_run_folder(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "evosax", None)  # import evosax now raises ImportError
    run = tmp_path / "run"
    argv = ["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run), "--set", "anneal.mode=snes",
            "--set", "anneal.islands=[]"]
    assert cli.main(argv) == 2
    assert 'anneal.mode=snes needs evosax: pip install -e ".[evosax]"' in capsys.readouterr().err
    assert not run.exists()
    with pytest.raises(UsageError, match=r"pip install"):  # and the adapter itself, however it is reached
        es.EvolutionStrategy("snes", 4, 3).init(jax.random.key(0), jnp.full(3, 0.5), 0.0, PARAMS)


def _develop(run, mode, cache, *extra):
    argv = ["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run)]
    sets = TINY + [f"anneal.mode={mode}", f"run.compile_cache={cache}"]
    assert cli.main(argv + [a for s in sets for a in ("--set", s)] + list(extra)) == 0


@pytest.fixture(scope="module", params=MODES)
def reference(request, tmp_path_factory, cache):
    run = tmp_path_factory.mktemp(request.param) / "run"
    _develop(run, request.param, cache)
    return request.param, run


def _flat(params: dict) -> np.ndarray:
    """A params JSON's numbers in the flat unit vector's order (`Space.to_json`)."""
    return np.array([v for x in params.values() for v in (x.values() if isinstance(x, dict) else [x])])


def test_develop_runs_and_keeps_frozen_groups(reference):
    _, run = reference
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in rows] == [0, 1, 2, 3]
    assert all(np.isfinite(r["draw_best_U"]) and np.isfinite(r["best_U_mean"]) and np.isfinite(r["sigma"]) for r in rows)
    assert all(np.isnan(r["temperature"]) and np.isnan(r["acceptance"]) for r in rows)
    assert json.loads((run / "summary.json").read_text())["finished"]
    cfg = RunFolder(run).load_config()
    # the champion's mean U is its mean terms' cost under each row's weights, across the stage change too
    assert rows[0]["alpha"] == 0.5 and rows[-1]["alpha"] == pytest.approx(0.9)
    for r in rows:
        terms = Terms(*(jnp.asarray(r[f"best_{k}"]) for k in Terms._fields))
        wt = objective.Weights(alpha=r["alpha"], beta=r["beta"], w=cfg.objective.w, eye=r["eye_weight"])
        assert r["best_U_mean"] == pytest.approx(float(objective.cost(terms, wt, objective.scales(cfg.objective, cfg.episode.seconds))),
                                                 rel=1e-4, abs=1e-5)
    sp = experiment.space(cfg)
    # no paired re-evaluation: P + 2K, as reports (the landscape's) count it
    assert experiment.make_run(cfg).rollouts_per_iteration == development.rollouts_per_iteration(cfg.anneal) == 4 + 2 * 2
    x0 = experiment.knobs(cfg, sp).x0
    never = schedule.make(cfg.schedule, sp).table.mask.max(axis=0) == 0  # frozen in every stage (the legs' gains)
    best = _flat(json.loads((run / "best_params.json").read_text()))
    start = _flat(sp.to_json(sp.from_unit(x0)))
    assert never.any() and np.array_equal(best[never], start[never])
    moved = RunFolder(run).chains_best()[0]  # the members' bests (the run's best is the race's, and may still be x0)
    assert np.all(moved[:, never] == np.asarray(x0)[never]) and np.any(moved[:, ~never] != np.asarray(x0)[~never])


@pytest.mark.parametrize("reference", ["cma_es"], indirect=True)  # one strategy: its state is a PyTree like any
def test_resume_at_a_chunk_boundary_ends_the_same(reference, tmp_path, cache):
    mode, ref = reference
    run = tmp_path / "run"
    _develop(run, mode, cache, "--max-iterations", "2")
    assert json.loads((run / "summary.json").read_text())["iterations_done"] == 2
    assert cli.main(["resume", str(run)]) == 0
    assert (run / "metrics.jsonl").read_text() == (ref / "metrics.jsonl").read_text()
    assert (run / "best_params.json").read_bytes() == (ref / "best_params.json").read_bytes()


@pytest.mark.parametrize("reference", ["cma_es"], indirect=True)
def test_four_devices_follow_the_one_device_run(reference, tmp_path, cache):
    """The population's rollouts sharded over 4 CPU devices, the strategy's update on whole arrays:
    the same samples, ranks and step sizes as on 1 device, every number equal to float32 rounding
    (summed over the shards, CMA-ES's covariance rounds differently and its samples turn away)."""
    mode, ref = reference
    run = tmp_path / "run"
    sets = TINY + [f"anneal.mode={mode}", f"run.compile_cache={cache}"]
    out = subprocess.run([sys.executable, "-m", "mjx_infant.cli", "develop", str(ROOT / "configs/quick.yaml"),
                          "--run-dir", str(run), *[a for s in sets for a in ("--set", s)]], cwd=ROOT,
                         env=dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=4"),
                         capture_output=True, text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    rows = [[json.loads(line) for line in (r / "metrics.jsonl").read_text().splitlines()] for r in (ref, run)]
    for a, b in zip(*rows):
        assert a["draw_best_chain"] == b["draw_best_chain"] and a["sigma"] == pytest.approx(b["sigma"], rel=1e-6)
        assert a["U_min"] == pytest.approx(b["U_min"], rel=1e-5, abs=1e-6)
    assert _flat(json.loads((ref / "best_params.json").read_text())) == pytest.approx(
        _flat(json.loads((run / "best_params.json").read_text())), rel=1e-5)

