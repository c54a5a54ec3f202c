"""Beyond the eight laws through Python: ConstrainedController, MetricLaw and TaskStack give the Rust results
(the law itself while no limit is active, torques within the limits, the metric law's paper laws, strict
priorities) on the default arm and the Panda, and every bad input is an error naming it."""

import numpy as np
import pytest

import taskspace as ts

DT = 0.002


@pytest.fixture(scope="module", params=["default", "panda"])
def robot(request):
    return ts.Robot.default_arm() if request.param == "default" else ts.Robot.bundled("panda")


def gains_for(robot):
    return {"q_rest": [float(x) for x in robot.rest]}


def states(robot, count, seed=7, spread=0.3):
    """`count` states about the rest posture (within the joint limits), with velocities and a target 5 cm off."""
    rng = np.random.default_rng(seed)
    model = robot.model
    lo, hi = model.lower_limits + 0.1, model.upper_limits - 0.1
    for _ in range(count):
        q = np.clip(robot.rest + rng.uniform(-spread, spread, model.nv), lo, hi)
        v = rng.uniform(-0.5, 0.5, model.nv)
        x = ts.frame_placement(model, q, robot.task_frame)[:3, 3]
        yield q, v, x + rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.1, 0.1, 3), rng.uniform(-0.5, 0.5, 3)


def relative(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-12)


# --------------------------------------------------------------------------------------------------------------
# ConstrainedController


@pytest.mark.parametrize("law", ["acc1", "acc2", "khatib", "dyn2"])
def test_constrained_is_the_law_while_no_limit_is_active(robot, law):
    model, frame, g = robot.model, robot.task_frame, gains_for(robot)
    plain = ts.Controller(law, model, frame, gains=g)
    limited = ts.ConstrainedController(law, model, frame, gains=g)  # the URDF limits, braking 20 rad/s²
    assert limited.law == law and limited.nv == model.nv and limited.task_dim == 3
    for q, v, x_d, xd_d, xdd_d in states(robot, 5):
        want = plain.step(q, v, x_d, xd_d, xdd_d, DT)
        got = limited.step(q, v, x_d, xd_d, xdd_d, DT)
        assert not limited.was_constrained
        np.testing.assert_array_equal(got, want)  # the law's own torque, returned unchanged
        np.testing.assert_array_equal(limited.task_error, plain.task_error)
    lo, hi = limited.acceleration_bounds
    assert lo.shape == hi.shape == (model.nv,) and np.all(lo < hi)
    np.testing.assert_array_equal(limited.limits["torque"], model.effort_limits)
    np.testing.assert_array_equal(limited.limits["braking"], 20.0)


@pytest.mark.parametrize("law", ["acc1", "khatib"])
def test_constrained_command_respects_the_torque_limits(robot, law):
    model, frame = robot.model, robot.task_frame
    q, v = robot.rest, np.zeros(model.nv)
    x = ts.frame_placement(model, q, frame)[:3, 3]
    target = x + np.array([0.3, -0.2, 0.2])  # far: the law's torque is large
    plain = ts.Controller(law, model, frame, gains=gains_for(robot)).step(q, v, target, np.zeros(3), np.zeros(3), DT)
    torque = np.abs(ts.gravity(model, q)) + 0.2 * np.abs(plain - ts.gravity(model, q)) + 0.1
    c = ts.ConstrainedController(law, model, frame, gains=gains_for(robot), torque=torque)
    tau = c.step(q, v, target, np.zeros(3), np.zeros(3), DT)
    assert c.was_constrained
    assert np.all(np.abs(tau) <= torque * (1 + 1e-9)), (tau, torque)
    assert np.any(np.abs(tau) > 0.99 * torque)  # some limit binds
    # it still pulls towards the target: the hand's acceleration points at it
    a = ts.aba(model, q, v, tau)
    j = ts.frame_jacobian(model, q, frame)[:3]
    assert (j @ a) @ (target - x) > 0
    # the same limits as a dict
    d = ts.ConstrainedController(law, model, frame, gains=gains_for(robot), limits={"torque": torque})
    np.testing.assert_array_equal(d.step(q, v, target, np.zeros(3), np.zeros(3), DT), tau)


def test_conflicting_limits_raise_naming_the_problem_never_a_torque():
    robot = ts.Robot.default_arm()
    model = robot.model
    c = ts.ConstrainedController("acc1", model, "hand", braking=5.0)
    q, v = robot.rest.copy(), np.zeros(model.nv)
    q[3] = model.upper_limits[3] + 0.05  # past the limit, moving out at the velocity limit
    v[3] = model.velocity_limits[3]
    x = ts.frame_placement(model, q, "hand")[:3, 3]
    with pytest.raises(ts.TaskspaceError, match=r"ConstrainedController.step: no command respects the limits.*joint 3"):
        c.step(q, v, x, np.zeros(3), np.zeros(3), DT)
    weak = ts.ConstrainedController("khatib", model, "hand", braking=5.0, torque=np.full(model.nv, 1e-3))
    q = robot.rest
    g = ts.gravity(model, q)
    v = -np.sign(g) * 0.9999 * model.velocity_limits
    x = ts.frame_placement(model, q, "hand")[:3, 3]
    with pytest.raises(ts.TaskspaceError, match="no command respects the limits: .*Infeasible"):
        weak.step(q, v, x, np.zeros(3), np.zeros(3), DT)


def test_bad_limits_are_named(robot):
    model, frame, n = robot.model, robot.task_frame, robot.model.nv
    make = lambda **kw: ts.ConstrainedController("acc1", model, frame, **kw)  # noqa: E731
    with pytest.raises(ValueError, match=rf"ConstrainedController: torque must have shape \({n},\), got shape \(3,\)"):
        make(torque=np.ones(3))
    with pytest.raises(ts.TaskspaceError, match=r"invalid limit limits.velocity\[2\] = 0: must be > 0"):
        make(velocity=np.where(np.arange(n) == 2, 0.0, 1.0))
    with pytest.raises(ts.TaskspaceError, match=r"invalid limit limits.lower\[0\]"):
        make(lower=np.ones(n), upper=np.zeros(n))
    with pytest.raises(ts.TaskspaceError, match="limits has an unknown key 'effort' .keys: torque, velocity"):
        make(limits={"effort": np.ones(n)})
    with pytest.raises(ts.TaskspaceError, match=rf"limits\['torque'\] must have {n} numbers, got 2"):
        make(limits={"torque": [1.0, 2.0]})
    with pytest.raises(ts.TaskspaceError, match="as a dict .limits=. or as keyword arrays"):
        make(limits={"torque": np.ones(n)}, velocity=np.ones(n))
    with pytest.raises(ts.TaskspaceError, match="unknown control law .pid."):
        ts.ConstrainedController("pid", model, frame)
    with pytest.raises(ts.TaskspaceError, match="hnad"):
        ts.ConstrainedController("acc1", model, "hnad")
    c = make()
    with pytest.raises(ValueError, match=rf"ConstrainedController.step: q must have shape \({n},\)"):
        c.step(np.zeros(3), np.zeros(n), np.zeros(3), np.zeros(3), np.zeros(3), DT)


# --------------------------------------------------------------------------------------------------------------
# MetricLaw

#: Which metric and nominal command is which paper law (crates/controllers/tests/stack.rs).
PAPER = [
    ("inverse_inertia", "torque", "khatib"),
    ("inverse_inertia", "compensated_torque", "dyn1"),
    ("inverse_inertia", "compensated_acceleration", "dyn2"),
    ("inverse_inertia_squared", "compensated_acceleration", "acc1"),
]


@pytest.mark.parametrize("metric,nominal,law", PAPER)
def test_metric_law_is_the_paper_law_it_contains(robot, metric, nominal, law):
    model, frame, g = robot.model, robot.task_frame, gains_for(robot)
    ml = ts.MetricLaw(metric, model, frame, nominal=nominal, gains=g)
    assert ml.metric == metric and ml.nominal == nominal and ml.nv == model.nv and ml.gains["q_rest"] == g["q_rest"]
    c = ts.Controller(law, model, frame, gains=g)
    worst = 0.0
    for q, v, x_d, xd_d, xdd_d in states(robot, 6):
        got = ml.step(q, v, x_d, xd_d, xdd_d, DT)
        want = c.step(q, v, x_d, xd_d, xdd_d, DT)
        worst = max(worst, relative(got, want))
    assert worst < 1e-10, f"{metric}/{nominal} vs {law}: {worst:.1e}"


def test_metric_law_is_gauss_principle_for_the_identity_metric(robot):
    """W = I: u = u1 + K (Kᵀ K)⁻¹ (b - Kᵀ (u1 - C - g)), K = M⁻¹ Jᵀ (no paper law; the closed form)."""
    model, frame, g = robot.model, robot.task_frame, gains_for(robot)
    ml = ts.MetricLaw("identity", model, frame, nominal="compensated_torque", gains=g)
    gains = ml.gains
    for q, v, x_d, xd_d, xdd_d in states(robot, 3):
        tau = ml.step(q, v, x_d, xd_d, xdd_d, DT)
        # the task constraint holds: J q̈ + J̇ q̇ = ẍ_r
        j = ts.frame_jacobian(model, q, frame)[:3]
        x = ts.frame_placement(model, q, frame)[:3, 3]
        jdot_v = ts.frame_classical_acceleration(model, q, v, frame)[:3]
        xdd_r = xdd_d + gains["kd"] * (xd_d - j @ v) + gains["kp"] * (x_d - x)
        np.testing.assert_allclose(j @ ts.aba(model, q, v, tau) + jdot_v, xdd_r, rtol=1e-9, atol=1e-9)


def test_bad_metric_law_arguments_are_named(robot):
    model, frame = robot.model, robot.task_frame
    with pytest.raises(ts.TaskspaceError, match="MetricLaw: unknown metric 'kinetic' .one of: inverse_inertia, "):
        ts.MetricLaw("kinetic", model, frame)
    with pytest.raises(ts.TaskspaceError, match="MetricLaw: unknown nominal 'zero' .one of: torque, compensated_torque"):
        ts.MetricLaw("identity", model, frame, nominal="zero")
    with pytest.raises(ts.TaskspaceError, match="hnad"):
        ts.MetricLaw("identity", model, "hnad")
    with pytest.raises(ts.TaskspaceError, match="gains"):
        ts.MetricLaw("identity", model, frame, gains={"kpp": 1.0})
    ml = ts.MetricLaw("identity", model, frame, pose=True)
    assert ml.task_dim == 6
    n = model.nv
    with pytest.raises(ValueError, match=r"MetricLaw.step: x_d must have shape \(7,\), got shape \(3,\)"):
        ml.step(np.zeros(n), np.zeros(n), np.zeros(3), np.zeros(6), np.zeros(6), DT)


# --------------------------------------------------------------------------------------------------------------
# TaskStack


def test_one_task_stack_with_the_paper_posture_is_acc1_and_dyn2(robot):
    """The Rust special cases: [frame task, paper posture] is law 4 at acceleration level, law 8 at torque level."""
    model, frame, g = robot.model, robot.task_frame, gains_for(robot)
    tasks = [{"kind": "position", "frame": frame}, {"kind": "posture", "q": robot.rest}]
    for level, law in [("acceleration", "acc1"), ("torque", "dyn2")]:
        stack = ts.TaskStack(model, tasks, level=level)
        c = ts.Controller(law, model, frame, gains=g)
        for q, v, x_d, xd_d, xdd_d in states(robot, 4):
            tau = stack.step(q, v, [(x_d, xd_d, xdd_d), None])
            assert relative(tau, c.step(q, v, x_d, xd_d, xdd_d, DT)) < 1e-10, level
            np.testing.assert_allclose(ts.rnea(model, q, v, stack.acceleration), tau, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("level", ["acceleration", "torque"])
def test_lower_tasks_do_not_move_the_higher_ones(robot, level):
    """Adding the orientation and the posture tasks changes q̈ only in the hand position's null space
    (J_1 Δq̈ = 0), and adding the posture task only in that of position and orientation."""
    model, frame = robot.model, robot.task_frame
    position = {"kind": "position", "frame": frame}
    orientation = {"kind": "orientation", "frame": frame}
    posture = {"kind": "posture", "q": robot.rest, "kp": 25.0, "kd": 10.0}
    stacks = [ts.TaskStack(model, tasks, level=level) for tasks in ([position], [position, orientation], [position, orientation, posture])]
    worst = [0.0, 0.0]
    for q, v, x_d, xd_d, xdd_d in states(robot, 5, spread=0.5):
        quat = np.array([1.0, 0.0, 0.0, 0.0])  # an orientation the hand is far from: task 2 must give way
        refs = [(x_d, xd_d, xdd_d), quat, None]
        acc = []
        for s in stacks:
            s.step(q, v, refs[: len(s.task_dims)])
            acc.append(s.acceleration)
        j = ts.frame_jacobian(model, q, frame)
        jp, jo = j[:3], j[3:]
        scale = np.linalg.norm(acc[2] - acc[0])
        assert scale > 1e-3  # the lower tasks do move the arm
        worst[0] = max(worst[0], np.linalg.norm(jp @ (acc[2] - acc[0])) / scale)
        worst[1] = max(worst[1], np.linalg.norm(j @ (acc[2] - acc[1])) / np.linalg.norm(acc[2] - acc[1]))
        assert np.linalg.norm(jo @ (acc[1] - acc[0])) > 1e-3  # the orientation task acts
    assert worst[0] < 1e-9 and worst[1] < 1e-9, worst
    res = stacks[2].resolutions
    assert [r["rank"] for r in res] == [3, 3, model.nv - 6] and res[2]["freedom_left"] == 0
    errors = stacks[2].task_errors
    assert [e.shape for e in errors] == [(3,), (3,), (model.nv,)]
    assert stacks[2].level == level and stacks[2].task_dims == [3, 3, model.nv]


def test_user_task_and_preference(robot):
    """A user task given the hand's own kinematics is the position task; the preference fills the null space."""
    model, frame = robot.model, robot.task_frame
    q, v, x_d, xd_d, xdd_d = next(states(robot, 1))
    gains = ts.default_gains()
    x = ts.frame_placement(model, q, frame)[:3, 3]
    j = ts.frame_jacobian(model, q, frame)[:3]
    jdot_v = ts.frame_classical_acceleration(model, q, v, frame)[:3]
    xdd_r = xdd_d + gains["kd"] * (xd_d - j @ v) + gains["kp"] * (x_d - x)
    pref = np.linspace(-1.0, 1.0, model.nv)
    user = ts.TaskStack(model, [{"kind": "user", "dim": 3}])
    position = ts.TaskStack(model, [{"kind": "position", "frame": frame}])
    a = user.step(q, v, [(j, jdot_v, xdd_r)], preference=pref)
    b = position.step(q, v, [(x_d, xd_d, xdd_d)], preference=pref)
    assert relative(a, b) < 1e-9
    np.testing.assert_allclose(j @ user.acceleration + jdot_v, xdd_r, rtol=1e-9, atol=1e-9)
    null = np.eye(model.nv) - np.linalg.pinv(j) @ j
    np.testing.assert_allclose(null @ user.acceleration, null @ pref, atol=1e-9)
    assert user.tasks == [{"kind": "user", "dim": 3}]
    assert position.tasks[0]["kp"] == gains["kp"] and position.tasks[0]["offset"] == [0.0, 0.0, 0.0]


def test_bad_stacks_and_references_are_named(robot):
    model, frame, n = robot.model, robot.task_frame, robot.model.nv
    err = ts.TaskspaceError
    with pytest.raises(err, match="TaskStack: a task stack needs at least one task"):
        ts.TaskStack(model, [])
    with pytest.raises(err, match=r"TaskStack: stack task 0 \(position\):.*hnad"):
        ts.TaskStack(model, [{"kind": "position", "frame": "hnad"}])
    with pytest.raises(err, match=r"tasks\[1\] has an unknown kind 'postur' \(kinds: position, pose, orientation, posture, user\)"):
        ts.TaskStack(model, [{"kind": "position", "frame": frame}, {"kind": "postur"}])
    with pytest.raises(err, match=r"tasks\[0\] \(a position task\) has an unknown key 'frmae'"):
        ts.TaskStack(model, [{"kind": "position", "frmae": frame}])
    with pytest.raises(err, match=r"tasks\[0\] \(a pose task\) has no 'frame'"):
        ts.TaskStack(model, [{"kind": "pose"}])
    with pytest.raises(err, match=r"tasks\[0\] has no 'kind'"):
        ts.TaskStack(model, [{"frame": frame}])
    with pytest.raises(err, match=r"tasks\[0\]\['q'\] must have %d numbers, got 3" % n):
        ts.TaskStack(model, [{"kind": "posture", "q": [0.0, 0.0, 0.0]}])
    with pytest.raises(err, match=r"stack task 0 \(orientation\): invalid gain kp = -1"):
        ts.TaskStack(model, [{"kind": "orientation", "frame": frame, "kp": -1.0}])
    with pytest.raises(err, match="unknown level 'velocity' .one of: acceleration, torque."):
        ts.TaskStack(model, [{"kind": "position", "frame": frame}], level="velocity")
    with pytest.raises(err, match="tasks must be a list of dicts"):
        ts.TaskStack(model, {"kind": "position", "frame": frame})
    with pytest.raises(err, match="regularization"):
        ts.TaskStack(model, [{"kind": "position", "frame": frame}], regularization={"dls_sgima": 1.0})
    stack = ts.TaskStack(model, [{"kind": "pose", "frame": frame}, {"kind": "posture"}, {"kind": "user", "dim": 2}])
    q, z = robot.rest, np.zeros(n)
    pose = np.array([0.5, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0])
    user = (np.zeros((2, n)), np.zeros(2), np.zeros(2))
    assert stack.step(q, z, [pose, q, user]).shape == (n,)
    with pytest.raises(err, match=r"references has 2 entries, the stack has 3 tasks \(pose, posture, user\)"):
        stack.step(q, z, [pose, q])
    with pytest.raises(ValueError, match=r"references\[0\] \(x_d of task 0, pose\) must have shape \(7,\), got shape \(3,\)"):
        stack.step(q, z, [pose[:3], q, user])
    with pytest.raises(ValueError, match=r"references\[0\]\[1\] \(xdot_d of task 0, pose\) must have shape \(6,\)"):
        stack.step(q, z, [(pose, np.zeros(3), np.zeros(6)), q, user])
    with pytest.raises(err, match=r"references\[1\] is None, but task 1 \(posture\) has no default target"):
        stack.step(q, z, [pose, None, user])
    with pytest.raises(ValueError, match=rf"references\[2\]\[0\] \(J of task 2, user\) must have shape \(2, {n}\)"):
        stack.step(q, z, [pose, q, (np.zeros((3, n)), np.zeros(2), np.zeros(2))])
    with pytest.raises(err, match=r"references\[2\] \(task 2, user\) must be a tuple \(J"):
        stack.step(q, z, [pose, q, np.zeros(2)])
    with pytest.raises(ValueError, match=rf"TaskStack.step: preference must have shape \({n},\)"):
        stack.step(q, z, [pose, q, user], preference=np.zeros(2))
    with pytest.raises(err, match="not finite"):
        stack.step(np.full(n, np.nan), z, [pose, q, user])


def test_the_priorities_example_runs_and_shows_the_priorities():
    """examples/python/stack_priorities.py on a short figure-8: the orientation task below the position does not
    disturb it (same error to a fraction of a millimetre), holds the orientation, and the posture gives way."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[3] / "examples" / "python" / "stack_priorities.py"
    spec = importlib.util.spec_from_file_location("stack_priorities", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    results = example.main(["--period", "2"])
    free, held = results["position"], results["position > orientation"]
    assert held["position"][0] < 1e-3 and abs(held["position"][0] - free["position"][0]) < 2e-4
    assert held["orientation"][0] < 0.25 * free["orientation"][0]
    assert held["posture"][0] > free["posture"][0]
