from pathlib import Path

import pytest

import mjx_infant
from mjx_infant import ConfigError, experiment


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
    assert cfg.body.total_mass == pytest.approx(10.46)
    limits = experiment.load(None, ["body.torque_limits={neck: 1.0}"]).body.torque_limits
    assert limits["neck"] == 1.0 and limits["hip"] == mjx_infant.Config().body.torque_limits["hip"]  # a partial map merges
