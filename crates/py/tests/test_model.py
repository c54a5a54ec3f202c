"""Model loading and what a Model tells about the robot: joints, limits, frames; pickling; gravity."""

import pickle

import numpy as np
import pytest

import taskspace as ts
from conftest import MODELS


def test_from_urdf_accepts_str_and_pathlike(panda):
    by_str = ts.Model.from_urdf(str(MODELS / "panda_arm7.urdf"))
    assert by_str.name == panda.name == "panda"
    assert panda.path == MODELS / "panda_arm7.urdf" or str(panda.path) == str(MODELS / "panda_arm7.urdf")


def test_from_urdf_string_equals_from_file(panda, rng):
    text = (MODELS / "panda_arm7.urdf").read_text()
    model = ts.Model.from_urdf_string(text)
    assert model.path is None
    assert model.urdf == text
    q = rng.uniform(-1, 1, 7)
    np.testing.assert_array_equal(ts.crba(model, q), ts.crba(panda, q))


def test_joints_limits_and_frames(panda):
    assert panda.nv == 7
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert [j.name for j in panda.joints] == panda.joint_names
    assert [j.index for j in panda.joints] == list(range(7))
    assert panda.joints[0].parent is None
    assert [j.parent for j in panda.joints[1:]] == list(range(6))
    assert all(j.kind == "revolute" and not j.continuous for j in panda.joints)
    for arr in (panda.lower_limits, panda.upper_limits, panda.velocity_limits, panda.effort_limits):
        assert arr.shape == (7,) and arr.dtype == np.float64
    assert np.all(panda.lower_limits < panda.upper_limits)
    assert panda.lower_limits[0] == pytest.approx(-2.8973)
    assert panda.effort_limits[0] == pytest.approx(87.0)
    np.testing.assert_allclose(np.linalg.norm(panda.joints[3].axis), 1.0)
    assert panda.frame_names[0] == "panda_link0"
    assert "panda_hand_tcp" in panda.frame_names
    tcp = panda.frame_id("panda_hand_tcp")
    frame = panda.frames[tcp]
    assert frame.name == "panda_hand_tcp" and frame.index == tcp and frame.joint == 6
    assert frame.placement.shape == (4, 4)
    assert panda.frames[0].joint is None
    assert panda.joint_index("panda_joint4") == 3
    assert panda.frame_id(tcp) == tcp
    assert panda.total_mass >= panda.moving_mass > 0
    assert "panda" in repr(panda) and "nv=7" in repr(panda)
    assert "panda_joint1" in repr(panda.joints[0])


def test_frame_by_name_equals_frame_by_index(panda, rng):
    q = rng.uniform(-1, 1, 7)
    tcp = panda.frame_id("panda_hand_tcp")
    np.testing.assert_array_equal(
        ts.frame_jacobian(panda, q, tcp), ts.frame_jacobian(panda, q, "panda_hand_tcp")
    )
    np.testing.assert_array_equal(ts.frame_jacobian(panda, q, np.int64(tcp)), ts.frame_jacobian(panda, q, tcp))


def test_pickle_round_trip(panda, rng):
    clone = pickle.loads(pickle.dumps(panda))
    assert clone.name == panda.name and clone.path == panda.path
    q, v, a = rng.uniform(-1, 1, (3, 7))
    np.testing.assert_array_equal(ts.rnea(clone, q, v, a), ts.rnea(panda, q, v, a))
    moon = panda.with_gravity(np.array([0.0, 0.0, -1.62]))
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(moon)).gravity, [0.0, 0.0, -1.62])


def test_with_gravity_scales_gravity_torques(panda, rng):
    q = rng.uniform(-1, 1, 7)
    moon = panda.with_gravity(np.array([0.0, 0.0, -9.81 / 6]))
    np.testing.assert_allclose(ts.gravity(moon, q), ts.gravity(panda, q) / 6, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(panda.gravity, [0.0, 0.0, -9.81])
    zero_g = panda.with_gravity(np.zeros(3))
    np.testing.assert_allclose(ts.gravity(zero_g, q), 0.0, atol=1e-15)


def test_rotor_inertia_adds_to_the_mass_matrix_diagonal_pickles_and_is_checked(panda, rng):
    """Model.with_armature: M + diag(armature), rnea + armature * a, aba its inverse; a pickle keeps it; a bad
    value names its joint; a Robot (whose records name it by its URDF) refuses a geared model."""
    armature = np.linspace(0.1, 0.4, 7)
    geared = panda.with_armature(armature)
    np.testing.assert_array_equal(panda.armature, np.zeros(7))
    q, v, a = rng.uniform(-1, 1, (3, 7))
    np.testing.assert_array_equal(ts.crba(geared, q), ts.crba(panda, q) + np.diag(armature))
    np.testing.assert_allclose(ts.rnea(geared, q, v, a), ts.rnea(panda, q, v, a) + armature * a, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ts.aba(geared, q, v, ts.rnea(geared, q, v, a)), a, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(ts.nle(geared, q, v), ts.nle(panda, q, v))
    clone = pickle.loads(pickle.dumps(geared))
    np.testing.assert_array_equal(clone.armature, armature)
    np.testing.assert_array_equal(ts.crba(clone, q), ts.crba(geared, q))
    bad = armature.copy()
    bad[3] = -0.2
    with pytest.raises(ts.TaskspaceError, match=r"Model.with_armature: joint 'panda_joint4' has an invalid armature -0.2"):
        panda.with_armature(bad)
    with pytest.raises(ValueError, match=r"armature must have shape \(7,\)"):
        panda.with_armature(np.zeros(6))
    with pytest.raises(ts.TaskspaceError, match="rotor inertias"):
        ts.Robot(geared, "panda_hand_tcp")
    with pytest.raises(ts.TaskspaceError, match="gravity"):
        ts.Robot(panda.with_gravity(np.zeros(3)), "panda_hand_tcp")


def test_default_robot_loads(sarcos):
    assert sarcos.nv == 7
    q = np.zeros(7)
    m = ts.crba(sarcos, q)
    np.testing.assert_allclose(m, m.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(m) > 0)


def test_dynamics_identities(panda, rng):
    """Physics through Python: M a + nle = rnea, M M⁻¹ = I, aba inverts rnea, C v + g = nle, T = ½ vᵀ M v."""
    q, v, a = rng.uniform(-1, 1, (3, 7))
    m = ts.crba(panda, q)
    np.testing.assert_allclose(m @ a + ts.nle(panda, q, v), ts.rnea(panda, q, v, a), atol=1e-10)
    np.testing.assert_allclose(m @ ts.minverse(panda, q), np.eye(7), atol=1e-10)
    tau = ts.rnea(panda, q, v, a)
    np.testing.assert_allclose(ts.aba(panda, q, v, tau), a, atol=1e-9)
    np.testing.assert_allclose(
        ts.coriolis_matrix(panda, q, v) @ v + ts.gravity(panda, q), ts.nle(panda, q, v), atol=1e-10
    )
    assert ts.kinetic_energy(panda, q, v) == pytest.approx(0.5 * v @ m @ v, abs=1e-10)
    # The joint placements of forward kinematics are rigid transforms.
    for t in ts.forward_kinematics(panda, q):
        np.testing.assert_allclose(t[:3, :3] @ t[:3, :3].T, np.eye(3), atol=1e-12)
        np.testing.assert_array_equal(t[3], [0, 0, 0, 1])
    # joint_jacobians: the tip's spatial velocity is the sum of the world columns (the last body is supported
    # by every joint); its angular part is the frame Jacobian's angular part.
    s = ts.joint_jacobians(panda, q)
    assert s.shape == (6, 7)
    np.testing.assert_allclose(s[3:], ts.frame_jacobian(panda, q, "panda_hand_tcp")[3:], atol=1e-12)


def test_point_jacobian_with_offset_matches_finite_differences(panda, rng):
    q = rng.uniform(-1, 1, 7)
    offset = np.array([0.0, 0.05, 0.1])
    j = ts.point_jacobian(panda, q, "panda_hand_tcp", offset)

    def point(qq):
        t = ts.frame_placement(panda, qq, "panda_hand_tcp")
        return t[:3, :3] @ offset + t[:3, 3]

    eps = 1e-6
    fd = np.column_stack([(point(q + eps * e) - point(q - eps * e)) / (2 * eps) for e in np.eye(7)])
    np.testing.assert_allclose(j, fd, atol=1e-8)
