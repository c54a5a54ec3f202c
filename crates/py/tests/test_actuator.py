"""The actuator bench from Python: known responses (the first-order valve's 1/(2π T_v), the ideal source's unit
gain), the hydraulic servo at its design bandwidth on two arms, the Bode figure, and clear errors."""

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import taskspace as ts  # noqa: E402
from taskspace import analysis  # noqa: E402


def test_the_first_order_valve_has_the_bandwidth_of_its_time_constant():
    # hydraulic: a first-order lag of T_v = 5 ms on the torque, so |G| = 1/sqrt(1 + (2π f T_v)²) and the -3 dB
    # point is 1/(2π T_v) = 31.8 Hz; its step has no overshoot and a 10-90 % rise of T_v ln 9.
    valve = ts.condition("hydraulic")["plant"]["valve_time_constant"]
    c = ts.characterise(3, "blocked", condition="hydraulic")
    assert c.bandwidth_hz == pytest.approx(1 / (2 * math.pi * valve), rel=0.03)
    expected = 1 / np.sqrt(1 + (2 * math.pi * c.frequency_hz * valve) ** 2)
    band = c.frequency_hz < 100
    assert np.max(np.abs(c.magnitude[band] / expected[band] - 1)) < 0.05
    assert c.overshoot < 1e-6
    assert c.rise_time == pytest.approx(valve * math.log(9), rel=0.05)


def test_the_ideal_source_delivers_the_command():
    # Unit magnitude at every frequency; the phase is the bench's timing alone, half a plant step h (the
    # command is timed at the middle of the step it is held over, the torque at its end): 180 f h degrees.
    c = ts.characterise(0, "blocked", condition="ideal")
    h = 1 / ts.condition("ideal")["plant"]["rate_hz"]
    assert c.bandwidth_hz is None
    assert np.max(np.abs(c.magnitude - 1)) < 1e-9
    assert np.max(np.abs(np.abs(c.phase_deg) - 180 * c.frequency_hz * h)) < 1e-6


@pytest.mark.parametrize("robot", [None, "panda"])
def test_the_hydraulic_servo_has_its_design_bandwidth_blocked_and_less_against_the_arm(robot):
    arm = None if robot is None else ts.Robot.bundled(robot)
    design = ts.condition("sarcos")["plant"]["actuator"]["torque_bandwidth_hz"]
    blocked = ts.characterise(3, "blocked", condition="sarcos", robot=arm)
    moving = ts.characterise(3, "moving", condition="sarcos", robot=arm)
    assert blocked.bandwidth_hz == pytest.approx(design, rel=0.1), blocked
    assert blocked.inertia == 0 and moving.inertia > 0
    assert moving.step_t.size == 0 and blocked.step_t.size == blocked.step_torque.size > 0
    # The same joint by name, and the result's short repr.
    again = ts.characterise(blocked.joint, "blocked", condition="sarcos", robot=arm)
    assert again.bandwidth_hz == blocked.bandwidth_hz
    assert "bandwidth" in repr(blocked) and len(repr(blocked)) < 200


def test_a_driven_joint_is_measured_with_the_dict_load():
    speed = 0.4 * ts.Robot.bundled("sarcos").model.joints[3].velocity_limit
    driven = ts.characterise(3, {"kind": "driven", "speed": speed}, condition="sarcos")
    blocked = ts.characterise(3, "blocked", condition="sarcos")
    assert driven.load == {"kind": "driven", "speed": speed}
    assert driven.bandwidth_hz is not None and driven.bandwidth_hz < blocked.bandwidth_hz


def test_bode_figure(tmp_path):
    items = [ts.characterise(3, load, condition="sarcos") for load in ("blocked", "moving")]
    fig = analysis.bode_figure(items, tmp_path / "bode.png")
    data = (tmp_path / "bode.png").read_bytes()
    assert data[:4] == b"\x89PNG" and len(data) > 10_000
    magnitude, phase = fig.axes
    assert len(magnitude.get_lines()) >= 2 and len(phase.get_lines()) == 2
    with pytest.raises(TypeError, match="Characterisation"):
        analysis.bode_figure([{"joint": "j"}])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"joint": 7}, "joint index 7 is out of range: the model has 7 joints"),
        ({"joint": -1}, "joint index -1 is out of range"),
        ({"joint": "elbow"}, "no movable joint named 'elbow'"),
        ({"joint": 0, "load": "stuck"}, "unknown load 'stuck'"),
        ({"joint": 0, "load": {"kind": "driven", "sped": 1.0}}, "load"),
        ({"joint": 0, "load": {"kind": "blocked", "speed": 1.0}}, "load.speed: unknown field"),
        ({"joint": 0, "bench": {"end_hz": 5000.0}}, "chirp needs"),
        ({"joint": 0, "bench": {"durationn": 1.0}}, "bench.durationn"),
        ({"joint": 0, "q": [0.0] * 6}, "posture"),
    ],
)
def test_bad_input_is_named(kwargs, message):
    with pytest.raises(ts.TaskspaceError, match=message):
        ts.characterise(**kwargs)
