"""taskspace.inertia: the rigid bodies identified from logs of simulated arms whose true URDF has other inertias than
the nominal one the pipeline is given (it is not told the truth), checked against the truth's M(q) and torques on
the default arm, the Panda and the iiwa; the identified bodies written back into a URDF that loads as the same
model; a log that excites too little leaves the inertias undetermined with a warning; bad inputs are errors that
name what is wrong."""

import json
import math
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import taskspace as ts
from taskspace import _native
from taskspace.inertia import identify_inertia, inertia_urdf
from taskspace.logs import JointLog
from taskspace.recommend import _parameter_rows, estimate_to_dict, friction_urdf, twin_friction, twin_urdf
from taskspace.twin import TwinWarning, identify_friction, identify_twin
from test_twin import ARM, ARM_TRUTH, after, excited_log, true_friction

BUNDLED = ("sarcos", "panda", "iiwa")
#: The true plant of the identification tests: a 4 ms valve, 1.6 x the URDF's friction, the default arm's sensor
#: noise, and a delay of 2 control periods (none on the iiwa, whose light wrist the logs' stiff PD drives unstable
#: with one).
DELAY = {"sarcos": 2, "panda": 2, "iiwa": 0}


def true_condition(name):
    return ts.condition(
        "ideal",
        plant={"valve_time_constant": 0.004, "friction_scale": ARM_TRUTH["friction_scale"]},
        sensors={"q_noise_std": ARM_TRUTH["q_noise"], "v_noise_std": ARM_TRUTH["v_noise"], "delay_periods": DELAY[name]},
    )


def perturbed_model(model, seed, scale=0.25, point=0.15, reach=0.05):
    """``model`` with every body scaled by a factor in ``1 ± scale`` and a point mass of ``point`` x its mass added
    within ``reach`` (m) of its frame's origin: a body that is still physically consistent, with another mass,
    centre of mass and inertia (10-25 % off in M(q))."""
    rng = np.random.default_rng(seed)
    parameters = []
    for j in model.joints:
        s, r = 1.0 + rng.uniform(-scale, scale), rng.uniform(-reach, reach, 3)
        m, c, inertia = j.mass, np.asarray(j.com), np.asarray(j.inertia)
        extra = point * m
        about_origin = s * (inertia + m * (c @ c * np.eye(3) - np.outer(c, c))) + extra * (r @ r * np.eye(3) - np.outer(r, r))
        h = s * m * c + extra * r
        parameters += [s * m + extra, *h, *about_origin[[0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]]]
    return _native.model_with_inertial_parameters(model, np.array(parameters + [0.0] * (2 * model.nv)))


def true_robot(robot, seed):
    """``robot`` whose URDF has the bodies of :func:`perturbed_model`: the true arm."""
    truth = ts.Model.from_urdf_string(inertia_urdf(robot.model.urdf, perturbed_model(robot.model, seed)))
    return ts.Robot(truth, robot.task_frame, robot.rest, robot.task_offset)


def before(log, seconds):
    """The part of ``log`` before ``seconds`` from its start."""
    k = int(np.searchsorted(log.t, log.t[0] + seconds))
    cut = lambda a: None if a is None else a[:k]  # noqa: E731
    return JointLog(log.joint_names, log.t[:k], log.q[:k], cut(log.v), cut(log.tau_cmd), cut(log.tau), log.source)


def mass_matrix_error(model, truth, q):
    """The mean relative Frobenius error of ``model``'s M(q) against ``truth``'s over the rows of ``q``."""
    m, t = ts.crba(model, q), ts.crba(truth, q)
    return float(np.mean(np.linalg.norm(m - t, axis=(1, 2)) / np.linalg.norm(t, axis=(1, 2))))


def held_out_torque_error(log, model, parameters, delay):
    """The RMS of what ``model`` (with the friction of ``parameters``, if any) leaves of a log's delivered torque,
    both sides smoothed as the estimator smooths them."""
    from taskspace.twin import _sample_period, _savitzky_golay, _window_samples

    dt = _sample_period(log)
    width = _window_samples(0.12, dt, order=4)
    q, v, a = (_savitzky_golay(log.q, width, 4, k, dt) for k in (0, 1, 2))
    tau = _savitzky_golay(log.tau, width, 4, 0, dt)
    q, v, a, tau = q[delay:], v[delay:], a[delay:], tau[: len(tau) - delay]
    predicted = ts.rnea(model, q, v, a)
    if parameters is not None:
        n = model.nv
        p = np.asarray(parameters)
        predicted = predicted + p[10 * n : 11 * n] * v + p[11 * n :] * np.tanh(v / 0.05)
    return float(np.sqrt(np.mean((tau - predicted) ** 2)))


@pytest.mark.parametrize("name", BUNDLED)
def test_the_written_urdf_loads_as_the_identified_model(name):
    robot = ts.Robot.bundled(name)
    nominal = robot.model
    body = perturbed_model(nominal, seed=7)
    written = inertia_urdf(nominal.urdf, body)
    back = ts.Model.from_urdf_string(written)
    rng = np.random.default_rng(0)
    q = rng.uniform(nominal.lower_limits, nominal.upper_limits, (30, nominal.nv))
    v, a = rng.normal(size=(2, 30, nominal.nv))
    m = ts.crba(body, q)
    assert np.max(np.abs(ts.crba(back, q) - m)) <= 1e-12 * np.max(np.abs(m))
    tau = ts.rnea(body, q, v, a)
    assert np.max(np.abs(ts.rnea(back, q, v, a) - tau)) <= 1e-12 * np.max(np.abs(tau))
    # The perturbation is a real one (the test would not see a write-back that kept the nominal bodies).
    assert mass_matrix_error(nominal, body, q) > 0.05
    # Each body's inertial sits on the link of its joint; the links fixed to a moving body lost theirs (the Panda's
    # hand and fingers are merged into link 7); the base's links, and everything but <inertial>, are untouched.
    before, after = ET.fromstring(nominal.urdf), ET.fromstring(written)
    carriers = {j.child_link for j in nominal.joints}
    for frame in nominal.frames:
        link = next(x for x in after.findall("link") if x.get("name") == frame.name)
        old = next(x for x in before.findall("link") if x.get("name") == frame.name)
        if frame.joint is None:
            assert ET.tostring(link) == ET.tostring(old)
        else:
            assert (link.find("inertial") is not None) == (frame.name in carriers)
    absorbed = [f.name for f in nominal.frames if f.joint is not None and f.name not in carriers]
    if name == "panda":
        assert "panda_hand" in absorbed and "panda_leftfinger" in absorbed

    def without_inertials(root):
        for link in root.findall("link"):
            for inertial in link.findall("inertial"):
                link.remove(inertial)
        return [ET.tostring(x) for x in root]

    assert without_inertials(before) == without_inertials(after)
    # It composes with the friction write-back, in either order.
    friction = {j: {"damping": 0.1 + i, "friction": 0.2 + i} for i, j in enumerate(nominal.joint_names)}
    for text in (friction_urdf(written, friction), inertia_urdf(friction_urdf(nominal.urdf, friction), body)):
        both = ts.Model.from_urdf_string(text)
        assert np.max(np.abs(ts.crba(both, q) - m)) <= 1e-12 * np.max(np.abs(m))
        assert [j.friction for j in both.joints] == [friction[j]["friction"] for j in nominal.joint_names]


#: The stated accuracy: M(q) where the log went within this mean relative error of the truth's (measured: 0.10 % on
#: the default arm, 0.07 % on the Panda, 0.7 % on the iiwa, whose wrist the excitation moves least), and at most
#: this fraction of the nominal model's error (11-15 %), as the torques of the held-out part of the log (measured:
#: RMS 1.0 -> 0.03 N m, 2.8 -> 0.04, 2.6 -> 0.09).
M_TOLERANCE = {"sarcos": 0.005, "panda": 0.005, "iiwa": 0.02}
BETTER_THAN_NOMINAL = 0.3


@pytest.mark.parametrize("name", BUNDLED)
def test_the_identified_inertias_are_the_true_arms_not_the_nominal_ones(name):
    nominal = ts.Robot.bundled(name)
    truth = true_robot(nominal, seed=0)
    whole = excited_log(truth, true_condition(name), seconds=12.0, amplitude=0.3)
    # Fitted on the first 8 s; the last 4 s (other configurations: the sines are not periodic) held out.
    log, other = before(whole, 8.0), after(whole, 8.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TwinWarning)
        est = identify_inertia(log, nominal, delay_samples=DELAY[name], replicates=50)
    identified = est.model(nominal)
    q = np.random.default_rng(1).uniform(log.q.min(axis=0), log.q.max(axis=0), (100, nominal.model.nv))
    e_nominal, e_identified = mass_matrix_error(nominal.model, truth.model, q), mass_matrix_error(identified, truth.model, q)
    # Torques the fit never saw.
    t_nominal = held_out_torque_error(other, nominal.model, None, DELAY[name])
    t_identified = held_out_torque_error(other, identified, est.parameters, DELAY[name])
    t_truth = held_out_torque_error(other, truth.model, None, DELAY[name])
    print(f"{name}: M error nominal {e_nominal:.4f}, identified {e_identified:.4f}; held-out torque RMS nominal "
          f"{t_nominal:.3f}, identified {t_identified:.3f}, truth without friction {t_truth:.3f} N m; "
          f"{est.excited} of {len(est.base)} base parameters determined; on the log {est.residual_rms}")
    assert e_identified < M_TOLERANCE[name] and e_identified < BETTER_THAN_NOMINAL * e_nominal
    assert t_identified < BETTER_THAN_NOMINAL * t_nominal
    # The consistent estimate is a URDF's (it loads), least squares is reported next to it, and both fit the log
    # far better than the nominal model.
    ts.Model.from_urdf_string(inertia_urdf(nominal.model.urdf, identified))
    assert est.least_squares is not None and len(est.parameters) == 12 * nominal.model.nv
    assert est.residual_rms["consistent"] < 0.5 * est.residual_rms["nominal"]
    assert est.residual_rms["least_squares"] <= est.residual_rms["consistent"] * 1.01
    # Most base parameters are determined, each with a finite standard error; the first body's mass is not (it
    # changes no joint torque), whatever the log, and says why.
    assert est.excited >= 0.5 * len(est.base)
    assert all(0.0 < e.std_error < math.inf for e in est.base if e.determined)
    first = est.bodies[0]
    assert first.joint == nominal.model.joint_names[0] and first.link == nominal.model.joints[0].child_link
    assert not first.mass.determined and math.isinf(first.mass.std_error) and "combination" in first.mass.reason


def test_the_twins_friction_is_not_the_inertial_error():
    """identify_twin fits the friction on the identified model's residual: on an arm whose inertias are not the
    nominal ones, that is the true friction, where the nominal model's residual gives another."""
    nominal = ts.Robot.default_arm()
    truth = true_robot(nominal, seed=3)
    log = excited_log(truth, ARM, seconds=12.0, amplitude=0.3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TwinWarning)
        twin = identify_twin(log, nominal, replicates=100)
        on_nominal = identify_friction(log, nominal, delay_samples=ARM_TRUTH["delay"], replicates=100)
    viscous, coulomb = true_friction(truth.model, ARM_TRUTH["friction_scale"])

    def error(friction):
        return float(np.max(np.abs(friction.coulomb - coulomb) / coulomb)), float(np.max(np.abs(friction.viscous - viscous) / viscous))

    print(f"worst relative Coulomb, viscous error: identified model {error(twin.friction)}, nominal {error(on_nominal)}")
    assert twin.delay.samples == ARM_TRUTH["delay"] and twin.inertia is not None
    assert max(error(twin.friction)) < 0.1
    assert max(error(on_nominal)) > 3 * max(error(twin.friction))
    # Its standard errors have the inertias' uncertainty in them (the joint fit's), and cover its errors.
    n = nominal.model.nv
    for i, (j, b, f) in enumerate(zip(twin.friction.joints, viscous, coulomb)):
        assert j.viscous.std_error >= twin.inertia.friction_std_error[i] and j.coulomb.std_error >= twin.inertia.friction_std_error[n + i]
        assert abs(j.viscous.value - b) <= 4 * j.viscous.std_error + 0.02 * b and abs(j.coulomb.value - f) <= 4 * j.coulomb.std_error + 0.02 * f, j


def test_the_twins_urdf_has_the_identified_inertias_and_friction_and_its_report_says_so():
    """What recommend writes (twin/robot.urdf, twin/estimate.json, the report's table) from the twin of the Panda
    whose bodies are not the nominal ones."""
    nominal = ts.Robot.bundled("panda")
    truth = true_robot(nominal, seed=0)
    log = excited_log(truth, true_condition("panda"), seconds=8.0, amplitude=0.3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TwinWarning)
        twin = identify_twin(log, nominal, replicates=50)
    base = ts.condition("hydraulic")
    friction = twin_friction(twin, nominal, base)
    written = ts.Model.from_urdf_string(friction_urdf(twin_urdf(twin, nominal), friction))
    q = np.random.default_rng(2).uniform(log.q.min(axis=0), log.q.max(axis=0), (50, nominal.model.nv))
    identified = twin.inertia.model(nominal)
    m = ts.crba(identified, q)
    assert np.max(np.abs(ts.crba(written, q) - m)) <= 1e-12 * np.max(np.abs(m))
    assert [j.friction for j in written.joints] == [friction[j]["friction"] for j in nominal.model.joint_names]
    assert mass_matrix_error(written, truth.model, q) < 0.1 * mass_matrix_error(nominal.model, truth.model, q)
    rows = {r[0]: r for r in _parameter_rows(twin, nominal, base)}
    first = nominal.model.joints[0]
    assert rows[f"{first.name} body mass (kg)"][4] == f"{first.mass:.4g}"
    assert rows["inertial base parameters determined"][1] == f"{twin.inertia.excited} of {len(twin.inertia.base)}"
    stored = json.loads(json.dumps(estimate_to_dict(twin), allow_nan=False))
    assert stored["inertia"]["parameters"] == list(twin.inertia.parameters)


def test_an_arm_held_still_determines_no_inertia():
    arm = ts.Robot.default_arm()
    rest = np.asarray(arm.rest)
    still = lambda t: (rest, 0.0 * rest, 0.0 * rest)  # noqa: E731
    log = excited_log(arm, ARM, seconds=4.0, motion=still)
    with pytest.warns(TwinWarning, match=r"inertia: the log does not determine (\d+) of the \1 base parameters"):
        est = identify_inertia(log, arm, replicates=20)
    assert est.least_squares is None and est.excited == 0
    assert all(not e.determined and math.isinf(e.std_error) and "does not excite" in e.reason for e in est.base)
    for body in est.bodies:
        assert not any(e.determined for e in (body.mass, *body.com, *body.inertia))
    # The twin's model is still a physical one (the prior where the log shows nothing).
    ts.Model.from_urdf_string(inertia_urdf(arm.model.urdf, est.model(arm)))
    with pytest.raises(ts.TaskspaceError, match="no least-squares estimate"):
        est.model(arm, "least-squares")
    with pytest.raises(ts.TaskspaceError, match="estimator must be 'consistent' or 'least-squares'"):
        est.model(arm, "ols")
    with pytest.raises(ts.TaskspaceError, match="the estimate is of the joints"):
        est.model(ts.Robot.bundled("panda"))


def test_a_log_where_only_the_first_joint_moves_determines_only_what_that_motion_shows():
    arm = ts.Robot.default_arm()
    rest = np.asarray(arm.rest)
    size = np.where(np.arange(arm.model.nv) == 0, 0.3, 0.0)
    w = 2 * np.pi * 0.7

    def motion(t):
        return rest + size * np.sin(w * t), size * w * np.cos(w * t), -size * w**2 * np.sin(w * t)

    log = excited_log(arm, ARM, seconds=6.0, motion=motion)
    with pytest.warns(TwinWarning, match="inertia: the log does not determine"):
        est = identify_inertia(log, arm, delay_samples=ARM_TRUTH["delay"], replicates=50)
    undetermined = [name for name, e in zip(est.base_names, est.base) if not e.determined]
    print(f"determined: {[n for n, e in zip(est.base_names, est.base) if e.determined]}")
    # A rotation about the first axis shows that axis's inertia of the whole arm, not the others'.
    assert 0 < est.excited < 0.25 * len(est.base)
    last = arm.model.joint_names[-1]
    assert f"{last} Izz" in undetermined or f"{last} Izz + ..." in undetermined
    assert all(math.isinf(e.std_error) for e in est.base if not e.determined)
    # what the log could not excite names those parameters and asks to move their joints
    from types import SimpleNamespace

    from taskspace.excitation import not_excited

    twin = SimpleNamespace(friction=None, inertia=est, actuator=None, hydraulic=None, delay=None, joint_names=tuple(arm.model.joint_names))
    missing = not_excited(twin)
    assert last in missing.joints
    assert sum(p.startswith("inertial base parameter") for p, _ in missing.parameters) == len(undetermined)


def test_bad_inputs_are_errors_that_name_the_array_and_its_shape():
    model = ts.Robot.default_arm().model
    n = model.nv
    good = np.zeros((50, n))
    f = _native.identify_inertial_parameters
    with pytest.raises(ValueError, match=r"q must have shape \(N, 7\).*got shape \(50, 6\)"):
        f(model, np.zeros((50, 6)), good, good, good)
    with pytest.raises(ValueError, match=r"q must have shape \(N, 7\).*got shape \(7,\)"):
        f(model, np.zeros(7), good, good, good)
    with pytest.raises(ValueError, match=r"v must have shape \(50, 7\), got shape \(49, 7\)"):
        f(model, good, np.zeros((49, n)), good, good)
    bad = good.copy()
    bad[12, 3] = np.nan
    with pytest.raises(ts.TaskspaceError, match=r"tau\[12, 3\] is not finite"):
        f(model, good, good, good, bad)
    with pytest.raises(ValueError, match="a must have dtype float64"):
        f(model, good, good, good.astype(np.float32), good)
    with pytest.raises(ts.TaskspaceError, match="blocks and draws go together"):
        f(model, good, good, good, good, blocks=[0] * 50)
    with pytest.raises(ValueError, match=r"draws must have shape \(R, 2\)"):
        f(model, good, good, good, good, blocks=[0] * 25 + [1] * 25, draws=np.ones((3, 5)))
    with pytest.raises(ts.TaskspaceError, match="prior_weight must be finite and positive"):
        f(model, good, good, good, good, prior_weight=0.0)
    with pytest.raises(ValueError, match=r"parameters must have shape \(84,\)"):
        _native.model_with_inertial_parameters(model, np.zeros(70))
    log = excited_log(ts.Robot.default_arm(), ARM, seconds=1.0)
    no_torque = JointLog(log.joint_names, log.t, log.q, log.v, log.tau_cmd, None, "no-torque log")
    with pytest.raises(ValueError, match="no-torque log: no measured torque: the inertias cannot be identified"):
        identify_inertia(no_torque, model)
    with pytest.raises(ts.TaskspaceError, match="the bodies belong to another robot"):
        inertia_urdf(model.urdf, ts.Robot.bundled("panda").model)
