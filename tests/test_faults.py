"""Fault injection on small runs: a full disk at each write the job makes, an edited config or
changed code under a stopped run, damaged or missing metrics and summaries, a point resumed on its
own beside its sweep, and a sweep killed at random moments. Every recovery is compared with an
uninterrupted run, bit for bit where the same program replays it; every refusal is one line that
names the file, key or fault, and leaves what was saved as it was."""
import errno
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import orbax.checkpoint as ocp
import pytest
import yaml

from mjx_infant import cli
from mjx_infant.jobs import develop, fingerprint, hooks, lock, runfolder, sweep
from mjx_infant.jobs.runfolder import RunFolder

from tiny_runs import ROOT, argv, cmd, job, results, same
from tiny_runs import run as in_subprocess


def _develop(run_dir, cache, *extra):
    return cli.main(argv("develop", "--run-dir", str(run_dir), *extra, cache=cache, engine="c"))


def _errors(capsys) -> list[str]:
    return [line for line in capsys.readouterr().err.splitlines() if "error" in line]


def _full():
    return OSError(errno.ENOSPC, "No space left on device")


@pytest.fixture(scope="module")
def reference(tmp_path_factory, cache):
    run = tmp_path_factory.mktemp("ref") / "run"
    assert _develop(run, cache) == 0
    return run


@pytest.fixture(scope="module")
def stopped_once(tmp_path_factory, cache):
    run = tmp_path_factory.mktemp("stopped") / "run"
    assert _develop(run, cache, "--max-iterations", "6") == 0
    return run


@pytest.fixture
def stopped(stopped_once, tmp_path):
    """A copy of a run stopped after 6 of its 8 iterations (checkpoints 2, 4, 6 kept)."""
    run = tmp_path / "run"
    shutil.copytree(stopped_once, run)
    assert RunFolder(run).checkpoint_steps() == [2, 4, 6]
    return run


class _FullAfter:
    """A file whose second write stores only its first `part` characters, then finds the disk full,
    as does its close (the flush of a full disk fails again)."""

    def __init__(self, f, part=100):
        self._f, self._writes, self._part = f, 0, part

    def write(self, text):
        self._writes += 1
        if self._writes >= 2:
            self._f.write(text[:self._part])
            self._f.flush()
            raise _full()
        return self._f.write(text)

    def flush(self):
        self._f.flush()

    def close(self):
        self._f.close()
        if self._writes >= 2:
            raise _full()


def _fail_checkpoint_at(monkeypatch, step, where=""):
    save = ocp.CheckpointManager.save

    def full(self, s, *args, **kwargs):
        if s == step and where in str(self.directory):
            raise _full()
        return save(self, s, *args, **kwargs)
    monkeypatch.setattr(ocp.CheckpointManager, "save", full)


def _fail_metrics_append(monkeypatch):
    monkeypatch.setattr(hooks, "open", lambda *a, **k: _FullAfter(open(*a, **k)), raising=False)


def _fail_results_at_4(monkeypatch):
    write = RunFolder.write_results

    def full(self, summary, best):
        if summary["iterations_done"] == 4:
            raise _full()
        return write(self, summary, best)
    monkeypatch.setattr(RunFolder, "write_results", full)


@pytest.mark.parametrize("fault, said", [
    (lambda mp: _fail_checkpoint_at(mp, 6), "could not save checkpoint step 6"),
    (_fail_metrics_append, "could not append to"),
    (_fail_results_at_4, "could not write the results in"),
])
def test_a_full_disk_at_each_write_is_one_line_and_the_resume_is_exact(reference, tmp_path, cache, monkeypatch,
                                                                        capsys, fault, said):
    run = tmp_path / "run"
    fault(monkeypatch)
    assert _develop(run, cache) == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and said in errors[0] and "No space left" in errors[0], errors
    assert not (run / "job.lock").exists()
    monkeypatch.undo()
    assert cli.main(["resume", str(run)]) == 0
    same(reference, run)


def test_a_full_disk_at_the_first_save_removes_the_new_folder_and_the_same_command_starts_again(
        reference, tmp_path, cache, monkeypatch, capsys):
    run = tmp_path / "run"
    _fail_checkpoint_at(monkeypatch, 0)
    assert _develop(run, cache) == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and "nothing was saved yet: the same command starts the run again" in errors[0]
    assert not run.exists()  # no --overwrite needed for the retry
    monkeypatch.undo()
    assert _develop(run, cache) == 0
    same(reference, run)


def test_a_full_disk_at_the_first_save_after_step_0_keeps_the_folder_and_resume_is_exact(
        reference, tmp_path, cache, monkeypatch, capsys):
    """Step 0 is saved, step 2 finds the disk full: the folder, its config and step 0 stay, and the
    advised resume goes on from step 0 to the same results (issue 43, item 1: the folder went)."""
    run = tmp_path / "run"
    _fail_checkpoint_at(monkeypatch, 2)
    assert _develop(run, cache) == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and "the last saved step is 0" in errors[0], errors
    assert (run / "config.yaml").is_file() and RunFolder(run).checkpoint_steps() == [0]
    monkeypatch.undo()
    assert cli.main(["resume", str(run)]) == 0
    same(reference, run)


def test_an_unwritable_job_log_falls_back_to_the_terminal_without_tracebacks(tmp_path, capsys):
    entry = "saving failed:\nTraceback (most recent call last):\n  File \"x.py\", line 1\nValueError: disk full\n" * 3
    assert not runfolder.append_log(tmp_path / "missing" / "job.log", entry)
    err = capsys.readouterr().err
    assert "cannot write" in err and "job.log" in err
    assert err.count("ValueError: disk full") == 1 and "Traceback" not in err and "x.py" not in err


def test_an_edited_config_is_refused_naming_the_key_and_loses_nothing(reference, stopped, cache, capsys):
    config = stopped / "config.yaml"
    original = config.read_text()
    before = (stopped / "metrics.jsonl").read_text()

    def edit(**changes):
        data = yaml.safe_load(original)
        for key, value in changes.items():
            section, name = key.split(".")
            data[section][name] = value
        config.write_text(yaml.safe_dump(data, sort_keys=False))

    t0 = yaml.safe_load(original)["anneal"]["t0"]
    edit(**{"anneal.t0": 2 * t0})
    assert cli.main(["resume", str(stopped)]) == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and f"anneal.t0: {json.dumps(t0)} -> {json.dumps(2 * t0)}" in errors[0]
    assert "--accept-changes" in errors[0]
    edit(**{"anneal.population": 8})  # a shape: refused even when changes are accepted
    assert cli.main(["resume", str(stopped), "--accept-changes"]) == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and "anneal.population changed" in errors[0] and "shapes of the saved state" in errors[0]
    assert (stopped / "metrics.jsonl").read_text() == before
    assert RunFolder(stopped).checkpoint_steps() == [2, 4, 6] and not (stopped / "checkpoints-broken").exists()
    config.write_text(original)
    assert cli.main(["resume", str(stopped)]) == 0
    same(reference, stopped)


def test_changes_accepted_on_resume_are_recorded(stopped, capsys):
    data = yaml.safe_load((stopped / "config.yaml").read_text())
    data["objective"]["power_ref"] = 2 * data["objective"]["power_ref"]
    (stopped / "config.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    assert cli.main(["resume", str(stopped), "--accept-changes"]) == 0
    assert "objective.power_ref" in (stopped / "job.log").read_text()
    history = json.loads((stopped / "fingerprint.json").read_text())["history"]
    assert len(history) == 1 and history[0]["changes"][0].startswith("objective.power_ref:")


def test_changed_code_is_refused_on_resume(stopped, monkeypatch, capsys):
    monkeypatch.setattr(fingerprint, "code_digest", lambda: "0" * 64)
    assert cli.main(["resume", str(stopped)]) == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and "model/control/optim" in errors[0]


@pytest.mark.parametrize("damage, resumes_from", [
    ("garbage at line 4", 2),    # rows 0-2 are whole: the newest checkpoint they reach is 2
    ("cut to 3 rows", 2),
    ("last line torn", 6),       # what a kill leaves: the replay writes it again
    ("an iteration missing", 2),
])
def test_a_damaged_metrics_log_resumes_from_a_checkpoint_it_reaches(reference, stopped, capsys, damage,
                                                                    resumes_from):
    metrics = stopped / "metrics.jsonl"
    lines = metrics.read_text().splitlines()
    text = {"garbage at line 4": "\n".join(lines[:3] + ["{not json"] + lines[4:]) + "\n",
            "cut to 3 rows": "\n".join(lines[:3]) + "\n",
            "last line torn": "\n".join(lines) + "\n" + lines[0][:50],
            "an iteration missing": "\n".join(lines[:3] + lines[4:]) + "\n"}[damage]
    metrics.write_text(text)
    assert cli.main(["resume", str(stopped)]) == 0
    err = capsys.readouterr().out
    if resumes_from < 6:  # rows 0-2 are all that is left whole
        assert "it holds iterations 0-2 while the newest checkpoint is at iteration 6" in err
    else:
        assert "newest checkpoint" not in err
    same(reference, stopped)


def test_a_deleted_metrics_log_is_refused_when_no_checkpoint_reaches_it(stopped, capsys):
    (stopped / "metrics.jsonl").unlink()
    assert cli.main(["resume", str(stopped)]) == 2
    out, err = capsys.readouterr()
    assert "metrics.jsonl is missing: it holds no iteration while the newest checkpoint is at iteration 6" in out
    errors = [line for line in err.splitlines() if "error" in line]
    assert len(errors) == 1 and "without a gap" in errors[0] and "2, 4, 6" in errors[0]
    assert RunFolder(stopped).checkpoint_steps() == [2, 4, 6]


def test_a_garbage_summary_is_rewritten_on_resume(reference, stopped):
    (stopped / "summary.json").write_text("{garbage")
    with pytest.warns(UserWarning, match="summary.json is damaged"):
        assert cli.main(["resume", str(stopped)]) == 0
    same(reference, stopped)


def test_the_commands_warnings_are_one_line_each(reference, stopped, cache):
    """A garbage summary seen from a terminal (a process of its own: in this one pytest records
    warnings instead of showing them): the command's one-line warning, without Python's file, line
    number and source line."""
    (stopped / "summary.json").write_text("{garbage")
    err = in_subprocess("resume", str(stopped), cache=cache).stderr
    warned = [line for line in err.splitlines() if "warning" in line.lower()]
    assert len(warned) == 1 and warned[0].startswith("mjx-infant: warning: "), err[-2000:]
    assert "summary.json is damaged" in warned[0] and "UserWarning" not in err and "warnings.warn" not in err
    same(reference, stopped)


def test_unreadable_checkpoints_are_one_line_each_with_their_tracebacks_in_the_job_log(reference, stopped,
                                                                                       monkeypatch, capfd):
    """Zero-byte manifests: TensorStore's reads of each step end after orbax closed their event loop,
    which Python prints as unraisable tracebacks, at any moment (issue 43, item 3)."""
    monkeypatch.setattr(sys, "unraisablehook", sys.__unraisablehook__)  # printed, as outside pytest
    for step in (2, 4, 6):
        (stopped / "checkpoints" / str(step) / "state" / "manifest.ocdbt").write_bytes(b"")
    assert cli.main(["resume", str(stopped)]) == 0
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Event loop is closed" not in err, err[-3000:]
    assert [line.split(" in ")[0] for line in err.splitlines() if "is unreadable" in line] == [
        f"mjx-infant: checkpoint step {s}" for s in (6, 4, 2)]
    assert (stopped / "job.log").read_text().count("is unreadable; moved it to") == 3
    same(reference, stopped)


def test_a_run_folder_replaced_under_a_stopping_job_gets_nothing(tmp_path, cache, monkeypatch, capsys):
    """`rm -rf DIR; mkdir DIR` while the job finishes its chunk after a SIGTERM: the job sees its lock
    gone and writes nothing into the new folder (issue 43, item 4: it wrote its checkpoint and results
    there, and its advised resume found no run folder)."""
    run_dir = tmp_path / "run"

    def replaced_then_stop(self):
        if (run_dir / "metrics.jsonl").is_file() and (run_dir / "metrics.jsonl").read_text():
            shutil.rmtree(run_dir)
            run_dir.mkdir()
            return True
        return False
    monkeypatch.setattr(hooks.StopSignal, "requested", replaced_then_stop)
    assert _develop(run_dir, cache) == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and f"{run_dir} was deleted or replaced while this job ran" in errors[0], errors
    assert "wrote nothing more there" in errors[0]
    assert run_dir.is_dir() and list(run_dir.iterdir()) == []  # nor removed, as a new run that saved nothing is


def test_a_finished_run_without_its_summary_gets_it_back(reference, tmp_path, cache):
    run = tmp_path / "run"
    assert _develop(run, cache) == 0
    summary = json.loads((run / "summary.json").read_text())
    (run / "summary.json").unlink()
    (run / "best_params.json").unlink()
    assert cli.main(["resume", str(run)]) == 0
    assert json.loads((run / "summary.json").read_text()) == summary
    same(reference, run)


# --- sweeps ---------------------------------------------------------------------------------------

def _sweep_file(tmp_path, cache, axes) -> Path:
    # no islands: 2 chains cannot split over quick.yaml's four
    tiny = {"anneal.population": 2, "anneal.islands": [], "episode.seconds": 0.2, "run.chunk": 2,
            "run.checkpoint_every": 2, "schedule.ramp": 1, "sim.impl": "c", "run.compile_cache": cache,
            **{f"schedule.stages.{s}.iterations": 1 for s in ("tones", "primitive", "efficient", "bipedal")}}
    path = tmp_path / "sweep.yaml"
    path.write_text(json.dumps({"base": str(ROOT / "configs/quick.yaml"), "set": tiny, "axes": axes}))
    return path


def test_a_sweep_holds_every_point_and_survives_a_point_resumed_alone(tmp_path, cache, capsys):
    """Two groups (two populations). While the sweep runs group 1, a job on a point of group 2 is
    refused. After the sweep stops, that point is resumed alone; the sweep then goes on from it."""
    path = _sweep_file(tmp_path, cache, {"anneal.population": [2, 4], "anneal.seed": [0, 1]})
    out = tmp_path / "sweep"
    point = out / "points" / "population-4_seed-1"
    refused = []

    def after_group(sweep_dir):  # runs inside the sweep job, with every lock held
        probe = subprocess.run([sys.executable, "-m", "mjx_infant.cli", "resume", str(point)], cwd=ROOT,
                               capture_output=True, text=True, timeout=300)
        refused.append((probe.returncode, probe.stderr))

    assert sweep.start(path, str(out), overwrite=False, max_iterations=2, after_group=after_group) == 0
    said = capsys.readouterr().out
    assert f"stopped at iteration 2 of 4; continue with `mjx-infant resume {out}`" in said  # not "the sweep folder"
    assert RunFolder(point).checkpoint_steps() == []  # the sweep stopped in group 1
    code, err = refused[0]
    assert code == 2 and f"{point} is in use by process {os.getpid()}" in err, err
    assert cli.main(["resume", str(point), "--max-iterations", "2"]) == 0  # the point alone, between sweep jobs
    capsys.readouterr()
    assert cli.main(["resume", str(out)]) == 0
    assert "(population-4_seed-0: none; population-4_seed-1: 0, 2); resuming them one at a time" \
        in capsys.readouterr().out
    for name in ("population-2_seed-0", "population-2_seed-1", "population-4_seed-0", "population-4_seed-1"):
        assert RunFolder(out / "points" / name).finished(), name
    solo = tmp_path / "solo"
    RunFolder(solo).prepare(RunFolder(point).load_config())
    assert develop.run_group([solo], fresh=True) == 0
    # the point ran alone throughout (first on its own, then in the sweep's batch of one): bit for bit
    assert RunFolder(point).metrics() == RunFolder(solo).metrics()


def test_a_full_disk_at_a_groups_first_save_does_not_strand_the_sweep(tmp_path, cache, monkeypatch, capsys):
    """One point got step 0 and the other did not: the resume runs them one at a time."""
    path = _sweep_file(tmp_path, cache, {"anneal.seed": [0, 1]})
    out = tmp_path / "sweep"
    _fail_checkpoint_at(monkeypatch, 0, where="seed-1")
    assert cli.main(["sweep", str(path), "--sweep-dir", str(out)]) == 2
    errors = _errors(capsys)
    # the advice that works (issue 43, item 2: it said the same command starts again, which refuses)
    assert len(errors) == 1 and "could not save checkpoint step 0" in errors[0], errors
    assert f"nothing of this run was saved yet: `mjx-infant resume {out}` starts it from iteration 0" in errors[0]
    assert cli.main(["sweep", str(path), "--sweep-dir", str(out)]) == 2  # the same command refuses
    assert "already exists" in _errors(capsys)[0]
    monkeypatch.undo()
    assert cli.main(["resume", str(out)]) == 0
    assert "no checkpoint step in common (seed-0: 0; seed-1: none)" in capsys.readouterr().out
    for seed in (0, 1):
        assert RunFolder(out / "points" / f"seed-{seed}").finished()
    assert cli.main(["resume", str(out)]) == 0  # a finished sweep (issue 43, item 8: an IndexError)
    assert "sweep done: 2 points in 1 group(s)" in capsys.readouterr().out


def test_a_sweep_killed_at_random_moments_resumes_bit_for_bit(tmp_path, cache):
    path = _sweep_file(tmp_path, cache, {"anneal.seed": [0, 1]})
    straight = tmp_path / "straight"
    job("sweep", str(path), "--sweep-dir", str(straight), cache=cache)  # in this process: no signal to take
    killed = tmp_path / "killed"
    rng = random.Random(32)
    proc = subprocess.Popen(cmd("sweep", str(path), "--sweep-dir", str(killed), cache=cache), cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(3):  # kill -9 at a random moment once rows are being written, then resume and kill again
        metrics = killed / "points" / "seed-0" / "metrics.jsonl"
        deadline = time.time() + 300
        while time.time() < deadline and proc.poll() is None and not (metrics.exists() and metrics.stat().st_size):
            time.sleep(0.02)
        time.sleep(rng.uniform(0.0, 1.5))
        if proc.poll() is not None:
            break
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
        proc = subprocess.Popen(cmd("resume", str(killed), cache=cache), cwd=ROOT,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert proc.wait(timeout=600) == 0
    for seed in (0, 1):
        a, b = straight / "points" / f"seed-{seed}", killed / "points" / f"seed-{seed}"
        assert results(a)[1] == results(b)[1]
        assert (a / "best_params.json").read_text() == (b / "best_params.json").read_text()


def test_a_ctrl_c_inside_an_extension_modules_init_is_delivered_again_after_it(monkeypatch):
    """A KeyboardInterrupt raised while an extension module initialises aborts the process, so
    the CLI's handler sends the signal again a moment later instead; elsewhere it raises at once."""
    import importlib.machinery
    from mjx_infant.jobs import interrupts

    kills = []
    monkeypatch.setattr(os, "kill", lambda pid, sig: kills.append((pid, sig)))
    monkeypatch.setattr(interrupts, "received", [])

    class Loader(importlib.machinery.ExtensionFileLoader):
        def exec_module(self, module):  # the frame the import machinery runs an extension's init in
            return interrupts._handle(signal.SIGINT, sys._getframe())

    assert Loader("ext", "/nowhere/ext.so").exec_module(None) is None
    time.sleep(10 * interrupts.RETRY_S)
    assert kills == [(os.getpid(), signal.SIGINT)] and interrupts.received == []
    with pytest.raises(KeyboardInterrupt):
        interrupts._handle(signal.SIGINT, sys._getframe())
    assert interrupts.received == [signal.SIGINT] and len(kills) == 1


@pytest.mark.parametrize("forget", [True, False])
def test_ctrl_c_inside_an_exec_while_starting_still_exits_130(tmp_path, forget):
    """A Ctrl-C that lands in an `exec` of a string (dataclasses' methods, built while jax imports)
    leaves CPython's mark of an unhandled one, and `python -m` then ends by SIGINT (-2) whatever
    the CLI returned; the control without the CLI's clearing shows the mark is really there."""
    (tmp_path / "ctrl_c_in_exec.py").write_text(
        "import sys\n"
        "from mjx_infant import cli\n"
        "cli._own_process = lambda: exec('raise KeyboardInterrupt')\n"
        f"{'' if forget else 'cli.interrupts.forget_unhandled = lambda: None'}\n"
        "sys.exit(cli.main(['develop', 'configs/quick.yaml']))\n")
    out = subprocess.run([sys.executable, "-m", "ctrl_c_in_exec"], cwd=tmp_path, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert out.returncode == (130 if forget else -signal.SIGINT), out.stderr[-2000:]
    assert out.stderr.strip().splitlines()[-1] == "mjx-infant: interrupted; what the job had saved stays"


@pytest.mark.parametrize("when", ["during the imports", "twice while it runs"])
def test_ctrl_c_at_any_moment_is_one_line_and_the_run_resumes(reference, tmp_path, cache, when):
    run = tmp_path / "run"
    proc = subprocess.Popen(cmd("develop", "--run-dir", str(run), cache=cache, engine="c"), cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if when == "during the imports":
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
    else:
        metrics = run / "metrics.jsonl"
        deadline = time.time() + 300
        while time.time() < deadline and proc.poll() is None and not (metrics.exists() and metrics.stat().st_size):
            time.sleep(0.02)
        proc.send_signal(signal.SIGINT)
        time.sleep(0.05)
        proc.send_signal(signal.SIGINT)  # the second stops at once
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err[-2000:]
    if when == "twice while it runs":
        assert "a second SIGINT; stopping now without saving" in err
    assert "Traceback" not in err, err[-3000:]
    if run.exists() and RunFolder(run).checkpoint_steps():
        assert cli.main(["resume", str(run)]) == 0
        same(reference, run)


def test_a_landscape_stopped_resumes_and_reports_with_its_own_command(tmp_path, monkeypatch, capsys):
    """Stopped as by SIGTERM, a landscape names its own command, which resumes it and writes its
    report; the same command on the finished landscape rewrites the report (issue 43, items 6, 7:
    "resume the sweep folder", then an IndexError)."""
    (tmp_path / "base.yaml").write_text("anneal: {population: 2, best_evals: 2}\nepisode: {seconds: 0.2}\n"
                                        "sim: {impl: c}\nanalysis: {seconds: 1.0, transient: 0.2}\n")
    out = tmp_path / "ls"
    args = ["landscape", str(tmp_path / "base.yaml"), "--out", str(out), "--grid", "2", "--ratios", "1",
            "--iterations", "2", "--keys", "2", "--seconds", "1", "--set", "run.chunk=1"]
    monkeypatch.setattr(hooks.StopSignal, "requested", lambda self: True)
    assert cli.main(args) == 128 + signal.SIGTERM
    said = capsys.readouterr().out
    again = (f"mjx-infant landscape {tmp_path / 'base.yaml'} --out {out} --grid 2 --ratios 1 --iterations 2 "
             "--set run.chunk=1")
    assert f"stopped at iteration 1 of 2; continue with `{again}`" in said and "the sweep folder" not in said, said
    assert not (out / "landscape.md").exists()
    monkeypatch.undo()
    assert cli.main(args) == 0
    assert "resuming the landscape" in capsys.readouterr().out and (out / "landscape.md").is_file()
    (out / "landscape.md").unlink()
    assert cli.main(args) == 0  # finished: the report again
    assert (out / "landscape.md").is_file()


def test_a_study_of_a_sweep_with_an_unfinished_point_is_refused_or_says_so(tmp_path, cache, capsys):
    """issue 43, item 9: the study took a point stopped at iteration 2 of 4 as final, silently."""
    path = _sweep_file(tmp_path, cache, {"arm": {"paper": {}}, "anneal.seed": [0, 1]})
    out = tmp_path / "sweep"
    assert cli.main(["sweep", str(path), "--sweep-dir", str(out), "--max-iterations", "2"]) == 0
    capsys.readouterr()
    study = ["study", str(out), "--seconds", "5", "--no-chains"]
    assert cli.main(study) == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and "arm-paper_seed-0 (iteration 2 of 4), arm-paper_seed-1 (iteration 2 of 4)" \
        in errors[0] and f"`mjx-infant resume {out}`" in errors[0] and "--allow-unfinished" in errors[0], errors
    assert not (out / "study.json").exists()
    assert cli.main([*study, "--allow-unfinished"]) == 0
    assert (out / "study.md").read_text().startswith("**Unfinished**")
    assert json.loads((out / "study.json").read_text())["unfinished"] == [
        "arm-paper_seed-0 (iteration 2 of 4)", "arm-paper_seed-1 (iteration 2 of 4)"]


def test_a_population_too_large_is_refused_before_its_state_is_allocated(tmp_path, cache, monkeypatch, capsys):
    """issue 43, item 10: the state (5 GB at 10^7 chains) was allocated, and its step-0 save copied
    to the host, before the chunk ran out of memory. 10^8 chains need about 850 GB for a chunk, more
    than any host running this has; nothing may be allocated, so the state's start fails the test."""
    def allocates(*args):
        raise AssertionError("the state was allocated")
    monkeypatch.setattr(develop, "_start", allocates)
    run_dir = tmp_path / "run"
    assert _develop(run_dir, cache, "--set", "anneal.population=100000000") == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and "anneal.population=100000000 needs" in errors[0] and "GB are free" in errors[0]
    assert "lower anneal.population" in errors[0] and not run_dir.exists()


def test_analyze_of_an_unwritable_run_folder_is_one_line_and_out_writes_elsewhere(reference, tmp_path, monkeypatch,
                                                                                 capsys):
    """issue 43, item 5: a read-only run folder gave a 15-line OSError traceback."""
    mkdir = Path.mkdir

    def read_only(self, *args, **kwargs):
        if self.is_relative_to(reference):
            raise OSError(errno.EROFS, "Read-only file system", str(self))
        return mkdir(self, *args, **kwargs)
    monkeypatch.setattr(Path, "mkdir", read_only)
    assert cli.main(["analyze", str(reference), "--seconds", "1"]) == 2
    errors = _errors(capsys)
    assert len(errors) == 1 and f"to {reference} (Read-only file system); pass --out DIR" in errors[0], errors
    elsewhere = tmp_path / "analysis"
    assert cli.main(["analyze", str(reference), "--seconds", "1", "--out", str(elsewhere)]) == 0
    assert (elsewhere / "report.md").is_file() and (elsewhere / "gait_metrics.json").is_file()
    assert (elsewhere / "figures" / "phases.png").is_file() and not (reference / "report.md").exists()
