"""The infant body of Tsujita & Masuda (section 3, Table 1) as a MuJoCo model built with MjSpec.

Frame: x forward, y to the left, z up. In the zero pose the torso lies along x, arms and legs
hang straight down (-z), feet point forward; the crawl posture is computed from it.

Subsystems are numbered as in the paper: 0 upper body (free base), 1 head, 2 lower body,
3 left arm, 4 right arm, 5 left leg, 6 right leg. Neck, waist, shoulders, hips and ankles have
three hinges, elbows and knees one: 28 actuated joints, each driven by a torque motor.
Actuators are ordered by subsystem (1..6); this order is the "joint index" everywhere else.

Masses and lengths are Table 1's; the paper's single torso (0.35 m, 6.2 kg) is split into upper
and lower body by `upper_body_fraction` (of length and of mass). Inertias come from the visual
shapes (capsules, a sphere for the head, a box for each foot) carrying the segment's mass.

Only the paper's contact candidates collide, and only with the floor: spheres at the shoulders,
elbows, hands, knees and the four corners of each foot (see `floor` for the contact law). So that
a fallen body lands on the floor instead of sinking through it, four more spheres collide with
the floor, and with nothing else (`BODY_GEOMS`): chest, belly and pelvis (the torso capsules'
end caps) and the head; their touching the floor is a fall, not a support.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco

from mjx_infant.config import param
from mjx_infant.errors import ConfigError
from mjx_infant.model.floor import FloorConfig, solimp, to_mujoco

SUBSYSTEMS = ("upper_body", "head", "lower_body", "left_arm", "right_arm", "left_leg", "right_leg")
LIMBS = ("left_arm", "right_arm", "left_leg", "right_leg")  # subsystems 3..6
SIDES = (("l", 1.0), ("r", -1.0))


@dataclass(frozen=True)
class BodyConfig:
    """Table 1 of the paper, plus the widths and radii that Table 1 leaves open (SI units)."""

    head_length: float = param(0.16, lo=0, lo_open=True, doc="Table 1, neck to crown")
    head_mass: float = param(1.0, lo=0, lo_open=True)
    torso_length: float = param(0.35, lo=0, lo_open=True, doc="Table 1, shoulder line to hip line")
    torso_mass: float = param(6.2, lo=0, lo_open=True)
    upper_body_fraction: float = param(0.5, lo=0.05, hi=0.95, doc="share of torso length and mass above the waist")
    upper_arm_length: float = param(0.12, lo=0, lo_open=True)
    upper_arm_mass: float = param(0.19, lo=0, lo_open=True)
    lower_arm_length: float = param(0.14, lo=0, lo_open=True, doc="elbow to hand contact point")
    lower_arm_mass: float = param(0.20, lo=0, lo_open=True)
    thigh_length: float = param(0.11, lo=0, lo_open=True)
    thigh_mass: float = param(0.41, lo=0, lo_open=True)
    shank_length: float = param(0.12, lo=0, lo_open=True)
    shank_mass: float = param(0.21, lo=0, lo_open=True)
    foot_length: float = param(0.06, lo=0, lo_open=True)
    foot_mass: float = param(0.12, lo=0, lo_open=True)
    # Not in Table 1: infant-sized guesses (about a 9-month-old).
    shoulder_width: float = param(0.16, lo=0, lo_open=True, doc="distance between shoulder joints")
    hip_width: float = param(0.11, lo=0, lo_open=True, doc="distance between hip joints")
    torso_radius: float = param(0.065, lo=0, lo_open=True)
    arm_radius: float = param(0.02, lo=0, lo_open=True)
    leg_radius: float = param(0.028, lo=0, lo_open=True)
    foot_width: float = param(0.04, lo=0, lo_open=True)
    contact_radius: float = param(0.02, lo=0, lo_open=True, doc="contact spheres at shoulders, elbows, hands, knees")
    foot_contact_radius: float = param(0.008, lo=0, lo_open=True, doc="contact spheres at the foot corners")
    joint_armature: float = param(0.003, lo=0, doc="rotor inertia [kg m^2]; keeps light distal joints stable under stiff PD")
    joint_damping: float = param(0.05, lo=0, doc="passive joint damping [N m s/rad]")
    torque_limits: dict[str, float] = param(
        {"neck": 4.0, "waist": 15.0, "shoulder": 8.0, "elbow": 5.0, "hip": 15.0, "knee": 8.0, "ankle": 3.0},
        doc="actuator torque limit per joint kind [N m]",
    )

    def check(self):
        kinds = {"neck", "waist", "shoulder", "elbow", "hip", "knee", "ankle"}
        if set(self.torque_limits) != kinds:
            raise ConfigError(f"torque_limits must name exactly {sorted(kinds)}, got {sorted(self.torque_limits)}")
        for k, v in self.torque_limits.items():
            if v <= 0:
                raise ConfigError(f"torque_limits.{k}: {v!r} must be > 0")


@dataclass(frozen=True)
class SimConfig:
    """MuJoCo options; the defaults are the fast MJX path (few Newton iterations, no eulerdamp)."""

    timestep: float = param(0.002, lo=0, lo_open=True, hi=0.02)
    solver_iterations: int = param(4, lo=1, hi=100)
    # MJX runs every line-search iteration for every chain under vmap, converged or not; 4 gave
    # bit-identical terms to 8 on 96 parameter sets (docs/benchmarks.md, benchmarks/solver_fidelity.py), with 9 % more
    # steps/s on CPU and 12 % less time per SA iteration on an H200.
    ls_iterations: int = param(4, lo=1, hi=100)
    integrator: str = param("euler", choices=("euler", "implicitfast"))
    joint_limits: bool = param(True, doc="hard joint-range constraints (each adds solver rows)")
    impl: str = param("auto", choices=("auto", "jax", "warp", "c"),
                      doc="physics engine: jax (MJX's JAX backend, any device), warp (MuJoCo Warp kernels, CUDA or "
                          "CPU; needs warp-lang), c (MuJoCo C on a thread pool, CPU hosts) or auto (c without an "
                          "accelerator, else jax)")


class Joint(NamedTuple):
    name: str
    subsystem: int
    kind: str  # torque-limit key
    group: str  # developmental group for stage-1 masks: neck, trunk, hips, arms, legs
    axis: tuple[float, float, float]
    range: tuple[float, float]


def joint_table() -> tuple[Joint, ...]:
    """The 28 actuated joints in actuator order (subsystems 1..6). Right-side roll/yaw axes are
    mirrored so that a positive angle means the same anatomical motion on both sides."""
    j = [
        Joint("neck_pitch", 1, "neck", "neck", (0, 1, 0), (-0.9, 1.2)),
        Joint("neck_yaw", 1, "neck", "neck", (0, 0, 1), (-1.2, 1.2)),
        Joint("neck_roll", 1, "neck", "neck", (1, 0, 0), (-0.6, 0.6)),
        Joint("waist_roll", 2, "waist", "trunk", (1, 0, 0), (-0.7, 0.7)),  # the paper's twist theta^(2)
        Joint("waist_pitch", 2, "waist", "trunk", (0, 1, 0), (-0.5, 0.8)),
        Joint("waist_yaw", 2, "waist", "trunk", (0, 0, 1), (-0.5, 0.5)),
    ]
    for sub, (s, m) in ((3, SIDES[0]), (4, SIDES[1])):
        j += [
            Joint(f"{s}_shoulder_pitch", sub, "shoulder", "arms", (0, 1, 0), (-2.0, 1.6)),
            Joint(f"{s}_shoulder_roll", sub, "shoulder", "arms", (m, 0, 0), (-0.5, 1.5)),
            Joint(f"{s}_shoulder_yaw", sub, "shoulder", "arms", (0, 0, m), (-1.0, 1.0)),
            Joint(f"{s}_elbow", sub, "elbow", "arms", (0, -1, 0), (0.0, 2.4)),
        ]
    for sub, (s, m) in ((5, SIDES[0]), (6, SIDES[1])):
        j += [
            Joint(f"{s}_hip_pitch", sub, "hip", "hips", (0, 1, 0), (-1.2, 1.8)),
            Joint(f"{s}_hip_roll", sub, "hip", "hips", (m, 0, 0), (-0.4, 1.0)),
            Joint(f"{s}_hip_yaw", sub, "hip", "hips", (0, 0, m), (-0.8, 0.8)),
            Joint(f"{s}_knee", sub, "knee", "legs", (0, 1, 0), (0.0, 2.6)),
            Joint(f"{s}_ankle_pitch", sub, "ankle", "legs", (0, 1, 0), (-0.7, 2.0)),
            Joint(f"{s}_ankle_roll", sub, "ankle", "legs", (m, 0, 0), (-0.5, 0.5)),
            Joint(f"{s}_ankle_yaw", sub, "ankle", "legs", (0, 0, m), (-0.5, 0.5)),
        ]
    return tuple(j)


JOINTS = joint_table()
JOINT_NAMES = tuple(jt.name for jt in JOINTS)


def contact_candidates() -> tuple[tuple[str, int, str], ...]:
    """(geom name, limb index into LIMBS, kind) of every contact sphere, in geom order."""
    out = []
    for limb, (s, _) in enumerate(SIDES):
        out += [(f"{s}_shoulder_contact", limb, "shoulder"), (f"{s}_elbow_contact", limb, "elbow"),
                (f"{s}_hand_contact", limb, "hand")]
    for k, (s, _) in enumerate(SIDES):
        limb = 2 + k
        out += [(f"{s}_knee_contact", limb, "knee")]
        out += [(f"{s}_foot_contact_{c}", limb, "foot") for c in ("heel_in", "heel_out", "toe_in", "toe_out")]
    return tuple(out)


CANDIDATES = contact_candidates()
# Contact sensor fields (mjtConDataField bits): found, force (3, contact frame), dist.
TOUCH_DATA = sum(1 << int(f) for f in (mujoco.mjtConDataField.mjCONDATA_FOUND, mujoco.mjtConDataField.mjCONDATA_FORCE,
                                       mujoco.mjtConDataField.mjCONDATA_DIST))
TIPS = ("l_hand_contact", "r_hand_contact", "l_knee_contact", "r_knee_contact")  # per limb, the CPG's tip
# The spheres by which a fallen body lands (a touch of any is a fall): the torso capsules' end caps
# (the chest's at the front of the upper body, the belly's at the waist, the pelvis's at the hips;
# a capsule's lowest point is always in a cap) and the head's own shape. Spheres like the
# candidates', so MJX runs no new collision or constraint kind for them. With fewer, the waist or
# the chest of a fallen body sinks 3-5 cm into the floor.
BODY_GEOMS = ("chest_contact", "belly_contact", "pelvis_contact", "head_geom")


def _capsule(body, name, p0, p1, radius, mass, rgba):
    return body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[*p0, *p1], size=[radius, 0, 0],
                         mass=mass, contype=0, conaffinity=0, rgba=rgba, group=1)


def _floor_only(geom, floor: FloorConfig):
    # Colliding only with the floor: contype 1 against the floor's conaffinity 1; the geom's own
    # conaffinity 0 keeps it from touching the other spheres or the body. priority 1 makes its
    # contact parameters (not a mix with the floor's) govern the pair. solref is set by
    # `build_spec` once the compiled model gives each sphere's regulariser.
    geom.contype, geom.conaffinity, geom.condim, geom.priority = 1, 0, 3, 1
    geom.solimp, geom.friction = list(solimp(floor)), [floor.friction, 0.005, 0.0001]
    return geom


def _sphere_contact(body, name, pos, radius, floor: FloorConfig):
    # Massless, so the segment's inertia stays its visual shape's.
    return _floor_only(body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=list(pos), size=[radius, 0, 0],
                                     density=0.0, rgba=[0.9, 0.5, 0.1, 1], group=2), floor)


def contact_regularisers(model: mujoco.MjModel) -> dict[str, float]:
    """MuJoCo's regulariser R of each colliding sphere's edge rows. R depends only on the impedance
    and the inverse weights frozen at qpos0, so sinking the zero pose below the floor, where every
    sphere is in contact, reads them all."""
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    data.qpos[2] -= 10.0
    mujoco.mj_forward(model, data)
    return {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(c.geom[1])): float(data.efc_R[c.efc_address])
            for c in data.contact[: data.ncon]}


def build_spec(body: BodyConfig = BodyConfig(), floor: FloorConfig = FloorConfig(),
               sim: SimConfig = SimConfig()) -> mujoco.MjSpec:
    """The infant as an MjSpec, contact parameters mapped from `floor`; `build_model` compiles it."""
    spec = _assemble(body, floor, sim)
    for name, reg in contact_regularisers(spec.compile()).items():
        spec.geom(name).solref = list(to_mujoco(floor, reg).solref)
    return spec


def _assemble(body: BodyConfig, floor: FloorConfig, sim: SimConfig) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = "mjx_infant"
    spec.option.timestep = sim.timestep
    spec.option.iterations = sim.solver_iterations
    spec.option.ls_iterations = sim.ls_iterations
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.integrator = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
                              "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}[sim.integrator]
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP
    if not sim.joint_limits:
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    spec.compiler.degree = False

    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=[0.82, 0.85, 0.88], rgb2=[0.62, 0.66, 0.7], width=256, height=256)
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                     rgb1=[0.75, 0.85, 0.95], rgb2=[0.25, 0.35, 0.5], width=256, height=256)
    spec.add_material(name="grid", texrepeat=[8, 8], reflectance=0.05).textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    spec.worldbody.add_light(name="sun", pos=[0, 0, 3], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], material="grid",
                            contype=0, conaffinity=1, condim=3)

    torso_c, arm_c, leg_c, head_c = [0.95, 0.8, 0.7, 1], [0.9, 0.75, 0.65, 1], [0.85, 0.72, 0.62, 1], [0.97, 0.85, 0.75, 1]
    lu = body.torso_length * body.upper_body_fraction
    ll = body.torso_length - lu
    mu = body.torso_mass * body.upper_body_fraction
    ml = body.torso_mass - mu
    tr = body.torso_radius
    armature, damping = body.joint_armature, body.joint_damping
    specs = {jt.name: jt for jt in JOINTS}

    def hinge(b, name):
        jt = specs[name]
        b.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(jt.axis), range=list(jt.range),
                    limited=mujoco.mjtLimited.mjLIMITED_TRUE, armature=armature, damping=damping)

    upper = spec.worldbody.add_body(name="upper_body", pos=[0, 0, 0.5])
    upper.add_freejoint(name="root")
    _capsule(upper, "upper_body_geom", (-lu / 2 + tr, 0, 0), (lu / 2 - tr * 0.3, 0, 0), tr, mu, torso_c)
    _sphere_contact(upper, "chest_contact", (lu / 2 - tr * 0.3, 0, 0), tr, floor)  # the capsule's front cap
    upper.add_site(name="imu", pos=[0, 0, 0], size=[0.01, 0, 0])
    spec.worldbody.add_camera(name="track", pos=[0.2, -1.1, 0.55], xyaxes=[1, 0.18, 0, -0.05, 0.3, 1],
                              mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM, targetbody="upper_body")

    head = upper.add_body(name="head", pos=[lu / 2, 0, 0])
    for n in ("neck_pitch", "neck_yaw", "neck_roll"):
        hinge(head, n)
    r_head = body.head_length / 2
    ang = math.radians(30)  # the head sits forward and up from the neck
    centre = [r_head * math.cos(ang), 0, r_head * math.sin(ang)]
    head.add_geom(name="head_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=centre, size=[r_head, 0, 0],
                  mass=body.head_mass, contype=0, conaffinity=0, rgba=head_c, group=1)
    head.add_site(name="eyes", pos=[centre[0] + 0.6 * r_head, 0, centre[2]], size=[0.01, 0, 0])

    lower = upper.add_body(name="lower_body", pos=[-lu / 2, 0, 0])
    for n in ("waist_roll", "waist_pitch", "waist_yaw"):
        hinge(lower, n)
    _capsule(lower, "lower_body_geom", (-tr * 0.3, 0, 0), (-ll + tr * 0.5, 0, 0), tr * 0.95, ml, torso_c)
    _sphere_contact(lower, "belly_contact", (-tr * 0.3, 0, 0), tr * 0.95, floor)  # the capsule's front cap
    _sphere_contact(lower, "pelvis_contact", (-ll + tr * 0.5, 0, 0), tr * 0.95, floor)  # its rear cap

    for s, m in SIDES:
        shoulder = upper.add_body(name=f"{s}_upper_arm", pos=[lu / 2, m * body.shoulder_width / 2, 0])
        for n in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw"):
            hinge(shoulder, f"{s}_{n}")
        _capsule(shoulder, f"{s}_upper_arm_geom", (0, 0, 0), (0, 0, -body.upper_arm_length), body.arm_radius,
                 body.upper_arm_mass, arm_c)
        _sphere_contact(shoulder, f"{s}_shoulder_contact", (0, 0, 0), body.contact_radius, floor)
        forearm = shoulder.add_body(name=f"{s}_lower_arm", pos=[0, 0, -body.upper_arm_length])
        hinge(forearm, f"{s}_elbow")
        _capsule(forearm, f"{s}_lower_arm_geom", (0, 0, 0), (0, 0, -body.lower_arm_length), body.arm_radius * 0.9,
                 body.lower_arm_mass, arm_c)
        _sphere_contact(forearm, f"{s}_elbow_contact", (0, 0, 0), body.contact_radius, floor)
        _sphere_contact(forearm, f"{s}_hand_contact", (0, 0, -body.lower_arm_length), body.contact_radius, floor)

    for s, m in SIDES:
        thigh = lower.add_body(name=f"{s}_thigh", pos=[-ll, m * body.hip_width / 2, 0])
        for n in ("hip_pitch", "hip_roll", "hip_yaw"):
            hinge(thigh, f"{s}_{n}")
        _capsule(thigh, f"{s}_thigh_geom", (0, 0, 0), (0, 0, -body.thigh_length), body.leg_radius,
                 body.thigh_mass, leg_c)
        shank = thigh.add_body(name=f"{s}_shank", pos=[0, 0, -body.thigh_length])
        hinge(shank, f"{s}_knee")
        _capsule(shank, f"{s}_shank_geom", (0, 0, 0), (0, 0, -body.shank_length), body.leg_radius * 0.85,
                 body.shank_mass, leg_c)
        _sphere_contact(shank, f"{s}_knee_contact", (0, 0, 0), body.contact_radius, floor)
        foot = shank.add_body(name=f"{s}_foot", pos=[0, 0, -body.shank_length])
        for n in ("ankle_pitch", "ankle_roll", "ankle_yaw"):
            hinge(foot, f"{s}_{n}")
        fr = body.foot_contact_radius
        half = [body.foot_length / 2, body.foot_width / 2, fr]
        foot.add_geom(name=f"{s}_foot_geom", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[body.foot_length / 2, 0, -fr],
                      size=half, mass=body.foot_mass, contype=0, conaffinity=0, rgba=leg_c, group=1)
        w = body.foot_width / 2
        corners = {"heel_in": (0, -m * w), "heel_out": (0, m * w),
                   "toe_in": (body.foot_length, -m * w), "toe_out": (body.foot_length, m * w)}
        for c, (x, y) in corners.items():
            _sphere_contact(foot, f"{s}_foot_contact_{c}", (x, y, -fr), fr, floor)

    _floor_only(spec.geom("head_geom"), floor)
    for jt in JOINTS:
        lim = body.torque_limits[jt.kind]
        spec.add_actuator(name=jt.name, target=jt.name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE, ctrlrange=[-lim, lim], gear=[1, 0, 0, 0, 0, 0])
    if sim.impl in ("warp", "c"):
        # Warp keeps one contact pool for all worlds (no fixed per-world slots) and MuJoCo C's
        # contact list changes with the state, so touch is read through a contact sensor per
        # candidate and body sphere; sensors do not act on the physics.
        for name in [n for n, _, _ in CANDIDATES] + list(BODY_GEOMS):
            spec.add_sensor(name=f"{name}_touch", type=mujoco.mjtSensor.mjSENS_CONTACT,
                            objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=name,
                            reftype=mujoco.mjtObj.mjOBJ_GEOM, refname="floor",
                            intprm=[TOUCH_DATA, 1, 1])  # reduce "mindist", one slot
        spec.add_numeric(name="contact_sensor_maxmatch", data=[1])  # a sphere-plane pair makes one contact
    return spec


def build_model(body: BodyConfig = BodyConfig(), floor: FloorConfig = FloorConfig(),
                sim: SimConfig = SimConfig()) -> mujoco.MjModel:
    return build_spec(body, floor, sim).compile()


def to_xml(body: BodyConfig = BodyConfig(), floor: FloorConfig = FloorConfig(),
           sim: SimConfig = SimConfig()) -> str:
    spec = build_spec(body, floor, sim)
    spec.compile()
    return spec.to_xml()
