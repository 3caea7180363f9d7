"""The population sharded over simulated CPU devices against 1 device: MJX's JAX backend over 2
processes of 2 devices each (a checkpoint saved there resumed on 1 device of 1 process), and the
MuJoCo C engine over 2 devices of one process."""
import json
import os
import socket
import subprocess
import sys

import numpy as np
import pytest

from tiny_runs import ROOT, set_args


def _cmd(args, devices, cache):
    """The tiny run on MJX's JAX backend (the C engine runs in one process only: it refuses
    --distributed), the program test_develop's reference compiles: the session's cache (conftest)
    holds it for whichever of the two runs second."""
    env = dict(os.environ)
    if devices > 1:  # one device as in the test process, whose programs the cache then serves
        env["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={devices}"
    cmd = [sys.executable, "-m", "mjx_infant.cli", *args]
    if args[0] == "develop":
        cmd += set_args(cache, "jax")
    return cmd, env


def _run(args, devices, cache):
    cmd, env = _cmd(args, devices, cache)
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]


def _metrics(run):
    return [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]


def _close(a, b):
    """Same decisions, and every number equal to float32 rounding carried through the physics: XLA
    compiles a different program for 1 chain per device than for 4 on one, so sums may round
    differently (~1e-7), and an 0.6 s rollout of the next iteration's proposals amplifies that to
    a few 1e-5 (distance_max: 4e-5 relative measured)."""
    ma, mb = _metrics(a), _metrics(b)
    assert [m["iteration"] for m in mb] == list(range(8))
    for x, y in zip(ma, mb):
        assert x["acceptance"] == y["acceptance"] and x["stage"] == y["stage"]
        for k, v in x.items():
            if isinstance(v, float):
                assert v == pytest.approx(y[k], rel=1e-4, abs=1e-6), k
    pa = json.loads((a / "best_params.json").read_text())
    pb = json.loads((b / "best_params.json").read_text())
    flat = lambda p: np.array([v for x in p.values() for v in (x.values() if isinstance(x, dict) else [x])])  # noqa: E731
    np.testing.assert_allclose(flat(pa), flat(pb), rtol=1e-5)


@pytest.fixture(scope="module")
def one_device(tmp_path_factory, cache):
    run = tmp_path_factory.mktemp("one") / "run"
    _run(["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run)], 1, cache)
    return run


def test_c_engine_on_two_devices_matches_one(tmp_path, cache):
    """The C engine under a sharded population: XLA gathers the shards for its callback, which
    runs on the first device, and splits the results again."""
    runs = [tmp_path / "one", tmp_path / "two"]
    for run, devices in zip(runs, (1, 2)):
        cmd, env = _cmd(["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run)], devices, cache)
        out = subprocess.run([*cmd, "--set", "sim.impl=c"], cwd=ROOT, env=env, capture_output=True, text=True,
                             timeout=600)  # the last --set wins
        assert out.returncode == 0, out.stderr[-3000:]
    assert "impl: c" in (runs[0] / "config.yaml").read_text()
    _close(*runs)


def test_two_processes_write_a_checkpoint_that_one_process_resumes(one_device, tmp_path, cache):
    """jax.distributed on one machine: 2 processes x 2 CPU devices run the first half (every process
    writes its shards of each orbax checkpoint), then one process on 1 device finishes it: a
    checkpoint saved on 4 devices of 2 processes restores onto 1 device of 1."""
    run = tmp_path / "run"
    with socket.socket() as s:
        s.bind(("localhost", 0))
        port = s.getsockname()[1]
    procs = []
    for i in range(2):
        cmd, env = _cmd(["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run), "--max-iterations", "4",
                         "--distributed", "--coordinator", f"localhost:{port}", "--num-processes", "2",
                         "--process-id", str(i)], 2, cache)
        procs.append(subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err[-3000:]
    assert json.loads((run / "summary.json").read_text())["iterations_done"] == 4
    _run(["resume", str(run)], 1, cache)
    _close(one_device, run)
