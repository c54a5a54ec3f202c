"""The batch forms (N x n inputs, one loop in Rust) equal N single calls, and calls from threads are safe."""

import threading

import numpy as np
import pytest

import taskspace as ts
from conftest import random_states

FRAME = "panda_hand_tcp"

CASES = {
    "rnea": lambda m, q, v, a: ts.rnea(m, q, v, a),
    "nle": lambda m, q, v, a: ts.nle(m, q, v),
    "gravity": lambda m, q, v, a: ts.gravity(m, q),
    "coriolis_matrix": lambda m, q, v, a: ts.coriolis_matrix(m, q, v),
    "crba": lambda m, q, v, a: ts.crba(m, q),
    "aba": lambda m, q, v, a: ts.aba(m, q, v, a),
    "forward_dynamics": lambda m, q, v, a: ts.forward_dynamics(m, q, v, a),
    "minverse": lambda m, q, v, a: ts.minverse(m, q),
    "kinetic_energy": lambda m, q, v, a: ts.kinetic_energy(m, q, v),
    "potential_energy": lambda m, q, v, a: ts.potential_energy(m, q),
    "forward_kinematics": lambda m, q, v, a: ts.forward_kinematics(m, q),
    "frame_placement": lambda m, q, v, a: ts.frame_placement(m, q, FRAME),
    "joint_jacobians": lambda m, q, v, a: ts.joint_jacobians(m, q),
    "frame_jacobian": lambda m, q, v, a: ts.frame_jacobian(m, q, FRAME),
    "frame_jacobian_local": lambda m, q, v, a: ts.frame_jacobian(m, q, FRAME, "local"),
    "point_jacobian": lambda m, q, v, a: ts.point_jacobian(m, q, FRAME, np.array([0.0, 0.0, 0.1])),
    "frame_classical_acceleration": lambda m, q, v, a: ts.frame_classical_acceleration(m, q, v, FRAME),
    "point_classical_acceleration": lambda m, q, v, a: ts.point_classical_acceleration(m, q, v, FRAME),
    "frame_jacobian_time_variation": lambda m, q, v, a: ts.frame_jacobian_time_variation(m, q, v, FRAME),
    "point_jacobian_time_variation": lambda m, q, v, a: ts.point_jacobian_time_variation(m, q, v, FRAME),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_batch_equals_single_calls(panda, rng, name):
    f = CASES[name]
    q, v, a = random_states(panda, rng, 16)
    batch = f(panda, q, v, a)
    singles = np.array([f(panda, q[k], v[k], a[k]) for k in range(16)])
    assert batch.dtype == np.float64 and batch.flags.c_contiguous
    assert batch.shape == singles.shape and batch.shape[0] == 16
    np.testing.assert_array_equal(batch, singles)


@pytest.mark.parametrize("name", ["rnea", "crba", "frame_jacobian", "kinetic_energy", "frame_classical_acceleration"])
def test_a_batch_large_enough_to_run_on_all_cores_equals_the_single_calls(panda, rng, name):
    """From 4096 samples a batch runs in chunks of 2048 on rayon's threads: 3 chunks and a short fourth here."""
    f = CASES[name]
    n = 3 * 2048 + 5
    q, v, a = random_states(panda, rng, n)
    batch = f(panda, q, v, a)
    picks = [0, 2047, 2048, 4095, 4096, 6143, 6144, n - 1]
    singles = np.array([f(panda, q[k], v[k], a[k]) for k in picks])
    np.testing.assert_array_equal(batch[picks], singles)
    serial = np.concatenate([f(panda, q[k : k + 2000], v[k : k + 2000], a[k : k + 2000]) for k in range(0, n, 2000)])
    np.testing.assert_array_equal(batch, serial)


def test_an_error_in_a_parallel_batch_names_the_first_failing_sample(panda, rng):
    q, v, a = random_states(panda, rng, 8192)
    q[7000, 1] = np.nan  # in the last chunk, which may well finish first
    q[3000, 6] = -np.inf
    with pytest.raises(ts.TaskspaceError, match=r"rnea, sample 3000: q\[6\] is not finite \(-inf\)"):
        ts.rnea(panda, q, v, a)


def test_results_are_fresh_arrays(panda, rng):
    """Each call returns a new array: results never alias the model's workspace or each other."""
    q = rng.uniform(-1, 1, 7)
    m1 = ts.crba(panda, q)
    m2 = ts.crba(panda, np.zeros(7))
    assert not np.shares_memory(m1, m2)
    np.testing.assert_array_equal(m1, ts.crba(panda, q))


def test_threads_share_a_model(panda, rng):
    """Several threads on one model (a batch releases the GIL, so their Rust work overlaps) get the right numbers."""
    q, v, a = random_states(panda, rng, 2000)
    want = ts.rnea(panda, q, v, a)
    results, errors = {}, []

    def work(i):
        try:
            for _ in range(5):
                results[i] = ts.rnea(panda, q, v, a)
                single = ts.crba(panda, q[i])
                np.testing.assert_array_equal(single, ts.crba(panda, q)[i])
        except Exception as e:  # noqa: BLE001  (reported below)
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for i in range(4):
        np.testing.assert_array_equal(results[i], want)
