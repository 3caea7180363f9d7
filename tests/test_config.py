import json
from pathlib import Path

import pytest

import mjx_infant
from mjx_infant import ConfigError, experiment
from mjx_infant.errors import UsageError
from mjx_infant.jobs import fingerprint
from mjx_infant.model import body


@pytest.mark.parametrize("override, message", [
    ("body.head_mass=0", "'body.head_mass'.*must be > 0"),
    ("body.thigh_length=-0.1", "'body.thigh_length'.*must be > 0"),
    ("body.shank_mass=heavy", "'body.shank_mass'.*expected a number"),
    ("body.tail_length=0.2", "'body.tail_length'.*unknown key"),
    ("floor.friction=[1, 2]", "'floor.friction'.*expected a number"),
    ("sim.solver_iterations=2.5", "'sim.solver_iterations'.*expected an integer"),
    ("sim.integrator=rk9", "'sim.integrator'.*not one of"),
    ("body.torque_limits={tail: 1.0}", "torque_limits must name exactly"),
    ("body.torque_limits={neck: -1.0}", "torque_limits.neck: -1.0 must be > 0"),
])
def test_bad_parameters_name_the_key(override, message):
    with pytest.raises(ConfigError, match=message):
        experiment.load(None, [override])


def test_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("body:\n  foot_mass: -1\n")
    with pytest.raises(ConfigError, match=r"'body.foot_mass' in .*bad.yaml"):
        experiment.load(path)
    with pytest.raises(ConfigError, match="does not exist"):
        experiment.load(tmp_path / "missing.yaml")


def test_defaults_file_matches_defaults():
    assert experiment.load(Path(__file__).parents[1] / "configs" / "default.yaml") == mjx_infant.Config()


def test_override_changes_the_body():
    cfg = experiment.load(None, ["body.head_mass=2.0", "floor.stiffness=2e4"])
    assert cfg.body.head_mass == 2.0 and cfg.floor.stiffness == 2.0e4
    assert body.build_model(cfg.body).body_mass.sum() == pytest.approx(10.46)  # the model is built from the config
    limits = experiment.load(None, ["body.torque_limits={neck: 1.0}"]).body.torque_limits
    assert limits["neck"] == 1.0 and limits["hip"] == mjx_infant.Config().body.torque_limits["hip"]  # a partial map merges


def test_a_config_written_under_the_old_section_name_still_loads(tmp_path):
    """The CPG's section was called `gait` until 2026-12-21 (analysis.gait holds the gait metrics):
    configs and run folders written then keep loading, and a resume's check sees no change."""
    path = tmp_path / "old.yaml"
    path.write_text("gait:\n  period: 0.8\n")
    cfg = experiment.load(path)
    assert cfg.cpg.period == 0.8 and cfg == experiment.load(None, ["cpg.period=0.8"])
    with pytest.raises(ConfigError, match=r"'gait' in .*old.yaml.*the old name of 'cpg', which is given too"):
        experiment.load(path, ["cpg.swing_duration=0.3"])
    recorded = fingerprint.make(cfg)
    recorded["config"]["gait"] = recorded["config"].pop("cpg")
    (tmp_path / "fingerprint.json").write_text(json.dumps(recorded))
    assert fingerprint.check(tmp_path / "fingerprint.json", cfg, accept=False, log=print) is None
    changed = experiment.load(None, ["cpg.period=0.9"])
    with pytest.raises(UsageError, match=r"cpg.period: 0.8 -> 0.9"):
        fingerprint.check(tmp_path / "fingerprint.json", changed, accept=False, log=print)
