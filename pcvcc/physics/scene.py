"""The robot as a MuJoCo model, built from the config (MjSpec; nothing hand-edited).

- Chassis: a free body whose frame is the kinematic model's platform frame (origin at the axle
  midpoint s_p, X forward, left wheel on +Y, Z up), carrying `chassis_mass` as a uniform box
  (`chassis_size` centred at `chassis_center`; the arm base links are part of it).
- Drive wheels: hinges about the platform's Y axis at (0, +-a, 0), each a solid disc of radius
  r_w (`wheel_mass`, `wheel_width`). They touch the floor as spheres of radius r_w: on a level
  floor a sphere's contact point is the disc's, straight below the axle, with no edge effects of
  a cylinder's rim; the disc is drawn. A positive angle rolls the robot forward, as phi in q.
- Casters: frictionless spheres under the chassis at (`caster_x`, 0) (ideal ball casters: they
  carry weight and pass any motion).
- Floor: a plane at z = -r_w, so that a wheel standing on it has its axle at z = 0, the
  kinematic model's axle plane; sliding friction `floor_friction`; every contact's stiffness is
  MuJoCo's solref time constant `contact_timeconst` (critically damped).
- Arms: each arm's chain model (pcvcc.model.urdf.arm_model: the same one Pinocchio's routes and
  the Python plant use, joints off the chain locked and merged, placements snapped) rebuilt body
  by body from the mount (x_l, +y_l, z_m) / (x_r, -y_r, z_m) turned by mount_rpy: each joint's
  placement, axis, limits and the inertia Pinocchio collected on it (the URDF's links, fixed
  children merged). A site marks each mount and each hand frame.
- Servos: MuJoCo velocity actuators on the 2 + 2m channels in omega's order, torque
  kv (u - velocity), clamped to the effort limit (wheels: `wheel_kv`, `wheel_effort`; joints:
  kv = `joint_kv_per_effort` x the URDF effort limit, clamped to it), with each motor's reflected
  rotor inertia as the joint's armature. Each servo also holds its joint's load at the start
  pose: a constant holding effort (the drive's gravity feed-forward, set when it is enabled),
  added to the velocity loop's torque, so that the arms stand still before the law's first
  command instead of sagging at their droop velocity (`settle`).
- Settle phase (before t = 0, `settle_s`): the robot is placed at the start configuration with
  the servos holding it and simulated until the platform has come to rest on its contacts (its
  sink into the floor and its tilt); then the wheel and joint angles and the planar pose are put
  back exactly at the start configuration, every velocity to zero, and the holding efforts
  solved again for that state: at t = 0 the robot is in static equilibrium, nothing falls.
- Integrator `implicitfast` (default): the servos' velocity feedback is integrated implicitly,
  so a stiff servo on a light link is stable at any kv; MuJoCo's default Euler is explicit in
  it and blows up when timestep kv / inertia passes 2 (the issue's kv = 1 on the 1e-3 kg links).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from pcvcc.config.schema import Config, MujocoSpec
from pcvcc.errors import ModelError
from pcvcc.model.platform import mount_rotation
from pcvcc.model.urdf import arm_model

SIDES = ("l", "r")
_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}
_CHASSIS_RGBA = (0.25, 0.27, 0.3, 1.0)
_ARM_RGBA = (0.55, 0.12, 0.1, 1.0)
_WHEEL_RGBA = (0.1, 0.1, 0.1, 1.0)


@dataclass(frozen=True)
class Scene:
    """A compiled model and where each part of q lives in it.

    Attributes:
        model: the compiled MjModel (share it; make an MjData per run).
        qpos_free: index of the chassis free joint's qpos (position 3, then quaternion 4).
        qpos_angles: qpos index of each wheel angle then each joint angle (2 + 2m), q[3:]'s order.
        dof_angles: the same joints' dof indices.
        actuators: actuator index per channel of omega (2 + 2m).
        hand_sites: site ids of the left and right hand frames.
        mount_sites: site ids of s_l and s_r.
        substeps: physics steps per control period.
    """

    model: mujoco.MjModel
    qpos_free: int
    qpos_angles: np.ndarray
    dof_angles: np.ndarray
    actuators: np.ndarray
    hand_sites: tuple[int, int]
    mount_sites: tuple[int, int]
    substeps: int

    def place(self, data: mujoco.MjData, q: np.ndarray) -> None:
        """Put the robot at configuration q (level, axle at z = 0, at rest) and recompute."""
        mujoco.mj_resetData(self.model, data)
        i = self.qpos_free
        data.qpos[i:i + 3] = (q[0], q[1], 0.0)
        data.qpos[i + 3:i + 7] = (np.cos(q[2] / 2), 0.0, 0.0, np.sin(q[2] / 2))
        data.qpos[self.qpos_angles] = q[3:]
        mujoco.mj_forward(self.model, data)

    def hold(self, data: mujoco.MjData) -> None:
        """Set every servo's holding effort to its joint's load in the state now, at rest: the
        generalised gravity force on each wheel and joint (qfrc_bias with zero velocities),
        applied for as long as `data` runs (qfrc_applied persists across steps)."""
        data.qvel[:] = 0.0
        data.qfrc_applied[:] = 0.0
        mujoco.mj_forward(self.model, data)
        data.qfrc_applied[self.dof_angles] = data.qfrc_bias[self.dof_angles]
        mujoco.mj_forward(self.model, data)

    def settle(self, data: mujoco.MjData, q: np.ndarray, settle_s: float) -> None:
        """Place the robot at q, held by its servos (`hold`), and let the platform come to rest on
        its contacts for settle_s with every command 0; then put q back exactly (the platform's
        height and tilt on the floor kept), every velocity at zero, and hold that state (module
        docstring: the settle phase)."""
        self.place(data, q)
        self.hold(data)
        data.ctrl[:] = 0.0
        n = int(round(settle_s / self.model.opt.timestep))
        if n:
            mujoco.mj_step(self.model, data, nstep=n)
        i = self.qpos_free
        yaw = self.configuration(data, q[2])[2]
        turn = np.array([np.cos((q[2] - yaw) / 2), 0.0, 0.0, np.sin((q[2] - yaw) / 2)])
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, turn, data.qpos[i + 3:i + 7].copy())   # the heading back, the tilt kept
        data.qpos[i + 3:i + 7] = quat / np.linalg.norm(quat)
        data.qpos[i:i + 2] = q[:2]
        data.qpos[self.qpos_angles] = q[3:]
        data.time = 0.0
        self.hold(data)

    def configuration(self, data: mujoco.MjData, mu_near: float) -> np.ndarray:
        """q read from the simulation: the axle midpoint's x, y and the chassis heading (the yaw
        of its X axis, the branch nearest `mu_near`), then wheel and joint angles."""
        i = self.qpos_free
        w, x, y, z = data.qpos[i + 3:i + 7]
        # the world direction of the chassis X axis, from the quaternion
        fx, fy = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z)
        yaw = float(np.arctan2(fy, fx))
        mu = yaw + 2 * np.pi * np.round((mu_near - yaw) / (2 * np.pi))
        return np.r_[data.qpos[i], data.qpos[i + 1], mu, data.qpos[self.qpos_angles]]

    def hands(self, data: mujoco.MjData) -> np.ndarray:
        """Both hand points in the world (6) [m]."""
        return np.concatenate([data.site_xpos[s] for s in self.hand_sites])

    def mounts(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """s_l and s_r in the world [m]."""
        return data.site_xpos[self.mount_sites[0]].copy(), data.site_xpos[self.mount_sites[1]].copy()


def _quat(R: np.ndarray) -> list[float]:
    """MuJoCo's (w, x, y, z) of a rotation matrix."""
    out = np.zeros(4)
    mujoco.mju_mat2Quat(out, np.ascontiguousarray(R, dtype=float).ravel())
    return list(out)


def _box_inertia(mass: float, size: tuple[float, ...]) -> list[float]:
    """Principal moments of a uniform box of full lengths `size` [kg m^2]."""
    x, y, z = size
    return [mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12]


def _check(spec: MujocoSpec, config: Config) -> None:
    """What the config's checks cannot see alone: the casters against the wheels, and the
    timestep against this config's period (another rate than the one the config was checked at)."""
    if spec.substeps(config.period) is None:
        raise ModelError(f"mujoco.timestep {spec.timestep:g} s does not divide the control period "
                         f"{config.period:g} s into whole physics steps", value=spec.timestep)
    pf = config.platform
    if spec.caster_radius > pf.r_w:
        raise ModelError(f"mujoco.caster_radius {spec.caster_radius} m is larger than the wheel radius "
                         f"r_w = {pf.r_w} m: the casters would lift the wheels", value=spec.caster_radius)


def build_spec(config: Config, spec: MujocoSpec) -> tuple[mujoco.MjSpec, int]:
    """The MjSpec of the robot (module docstring) and its physics steps per control period."""
    _check(spec, config)
    pf = config.platform
    substeps = spec.substeps(config.period)
    s = mujoco.MjSpec()
    s.modelname = f"pcvcc_{config.name}"
    s.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    s.compiler.autolimits = True
    s.compiler.degree = False   # joint ranges in rad, as the URDF's
    s.option.timestep = config.period / substeps
    s.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{spec.integrator.upper()}")
    s.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    solref = [spec.contact_timeconst, 1.0]
    s.visual.global_.offwidth, s.visual.global_.offheight = 1280, 960

    s.worldbody.add_light(pos=[0, 0, 4], dir=[0, 0, -1], diffuse=[0.8, 0.8, 0.8], castshadow=False)
    s.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                         rgb1=[0.82, 0.84, 0.86], rgb2=[0.72, 0.74, 0.76], width=512, height=512)
    s.add_material(name="grid", texrepeat=[8, 8], textures=["", "grid"])
    s.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], pos=[0, 0, -pf.r_w],
                         friction=[spec.floor_friction, 0.005, 0.0001], solref=solref, material="grid")

    chassis = s.worldbody.add_body(name="chassis")
    chassis.add_freejoint(name="chassis")
    chassis.mass = spec.chassis_mass
    chassis.ipos = list(spec.chassis_center)
    chassis.inertia = _box_inertia(spec.chassis_mass, spec.chassis_size)
    chassis.explicitinertial = True
    chassis.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[v / 2 for v in spec.chassis_size],
                     pos=list(spec.chassis_center), contype=0, conaffinity=0, rgba=_CHASSIS_RGBA)
    for k, x in enumerate(spec.caster_x):
        # priority: the caster's condim 1 (frictionless) wins over the floor's 3
        chassis.add_geom(name=f"caster{k}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[spec.caster_radius, 0, 0],
                         pos=[x, 0.0, -(pf.r_w - spec.caster_radius)], condim=1, priority=1, solref=solref,
                         rgba=_WHEEL_RGBA)

    wheel_joints = []
    r, w, mw = pf.r_w, spec.wheel_width, spec.wheel_mass
    disc = [mw * (3 * r * r + w * w) / 12, mw * r * r / 2, mw * (3 * r * r + w * w) / 12]
    for side, y in (("l", pf.a), ("r", -pf.a)):
        wheel = chassis.add_body(name=f"wheel_{side}", pos=[0.0, y, 0.0])
        wheel.mass, wheel.inertia, wheel.explicitinertial = mw, disc, True
        joint = wheel.add_joint(name=f"phi_{side}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0],
                                armature=spec.wheel_armature)
        wheel_joints.append(joint.name)
        wheel.add_geom(name=f"tyre_{side}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0], solref=solref,
                       friction=[spec.floor_friction, 0.005, 0.0001], group=3, rgba=[0, 0, 0, 0])
        wheel.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[r, w / 2, 0], quat=_quat(pin.utils.rotate("x", np.pi / 2)),
                       contype=0, conaffinity=0, rgba=_WHEEL_RGBA)
        wheel.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.6 * r, w / 2 + 0.002, 0.04 * r], contype=0,
                       conaffinity=0, rgba=[0.8, 0.8, 0.8, 1])   # a spoke, so the wheel is seen to turn

    arm_joints, efforts = [], []
    mounts = ((pf.x_l, pf.y_l, pf.z_m), (pf.x_r, -pf.y_r, pf.z_m))
    for side, arm, mount in zip(SIDES, (config.left, config.right), mounts):
        names, eff = _add_arm(chassis, side, arm, mount, spec)
        arm_joints += names
        efforts += eff

    for name in wheel_joints:
        _servo(s, name, spec.wheel_kv, spec.wheel_effort)
    for name, effort in zip(arm_joints, efforts):
        _servo(s, name, spec.joint_kv_per_effort * effort, effort)

    s.worldbody.add_camera(name="overview", pos=[-1.6, -2.6, 1.5], mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODY,
                                 targetbody="chassis")
    return s, substeps


def _servo(s: mujoco.MjSpec, joint: str, kv: float, effort: float) -> None:
    act = s.add_actuator(name=f"servo_{joint}", target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_velocity(kv=kv)
    act.forcelimited = True
    act.forcerange = [-effort, effort]
    act.ctrllimited = False


def _add_arm(chassis, side: str, arm, mount: tuple[float, float, float], spec: MujocoSpec) -> tuple[list[str], list[float]]:
    """One arm's bodies below its mount; the joint names and effort limits, base to tip."""
    chain = arm_model(arm)
    model = chain.model
    base = chassis.add_body(name=f"mount_{side}", pos=list(mount), quat=_quat(mount_rotation(arm.mount_rpy)))
    base.add_site(name=f"s_{side}", pos=[0, 0, 0], size=[0.02, 0, 0], rgba=[0.1, 0.6, 0.1, 1])
    # mount_ body is a frame only: massless bodies without joints are fused into the chassis
    bodies = {0: base}
    names, efforts = [], []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        short = jm.shortname()
        axis = _AXES.get(short) or (tuple(jm.extract().axis) if short == "JointModelRevoluteUnaligned" else None)
        if axis is None:
            raise ModelError(f"joint '{model.names[j]}' ({short}) cannot be built in MuJoCo", value=model.names[j])
        M = model.jointPlacements[j]
        body = bodies[model.parents[j]].add_body(name=f"{side}_{model.names[j]}", pos=list(M.translation),
                                                 quat=_quat(M.rotation))
        inertia = model.inertias[j]
        if inertia.mass <= 0:
            raise ModelError(f"link of joint '{model.names[j]}' in {arm.urdf} has no mass; the MuJoCo plant needs "
                             "the URDF's inertials", value=model.names[j])
        body.mass = inertia.mass
        body.ipos = list(inertia.lever)
        I = inertia.inertia
        body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        body.explicitinertial = True
        lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
        joint = body.add_joint(name=f"{side}_{model.names[j]}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis),
                               armature=spec.joint_armature)
        if np.isfinite(lo) and np.isfinite(hi):
            joint.range = [lo, hi]
            joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        effort = float(model.effortLimit[jm.idx_v])
        if not (effort > 0 and np.isfinite(effort)):
            raise ModelError(f"joint '{model.names[j]}' in {arm.urdf} has no effort limit; the MuJoCo plant's "
                             "servos need one", value=model.names[j])
        names.append(joint.name)
        efforts.append(effort)
        bodies[j] = body
    # drawn links: a capsule from each joint to its children's joints and to the hand
    frame = model.frames[chain.frame_id]
    for j in range(1, model.njoints):
        ends = [model.jointPlacements[k].translation for k in range(1, model.njoints) if model.parents[k] == j]
        if frame.parentJoint == j:
            ends.append(frame.placement.translation)
        for end in ends:
            if np.linalg.norm(end) > 1e-6:
                bodies[j].add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, *end], size=[0.035, 0, 0],
                                   contype=0, conaffinity=0, rgba=_ARM_RGBA)
    bodies[frame.parentJoint].add_site(name=f"hand_{side}", pos=list(frame.placement.translation),
                                       quat=_quat(frame.placement.rotation), size=[0.025, 0, 0],
                                       rgba=[0.1, 0.3, 0.9, 1])
    return names, efforts


def build_scene(config: Config, spec: MujocoSpec) -> Scene:
    """Compile the robot's model (module docstring).

    Raises:
        ModelError: an arm without inertials or effort limits, a joint MuJoCo cannot build, a
            caster larger than the wheels, or MuJoCo's compiler refusing the model.
    """
    s, substeps = build_spec(config, spec)
    try:
        model = s.compile()
    except ValueError as exc:
        raise ModelError(f"MuJoCo cannot compile the robot's model: {exc}") from exc
    jid = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
    joints = ["phi_l", "phi_r"] + [model.joint(k).name for k in range(model.njnt)
                                   if model.joint(k).name.startswith(("l_", "r_"))]
    joints = joints[:2] + [n for n in joints[2:] if n.startswith("l_")] + [n for n in joints[2:] if n.startswith("r_")]
    ids = [jid(n) for n in joints]
    acts = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo_{n}") for n in joints]
    site = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)  # noqa: E731
    return Scene(model=model, qpos_free=int(model.jnt_qposadr[jid("chassis")]),
                 qpos_angles=np.array([model.jnt_qposadr[i] for i in ids]),
                 dof_angles=np.array([model.jnt_dofadr[i] for i in ids]), actuators=np.array(acts),
                 hand_sites=(site("hand_l"), site("hand_r")), mount_sites=(site("s_l"), site("s_r")),
                 substeps=substeps)
