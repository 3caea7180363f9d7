"""Bad input never runs: non-finite numbers in configs, `--set`, params files and sweep axes;
fuzzed loaders that either load or raise ConfigError; locked run folders; unwritable folders."""
import dataclasses
import json
import math
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mjx_infant import ConfigError, UsageError, cli, config, experiment
from mjx_infant.control import params
from mjx_infant.jobs import develop, lock, sweep
from mjx_infant.jobs.runfolder import RunFolder, SweepFolder

ROOT = Path(__file__).parents[1]
FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


# --- non-finite numbers ---------------------------------------------------------------------------

@pytest.mark.parametrize("override, key", [
    ("floor.stiffness=nan", "floor.stiffness"),
    ("floor.stiffness=.nan", "floor.stiffness"),
    ("body.head_mass=.inf", "body.head_mass"),
    ("sim.timestep=-.inf", "sim.timestep"),
    ("anneal.t0=1e400", "anneal.t0"),  # no YAML float: read as text, then float() gives inf
    ("params.kp_bounds=[1.0, .nan]", r"params.kp_bounds\[1\]"),
    ("body.torque_limits={neck: .nan}", "body.torque_limits.neck"),
    ("objective.nonfinite_penalty=.inf", "objective.nonfinite_penalty"),
])
def test_a_non_finite_number_is_refused_naming_the_key(override, key):
    with pytest.raises(ConfigError, match=rf"'{key}' in defaults \(with --set .*\): expected a finite number"):
        experiment.load(None, [override])


def test_an_empty_config_file_is_refused_not_run_on_the_defaults(tmp_path):
    for text in ("", "# only a comment\n"):
        path = tmp_path / "empty.yaml"
        path.write_text(text)
        with pytest.raises(ConfigError, match=f"config file {path} is empty"):
            experiment.load(path)
    assert experiment.load(None).anneal.population == 64  # no file at all is the defaults, as documented


def test_a_population_of_one_is_refused_naming_the_key():
    with pytest.raises(ConfigError, match="anneal.population"):
        experiment.load(None, ["anneal.population=1"])


def test_a_metrics_log_cut_at_its_last_line_is_read_with_a_warning(tmp_path):
    run = RunFolder(tmp_path / "run")
    run.path.mkdir()
    rows = [{"iteration": i, "best_U_mean": 1.0 / (i + 1)} for i in range(3)]
    text = "".join(json.dumps(r) + "\n" for r in rows)
    run.metrics_file.write_text(text + '{"iteration": 3, "best_U')  # what a kill -9 mid-write leaves
    with pytest.warns(UserWarning, match=r"metrics.jsonl: its last line \(4\) is cut short.*the 3 rows before it"):
        assert run.metrics() == rows
    run.metrics_file.write_text(text.replace('{"iteration": 1', 'garbage {"iteration": 1', 1))
    with pytest.raises(UsageError, match=r"metrics.jsonl: line 2 is not JSON"):
        run.metrics()


def test_a_non_finite_number_in_a_file_names_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("floor:\n  damping: .nan\n")
    with pytest.raises(ConfigError, match=r"'floor.damping' in .*bad.yaml: expected a finite number"):
        experiment.load(path)


def test_the_cli_refuses_nan_before_running(tmp_path, capsys):
    run = tmp_path / "run"
    assert cli.main(["develop", str(ROOT / "configs/quick.yaml"), "--set", "floor.stiffness=nan",
                     "--run-dir", str(run)]) == 2
    err = capsys.readouterr().err
    assert "'floor.stiffness'" in err and "finite" in err and len(err.strip().splitlines()) == 1
    assert not run.exists()


def test_an_unknown_random_start_group_is_refused_before_running(tmp_path, capsys):
    run = tmp_path / "run"
    assert cli.main(["develop", str(ROOT / "configs/quick.yaml"), "--set", "anneal.random_start=[phases]",
                     "--run-dir", str(run)]) == 2
    err = capsys.readouterr().err
    assert "'anneal.random_start'" in err and "'phases'" in err and "gamma" in err and len(err.strip().splitlines()) == 1
    assert not run.exists()


@pytest.mark.parametrize("value", ["NaN", "Infinity", "-Infinity", "1" + "0" * 400, "1e400"])
def test_a_params_file_with_a_non_finite_gain_is_refused(tmp_path, value):
    sp = params.space()
    data = json.loads((ROOT / "configs/params/diagonal.json").read_text())
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data).replace(json.dumps(data["kpb"]), value, 1))
    with pytest.raises(ConfigError, match=r"p.json: 'kpb' (must be a finite number|.*outside its bounds)"):
        sp.load(path)
    data["kd"]["knee"] = float("nan")
    with pytest.raises(ConfigError, match=r"x.json: 'kd.knee' must be a finite number, got nan"):
        sp.from_json(data, "x.json")


def test_simulate_refuses_a_nan_params_file(tmp_path, capsys):
    data = json.loads((ROOT / "configs/params/diagonal.json").read_text())
    data["gamma"]["left_arm"] = float("nan")
    path = tmp_path / "nan.json"
    path.write_text(json.dumps(data))  # json writes NaN, which json reads back
    assert cli.main(["simulate", "--params", str(path), "--out", str(tmp_path / "sim")]) == 2
    assert "'gamma.left_arm' must be a finite number" in capsys.readouterr().err
    assert not (tmp_path / "sim").exists()


def test_a_nan_sweep_axis_names_the_point_and_the_key(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text(f"base: {ROOT / 'configs/quick.yaml'}\naxes:\n  floor.stiffness: [10000.0, .nan]\n")
    base, common, points, _ = sweep.read(path)
    with pytest.raises(ConfigError, match=r"sweep point stiffness-nan: 'floor.stiffness' .*expected a finite number"):
        sweep.configs(base, common, points)


# --- fuzzed loaders -------------------------------------------------------------------------------

def _keys(data, prefix=""):
    for k, v in data.items():
        yield prefix + k
        if isinstance(v, dict):
            yield from _keys(v, f"{prefix}{k}.")


KEYS = sorted(_keys(config.to_dict(experiment.Config())))
SECTIONS = [f.name for f in dataclasses.fields(experiment.Config)]
NAMES = sorted({k.split(".")[-1] for k in KEYS})
scalars = st.one_of(st.none(), st.booleans(), st.integers(), st.integers(min_value=10**300, max_value=10**310),
                    st.floats(), st.floats(min_value=-10, max_value=10), st.text(max_size=8),
                    st.sampled_from(["nan", ".inf", "1e400", "2001-13-45", "euler", "tones", "chains"]))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.sampled_from(NAMES) | st.text(max_size=5),
                                                                       inner, max_size=4)), max_leaves=8)
sections = st.dictionaries(st.sampled_from(NAMES) | st.text(max_size=5), values, max_size=5)
documents = st.one_of(st.dictionaries(st.sampled_from(SECTIONS) | scalars, sections | values, max_size=5),
                      values, st.text(max_size=60))
raw_values = st.one_of(st.text(max_size=20), st.floats().map(repr), st.integers().map(str),
                       st.sampled_from(["nan", ".nan", "-.inf", "1e400", "[1, 2]", "{a: 1}", "[", "{", "2001-13-45",
                                        "null", "true", "'x'", "[tones, crawling]", "{neck: -1}", "!!python/none"]))
overrides = st.lists(st.one_of(st.builds(lambda k, v: f"{k}={v}", st.sampled_from(KEYS) | st.text(max_size=10),
                                         raw_values), st.text(max_size=20)), max_size=4)


def _finite_leaves(obj):
    if dataclasses.is_dataclass(obj):
        return all(_finite_leaves(getattr(obj, f.name)) for f in dataclasses.fields(obj))
    if isinstance(obj, (tuple, list)):
        return all(map(_finite_leaves, obj))
    if isinstance(obj, dict):
        return all(map(_finite_leaves, obj.values()))
    return not isinstance(obj, float) or math.isfinite(obj)


def _loads_or_config_error(load):
    try:
        cfg = load()
    except ConfigError:
        return
    # What loads passes its own checks again (every bound and every section's `check`), and holds
    # no NaN or infinity.
    assert config.from_dict(experiment.Config, config.to_dict(cfg)) == cfg
    assert _finite_leaves(cfg)


@FUZZ
@given(doc=documents, sets=overrides)
def test_random_yaml_and_overrides_load_or_raise_config_error(tmp_path, doc, sets):
    path = tmp_path / "fuzz.yaml"
    path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc))
    _loads_or_config_error(lambda: experiment.load(path, sets))


@FUZZ
@given(sets=overrides)
def test_random_overrides_of_the_quick_config_load_or_raise_config_error(sets):
    _loads_or_config_error(lambda: experiment.load(ROOT / "configs/quick.yaml", sets))


SPACE = params.space()
VALID = SPACE.to_json(SPACE.load(ROOT / "configs/params/diagonal.json"))
LEAVES = [(k,) for k, v in VALID.items() if not isinstance(v, dict)] + \
         [(k, g) for k, v in VALID.items() if isinstance(v, dict) for g in v]


@st.composite
def params_files(draw):
    data = json.loads(json.dumps(VALID))
    for _ in range(draw(st.integers(0, 3))):
        where = draw(st.sampled_from(LEAVES + [(k,) for k in VALID]))
        node = data
        for part in where[:-1]:
            node = node.get(part) if isinstance(node, dict) else None
        if not isinstance(node, dict):  # an earlier change removed or replaced that mapping
            continue
        change = draw(st.sampled_from(["set", "delete", "add"]))
        if change == "set":
            node[where[-1]] = draw(values)
        elif change == "delete":
            node.pop(where[-1], None)
        else:
            node[draw(st.text(max_size=5))] = draw(values)
    text = json.dumps(data)  # writes NaN and Infinity, which Python's json reads back
    return draw(st.one_of(st.just(text), st.text(max_size=40), st.just(text[:draw(st.integers(0, len(text)))])))


@FUZZ
@given(text=params_files())
def test_random_params_files_load_or_raise_config_error(tmp_path, text):
    path = tmp_path / "fuzz.json"
    path.write_text(text)
    try:
        p = SPACE.load(path)
    except ConfigError:
        return
    for leaf, ((lo, hi), _, _) in zip(p, SPACE._bounds()):
        values = [float(x) for x in (leaf.ravel() if hasattr(leaf, "ravel") else [leaf])]
        assert all(math.isfinite(x) and lo <= x <= hi for x in values)


# --- locked folders -------------------------------------------------------------------------------

@pytest.fixture
def holder():
    """A live process that 'holds' a lock."""
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    yield proc.pid
    proc.kill()
    proc.wait()


def _lock(folder: Path, pid: int, host: str = socket.gethostname()) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / RunFolder(folder).lock_file.name
    path.write_text(json.dumps({"host": host, "pid": pid, "since": "earlier", "command": "mjx-infant develop"}))
    return path


def test_a_locked_run_folder_refuses_develop_and_resume(tmp_path, holder, capsys):
    run = tmp_path / "run"
    _lock(run, holder)
    for argv in (["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run), "--overwrite"],
                 ["resume", str(run)]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert f"in use by process {holder} on host {socket.gethostname()}" in err and len(err.splitlines()) == 1
    assert [p.name for p in run.iterdir()] == ["job.lock"]  # --overwrite cleared nothing


def test_a_locked_sweep_folder_refuses_a_second_sweep(tmp_path, holder):
    folder = tmp_path / "sweep"
    _lock(folder, holder)
    spec = tmp_path / "sweep.yaml"
    spec.write_text(f"base: {ROOT / 'configs/quick.yaml'}\naxes:\n  anneal.seed: [0, 1]\n")
    with pytest.raises(UsageError, match=f"in use by process {holder}"):
        sweep.start(spec, str(folder), overwrite=True)
    with pytest.raises(UsageError, match=f"in use by process {holder}"):
        sweep.resume(folder)
    assert SweepFolder(folder).lock_file.is_file() and not SweepFolder(folder).index_file.exists()


def test_a_stale_lock_is_cleared_and_a_lock_is_released(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True,
                          check=True)
    folder = tmp_path / "run"
    path = _lock(folder, int(dead.stdout))  # that process has exited: the lock is stale
    with lock.held([(path, folder)]):
        assert json.loads(path.read_text())["pid"] == os.getpid()
        assert lock.acquire(path, folder) is False  # its holder again: re-entrant, the outer holder keeps it
    assert not path.exists()
    path.write_text("")  # a process killed between creating and writing its lock
    os.utime(path, (0, 0))
    with lock.held([(path, folder)]):
        assert path.is_file()


def test_a_lock_from_another_host_is_left_alone(tmp_path):
    folder = tmp_path / "run"
    path = _lock(folder, 1, host="elsewhere.example")
    with pytest.raises(UsageError, match=f"process 1 on host elsewhere.example .*delete {path}"):
        lock.acquire(path, folder)


# --- unwritable folders ---------------------------------------------------------------------------

def test_a_run_folder_on_an_unwritable_path_is_one_line(tmp_path, capsys):
    # Root ignores chmod, so the unwritable path here is one under a plain file (mkdir fails there
    # for any user); the chmod'ed folder is tested as well where the tests do not run as root.
    blocker = tmp_path / "file"
    blocker.write_text("")
    unwritable = [blocker / "run"]
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        unwritable.append(ro / "run")
    for run in unwritable:
        assert cli.main(["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"mjx-infant: error: cannot write to {run}") and len(err.splitlines()) == 1
    with pytest.raises(UsageError, match="cannot write to"):
        develop.resume(str(blocker / "run"))
