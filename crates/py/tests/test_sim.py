"""Experiments through Python equal the Rust ones: the figure8 example's MCAP log (a Rust program) against
`simulate` with the configuration stored in that log; the Table I runner against single runs; configs."""

import json
import os
import pickle
import subprocess

import numpy as np
import pytest

import taskspace as ts
from conftest import MODELS, ROOT


@pytest.fixture(scope="module")
def rust_log(tmp_path_factory, examples):
    """A run of the Rust figure8 example (the binary `cargo test` built in scripts/test.sh), logged to MCAP."""
    path = tmp_path_factory.mktemp("rust") / "acc2.mcap"
    subprocess.run(
        [examples["figure8"], "acc2", "--speed", "fast", "--condition", "hydraulic", "--seed", "3", "--mcap", str(path)],
        cwd=ROOT, check=True, capture_output=True, timeout=900,
    )
    return ts.read_mcap(path)


def test_python_run_equals_the_rust_example(rust_log):
    config = rust_log.config
    assert config["law"] == "acc2" and config["seed"] == 3 and config["condition"]["name"] == "hydraulic"
    r = ts.simulate(config=config)
    assert r.config == config
    assert r.t.shape == rust_log.t.shape
    for name in ("t", "q", "v", "x", "x_d", "e", "tau_cmd", "tau"):
        # The log stores JSON numbers: equal to the last bit or one round-off of the text conversion.
        np.testing.assert_allclose(getattr(r, name), getattr(rust_log, name), rtol=1e-12, atol=1e-12, err_msg=name)
    assert rust_log.joint_names == ts.Robot.default_arm().model.joint_names


def test_simulate_returns_arrays_and_metrics():
    r = ts.simulate("khatib", condition="ideal", period=2.0)
    n = 7
    rows = r.t.shape[0]
    assert rows == 3001  # 2 s ramp + 2 cycles of 2 s at 500 Hz, both ends
    for name, shape in [("q", (rows, n)), ("v", (rows, n)), ("tau_cmd", (rows, n)), ("tau", (rows, n)),
                        ("x", (rows, 3)), ("x_d", (rows, 3)), ("e", (rows, 3)), ("posture_error", (rows,))]:
        a = getattr(r, name)
        assert a.shape == shape and a.dtype == np.float64, name
    np.testing.assert_allclose(r.e, r.x_d - r.x, atol=1e-15)
    assert r.law == "khatib" and r.period == 2.0 and r.condition_name == "ideal"
    m = r.metrics
    assert not m.diverged and 0 < m.rms_error <= m.max_error < 0.01
    window = r.t >= 2.0 - 1e-9
    assert m.rms_error == pytest.approx(np.sqrt(np.mean(r.error_norm[window] ** 2)), rel=1e-9)
    again = pickle.loads(pickle.dumps(r))
    np.testing.assert_array_equal(again.q, r.q)


def test_table_equals_single_runs():
    t = ts.table("hydraulic", laws=["vel", "dyn1"], periods=[2.0], seed=5)
    assert [e["law"] for e in t.entries] == ["vel", "dyn1"]
    for law in ("vel", "dyn1"):
        single = ts.simulate(law, condition="hydraulic", period=2.0, seed=5)
        assert t.get(law, 2.0) == single.metrics
    md = t.to_markdown()
    assert "| fast (2 s) |" in md and "2) vel" in md and "7) dyn1" in md
    assert t.to_csv().splitlines()[0].startswith("condition,law,paper_number,period_s,rms_error_m")
    assert json.loads(t.to_json())["seed"] == 5
    frame = t.to_dataframe()
    assert list(frame["law"]) == ["vel", "dyn1"] and set(frame["condition"]) == {"hydraulic"}
    assert frame["rms_error"].iloc[0] == t.get("vel", 2.0).rms_error
    assert pickle.loads(pickle.dumps(t)).to_markdown() == md


def test_experiment_config_presets_and_overrides():
    cfg = ts.experiment_config("4", condition="hydraulic", period=4.0, gains={"kp": 150.0}, seed=2, model_error=0.1)
    assert cfg["law"] == "acc1" and cfg["seed"] == 2
    assert cfg["trajectory"]["kind"] == "figure8" and cfg["trajectory"]["period"] == 4.0
    assert cfg["condition"]["controller_model"] == {"kind": "perturbed", "magnitude": 0.1}
    assert cfg["gains"]["kp"] == 150.0 and cfg["gains"]["kd"] == ts.default_gains()["kd"]
    assert ts.experiment_config(model_error=0.0)["condition"]["controller_model"] == {"kind": "exact"}
    slow = ts.condition("hydraulic", plant={"valve_time_constant": 0.02})
    assert slow["plant"]["valve_time_constant"] == 0.02 and slow["plant"]["friction_scale"] == 1.0
    circle = {"kind": "circle", "radius": 0.05, "period": 2.0, "cycles": 1,
              "plane": {"horizontal": [1.0, 0.0, 0.0], "vertical": [0.0, 0.0, 1.0]}}
    r = ts.simulate("dyn2", trajectory=circle)
    assert r.config["trajectory"]["kind"] == "circle" and not r.metrics.diverged
    # Another variant replaces the old one whole (its magnitude is not left behind), also from a complete
    # condition dict, which is what the tuner and the sweeps receive; the same variant merges field by field.
    exact = ts.condition("hydraulic", controller_model={"kind": "exact"})
    assert exact["controller_model"] == {"kind": "exact"}
    assert ts.condition(exact)["controller_model"] == {"kind": "exact"}
    assert ts.condition("hydraulic", controller_model={"magnitude": 0.3})["controller_model"] == {"kind": "perturbed", "magnitude": 0.3}


def test_config_errors():
    with pytest.raises(ts.TaskspaceError, match=r"unknown control law 'fast'"):
        ts.experiment_config("fast")
    with pytest.raises(ts.TaskspaceError, match=r"unknown condition 'wet' \(known: ideal, hydraulic"):
        ts.experiment_config(condition="wet")
    with pytest.raises(ts.TaskspaceError, match=r"model error magnitude must be in \[0, 1\), got 1.5"):
        ts.experiment_config(model_error=1.5)
    with pytest.raises(ts.TaskspaceError, match=r"trajectory period must be positive and finite, got -2"):
        ts.experiment_config(period=-2.0)
    with pytest.raises(ts.TaskspaceError, match=r"gains.stiffness: unknown field; known: kp, kd"):
        ts.simulate("acc2", gains={"stiffness": 1.0})
    with pytest.raises(ts.TaskspaceError, match=r"seed must be a non-negative integer"):
        ts.experiment_config(seed=-1)
    with pytest.raises(ts.TaskspaceError, match=r"give config or options, not both"):
        ts.simulate(config=ts.experiment_config(), seed=2)


def test_a_diverging_run_is_a_result_not_an_error():
    r = ts.simulate("khatib", condition="hydraulic", period=2.0, gains={"kp": 400000.0, "kd": 20.0})
    assert r.metrics.diverged and r.metrics.rms_error is None and r.metrics.divergence
    assert r.t[-1] == pytest.approx(r.metrics.diverged_at, abs=0.01)


def test_robot_from_another_urdf_and_pickle():
    model = ts.Model.from_urdf(MODELS / "panda_arm7.urdf")
    robot = ts.Robot(model, "panda_hand_tcp", np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8]))
    assert robot.task_frame == "panda_hand_tcp" and robot.rest.shape == (7,)
    clone = pickle.loads(pickle.dumps(robot))
    np.testing.assert_array_equal(clone.rest, robot.rest)
    middle = ts.Robot(model, "panda_hand_tcp")
    np.testing.assert_allclose(middle.rest, (model.lower_limits + model.upper_limits) / 2)
    gains = {"q_rest": robot.rest.tolist()}
    r = ts.simulate("dyn1", robot=robot, gains=gains, period=4.0)
    assert r.q.shape[1] == 7 and np.isfinite(r.q).all()
    with pytest.raises(ts.TaskspaceError, match=r"no frame named 'tool'"):
        ts.Robot(model, "tool")
    with pytest.raises(ValueError, match=r"Robot: rest must have shape \(7,\), got shape \(3,\)"):
        ts.Robot(model, "panda_hand_tcp", np.zeros(3))


def test_results_and_logs_print_short(tmp_path):
    r = ts.simulate("hsu", condition="hydraulic", period=2.0, mcap=tmp_path / "run.mcap")
    text = repr(r)
    assert len(text) < 200, text
    assert text.startswith("SimResult(law='hsu', condition='hydraulic', period=2.0, seed=1, 3001 steps x 7 joints")
    assert f"rms_error={1e3 * r.metrics.rms_error:.3f} mm" in text
    log = repr(ts.read_mcap(tmp_path / "run.mcap"))
    assert len(log) < 300 and log.startswith("McapLog(law='hsu', condition='hydraulic', topics: ") and "/joint_state (3001)" in log, log
    diverged = ts.simulate("khatib", condition="hydraulic", period=2.0, gains={"kp": 400000.0, "kd": 20.0})
    assert "diverged at" in repr(diverged)


def test_read_mcap_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"cannot read MCAP file .*missing\.mcap"):
        ts.read_mcap(tmp_path / "missing.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(ts.TaskspaceError, match=r"junk\.mcap: not an MCAP file"):
        ts.read_mcap(junk)


def test_simulate_writes_a_log_python_reads(tmp_path):
    path = tmp_path / "run.mcap"
    r = ts.simulate("hsu", period=2.0, mcap=path)
    log = ts.read_mcap(path)
    assert log.config == r.config
    np.testing.assert_allclose(log.q, r.q, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(log.topics["/task"]["error_norm"], r.error_norm, rtol=1e-9, atol=1e-12)
    assert set(log.frames) == set(ts.Robot.default_arm().model.frame_names)
    hand = log.frames["hand"]
    assert {"translation.x", "rotation.w", "child_frame_id"} <= set(hand)


def test_contact_metrics_come_back_to_python():
    blocked = ts.simulate("vel-int", condition="contact", period=4.0)
    assert blocked.config["condition"]["engine"] == "rapier"
    c = blocked.metrics.contact
    assert c["peak_contact_force"] > 100.0 and c["windup"] > 1.0  # law 1's integrator winds up on the obstacle
    free = ts.simulate("acc2", condition="contact", period=4.0).metrics.contact
    assert free["windup"] is None and free["recovery_time"] is not None and free["peak_contact_force"] > 0.0
    assert ts.simulate("acc2", condition="ideal", period=2.0).metrics.contact is None


def test_the_sarcos_condition_returns_pressures_and_spools():
    assert "sarcos" in ts.CONDITIONS
    r = ts.simulate("khatib", condition="sarcos", period=2.0)
    rows = r.t.shape[0]
    for name in ("pressure_a", "pressure_b", "spool"):
        a = getattr(r, name)
        assert a.shape == (rows, 7) and np.all(np.isfinite(a)), name
    supply = r.config["condition"]["plant"]["actuator"]["supply_pressure"]
    assert np.all((r.pressure_a >= 0) & (r.pressure_a <= supply) & (r.pressure_b >= 0) & (r.pressure_b <= supply))
    assert not r.metrics.diverged
    assert ts.simulate("khatib", condition="ideal", period=2.0).spool.shape == (rows, 0)
