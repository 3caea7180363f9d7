"""The develop job end to end: resume equality (three ways), metrics continuity, refusals, the folder
lock, a broken checkpoint, a full disk, and a run whose population is all non-finite. The job's
behaviours run on the MuJoCo C engine; MJX's JAX backend runs the two that depend on the engine's
program (a whole run, and the exact resume after kill -9 mid-chunk), with 2 chains on shorter
episodes, since its compile dominates."""
import errno
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import orbax.checkpoint as ocp
import pytest

from mjx_infant import ConfigError, cli

from tiny_runs import ROOT, TINY  # noqa: E402
from tiny_runs import argv as _argv, cmd as _cmd, job as _job, run as _run, results as _results, same as _same  # noqa: E402


@pytest.fixture(scope="module")
def references(tmp_path_factory, cache):
    """engine -> the folder of an uninterrupted run on it, made once per module."""
    made = {}

    def get(engine):
        if engine not in made:
            made[engine] = tmp_path_factory.mktemp(f"ref-{engine}") / "run"
            _job("develop", "--run-dir", str(made[engine]), cache=cache, engine=engine)
        return made[engine]
    return get


@pytest.fixture(scope="module")
def reference(references):
    return references("c")


@pytest.mark.parametrize("engine", ["c", "jax"])
def test_uninterrupted_run_folder(references, engine):
    reference = references(engine)
    summary, metrics = _results(reference)
    assert summary["finished"] and summary["iterations_done"] == 8 and summary["status"] == "done"
    assert not (reference / "job.lock").exists()  # released at the end
    assert [m["stage_name"] for m in metrics] == ["tones"] * 2 + ["primitive"] * 2 + ["efficient"] * 2 + ["bipedal"] * 2
    assert {"alpha", "beta", "temperature", "acceptance", "best_U_mean", "U_mean", "U_std", "forward_mean",
            "power_mean", "tracking_mean", "best_params"} <= set(metrics[0])
    assert metrics[0]["alpha"] > metrics[-1]["alpha"]  # alpha >> beta early, alpha << beta late
    params = reference / "best_params.json"
    assert cli.main(["simulate", "--params", str(params), "--seconds", "0.2", "--out", str(reference / "sim")]) == 0
    for name in ("config.yaml", "checkpoints"):
        assert (reference / name).exists()
    assert f"impl: {engine}" in (reference / "config.yaml").read_text()


def test_resume_at_chunk_boundary(reference, tmp_path, cache):
    run = tmp_path / "run"
    _job("develop", "--run-dir", str(run), "--max-iterations", "4", cache=cache, engine="c")
    assert json.loads((run / "summary.json").read_text())["iterations_done"] == 4
    _job("resume", str(run), cache=cache)
    _same(reference, run)


@pytest.mark.parametrize("engine,sig", [("c", signal.SIGTERM), ("c", signal.SIGKILL), ("jax", signal.SIGKILL)])
def test_resume_after_signal_mid_chunk(references, tmp_path, cache, engine, sig, capsys):
    reference = references(engine)
    run = tmp_path / "run"
    proc = subprocess.Popen(_cmd("develop", "--run-dir", str(run), cache=cache, engine=engine), cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    metrics = run / "metrics.jsonl"
    deadline = time.time() + 300
    # Wait until the third iteration has been logged: the second chunk is done, the third in flight.
    while time.time() < deadline and proc.poll() is None:
        if metrics.exists() and len(metrics.read_text().splitlines()) >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    assert cli.main(["resume", str(run)]) == 2  # a second job on the folder is refused
    assert f"in use by process {proc.pid} on host" in capsys.readouterr().err
    os.kill(proc.pid, sig)
    code = proc.wait(timeout=300)
    assert code == (128 + sig if sig == signal.SIGTERM else -sig)
    summary = json.loads((run / "summary.json").read_text())
    assert not summary["finished"] and summary["status"] == "stopped"
    assert (run / "job.lock").exists() == (sig == signal.SIGKILL)  # kill -9 leaves a stale lock: resume clears it
    _job("resume", str(run), cache=cache)
    _same(reference, run)


def test_refuses_to_overwrite_and_names_bad_keys(reference, tmp_path, capsys):
    assert cli.main(["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(reference)]) == 2
    assert "already exists" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["develop"])
    bad = tmp_path / "bad.yaml"
    for text, message in [("anneal:\n  populaton: 3\n", "'anneal.populaton' in .*bad.yaml.*unknown key"),
                          ("anneal:\n  stage_cooling: 1.5\n", "'anneal.stage_cooling' in .*bad.yaml.*<= 1.0"),
                          ("anneal:\n  mode: greedy\n", "'anneal.mode' in .*bad.yaml.*not one of"),
                          ("schedule:\n  order: [tones, crawling]\n", "unknown stage 'crawling'"),
                          ("run:\n  chunk: 3\n", "multiple of run.chunk")]:
        bad.write_text(text)
        with pytest.raises(ConfigError, match=message):
            from mjx_infant.jobs import develop
            develop.start(bad, [], str(tmp_path / "x"), False)
    assert not (tmp_path / "x").exists() or not any((tmp_path / "x").iterdir())


def test_broken_checkpoint_falls_back_to_the_previous_one(reference, tmp_path, cache):
    run = tmp_path / "run"
    _job("develop", "--run-dir", str(run), "--max-iterations", "6", cache=cache, engine="c")
    steps = sorted(int(p.name) for p in (run / "checkpoints").iterdir() if p.name.isdigit())
    assert steps[-1] == 6
    for f in (run / "checkpoints" / "6").rglob("*"):
        if f.is_file() and f.suffix != ".json" and "metadata" not in f.name:
            f.write_bytes(b"\0" * 7)  # a committed step whose array data are garbage
    out = _run("resume", str(run), cache=cache)
    said = [line for line in out.stderr.splitlines() if "unreadable" in line]
    assert len(said) == 1 and f"checkpoint step 6 in {run / 'checkpoints'} is unreadable" in said[0]
    assert f"details in {run / 'job.log'}" in said[0] and "Traceback" in (run / "job.log").read_text()
    assert "checkpoints-broken" in said[0] and len(out.stderr) < 2000  # no TensorStore dump on the terminal
    _same(reference, run)  # replayed from step 4 to the same end


def test_a_full_disk_at_a_checkpoint_is_one_line_and_loses_nothing(reference, tmp_path, cache, monkeypatch, capsys):
    run = tmp_path / "run"
    save = ocp.CheckpointManager.save

    def full_at_4(self, step, *args, **kwargs):
        if step == 4:
            raise OSError(errno.ENOSPC, "No space left on device")
        return save(self, step, *args, **kwargs)

    monkeypatch.setattr(ocp.CheckpointManager, "save", full_at_4)
    assert cli.main(_argv("develop", "--run-dir", str(run), cache=cache, engine="c")) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1 and "could not save checkpoint step 4" in err[0] and "No space left" in err[0]
    assert "the last saved step is 2" in err[0]
    assert json.loads((run / "summary.json").read_text())["iterations_done"] == 2  # the last good results stay
    assert not (run / "job.lock").exists()
    monkeypatch.undo()
    _job("resume", str(run), cache=cache)
    _same(reference, run)


def test_an_all_non_finite_population_fails_the_run(tmp_path, cache, capsys):
    """A floor a million times too stiff at a 20 ms step: every rollout blows up in its first
    control step. The run stops after run.max_nonfinite_iterations, keeps its checkpoint, is
    marked failed, names the suspect keys, and cannot be resumed."""
    run = tmp_path / "run"
    sets = TINY + [f"run.compile_cache={cache}", "floor.stiffness=1e10", "sim.timestep=0.02", "episode.seconds=0.2",
                   "run.max_nonfinite_iterations=2"]
    argv = ["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run)]
    assert cli.main(argv + [a for s in sets for a in ("--set", s)]) == 1
    err = capsys.readouterr().err
    said = [line for line in err.splitlines() if "error" in line]
    assert len(said) == 1 and f"run {run} failed at iteration 2" in said[0], err[-2000:]
    assert "went non-finite for 2 iterations in a row" in said[0]
    # Within the first two 0.1 s control steps (which one depends on the engine's solver).
    when = re.search(r"non-finite first, (?:at )?([\d.]+)(?:-([\d.]+))? s into the episode", said[0])
    assert when and float(when.group(2) or when.group(1)) <= 0.2 * (1 + 1e-5), said[0]
    assert "suspect keys: floor.*, sim.*, body.*" in said[0] and "floor.stiffness=10000000000.0" in said[0]
    summary, metrics = _results(run)
    assert summary["status"] == "failed" and not summary["finished"] and summary["iterations_done"] == 2
    assert summary["reason"] in said[0] and all(m["nonfinite_min"] == 1.0 for m in metrics)
    assert 2 in [int(p.name) for p in (run / "checkpoints").iterdir() if p.name.isdigit()]
    assert cli.main(["resume", str(run)]) == 2
    assert "failed" in capsys.readouterr().err
