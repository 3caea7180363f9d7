import itertools

import mujoco
import numpy as np
import pytest

from mjx_infant.model import body

TABLE_1 = {  # segment: (length m, mass kg), Tsujita & Masuda Table 1
    "head": (0.16, 1.0), "torso": (0.35, 6.2), "upper_arm": (0.12, 0.19), "lower_arm": (0.14, 0.20),
    "thigh": (0.11, 0.41), "shank": (0.12, 0.21), "foot": (0.06, 0.12),
}


def _pos(model, data, kind, name):
    obj = {"body": mujoco.mjtObj.mjOBJ_BODY, "geom": mujoco.mjtObj.mjOBJ_GEOM}[kind]
    i = mujoco.mj_name2id(model, obj, name)
    return (data.xpos if kind == "body" else data.geom_xpos)[i].copy()


def test_joints_and_actuators(infant):
    m = infant.model
    kinds = [m.jnt_type[j] for j in range(m.njnt)]
    assert kinds.count(mujoco.mjtJoint.mjJNT_FREE) == 1
    assert kinds.count(mujoco.mjtJoint.mjJNT_HINGE) == 28 and m.njnt == 29
    assert m.nu == 28 and m.nq == 35 and m.nv == 34
    actuated = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.actuator_trnid[a, 0]) for a in range(m.nu)]
    assert actuated == list(body.JOINT_NAMES)
    assert [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(m.nu)] == list(body.JOINT_NAMES)
    per_subsystem = {s: sum(j.subsystem == s for j in body.JOINTS) for s in range(1, 7)}
    assert per_subsystem == {1: 3, 2: 3, 3: 4, 4: 4, 5: 7, 6: 7}
    for name in ("l_shoulder_pitch", "r_elbow", "waist_roll", "neck_yaw", "l_knee", "r_ankle_roll"):
        assert name in body.JOINT_NAMES
    assert np.all(m.actuator_ctrllimited) and np.all(m.actuator_ctrlrange[:, 1] > 0)
    assert np.all(m.jnt_limited[1:])


def test_masses_and_lengths_are_table_1(infant):
    m = infant.model
    mass = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b): m.body_mass[b] for b in range(m.nbody)}
    assert mass["upper_body"] + mass["lower_body"] == pytest.approx(TABLE_1["torso"][1])
    assert mass["head"] == pytest.approx(TABLE_1["head"][1])
    for s in "lr":
        assert mass[f"{s}_upper_arm"] == pytest.approx(TABLE_1["upper_arm"][1])
        assert mass[f"{s}_lower_arm"] == pytest.approx(TABLE_1["lower_arm"][1])
        assert mass[f"{s}_thigh"] == pytest.approx(TABLE_1["thigh"][1])
        assert mass[f"{s}_shank"] == pytest.approx(TABLE_1["shank"][1])
        assert mass[f"{s}_foot"] == pytest.approx(TABLE_1["foot"][1])
    assert m.body_mass.sum() == pytest.approx(9.46)
    assert np.all(m.body_inertia[1:] > 0)

    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)  # zero pose: limbs hang straight
    dist = lambda a, b: np.linalg.norm(_pos(m, d, *a) - _pos(m, d, *b))
    for s in "lr":
        assert dist(("body", f"{s}_upper_arm"), ("body", f"{s}_lower_arm")) == pytest.approx(0.12)
        assert dist(("body", f"{s}_lower_arm"), ("geom", f"{s}_hand_contact")) == pytest.approx(0.14)
        assert dist(("body", f"{s}_thigh"), ("body", f"{s}_shank")) == pytest.approx(0.11)
        assert dist(("body", f"{s}_shank"), ("body", f"{s}_foot")) == pytest.approx(0.12)
        heel = _pos(m, d, "geom", f"{s}_foot_contact_heel_in")
        toe = _pos(m, d, "geom", f"{s}_foot_contact_toe_in")
        assert np.linalg.norm(toe - heel) == pytest.approx(0.06)
    torso = _pos(m, d, "body", "l_upper_arm")[0] - _pos(m, d, "body", "l_thigh")[0]
    assert torso == pytest.approx(0.35)
    head = m.geom("head_geom")
    assert np.linalg.norm(head.pos) + head.size[0] == pytest.approx(0.16)  # neck to crown


def test_only_candidate_spheres_and_the_torso_and_head_touch_the_floor(infant):
    m = infant.model
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(m.ngeom)]
    colliding = {
        frozenset((names[a], names[b]))
        for a, b in itertools.combinations(range(m.ngeom), 2)
        if (m.geom_contype[a] & m.geom_conaffinity[b]) or (m.geom_contype[b] & m.geom_conaffinity[a])
    }
    expected = {frozenset(("floor", n)) for n, _, _ in body.CANDIDATES} | {frozenset(("floor", n))
                                                                             for n in body.BODY_GEOMS}
    assert colliding == expected
    for n in body.BODY_GEOMS:  # spheres: one contact slot each
        assert m.geom(n).type == mujoco.mjtGeom.mjGEOM_SPHERE
    assert len(body.CANDIDATES) == 16
    kinds = [k for _, _, k in body.CANDIDATES]
    assert {k: kinds.count(k) for k in set(kinds)} == {"shoulder": 2, "elbow": 2, "hand": 2, "knee": 2, "foot": 8}
    for n, _, _ in body.CANDIDATES:
        assert m.geom(n).type == mujoco.mjtGeom.mjGEOM_SPHERE


def test_crawl_posture_puts_hands_and_knees_on_the_floor(infant):
    m = infant.model
    d = mujoco.MjData(m)
    d.qpos[:] = infant.qpos0
    mujoco.mj_kinematics(m, d)
    z = {n: d.geom_xpos[m.geom(n).id, 2] - m.geom(n).size[0] for n, _, _ in body.CANDIDATES}
    for tip in body.TIPS:
        assert z[tip] == pytest.approx(0.0, abs=2e-3)  # touching (within 2 mm)
    others = [n for n in z if n not in body.TIPS]
    assert min(z[n] for n in others) > 0.005  # elbows, shoulders and feet clear of the floor
    for n in body.BODY_GEOMS:  # torso and head well clear (their touching the floor is a fall)
        assert d.geom_xpos[m.geom(n).id, 2] - m.geom(n).size[0] > 0.03, n
    for jt, q in zip(body.JOINTS, infant.qpos0[infant.idx.qpos]):
        assert jt.range[0] <= q <= jt.range[1], jt.name


def test_mjcf_round_trip(tmp_path):
    path = tmp_path / "infant.xml"
    path.write_text(body.to_xml())
    loaded = mujoco.MjModel.from_xml_path(str(path))
    built = body.build_model()
    assert loaded.nu == built.nu and loaded.ngeom == built.ngeom
    np.testing.assert_allclose(loaded.geom_solref, built.geom_solref, rtol=1e-5)  # MJCF keeps 6 digits
    np.testing.assert_allclose(loaded.body_mass, built.body_mass)
