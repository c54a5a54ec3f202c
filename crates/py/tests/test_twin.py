"""taskspace.twin: friction, actuator lag, sensor noise and delay identified from logs of the simulator, checked
against the parameters the simulator was given (which the estimators are not told), on the default arm and on the
Panda; logs that excite too little give warnings and infinite uncertainties; bad logs give clear errors."""

import math
import warnings

import numpy as np
import pytest

import taskspace as ts
from taskspace.excitation import design_excitation, not_excited
from taskspace.logs import JointLog
from taskspace.twin import (
    TwinWarning,
    identify_actuator,
    identify_delay,
    identify_friction,
    identify_hydraulic,
    identify_sensors,
    identify_twin,
)


def excited_log(robot, condition, *, seconds=2.0, seed=3, amplitude=0.2, motion=None):
    """A log of ``robot`` under ``condition`` driven by a computed-torque PD (the robot's own model) along a sum of
    two sines per joint around the rest posture, as a lab would excite an arm: what the sensors measure (``q``,
    ``v``, with the condition's noise and delay), the command and the delivered torque, one row per control
    period. ``motion(t)`` may replace the reference: it returns ``(q_d, qd_d, qdd_d)``."""
    plant = ts.Plant(condition, robot=robot, seed=seed)
    model, rest, n, dt = robot.model, np.asarray(robot.rest), plant.nv, plant.control_period
    span = np.asarray(model.upper_limits) - np.asarray(model.lower_limits)
    size = np.minimum(amplitude, 0.1 * span)
    rng = np.random.default_rng(seed)
    slow, fast = 0.6 + 0.11 * np.arange(n), 1.3 + 0.17 * np.arange(n)
    phase = rng.uniform(0, 2 * np.pi, (2, n))

    def sines(t):
        w1, w2 = 2 * np.pi * slow, 2 * np.pi * fast
        s1, s2 = np.sin(w1 * t + phase[0]) - np.sin(phase[0]), 0.5 * (np.sin(w2 * t + phase[1]) - np.sin(phase[1]))
        d1, d2 = w1 * np.cos(w1 * t + phase[0]), 0.5 * w2 * np.cos(w2 * t + phase[1])
        dd1, dd2 = -w1**2 * np.sin(w1 * t + phase[0]), -0.5 * w2**2 * np.sin(w2 * t + phase[1])
        return rest + size * (s1 + s2), size * (d1 + d2), size * (dd1 + dd2)

    reference = motion or sines
    inertia = np.diag(ts.crba(model, rest))
    rows = {"t": [], "q": [], "v": [], "tau_cmd": [], "tau": []}
    for k in range(int(round(seconds / dt)) + 1):
        t = k * dt
        q, v = plant.measure()
        q_d, qd_d, qdd_d = reference(t)
        tau_cmd = ts.rnea(model, q_d, qd_d, qdd_d) + inertia * (400.0 * (q_d - q) + 40.0 * (qd_d - v))
        for name, value in (("t", t), ("q", q), ("v", v), ("tau_cmd", tau_cmd), ("tau", plant.applied_torque)):
            rows[name].append(np.array(value, float))
        plant.advance(tau_cmd)
    log = JointLog(joint_names=tuple(model.joint_names), source=f"excited {robot.name}", **{k: np.array(v) for k, v in rows.items()})
    effort = np.asarray(model.effort_limits)
    assert np.mean(np.abs(log.tau_cmd) > effort) < 0.01, "the excitation saturates the actuators"
    assert np.all((log.q > model.lower_limits) & (log.q < model.upper_limits)), "the excitation leaves the joint ranges"
    return log


def after(log, seconds):
    """The part of ``log`` after its first ``seconds`` (past the start-up kick of a reference that starts moving)."""
    k = int(np.searchsorted(log.t, log.t[0] + seconds))
    cut = lambda a: None if a is None else a[k:]  # noqa: E731
    return JointLog(log.joint_names, log.t[k:], log.q[k:], cut(log.v), cut(log.tau_cmd), cut(log.tau), log.source)


def true_friction(model, scale, floor=None):
    """The plant's friction per joint (``PlantConfig::joint_friction``): ``scale`` x the larger of the URDF's and the
    floor's (Coulomb ``floor["coulomb"]`` x effort, viscous ``floor["viscous"]`` x effort / velocity limit)."""
    viscous, coulomb = [], []
    for j in model.joints:
        b_floor = floor["viscous"] * j.effort_limit / j.velocity_limit if floor else 0.0
        f_floor = floor["coulomb"] * j.effort_limit if floor else 0.0
        viscous.append(scale * max(j.damping, b_floor))
        coulomb.append(scale * max(j.friction, f_floor))
    return np.array(viscous), np.array(coulomb)


def within(estimate, truth, relative, absolute=0.0):
    return abs(estimate - truth) <= relative * abs(truth) + absolute


def check_friction(friction, truth_viscous, truth_coulomb, rel, abs_viscous, abs_coulomb):
    table = []
    for j, b, f in zip(friction.joints, truth_viscous, truth_coulomb):
        table.append(f"{j.joint}: b {j.viscous.value:.4f} ± {j.viscous.std_error:.4f} (true {b:.4f}), "
                     f"f_c {j.coulomb.value:.4f} ± {j.coulomb.std_error:.4f} (true {f:.4f})")
    report = "\n".join(table)
    print(report)
    for j, b, f in zip(friction.joints, truth_viscous, truth_coulomb):
        assert j.viscous.determined and j.coulomb.determined, report
        assert within(j.viscous.value, b, rel, abs_viscous), report
        assert within(j.coulomb.value, f, rel, abs_coulomb), report
        # The stated uncertainty is honest: the error is within 4 standard errors (and 2 % for the bias of
        # differentiating noisy positions, which no spread shows).
        for estimate, truth in ((j.viscous, b), (j.coulomb, f)):
            assert 0.0 < estimate.std_error < math.inf
            assert abs(estimate.value - truth) <= 4 * estimate.std_error + 0.02 * truth, report


# The default arm: a valve of 8 ms, 1.6 x the URDF's friction, encoder noise 2e-5 rad, a velocity sensor of
# 0.005 rad/s noise, two control periods of delay.
ARM_TRUTH = dict(valve=0.008, friction_scale=1.6, q_noise=2e-5, v_noise=0.005, delay=2)
ARM = ts.condition(
    "ideal",
    plant={"valve_time_constant": ARM_TRUTH["valve"], "friction_scale": ARM_TRUTH["friction_scale"]},
    sensors={"q_noise_std": ARM_TRUTH["q_noise"], "v_noise_std": ARM_TRUTH["v_noise"], "delay_periods": ARM_TRUTH["delay"]},
)
# The Panda: a valve of 4 ms, 2 x its friction with the hydraulic floor (its URDF has no Coulomb friction), a
# 16-bit ADC after 5e-5 rad of noise, velocity by differences through a 40 Hz low-pass, one period of delay.
PANDA_FLOOR = {"coulomb": 0.002, "viscous": 0.01}
PANDA_TRUTH = dict(valve=0.004, friction_scale=2.0, q_noise=5e-5, adc_bits=16, filter_hz=40.0, delay=1)
PANDA = ts.condition(
    "ideal",
    plant={"valve_time_constant": PANDA_TRUTH["valve"], "friction_scale": PANDA_TRUTH["friction_scale"], "friction_floor": PANDA_FLOOR},
    sensors={
        "q_noise_std": PANDA_TRUTH["q_noise"],
        "adc_bits": PANDA_TRUTH["adc_bits"],
        "velocity_from_differences": True,
        "velocity_filter_hz": PANDA_TRUTH["filter_hz"],
        "delay_periods": PANDA_TRUTH["delay"],
    },
)


# 12 s of motion: the twin identifies the inertias too (under 2.1 s at 500 Hz a log is too short for them, and the
# twin keeps the nominal ones) and fits the friction on their residual, which is as good as the nominal model's
# (here the truth's) only where the log excites the inertias well.
LOG_SECONDS = 12.0


@pytest.fixture(scope="module")
def arm_log():
    return excited_log(ts.Robot.default_arm(), ARM, seconds=LOG_SECONDS)


@pytest.fixture(scope="module")
def panda_log():
    return excited_log(ts.Robot.bundled("panda"), PANDA, amplitude=0.25, seconds=LOG_SECONDS)


def test_the_default_arms_twin_is_the_simulators(arm_log):
    arm = ts.Robot.default_arm()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TwinWarning)
        twin = identify_twin(arm_log, arm)
    # Everything is determined but some of the inertias' base parameters, which the motion does not all excite.
    assert [str(w.message) for w in caught] == [w for w in twin.warnings if ": inertia: the log does not determine" in w]
    print(f"T_v {twin.actuator.time_constant}, sigma_q {twin.sensors.q_noise_std}, sigma_v {twin.sensors.v_noise_std}, delay {twin.delay}")
    assert within(twin.actuator.time_constant.value, ARM_TRUTH["valve"], 0.01)
    assert twin.actuator.relative_misfit < 1e-3
    assert within(twin.sensors.q_noise_std.value, ARM_TRUTH["q_noise"], 0.05)
    assert twin.sensors.velocity == "sensor" and twin.sensors.adc_bits == 0
    assert within(twin.sensors.v_noise_std.value, ARM_TRUTH["v_noise"], 0.05)
    assert twin.delay.determined and twin.delay.samples == ARM_TRUTH["delay"] and twin.delay.resolution == pytest.approx(0.002)
    viscous, coulomb = true_friction(arm.model, ARM_TRUTH["friction_scale"])
    check_friction(twin.friction, viscous, coulomb, rel=0.05, abs_viscous=0.002, abs_coulomb=0.002)
    overrides = twin.condition_overrides()
    assert overrides["sensors"]["delay_periods"] == ARM_TRUTH["delay"]
    rebuilt = ts.condition("ideal", **overrides)
    assert rebuilt["plant"]["valve_time_constant"] == twin.actuator.time_constant.value
    assert set(twin.joint_friction()) == set(arm.model.joint_names)


def test_the_pandas_twin_is_the_simulators(panda_log):
    panda = ts.Robot.bundled("panda")
    twin = identify_twin(panda_log, panda)
    print(f"T_v {twin.actuator.time_constant}, sigma_q {twin.sensors.q_noise_std}, filter {twin.sensors.velocity_filter_hz}, delay {twin.delay}")
    assert within(twin.actuator.time_constant.value, PANDA_TRUTH["valve"], 0.01)
    assert twin.sensors.adc_bits == PANDA_TRUTH["adc_bits"]
    assert within(twin.sensors.q_noise_std.value, PANDA_TRUTH["q_noise"], 0.05)
    assert twin.sensors.velocity == "differences" and within(twin.sensors.velocity_filter_hz, PANDA_TRUTH["filter_hz"], 1e-6)
    assert twin.delay.determined and twin.delay.samples == PANDA_TRUTH["delay"]
    viscous, coulomb = true_friction(panda.model, PANDA_TRUTH["friction_scale"], PANDA_FLOOR)
    check_friction(twin.friction, viscous, coulomb, rel=0.15, abs_viscous=0.002, abs_coulomb=0.002)
    sensors = ts.condition("ideal", **twin.condition_overrides())["sensors"]
    assert sensors["velocity_from_differences"] and sensors["adc_bits"] == 16 and sensors["delay_periods"] == 1


def test_the_sarcos_arms_twin_says_its_servo_is_not_a_first_order_lag_and_has_the_sarcos_sensors():
    arm = ts.Robot.default_arm()
    log = excited_log(arm, "sarcos", seconds=LOG_SECONDS)
    with pytest.warns(TwinWarning, match="not a first-order lag of the command") as caught:
        twin = identify_twin(log, arm)
    # and the inertias' base parameters that the sarcos sensors' noise leaves undetermined
    others = [str(w.message) for w in caught if ": inertia: the log does not determine" not in str(w.message)]
    assert len(others) == 1, others
    actuator = twin.actuator
    bench = np.median([ts.characterise(j, "blocked", condition="sarcos").bandwidth_hz for j in (1, 3, 5)])
    print(f"equivalent {actuator.bandwidth_hz:.1f} Hz ({actuator.time_constant}), bench {bench:.1f} Hz, misfit "
          f"{actuator.relative_misfit:.3f}, gains {np.round(actuator.gain, 3)}, sigma_q {twin.sensors.q_noise_std}, "
          f"filter {twin.sensors.velocity_filter_hz}, delay {twin.delay}")
    # The servo on the moving arm is slower than on the bench and delivers less than commanded, most on the light
    # wrists (the bench's free inertias show it too); the fit says it is no first-order lag, and how unsure it is.
    assert actuator.relative_misfit > 0.5 and actuator.bandwidth_hz < bench
    assert actuator.time_constant.std_error > 0.25 * actuator.time_constant.value
    assert all(0.3 < g < 1.0 for g in actuator.gain)
    # The preset's sensors: 1e-4 rad of noise through a 16-bit ADC, differences through 50 Hz, one period late.
    sensors = twin.sensors
    assert sensors.adc_bits == 16 and sensors.velocity == "differences" and within(sensors.velocity_filter_hz, 50.0, 1e-6)
    assert within(sensors.q_noise_std.value, 1e-4, 0.05)
    assert twin.delay.determined and twin.delay.samples == 1
    viscous, coulomb = true_friction(arm.model, 1.0)
    check_friction(twin.friction, viscous, coulomb, rel=0.1, abs_viscous=0.002, abs_coulomb=0.002)
    # What the servo is: replayed against the log, the preset's 30 Hz servo reproduces it, the valve does not.
    h = twin.hydraulic
    print(f"hydraulic {h.bandwidth_hz}, replay misfit {h.replay_misfit:.3f}, first-order {h.first_order_replay_misfit:.3f}, window {h.window}")
    assert twin.actuator_kind == "hydraulic" and within(h.bandwidth_hz.value, 30.0, 0.05)
    assert h.replay_misfit < 0.1 < 0.5 < h.first_order_replay_misfit
    assert twin.condition_overrides()["plant"]["actuator"]["torque_bandwidth_hz"] == h.bandwidth_hz.value


def test_the_hydraulic_servos_bandwidth_comes_from_a_pandas_log_and_a_still_arm_shows_none():
    panda = ts.Robot.bundled("panda")
    condition = ts.condition("sarcos", plant={"actuator": {"kind": "hydraulic", "torque_bandwidth_hz": 40.0}})
    log = excited_log(panda, condition, seconds=2.0)
    first_order = identify_actuator(log, panda)
    h = identify_hydraulic(log, panda, first_order=first_order, delay_samples=1, replicates=50)
    print(f"hydraulic {h.bandwidth_hz}, replay misfit {h.replay_misfit:.3f}, first-order {h.first_order_replay_misfit:.3f}, window {h.window}")
    assert within(h.bandwidth_hz.value, 40.0, 0.05) and h.bandwidth_hz.determined and h.config["kind"] == "hydraulic"
    assert h.replay_misfit < 0.1 and h.first_order_replay_misfit > 0.4
    # another 30 Hz servo numbers (a slower spool) are the caller's to give: the fit keeps them and finds another bandwidth
    other = identify_hydraulic(log, panda, hydraulic={"spool_frequency_hz": 60.0}, delay_samples=1, replicates=50)
    assert other.config["spool_frequency_hz"] == 60.0 and other.bandwidth_hz.value != h.bandwidth_hz.value
    assert other.replay_misfit > h.replay_misfit
    with pytest.raises(ValueError, match="plant rate 1700.0 Hz must be a whole multiple of the log.s 500 Hz"):
        identify_hydraulic(log, panda, plant_rate_hz=1700.0)
    rest = np.asarray(panda.rest)
    still = excited_log(panda, condition, seconds=1.5, motion=lambda t: (rest, 0.0 * rest, 0.0 * rest))
    with pytest.warns(TwinWarning, match="hydraulic actuator: no joint moves"):
        none = identify_hydraulic(still, panda, replicates=50)
    assert not none.bandwidth_hz.determined and math.isinf(none.bandwidth_hz.std_error)


def test_a_log_of_the_default_arms_run_gives_its_valve_lag():
    run = ts.simulate("khatib", condition="hydraulic", period=1.0, trajectory={"cycles": 1})
    actuator = identify_actuator(JointLog.from_run(run), ts.Robot.default_arm())
    assert within(actuator.time_constant.value, 0.005, 0.01), actuator


def test_an_arm_held_still_determines_no_friction_and_no_delay():
    arm = ts.Robot.default_arm()
    rest = np.asarray(arm.rest)
    still = lambda t: (rest, 0.0 * rest, 0.0 * rest)  # noqa: E731
    log = excited_log(arm, ARM, seconds=1.5, motion=still)
    with pytest.warns(TwinWarning) as caught:
        twin = identify_twin(log, arm)
    messages = " ".join(str(w.message) for w in caught)
    assert "barely moves" in messages and "delay: no joint moves" in messages
    for j in twin.friction.joints:
        assert not j.viscous.determined and not j.coulomb.determined
        assert math.isinf(j.viscous.std_error) and math.isinf(j.coulomb.std_error) and "barely moves" in j.viscous.reason
    assert not twin.delay.determined and math.isinf(twin.delay.std_error)
    assert "delay_periods" not in twin.condition_overrides()["sensors"] and twin.joint_friction() == {}
    # What a still arm does show: the sensor noise.
    assert within(twin.sensors.q_noise_std.value, ARM_TRUTH["q_noise"], 0.1)
    assert set(twin.warnings) == {str(w.message) for w in caught}


def test_a_joint_that_does_not_move_or_never_reverses_is_flagged():
    arm = ts.Robot.default_arm()
    rest = np.asarray(arm.rest)
    size = np.array([0.2, 0.0, 0.2, 0.2, 0.2, 0.0, 0.2])
    drift = np.zeros(7)
    drift[1] = -0.25  # joint 1 (0-based) moves down at 0.25 ± 0.15 rad/s: never up
    w = 2 * np.pi * np.array([0.8, 1.0, 1.1, 0.9, 1.3, 1.0, 1.2])

    def motion(t):
        wobble = np.where(np.arange(7) == 1, 0.15 / w, size)
        return rest + drift * t + wobble * np.sin(w * t), drift + wobble * w * np.cos(w * t), -wobble * w**2 * np.sin(w * t)

    log = after(excited_log(arm, ARM, seconds=1.8, motion=motion), 0.3)
    with pytest.warns(TwinWarning) as caught:
        friction = identify_friction(log, arm, delay_samples=ARM_TRUTH["delay"])
    names = arm.model.joint_names
    messages = " ".join(str(w.message) for w in caught)
    assert f"joint {names[5]} barely moves" in messages and f"joint {names[1]}'s velocity never changes sign" in messages
    still, one_way = friction.joints[5], friction.joints[1]
    assert not still.viscous.determined and not still.coulomb.determined and math.isinf(still.coulomb.std_error)
    assert one_way.viscous.determined and not one_way.coulomb.determined and math.isinf(one_way.coulomb.std_error)
    viscous, _ = true_friction(arm.model, ARM_TRUTH["friction_scale"])
    assert within(one_way.viscous.value, viscous[1], 0.5), one_way


def test_a_joint_the_log_barely_moves_is_undetermined_until_its_excitation_is_run():
    """Issue 19: a log that excites a joint too little gives a warning and an infinite uncertainty for its
    friction, not a confident number; the excitation designed for that joint (taskspace.excitation), run on the
    same simulated arm, determines it."""
    arm = ts.Robot.default_arm()
    wrist = arm.model.joint_names.index("R_WR")
    log = excited_log(arm, ARM, seconds=1.5, amplitude=np.where(np.arange(7) == wrist, 0.0, 0.2))
    with pytest.warns(TwinWarning, match="joint R_WR barely moves"):
        before = identify_twin(log, arm, replicates=50)
    still = before.friction.joints[wrist]
    assert not still.viscous.determined and not still.coulomb.determined
    assert math.isinf(still.viscous.std_error) and math.isinf(still.coulomb.std_error)
    assert all(j.viscous.determined and j.coulomb.determined for k, j in enumerate(before.friction.joints) if k != wrist)
    missing = not_excited(before)
    assert missing.joints == ("R_WR",) and [p for p, _ in missing.parameters] == ["R_WR viscous friction", "R_WR Coulomb friction"]

    excitation = design_excitation(arm, missing.joints, fundamental_hz=0.5, candidates=4)
    run = after(excited_log(arm, ARM, seconds=excitation.period, motion=excitation.sample), 0.3)  # past the move to its start
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TwinWarning)  # the joints it holds barely move in it
        friction = identify_friction(run, arm, delay_samples=ARM_TRUTH["delay"], replicates=50)
    moved = friction.joints[wrist]
    viscous, coulomb = true_friction(arm.model, ARM_TRUTH["friction_scale"])
    print(f"R_WR before: {still.viscous}, {still.coulomb}; after: {moved.viscous}, {moved.coulomb} "
          f"(true b {viscous[wrist]:.4f}, f_c {coulomb[wrist]:.4f}; condition number {excitation.condition_number:.1f})")
    assert moved.viscous.determined and moved.coulomb.determined
    assert within(moved.viscous.value, viscous[wrist], 0.1, 0.002) and within(moved.coulomb.value, coulomb[wrist], 0.1, 0.002)
    assert 0.0 < moved.viscous.std_error < 0.1 * viscous[wrist] and 0.0 < moved.coulomb.std_error < 0.1 * coulomb[wrist]


def test_a_log_without_what_an_estimator_needs_says_what_cannot_be_done(arm_log):
    arm = ts.Robot.default_arm()
    no_command = JointLog(arm_log.joint_names, arm_log.t, arm_log.q, arm_log.v, None, arm_log.tau, "no-command log")
    with pytest.raises(ValueError, match="no-command log: no commanded torque: the actuator cannot be identified"):
        identify_actuator(no_command, arm)
    with pytest.warns(TwinWarning, match="no commanded torque"):
        twin = identify_twin(no_command, arm)
    assert twin.actuator is None and "actuator" in twin.not_identified and "valve_time_constant" not in twin.condition_overrides()["plant"]
    only_q = JointLog(arm_log.joint_names, arm_log.t, arm_log.q, source="q-only log")
    for estimator in (identify_friction, identify_delay):
        with pytest.raises(ValueError, match="q-only log: no measured torque"):
            estimator(only_q, arm)
    assert identify_sensors(only_q, arm).velocity == "none"


def test_bad_logs_are_errors_that_name_the_problem(arm_log):
    arm = ts.Robot.default_arm()
    tau = arm_log.tau.copy()
    tau[40, 3] = np.nan
    nan = JointLog(arm_log.joint_names, arm_log.t, arm_log.q, arm_log.v, arm_log.tau_cmd, tau, "nan log")
    with pytest.raises(ValueError, match=f"nan log: tau of joint {arm.model.joint_names[3]} is not finite at sample 40"):
        identify_twin(nan, arm)
    t = arm_log.t.copy()
    t[100:] += 0.0007
    with pytest.raises(ValueError, match="uniformly sampled log; the step to sample 100"):
        identify_sensors(JointLog(arm_log.joint_names, t, arm_log.q, source="jittered"), arm)
    with pytest.raises(ValueError, match="not the model's"):
        identify_sensors(arm_log, ts.Robot.bundled("panda"))
    short = JointLog(arm_log.joint_names, arm_log.t[:50], arm_log.q[:50], source="short")
    with pytest.raises(ValueError, match="the log has 50 samples"):
        identify_sensors(short, arm)
    single = JointLog(arm_log.joint_names, arm_log.t[:1], arm_log.q[:1], source="one sample")
    with pytest.raises(ValueError, match="one sample: the twin's estimators need a log of at least 2 samples, it has 1"):
        identify_sensors(single, arm)
    with pytest.raises(ValueError, match="torque_limit_scale must be positive"):
        identify_actuator(arm_log, arm, torque_limit_scale=0.0)


def test_a_figure8_runs_mcap_log_shows_the_sensors_the_controller_saw(tmp_path):
    """A run's log (``simulate(..., mcap=...)``, as ``figure8 --mcap`` writes it) holds what the sensors gave the
    controller, so its twin has the condition's noise and delay (not a noiseless, undelayed arm)."""
    from taskspace.logs import read_log

    arm = ts.Robot.default_arm()
    path = tmp_path / "run.mcap"
    run = ts.simulate("khatib", condition=ARM, period=2.0, trajectory={"cycles": 1}, mcap=str(path))
    assert not np.array_equal(run.q_measured, run.q)
    log = read_log(path, robot=arm)
    np.testing.assert_array_equal(log.q, run.q_measured)
    np.testing.assert_array_equal(log.v, run.v_measured)
    np.testing.assert_array_equal(JointLog.from_run(run).q, run.q_measured)
    sensors = identify_sensors(log, arm)
    assert within(sensors.q_noise_std.value, ARM_TRUTH["q_noise"], 0.1), sensors
    assert sensors.velocity == "sensor" and within(sensors.v_noise_std.value, ARM_TRUTH["v_noise"], 0.1), sensors
    delay = identify_delay(log, arm)
    assert delay.determined and delay.samples == ARM_TRUTH["delay"], delay
