"""The README's main job (`mjx-infant develop configs/quick.yaml`) grows a crawl from the untrained
body. A file of its own, so the test runner can give its few minutes a worker of their own."""
import json
import subprocess
import sys
from pathlib import Path

import jax

ROOT = Path(__file__).parents[1]


def test_quick_config_end_to_end(tmp_path):
    run = tmp_path / "quick"
    cmd = [sys.executable, "-m", "mjx_infant.cli", "develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run),
           "--set", f"run.compile_cache={tmp_path / 'cache'}"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, timeout=900)
    summary = json.loads((run / "summary.json").read_text())
    metrics = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    # The README's main job runs the fastest engine here, and its run folder names it for resume.
    assert f"impl: {'c' if jax.default_backend() == 'cpu' else 'jax'}" in (run / "config.yaml").read_text()
    assert summary["finished"] and summary["iterations_done"] == 50 and len(metrics) == 50
    assert all(map(lambda m: m["best_U_mean"] == m["best_U_mean"], metrics))  # no NaN anywhere in the log
    # it grows a crawl from the untrained start: the final best falls in none of its fresh rollouts, a later stage
    # improved on the first, and re-simulated for 10 s as `analyze` does it crawls on where the untrained robot falls
    assert summary["best_terms"]["fell"] == 0.0 and summary["best_terms"]["forward"] > 0.2, summary["best_terms"]
    assert summary["best_stage"] != "tones" and any(s["beat_previous"] for s in summary["stage_bests"][1:])
    from mjx_infant import analysis
    _, sims = analysis.resimulate(analysis.load(run), seconds=10.0)
    (trained, _), (untrained, _) = sims["best"], sims["initial"]
    assert not trained["fell"] and float(trained["forward"]) > 1.0, trained
    assert untrained["fell"] and float(untrained["fall_time"]) < 2.0
