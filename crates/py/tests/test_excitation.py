"""taskspace.excitation and ``python -m taskspace excite``: Fourier excitations for any arm (the Panda, the iiwa,
the default arm, a 6-DOF arm) that keep their joint limits on a grid finer than the design's, start at rest,
hold the joints they do not move, write CSV and JSON that reproduce them, and refuse bad arguments by name."""

import dataclasses
import json
import math
import warnings

import numpy as np
import pytest

import taskspace as ts
from conftest import MODELS
from taskspace.__main__ import main
from taskspace.excitation import DEFAULTS, ExcitationWarning, design_excitation, excite_command, not_excited
from taskspace.twin import TwinWarning, identify_twin
from test_twin import ARM, excited_log

#: Fewer candidates than the default 16: the tests check the guarantees, not the best conditioning.
FAST = dict(candidates=4)


def six_dof_panda(tmp_path):
    """The Panda with its last joint locked: a 6-DOF arm from a URDF file."""
    text = (MODELS / "panda_arm7.urdf").read_text().replace('name="panda_joint7" type="revolute"', 'name="panda_joint7" type="fixed"', 1)
    path = tmp_path / "panda6.urdf"
    path.write_text(text)
    return ts.Robot(ts.Model.from_urdf(path), "panda_hand_tcp")


def check_limits(e, model):
    """Every moving joint within ``limit_margin`` of its limits (to 1 mrad: the design checks 400 points of a
    period, this 20000) and under ``velocity_fraction`` of its velocity limit (to 1 %); held joints still."""
    q, qd, qdd = e.sample(e.period * np.arange(20000) / 20000)
    margin, fraction = DEFAULTS["limit_margin"], DEFAULTS["velocity_fraction"]
    for i, name in enumerate(model.joint_names):
        if name in e.moving:
            assert q[:, i].min() >= model.lower_limits[i] + margin - 1e-3, name
            assert q[:, i].max() <= model.upper_limits[i] - margin + 1e-3, name
            assert np.abs(qd[:, i]).max() <= 1.01 * fraction * model.velocity_limits[i], name
            assert np.ptp(q[:, i]) > 0.2, f"{name} barely moves"
        else:
            assert np.all(q[:, i] == e.offset[i]) and np.all(qd[:, i] == 0.0) and np.all(qdd[:, i] == 0.0), name


@pytest.mark.parametrize("name", ["panda", "iiwa", "sarcos", "six-dof"])
def test_every_arm_gets_an_excitation_in_its_limits_that_starts_at_rest(name, tmp_path):
    robot = six_dof_panda(tmp_path) if name == "six-dof" else ts.Robot.bundled(name)
    model = robot.model
    e = design_excitation(robot, **FAST)
    print(f"{name}: condition number {e.condition_number:.1f} of {e.base_parameters} base parameters, peaks {e.peaks}")
    assert e.moving == tuple(model.joint_names) and math.isfinite(e.condition_number) and e.condition_number > 1
    check_limits(e, model)
    _, qd0, qdd0 = e.sample(0.0)
    assert np.abs(qd0).max() < 1e-12 and np.abs(qdd0).max() < 1e-12
    np.testing.assert_allclose(e.sample(e.period)[0], e.start, atol=1e-12)  # back at the start after a period
    assert e.peaks["torque_fraction"] <= DEFAULTS["torque_fraction"]
    assert e.peaks["position_margin"] >= DEFAULTS["limit_margin"] - 1e-3
    again = design_excitation(robot, **FAST)
    assert np.array_equal(again.a, e.a) and again.condition_number == e.condition_number  # seeded


def test_the_derivatives_are_those_of_the_positions():
    e = design_excitation(ts.Robot.bundled("panda"), ["panda_joint2", "panda_joint4"], **FAST)
    t, h = np.array([0.7, 3.1, 8.2]), 1e-5
    q, qd, qdd = e.sample(t)
    q0, qd0, _ = e.sample(t - h)
    q1, qd1, _ = e.sample(t + h)
    np.testing.assert_allclose((q1 - q0) / (2 * h), qd, atol=1e-7)
    np.testing.assert_allclose((qd1 - qd0) / (2 * h), qdd, atol=1e-6)
    assert q.shape == (3, 7) and e.sample(0.7)[0].shape == (7,)


def test_a_subset_moves_alone_around_a_given_posture_and_excites_fewer_parameters():
    panda = ts.Robot.bundled("panda")
    everything = design_excitation(panda, **FAST)
    posture = np.array(panda.rest) + 0.1
    wrist = design_excitation(panda, ["panda_joint7", "panda_joint6"], posture=posture, **FAST)
    assert wrist.moving == ("panda_joint6", "panda_joint7")  # in the model's order
    check_limits(wrist, panda.model)
    np.testing.assert_array_equal(wrist.offset[:5], posture[:5])
    assert wrist.base_parameters < everything.base_parameters and math.isfinite(wrist.condition_number)
    # the rest posture by default
    rested = design_excitation(panda, ["panda_joint7"], **FAST)
    np.testing.assert_array_equal(rested.start[:6], np.asarray(panda.rest)[:6])
    # a model has no rest posture: its joints' mid-ranges
    middle = 0.5 * (panda.model.lower_limits + panda.model.upper_limits)
    np.testing.assert_array_equal(design_excitation(panda.model, ["panda_joint7"], **FAST).offset[:6], middle[:6])


def test_an_unmet_torque_bound_is_a_warning_that_says_how_far():
    with pytest.warns(ExcitationWarning, match=r"the nominal torque reaches 0\.\d\d of the effort limit \(bound 0\.01\)"):
        e = design_excitation(ts.Robot.bundled("panda"), torque_fraction=0.01, **FAST)
    assert e.peaks["torque_fraction"] > 0.01


def test_csv_and_json_hold_the_trajectory(tmp_path):
    panda = ts.Robot.bundled("panda")
    e = design_excitation(panda, ["panda_joint1", "panda_joint5"], fundamental_hz=0.5, **FAST)
    e.write_csv(tmp_path / "x.csv", rate_hz=200, periods=2)
    header = (tmp_path / "x.csv").read_text().splitlines()[0].split(",")
    names = panda.model.joint_names
    assert header == ["t", *[f"{k}.{n}" for k in ("q", "qd", "qdd") for n in names]]
    rows = np.loadtxt(tmp_path / "x.csv", delimiter=",", skiprows=1)
    assert rows.shape == (2 * 2.0 * 200 + 1, 1 + 3 * 7) and rows[-1, 0] == pytest.approx(4.0)
    q, qd, qdd = e.sample(rows[:, 0])
    np.testing.assert_array_equal(rows[:, 1:], np.column_stack([q, qd, qdd]))
    data = json.loads(e.write_json(tmp_path / "x.json", command="python -m taskspace excite ...").read_text())
    assert data["command"] == "python -m taskspace excite ..." and data["moving"] == ["panda_joint1", "panda_joint5"]
    # the formula and the coefficients of the file give the samples
    a, b, w = np.array(data["a"]), np.array(data["b"]), data["omega"] * np.arange(1, data["settings"]["harmonics"] + 1)
    t = 0.37
    by_hand = np.array(data["offset"]) + (a / w) @ np.sin(w * t) - (b / w) @ np.cos(w * t)
    np.testing.assert_allclose(by_hand, e.sample(t)[0], atol=1e-15)
    assert data["period"] == pytest.approx(2.0) and data["settings"]["seed"] == 1 and data["settings"]["start_at_rest"]
    for rate, message in ((0.0, "rate_hz must be a positive number"), (float("nan"), "rate_hz must be a positive number"),
                          (True, "rate_hz must be a positive number"), (40.0, "too slow for the highest harmonic \\(2.5 Hz\\)")):
        with pytest.raises(ValueError, match=message):
            e.write_csv(tmp_path / "bad.csv", rate_hz=rate)
    with pytest.raises(ValueError, match="periods must be a positive whole number, got 1.5"):
        e.write_csv(tmp_path / "bad.csv", rate_hz=200, periods=1.5)


@pytest.mark.parametrize(
    "joints, options, message",
    [
        (["panda_joint9"], {}, "has no joint 'panda_joint9'; its joints: panda_joint1, "),
        ("panda_joint1", {}, "joints must be a list of joint names, got the string"),
        ([], {}, "no joint to move"),
        (["panda_joint2", "panda_joint2"], {}, "joint 'panda_joint2' is given twice"),
        (None, {"harmonic": 3}, "unknown setting 'harmonic'; the settings: fundamental_hz, harmonics"),
        (["panda_joint1"], {"posture": [0.0] * 3}, r"posture must have one angle per joint, shape \(7,\), got shape \(3,\)"),
        (["panda_joint1"], {"posture": [0.0, 5.0, 0, -2, 0, 2, 0]}, "joint panda_joint2 is held at 5, outside its limits"),
        (None, {"harmonics": 1}, "starting at rest needs at least 2 harmonics"),
        (None, {"candidates": 1}, "at least 2 candidates"),
        (None, {"coulomb_smoothing": 0.0}, "coulomb_smoothing must be a positive number"),
    ],
)
def test_bad_arguments_are_errors_that_name_them(joints, options, message):
    with pytest.raises(ValueError, match=message):
        design_excitation(ts.Robot.bundled("panda"), joints, **options)


def test_the_command_writes_what_the_function_designs_and_records_itself(tmp_path, capsys):
    six = six_dof_panda(tmp_path)
    out = tmp_path / "six"
    command = excite_command(six, ["panda_joint2", "panda_joint3"], out)
    assert command.startswith("python -m taskspace excite --urdf ") and "--rest" not in command
    argv = command.split()[3:]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    data = json.loads((out / "excitation.json").read_text())
    e = design_excitation(six, ["panda_joint2", "panda_joint3"])
    assert data["a"] == e.a.tolist() and data["offset"] == e.offset.tolist() and data["condition_number"] == e.condition_number
    assert data["command"] == "python -m taskspace " + " ".join(argv)
    assert f"condition number: {e.condition_number:.4g}" in printed and "joints: panda_joint2 panda_joint3" in printed
    rows = np.loadtxt(out / "excitation.csv", delimiter=",", skiprows=1)
    assert rows.shape == (2 * 10 * 1000 + 1, 1 + 3 * 6)  # the defaults: 2 periods of 10 s at 1 kHz
    # a bundled robot at another rest posture: the command says so
    panda = ts.Robot.bundled("panda")
    moved = ts.Robot(panda.model, panda.task_frame, np.asarray(panda.rest) + 0.05)
    command = excite_command(moved, ["panda_joint7"], tmp_path / "p")
    assert command.startswith("python -m taskspace excite --robot panda --rest ")
    assert main(command.split()[3:] + ["--rate", "100"]) == 0
    data = json.loads((tmp_path / "p" / "excitation.json").read_text())
    assert data["offset"][:6] == list(moved.rest)[:6]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--robot", "panda", "--joints", "wrist"], "panda has no joint 'wrist'"),
        (["--robot", "ur5"], "unknown bundled robot 'ur5'"),
        (["--robot", "panda", "--rate", "-5"], "rate_hz must be a positive number"),
        (["--robot", "panda", "--periods", "0"], "periods must be a positive whole number"),
        (["--urdf", str(MODELS / "iiwa.urdf")], "--urdf needs --frame"),
    ],
)
def test_bad_options_of_the_command_are_clear_errors(args, message, tmp_path, capsys):
    assert main(["excite", *args, "--out", str(tmp_path / "x")]) == 2
    assert message in capsys.readouterr().err


def test_what_a_twin_could_not_excite_names_the_joints_to_move():
    arm = ts.Robot.default_arm()
    with warnings.catch_warnings():
        warnings.simplefilter("error", TwinWarning)
        # 1.5 s are too few samples for the inertias (a warning of the log's length, not of its excitation)
        warnings.filterwarnings("ignore", "excited .*: inertia: the log's .* samples are too few", TwinWarning)
        twin = identify_twin(excited_log(arm, ARM, seconds=1.5), arm, replicates=20)
    assert twin.inertia is None and not not_excited(twin) and not_excited(twin).joints == ()
    # an arm too still for the delay, every joint's friction determined: every joint is to move
    still = dataclasses.replace(twin, delay=dataclasses.replace(twin.delay, determined=False, reason="no joint moves"))
    missing = not_excited(still)
    assert missing.parameters == (("delay", "no joint moves"),) and missing.joints == tuple(arm.model.joint_names)
