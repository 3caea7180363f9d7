"""`ik` against its own forward kinematics, and that forward kinematics against MuJoCo's."""
import jax
import mujoco
import numpy as np
import pytest

from mjx_infant.control import ik
from mjx_infant.model import body
from mjx_infant.model.indices import indices

BODY = body.BodyConfig()
RANGE = {j.name: j.range for j in body.JOINTS}
SIDES = (("l", 1.0), ("r", -1.0))


@pytest.fixture(autouse=True)
def x64():
    with jax.enable_x64(True):
        yield


def arm_grid():
    """Joint-space grid over the shoulder pitch/roll and elbow ranges, plus random samples."""
    axes = [np.linspace(*RANGE[f"l_{n}"], k) for n, k in (("shoulder_pitch", 9), ("shoulder_roll", 7), ("elbow", 7))]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    lo, hi = np.array([[RANGE[f"l_{n}"][i] for n in ("shoulder_pitch", "shoulder_roll", "elbow")] for i in (0, 1)])
    return np.concatenate([grid, np.random.default_rng(0).uniform(lo, hi, (500, 3))])


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_arm_round_trip(side):
    angles = arm_grid()
    target = np.asarray(ik.fk_arm(angles, side, BODY))
    assert target.dtype == np.float64
    solved = np.asarray(ik.arm_ik(target, side, BODY))
    np.testing.assert_allclose(ik.fk_arm(solved, side, BODY), target, atol=1e-9)
    np.testing.assert_allclose(solved, angles, atol=1e-6)  # the solution is unique within the ranges


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_arm_out_of_reach_is_clipped(side):
    a1, a2 = BODY.upper_arm_length, BODY.lower_arm_length
    d_min = np.sqrt(a1**2 + a2**2 + 2 * a1 * a2 * np.cos(ik.ELBOW_MAX))
    direction = np.array([0.3, 0.1 * side, -1.0]) / np.linalg.norm([0.3, 0.1, -1.0])
    for d, reached in ((1.0, a1 + a2), (0.01, d_min)):
        got = np.asarray(ik.fk_arm(ik.arm_ik(d * direction, side, BODY), side, BODY))
        np.testing.assert_allclose(got, reached * direction, atol=1e-9)
    # straight sideways is beyond the lateral reach with yaw = 0 unless the elbow is straight:
    # the roll saturates, the distance is still met
    sideways = np.array([0.0, 0.2 * side, 0.0])
    solved = np.asarray(ik.arm_ik(sideways, side, BODY))
    np.testing.assert_allclose(solved[1], np.pi / 2, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(ik.fk_arm(solved, side, BODY)), 0.2, atol=1e-9)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_leg_round_trip(side):
    """Knees on the thigh sphere with the hip abducted (outward, within the roll limit) come back."""
    rng = np.random.default_rng(2)
    lo, hi = RANGE["l_hip_pitch"]
    angles = np.stack([rng.uniform(lo, hi, 500), rng.uniform(0.0, ik.HIP_ROLL_MAX, 500)], -1)
    knee = np.asarray(ik.fk_leg(angles, side, BODY))
    np.testing.assert_allclose(np.linalg.norm(knee, axis=-1), BODY.thigh_length, atol=1e-12)
    solved = np.asarray(ik.leg_ik(knee * [1.0, 0.0, 1.0], BODY))  # the target's y is not used
    np.testing.assert_allclose(ik.fk_leg(solved, side, BODY), knee, atol=1e-9)
    np.testing.assert_allclose(solved, angles, atol=1e-6)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_leg_meets_forward_offset_and_height(side):
    """A lifted knee keeps the target's x and z; abduction, outward on either side, takes up the
    rest of the thigh's length. Beyond the sagittal disc the direction is kept with no roll; past
    the roll limit the knee stays lower than asked."""
    t = BODY.thigh_length
    lifted = np.array([[0.0, 0.0, -0.08], [0.03, 0.0, -0.09], [-0.05, 0.0, -0.07]])
    got = np.asarray(ik.fk_leg(ik.leg_ik(lifted, BODY), side, BODY))
    np.testing.assert_allclose(got[:, [0, 2]], lifted[:, [0, 2]], atol=1e-9)
    np.testing.assert_allclose(side * got[:, 1], np.sqrt(t**2 - (lifted**2).sum(-1)), atol=1e-9)
    far = np.array([0.06, 0.0, -0.2])
    solved = np.asarray(ik.leg_ik(far, BODY))
    assert solved[1] == 0.0
    np.testing.assert_allclose(ik.fk_leg(solved, side, BODY), t * far / np.linalg.norm(far), atol=1e-9)
    high = np.asarray(ik.leg_ik(np.array([0.0, 0.0, -0.02]), BODY))
    assert high[1] == pytest.approx(ik.HIP_ROLL_MAX)
    assert np.asarray(ik.fk_leg(high, side, BODY))[2] < -0.02


def test_fk_matches_mujoco():
    model = body.build_model(BODY)
    data = mujoco.MjData(model)
    adr = dict(zip(body.JOINT_NAMES, indices(model).qpos))
    rng = np.random.default_rng(3)

    def pos(kind, name):
        obj = mujoco.mjtObj.mjOBJ_GEOM if kind == "geom" else mujoco.mjtObj.mjOBJ_BODY
        i = mujoco.mj_name2id(model, obj, name)
        return (data.geom_xpos if kind == "geom" else data.xpos)[i]

    def frame(name):
        return data.xmat[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)].reshape(3, 3)

    for _ in range(6):
        data.qpos[:] = model.qpos0
        quat = rng.normal(size=4)
        data.qpos[3:7] = quat / np.linalg.norm(quat)
        for jt in body.JOINTS:  # every joint random (yaws of shoulders and hips stay 0)
            if not jt.name.endswith(("shoulder_yaw", "hip_yaw")):
                data.qpos[adr[jt.name]] = rng.uniform(*jt.range)
        mujoco.mj_kinematics(model, data)
        for s, m in SIDES:
            arm = np.array([data.qpos[adr[f"{s}_{n}"]] for n in ("shoulder_pitch", "shoulder_roll", "elbow")])
            hand = frame("upper_body").T @ (pos("geom", f"{s}_hand_contact") - pos("body", f"{s}_upper_arm"))
            np.testing.assert_allclose(ik.fk_arm(arm, m, BODY), hand, atol=1e-9)
            leg = np.array([data.qpos[adr[f"{s}_{n}"]] for n in ("hip_pitch", "hip_roll")])
            knee = frame("lower_body").T @ (pos("geom", f"{s}_knee_contact") - pos("body", f"{s}_thigh"))
            np.testing.assert_allclose(ik.fk_leg(leg, m, BODY), knee, atol=1e-9)
