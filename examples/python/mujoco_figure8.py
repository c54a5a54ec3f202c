"""Drive a MuJoCo simulation of a bundled arm with any of the eight laws on taskspace's figure-8.

    python examples/python/mujoco_figure8.py --law khatib                  # the default arm, 4 s per cycle
    python examples/python/mujoco_figure8.py --law dyn2 --robot panda --period 2 --geometry
    python examples/python/mujoco_figure8.py --law khatib --mujoco-dynamics   # M and bias forces from MuJoCo

MuJoCo (``pip install mujoco``) compiles the robot's URDF; the law runs with taskspace's own model of the robot
(exact here: the same URDF). Every control period the state is read from ``MjData`` (``qpos``, ``qvel``), the law's
torque, clipped at the URDF effort limits as taskspace's plant clips it, is written to ``qfrc_applied``, and MuJoCo
steps; the reference is taskspace's figure-8 for the robot, and the error is the task point's distance from it over
the trajectory's measurement window, as in ``taskspace.simulate``. The printed line compares it with the native
plant's error for the same law under the ``ideal`` condition, whose settings the MuJoCo model copies: the control
rate (500 Hz), the integration step (0.5 ms) and the integrator (RK4), no friction, no contact.

How the URDF becomes a MuJoCo model (:func:`mujoco_model`): meshes, collision bodies, materials and any
``<dynamics>`` (MuJoCo would turn damping and friction into ``dof_damping`` and ``frictionloss``) are removed; with
``--geometry`` the boxes, cylinders and spheres of the visual and collision elements stay (for a viewer; contact is
off, so they change nothing). The compiler keeps the
URDF inertias as written (``balanceinertia="false"``, and ``inertiafromgeom="false"``: shapes add no mass) and the
links on fixed joints as bodies of their own (``fusestatic="false"``), joint limits are off (the figure-8 stays
inside them).

The checks it makes before running (:func:`check_conventions`), each a clear error if it fails:
- joint order: MuJoCo's hinge joints and taskspace's joints are matched **by name**, and every state and torque
  goes through that permutation (MuJoCo orders joints by its body tree, taskspace by the URDF's depth-first order;
  for the bundled arms they coincide, for others they need not);
- the joint kinds: every joint is a 1-DOF hinge or slide (``nq == nv``), no free joint;
- the conventions: at a random state, MuJoCo's ``mj_fullM`` equals taskspace's ``crba``, its ``qfrc_bias`` equals
  ``nle`` (same gravity, same inertias, same axes), and the task frame's position equals the body position MuJoCo
  computes, to 1e-9 relative.
"""

from __future__ import annotations

import argparse
import sys
import xml.etree.ElementTree as ET

import numpy as np

import taskspace as ts

#: The MuJoCo compiler settings (see the module documentation).
COMPILER = {"angle": "radian", "autolimits": "true", "fusestatic": "false", "balanceinertia": "false", "inertiafromgeom": "false"}
#: The primitive shapes kept by ``--geometry`` (meshes need files the bundled URDFs do not all ship).
PRIMITIVES = ("box", "cylinder", "sphere")


def mujoco_urdf(robot: ts.Robot, step: float, geometry: bool) -> str:
    """The robot's URDF with what MuJoCo should not see removed and the compiler and option settings added."""
    root = ET.fromstring(robot.description(include_urdf=True)["urdf_text"])
    for link in root.findall("link"):
        for tag in ("collision", "visual"):
            for element in link.findall(tag):
                shape = element.find("geometry")
                keep = geometry and shape is not None and any(shape.find(p) is not None for p in PRIMITIVES)
                if keep:
                    for material in element.findall("material"):
                        element.remove(material)
                else:
                    link.remove(element)
    for tag in ("material", "transmission", "gazebo", "ros2_control", "mujoco"):
        for element in root.findall(tag):
            root.remove(element)
    for joint in root.findall("joint"):
        for element in joint.findall("dynamics") + joint.findall("mimic"):
            joint.remove(element)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", {**COMPILER, "discardvisual": "false" if geometry else "true"})
    option = ET.SubElement(mj, "option", {"timestep": repr(step), "integrator": "RK4", "gravity": "0 0 -9.81"})
    ET.SubElement(option, "flag", {"contact": "disable", "limit": "disable"})
    return ET.tostring(root, encoding="unicode")


def mujoco_model(robot: ts.Robot, step: float, geometry: bool = False):
    """The compiled ``MjModel`` of the robot (see :func:`mujoco_urdf`)."""
    import mujoco

    return mujoco.MjModel.from_xml_string(mujoco_urdf(robot, step, geometry))


def joint_order(model, robot: ts.Robot) -> np.ndarray:
    """``order[i]``: the MuJoCo dof of taskspace's joint ``i``, matched by name; an error names what differs."""
    import mujoco

    names = robot.model.joint_names
    if model.nq != model.nv or model.nv != len(names):
        raise ValueError(f"MuJoCo compiled nq={model.nq}, nv={model.nv} for the {len(names)} joints of {robot.name}")
    kinds = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    mj_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    for j, name in enumerate(mj_names):
        if int(model.jnt_type[j]) not in kinds:
            raise ValueError(f"MuJoCo joint {name!r} is not a hinge or a slide (type {model.jnt_type[j]})")
    missing = sorted(set(names) - set(mj_names))
    if missing or len(mj_names) != len(names):
        raise ValueError(f"joints differ: taskspace {names}, MuJoCo {mj_names} (missing in MuJoCo: {missing})")
    return np.array([model.jnt_dofadr[mj_names.index(name)] for name in names])


def check_conventions(model, robot: ts.Robot, order: np.ndarray, seed: int = 3) -> float:
    """``mj_fullM`` = ``crba``, ``qfrc_bias`` = ``nle`` and the task body's position = taskspace's at a random state
    (taskspace's joint order); returns the largest relative difference, raising if it exceeds 1e-9."""
    import mujoco

    rng = np.random.default_rng(seed)
    ts_model = robot.model
    lo = np.where(np.isfinite(ts_model.lower_limits), ts_model.lower_limits, -np.pi)
    hi = np.where(np.isfinite(ts_model.upper_limits), ts_model.upper_limits, np.pi)
    q, v = rng.uniform(lo, hi), rng.uniform(-1.0, 1.0, ts_model.nv)
    data = mujoco.MjData(model)
    data.qpos[order], data.qvel[order] = q, v
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    # URDF links are MuJoCo bodies of the same name (fusestatic="false"), and taskspace's frames are the links.
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.task_frame)
    pairs = {
        "M (mj_fullM vs crba)": (full[np.ix_(order, order)], ts.crba(ts_model, q)),
        "bias (qfrc_bias vs nle)": (data.qfrc_bias[order], ts.nle(ts_model, q, v)),
    }
    if body < 0:
        raise ValueError(f"MuJoCo has no body named {robot.task_frame!r}, the task frame's link")
    pairs["task frame position (xpos vs frame_placement)"] = (data.xpos[body], ts.frame_placement(ts_model, q, robot.task_frame)[:3, 3])
    worst = 0.0
    for what, (got, want) in pairs.items():
        err = float(np.max(np.abs(got - want)) / (1.0 + np.max(np.abs(want))))
        if not err <= 1e-9:
            raise ValueError(f"MuJoCo and taskspace disagree on {what}: relative difference {err:.2e} at q = {q.tolist()}")
        worst = max(worst, err)
    return worst


def mujoco_terms(model, data, robot: ts.Robot, order: np.ndarray, q: np.ndarray, v: np.ndarray) -> dict:
    """The law's dynamics terms from MuJoCo at the current state (``mj_fullM`` and ``qfrc_bias``, in taskspace's
    joint order), with the task kinematics (``x``, ``J``, ``J̇ q̇``, ``J̇``) of taskspace's model."""
    import mujoco

    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    m, frame, offset = robot.model, robot.task_frame, robot.task_offset
    x = ts.frame_placement(m, q, frame) @ np.append(offset, 1.0)
    return {
        "mass_matrix": full[np.ix_(order, order)],
        "bias": data.qfrc_bias[order].copy(),
        "x": x[:3],
        "jacobian": ts.point_jacobian(m, q, frame, offset),
        "jdot_qdot": ts.point_classical_acceleration(m, q, v, frame, offset),
        "jdot": ts.point_jacobian_time_variation(m, q, v, frame, offset),
    }


def run(law: str, robot: ts.Robot, period: float, geometry: bool = False, condition: str = "ideal", mujoco_dynamics: bool = False) -> dict:
    """The law on the figure-8 in MuJoCo, with the control and integration settings of ``condition``'s native plant.
    With ``mujoco_dynamics`` the law takes ``M`` and the bias forces from MuJoCo every step (``Controller.step``'s
    ``terms``) instead of computing them with its own model. Returns the RMS and the largest task error (m) over
    the measurement window, and the check's residual."""
    import mujoco

    plant = ts.Plant(condition, robot=robot)
    if plant.condition["plant"]["integrator"] != "rk4" or plant.condition["controller_model"]["kind"] != "exact":
        raise ValueError(f"condition {condition!r}: this example models an RK4 plant with an exact controller model")
    dt, step = plant.control_period, plant.step_size
    substeps = round(dt / step)
    model = mujoco_model(robot, step, geometry)
    order = joint_order(model, robot)
    residual = check_conventions(model, robot, order)
    data = mujoco.MjData(model)
    data.qpos[order] = robot.rest
    mujoco.mj_forward(model, data)

    trajectory = ts.Trajectory.for_robot(robot, ts.figure8(period))
    controller = ts.Controller(law, robot.model, robot.task_frame, gains=ts.default_gains(robot), offset=robot.task_offset)
    effort = robot.model.effort_limits
    start, end = trajectory.measurement_window
    errors = []
    for k in range(round(trajectory.duration / dt)):
        t = k * dt
        q, v = data.qpos[order].copy(), data.qvel[order].copy()
        x_d, xdot_d, xddot_d = trajectory.sample(t)
        x = ts.frame_placement(robot.model, q, robot.task_frame) @ np.append(robot.task_offset, 1.0)
        if start <= t <= end:
            errors.append(np.linalg.norm(x_d - x[:3]))
        terms = mujoco_terms(model, data, robot, order, q, v) if mujoco_dynamics else None
        tau = np.clip(controller.step(q, v, x_d, xdot_d, xddot_d, dt, terms=terms), -effort, effort)
        data.qfrc_applied[order] = tau
        for _ in range(substeps):
            mujoco.mj_step(model, data)
        if not np.all(np.isfinite(data.qpos)):
            raise RuntimeError(f"{law}: the MuJoCo state diverged at t = {t:.3f} s")
    errors = np.array(errors)
    return {
        "law": controller.law,
        "rms_error": float(np.sqrt(np.mean(errors**2))),
        "max_error": float(errors.max()),
        "check_residual": residual,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--law", default="khatib", help="one of the eight laws (name or paper number)")
    parser.add_argument("--robot", default="sarcos", choices=ts.Robot.bundled_names())
    parser.add_argument("--period", type=float, default=4.0, help="seconds per figure-8 cycle")
    parser.add_argument("--geometry", action="store_true", help="keep the URDF's boxes, cylinders and spheres")
    parser.add_argument("--mujoco-dynamics", action="store_true", help="the law takes M and the bias forces from MuJoCo (not law 1)")
    args = parser.parse_args(argv)
    robot = ts.Robot.bundled(args.robot)
    mj = run(args.law, robot, args.period, args.geometry, mujoco_dynamics=args.mujoco_dynamics)
    law = mj["law"]
    native = ts.simulate(law, robot=robot, condition="ideal", period=args.period).metrics
    print(
        f"{law} on {robot.name}, {args.period:g} s per cycle: RMS error {1e3 * mj['rms_error']:.4f} mm in MuJoCo, "
        f"{1e3 * native.rms_error:.4f} mm on taskspace's native plant (conventions checked to {mj['check_residual']:.1e})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
