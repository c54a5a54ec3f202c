"""examples/python/mujoco_figure8.py: every law drives MuJoCo's compilation of the bundled arms as it drives
taskspace's native plant, and the example's convention checks catch a model that is not the robot."""

import importlib.util
import re
import subprocess
import sys

import mujoco  # a test requirement (crates/py/requirements-test.txt): a missing MuJoCo fails, never skips
import numpy as np
import pytest

import taskspace as ts
from conftest import ROOT

EXAMPLE = ROOT / "examples" / "python" / "mujoco_figure8.py"
_spec = importlib.util.spec_from_file_location("mujoco_figure8", EXAMPLE)
example = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(example)


@pytest.mark.parametrize("robot", ["sarcos", "panda"])
def test_every_law_tracks_in_mujoco_as_on_the_native_plant(robot):
    """Same control rate, step and integrator as `ideal`, exact model: the errors agree to 0.1 % (the two RK4
    integrations of the same arm differ at 1e-4 relative; a wrong joint order, axis or inertia changes them by far
    more, or fails the convention check)."""
    arm = ts.Robot.bundled(robot)
    for law in ts.LAWS:
        mj = example.run(law, arm, 2.0)
        native = ts.simulate(law, robot=arm, condition="ideal", period=2.0).metrics
        assert mj["law"] == law and mj["check_residual"] < 1e-12
        assert mj["rms_error"] == pytest.approx(native.rms_error, rel=1e-3), law
        assert mj["max_error"] == pytest.approx(native.max_error, rel=1e-3), law


def test_every_law_but_law_1_tracks_alike_with_mujocos_mass_matrix_and_bias_forces():
    """Controller.step(terms=...) with MuJoCo's mj_fullM and qfrc_bias: the same errors as with the law's own model
    (to 0.1 %), and law 1, whose feedforward is at its integrated posture, refuses them by name."""
    arm = ts.Robot.bundled("panda")
    for law in ts.LAWS:
        if law == "vel-int":
            with pytest.raises(ts.TaskspaceError, match="law vel-int cannot use the caller's dynamics terms"):
                example.run(law, arm, 2.0, mujoco_dynamics=True)
            continue
        own = example.run(law, arm, 2.0)
        theirs = example.run(law, arm, 2.0, mujoco_dynamics=True)
        assert theirs["rms_error"] == pytest.approx(own["rms_error"], rel=1e-3), law


def test_controller_terms_are_checked_by_name():
    arm = ts.Robot.default_arm()
    c = ts.Controller("khatib", arm.model, arm.task_frame)
    q, v = np.asarray(arm.rest), np.zeros(7)
    x = ts.frame_placement(arm.model, q, arm.task_frame)[:3, 3]
    terms = {"mass_matrix": ts.crba(arm.model, q), "bias": ts.nle(arm.model, q, v), "x": x,
             "jacobian": ts.frame_jacobian(arm.model, q, arm.task_frame)[:3], "jdot_qdot": np.zeros(3)}
    args = (q, v, x + 0.01, np.zeros(3), np.zeros(3), 0.002)
    np.testing.assert_allclose(c.step(*args, terms=terms), c.step(*args), rtol=1e-10, atol=1e-10)
    with pytest.raises(ValueError, match=r"terms\['mass_matrix'\] must have shape \(7, 7\)"):
        c.step(*args, terms={**terms, "mass_matrix": np.zeros((6, 6))})
    with pytest.raises(ts.TaskspaceError, match="terms has no 'bias'"):
        c.step(*args, terms={k: v for k, v in terms.items() if k != "bias"})
    with pytest.raises(ts.TaskspaceError, match="terms has an unknown key 'mass'"):
        c.step(*args, terms={**terms, "mass": 1.0})


def test_the_command_line_with_geometry():
    done = subprocess.run(
        [sys.executable, str(EXAMPLE), "--law", "6", "--robot", "panda", "--period", "2", "--geometry"],
        capture_output=True, text=True, timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("khatib on panda, 2 s per cycle: RMS error ") and "mm in MuJoCo" in done.stdout
    model = example.mujoco_model(ts.Robot.bundled("panda"), 5e-4, geometry=True)
    assert model.ngeom > 0 and example.mujoco_model(ts.Robot.bundled("panda"), 5e-4).ngeom == 0


def compile_edited(robot, edit):
    """MuJoCo's model of `robot` with `edit` applied to the URDF text it compiles."""
    return mujoco.MjModel.from_xml_string(edit(example.mujoco_urdf(robot, 5e-4, False)))


def test_a_joint_missing_or_renamed_in_mujoco_is_refused_by_name():
    arm = ts.Robot.bundled("sarcos")
    renamed = compile_edited(arm, lambda text: text.replace('name="R_EB"', 'name="elbow"'))
    with pytest.raises(ValueError, match=r"joints differ: .*missing in MuJoCo: \['R_EB'\]"):
        example.joint_order(renamed, arm)


def test_joints_in_another_order_are_matched_by_name():
    """A permutation of the dofs (as a URDF whose body tree MuJoCo walks in another order would give) goes
    through the name matching: the checks pass on the permuted indices and fail on the identity."""
    arm = ts.Robot.bundled("panda")
    model = example.mujoco_model(arm, 5e-4)
    order = example.joint_order(model, arm)
    assert list(order) == list(range(arm.model.nv))  # the bundled arms agree; the check is what makes others safe
    with pytest.raises(ValueError, match="disagree on M"):
        example.check_conventions(model, arm, order[::-1])


def test_an_inertia_that_differs_is_found_by_the_convention_check():
    arm = ts.Robot.bundled("panda")
    masses = re.findall(r'<mass value="([^"]+)"', example.mujoco_urdf(arm, 5e-4, False))
    value = masses[3]  # a link the joints move (the first is the fixed base's, which M does not see)
    heavier = compile_edited(arm, lambda t: t.replace(f'<mass value="{value}"', f'<mass value="{float(value) * 1.01!r}"'))
    order = example.joint_order(heavier, arm)
    with pytest.raises(ValueError, match=r"disagree on (M|bias)"):
        example.check_conventions(heavier, arm, order)
    assert np.isfinite(example.check_conventions(example.mujoco_model(arm, 5e-4), arm, order))


@pytest.mark.parametrize("robot", ["sarcos", "panda"])
def test_rotor_inertia_is_mujocos_joint_armature(robot):
    """Model.with_armature against MuJoCo's dof_armature on the same compiled arm: mj_fullM = crba,
    qfrc_inverse of mj_inverse = rnea, and qacc of mj_forward under a torque = aba, to 1e-9 relative."""
    arm = ts.Robot.bundled(robot)
    model = example.mujoco_model(arm, 0.001)
    order = example.joint_order(model, arm)
    armature = np.linspace(0.05, 0.35, arm.model.nv)
    model.dof_armature[order] = armature
    geared = arm.model.with_armature(armature)
    np.testing.assert_array_equal(geared.armature, armature)
    rng = np.random.default_rng(11)
    q = arm.rest + rng.uniform(-0.3, 0.3, arm.model.nv)
    v, a, tau = rng.uniform(-1, 1, (3, arm.model.nv))
    data = mujoco.MjData(model)
    data.qpos[order], data.qvel[order] = q, v
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)

    def close(got, want):
        return float(np.max(np.abs(got - want)) / (1.0 + np.max(np.abs(want))))

    assert close(full[np.ix_(order, order)], ts.crba(geared, q)) < 1e-9
    assert close(full[np.ix_(order, order)], ts.crba(arm.model, q) + np.diag(armature)) < 1e-9
    data.qacc[order] = a
    mujoco.mj_inverse(model, data)
    assert close(data.qfrc_inverse[order], ts.rnea(geared, q, v, a)) < 1e-9
    data.qfrc_applied[order] = tau
    mujoco.mj_forward(model, data)
    assert close(data.qacc[order], ts.aba(geared, q, v, tau)) < 1e-9
    # and the rotors matter: without them taskspace's aba is far from MuJoCo's
    assert close(data.qacc[order], ts.aba(arm.model, q, v, tau)) > 1e-3
