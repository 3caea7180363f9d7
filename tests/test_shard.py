"""The population sharded over simulated CPU devices against 1 device, on the MuJoCo C engine: 2
devices of one process, and 2 processes of 2 devices each (jax.distributed, a checkpoint saved
there resumed on 1 device of 1 process). Each device's share of the chains goes to its own call of
the engine's callback, so each host steps its own share."""
import json
import os
import socket
import subprocess
import sys

import numpy as np
import pytest

from tiny_runs import ROOT, argv, job

# The CLI with the C engine's callback watched: the member count of every call it gets, into a file.
WATCHED = """
import json, sys
from mjx_infant import cli
from mjx_infant.model import c_engine
seen, step = set(), c_engine.Physics._step
def watched(self, bits, *rest):
    seen.add(int(bits.size // bits.shape[-1]))
    return step(self, bits, *rest)
c_engine.Physics._step = watched
code = cli.main(sys.argv[2:])
open(sys.argv[1], "w").write(json.dumps(sorted(seen)))
sys.exit(code)
"""


def _cmd(record, devices, *args, cache):
    env = dict(os.environ, XLA_FLAGS=f"--xla_force_host_platform_device_count={devices}")
    return [sys.executable, "-c", WATCHED, str(record), *argv(*args, cache=cache, engine="c")], env


def _metrics(run):
    return [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]


def _close(a, b):
    """Same decisions, and every number equal to float32 rounding carried through the physics: XLA
    compiles a different program for each layout, so the controller's sums may round differently
    (~1e-7), and an 0.6 s rollout of the next iteration's proposals amplifies that (up to ~1e-5)."""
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
    job("develop", "--run-dir", str(run), cache=cache, engine="c")
    return run


def test_c_engine_on_two_devices_matches_one(one_device, tmp_path, cache):
    """4 chains on 2 devices: the callback steps half of each batch (an iteration's 2P = 8 paired
    rollouts with the race's 2K = 4, the start's 2K), never the whole, and the run matches the
    one-device run."""
    run, record = tmp_path / "run", tmp_path / "calls.json"
    cmd, env = _cmd(record, 2, "develop", "--run-dir", str(run), cache=cache)
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads(record.read_text()) == [2, 6]  # the start's 2K = 4 and an iteration's 2P + 2K = 12, halved
    assert "impl: c" in (run / "config.yaml").read_text()
    _close(one_device, run)


def test_two_processes_write_a_checkpoint_that_one_process_resumes(one_device, tmp_path, cache):
    """jax.distributed on one machine: 2 processes x 2 CPU devices run the first half, each stepping
    its own quarter-shares of the chains and writing its shards of each orbax checkpoint; then this
    process, on 1 device, finishes it: a checkpoint saved on 4 devices of 2 processes restores onto 1."""
    run = tmp_path / "run"
    with socket.socket() as s:
        s.bind(("localhost", 0))
        port = s.getsockname()[1]
    procs = []
    for i in range(2):
        cmd, env = _cmd(tmp_path / f"calls-{i}.json", 2, "develop", "--run-dir", str(run), "--max-iterations", "4",
                        "--distributed", "--coordinator", f"localhost:{port}", "--num-processes", "2",
                        "--process-id", str(i), cache=cache)
        procs.append(subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err[-3000:]
    for i in range(2):  # each host stepped a quarter of every batch: 1 of the start's 4, 3 of an iteration's 12
        assert json.loads((tmp_path / f"calls-{i}.json").read_text()) == [1, 3]
    assert json.loads((run / "summary.json").read_text())["iterations_done"] == 4
    job("resume", str(run), cache=cache)
    _close(one_device, run)
