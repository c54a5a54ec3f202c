"""Strict task priorities on the simulated arm: the hand's position on the figure-8, over an orientation of the
hand, over a rest posture (``ts.TaskStack``, run against ``ts.Plant``).

    python examples/python/stack_priorities.py                          # the default arm, ideal condition
    python examples/python/stack_priorities.py --robot panda --level acceleration --tilt 30

The orientation target is the hand's rest orientation tilted by ``--tilt`` degrees about the world x axis, and the
posture task pulls every joint to the rest posture. With 7 joints, position (3) and orientation (3) leave one
direction to the posture. The run is made twice, position > posture and position > orientation > posture: the
position's error is the same in both (the task below it does not disturb it), the orientation, free in the
first run, is held in the second, and the posture gives way (its error grows: it keeps only what the tasks above
it leave). Printed: each task's RMS and largest error over the run.
"""

import argparse

import numpy as np

import taskspace as ts


def quaternion(r: np.ndarray) -> np.ndarray:
    """The unit quaternion ``[w, x, y, z]`` of the rotation matrix ``r``."""
    w = np.sqrt(max(0.0, 1.0 + np.trace(r))) / 2.0
    x = np.copysign(np.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2.0, r[2, 1] - r[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2.0, r[0, 2] - r[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2.0, r[1, 0] - r[0, 1])
    return np.array([w, x, y, z])


def rotation_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def run(plant: ts.Plant, order: list, level: str, tilt: float, period: float) -> dict:
    """One run of the stack with the tasks in `order` (names: position, orientation) over the posture; the errors of
    each task (also of the orientation when it is not one of the tasks)."""
    robot, model = plant.robot, plant.controller_model
    frame = robot.task_frame
    plant.reset()
    rest_rotation = ts.frame_placement(model, robot.rest, frame)[:3, :3]
    target_rotation = rotation_x(np.radians(tilt)) @ rest_rotation
    target = quaternion(target_rotation)
    tasks = {
        "position": {"kind": "position", "frame": frame, "offset": robot.task_offset},
        "orientation": {"kind": "orientation", "frame": frame},
    }
    stack = ts.TaskStack(model, [tasks[name] for name in order] + [{"kind": "posture", "q": robot.rest}], level=level)
    reference = ts.Trajectory.for_robot(robot, ts.figure8(period))
    errors = {"position": [], "orientation": [], "posture": []}
    for _ in range(round(reference.duration / plant.control_period) + 1):
        q, v = plant.measure()
        x_d, xd_d, xdd_d = reference.sample(plant.time)
        references = {"position": (x_d, xd_d, xdd_d), "orientation": target}  # (x_d, xdot_d, xddot_d), or x_d
        tau = stack.step(q, v, [references[name] for name in order] + [None])
        plant.advance(tau)
        # the true errors after the step: position (m), orientation angle (rad), posture (rad, the joints' norm)
        rotation = ts.frame_placement(model, plant.q, frame)[:3, :3]
        cos = (np.trace(target_rotation.T @ rotation) - 1.0) / 2.0
        errors["position"].append(np.linalg.norm(x_d - plant.x))
        errors["orientation"].append(np.arccos(np.clip(cos, -1.0, 1.0)))
        errors["posture"].append(np.linalg.norm(robot.rest - plant.q))
    return {name: (np.sqrt(np.mean(np.square(e))), np.max(e)) for name, e in errors.items()}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robot", default=None, help="a bundled robot (sarcos, panda, iiwa); default: the default arm")
    parser.add_argument("--condition", default="ideal", help="the plant's condition (default: ideal)")
    parser.add_argument("--level", default="torque", choices=["acceleration", "torque"])
    parser.add_argument("--tilt", type=float, default=20.0, help="the orientation target's tilt from rest (deg)")
    parser.add_argument("--period", type=float, default=4.0, help="the figure-8's period (s)")
    args = parser.parse_args(argv)
    robot = ts.Robot.bundled(args.robot) if args.robot else None
    plant = ts.Plant(args.condition, robot=robot, seed=1)
    print(f"{plant.robot.name}, {args.condition}, {args.level} level, orientation target tilted {args.tilt:g} deg")
    print(f"{'priorities':34} {'position mm (RMS/max)':>22} {'orientation deg':>16} {'posture rad':>12}")
    results = {}
    for order in (["position"], ["position", "orientation"]):
        e = run(plant, order, args.level, args.tilt, args.period)
        results[" > ".join(order)] = e
        p, o, r = e["position"], e["orientation"], e["posture"]
        print(
            f"{' > '.join(order + ['posture']):34} {1e3 * p[0]:10.2f} / {1e3 * p[1]:7.2f} "
            f"{np.degrees(o[0]):7.2f} / {np.degrees(o[1]):6.2f} {r[0]:5.3f} / {r[1]:5.3f}"
        )
    return results


if __name__ == "__main__":
    main()
