"""Any arm, and nothing silently wrong (issue 12): the robot in every configuration, result and sweep record;
strict configurations; gains that follow the robot; limit metrics."""

import json

import numpy as np
import pytest

import taskspace as ts
from conftest import MODELS

PANDA_READY = [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4]
SHORT = {"cycles": 1}


@pytest.fixture(scope="module")
def panda_robot():
    return ts.Robot(ts.Model.from_urdf(MODELS / "panda_arm7.urdf"), "panda_hand_tcp", np.array(PANDA_READY))


@pytest.mark.parametrize(
    "make, path",
    [
        (lambda: ts.condition("hydraulic", plant={"valve_lag": 0.01}), "condition.plant.valve_lag"),
        (lambda: ts.condition("hydraulic", sensors={"q_noise": 0.5}), "condition.sensors.q_noise"),
        (lambda: ts.experiment_config("acc2", trajectory={"half_widht": 0.2}), "trajectory.half_widht"),
        (lambda: ts.simulate(config={**ts.experiment_config("acc2"), "seeed": 3}), "seeed"),
        (lambda: ts.experiment_config("acc2", gains={"regularization": {"dls_sigm": 0.1}}), "gains.regularization.dls_sigm"),
        (lambda: ts.table("ideal", laws=["vel"], periods=[2.0], gains={"kpp": 3}), "gains.kpp"),
    ],
)
def test_a_misspelt_field_is_an_error_that_names_its_path(make, path):
    with pytest.raises(ts.TaskspaceError, match=f"{path}: unknown field; known: "):
        make()


def test_a_result_records_its_robot_and_reruns_from_its_own_record(panda_robot):
    r = ts.simulate("khatib", robot=panda_robot, period=2.0, trajectory=SHORT)
    assert r.config["robot"]["urdf_sha256"] == panda_robot.urdf_sha256
    assert r.config["robot"]["rest"] == PANDA_READY
    assert r.config["gains"]["q_rest"] == PANDA_READY  # the robot's defaults, not the default arm's
    # The record alone (through JSON, as in a file) reruns the run: the robot is rebuilt from it.
    again = ts.simulate(config=json.loads(json.dumps(r.config)))
    assert again.metrics == r.metrics
    # Another robot than the record's is refused, naming both hashes.
    with pytest.raises(ts.TaskspaceError, match=panda_robot.urdf_sha256):
        ts.simulate(config=r.config, robot=ts.Robot.default_arm())
    # A record whose URDF text changed is another robot.
    edited = {**r.config["robot"], "urdf_text": (MODELS / "panda_arm7.urdf").read_text().replace('effort="87.0"', 'effort="80.0"')}
    with pytest.raises(ts.TaskspaceError, match="not the same robot"):
        ts.Robot.from_description(edited)


def test_default_gains_follow_the_robot(panda_robot):
    arm = ts.default_gains()
    assert arm["kqd"] == [6.0, 4.0, 2.0, 2.0, 0.5, 0.4, 0.35] and arm["alpha"] == 5.0
    g = ts.default_gains(panda_robot)
    assert g["q_rest"] == PANDA_READY and len(g["kqd"]) == 7 and g["kqd"] != arm["kqd"]
    # A singular rest posture is refused before any run: the iiwa's mid-range (all zeros) is straight up.
    iiwa = ts.Model.from_urdf(MODELS / "iiwa.urdf")
    with pytest.raises(ts.TaskspaceError, match="singular"):
        ts.Robot(iiwa, "lbr_iiwa_link_7")


def test_limit_metrics_are_in_results_tables_and_sweep_records():
    r = ts.simulate("khatib", period=1.0, trajectory={"half_width": 0.3, "half_height": 0.15, **SHORT})
    v = r.metrics.limits["velocity"]
    assert v["time"] > 0 and v["excess"] > 0 and v["joint"] in ts.Robot.default_arm().model.joint_names
    t = ts.table("ideal", laws=["vel"], periods=[2.0])
    assert "velocity_limit_excess_rad_s" in t.to_csv().splitlines()[0]
    assert t.get("vel", 2.0).limits["position"] == {"time": 0.0, "excess": 0.0, "joint": None}


@pytest.mark.parametrize("file_format", ["csv", "parquet"])
def test_two_robots_in_one_sweep_output_resume_correctly(tmp_path, panda_robot, file_format):
    pytest.importorskip("pyarrow") if file_format == "parquet" else None
    arm = ts.Robot.default_arm()
    out = tmp_path / f"r.{file_format}"
    runs = ts.grid(law=["acc2", "dyn1"], period=[2.0], trajectory=[SHORT])
    first = ts.sweep(runs, out=out, format=file_format, dataframe=False)
    # The same runs on another robot are other runs: not the default arm's numbers again.
    second = ts.sweep(runs, out=out, format=file_format, robot=panda_robot, dataframe=False)
    assert [r["robot"] for r in second] == [f"panda@{panda_robot.urdf_sha256[:12]}"] * 2
    assert all(a["rms_error"] != b["rms_error"] for a, b in zip(first, second))
    assert {r["run_id"] for r in first}.isdisjoint(r["run_id"] for r in second)
    reference = ts.simulate("dyn1", robot=panda_robot, period=2.0, trajectory=SHORT).metrics.rms_error
    assert second[1]["rms_error"] == pytest.approx(reference, rel=1e-12)
    # A robot axis in one grid: both robots resume from the same output, nothing is run again.
    both = ts.grid(robot=[arm, panda_robot], law=["acc2", "dyn1"], period=[2.0], trajectory=[SHORT])

    class NoRuns:
        def submit(self, *args, **kwargs):
            raise AssertionError("a run was redone although its record is in the output")

    resumed = ts.sweep(both, NoRuns(), out=out, format=file_format, dataframe=False)
    assert [r["rms_error"] for r in resumed] == [r["rms_error"] for r in first + second]
    assert [json.loads(r["config"])["robot"]["name"] for r in resumed] == ["sarcos_master_arm"] * 2 + ["panda"] * 2


def test_the_figure8_faces_each_arms_base_and_the_configuration_records_the_plane():
    # The default arm keeps its frontal x-z plane; the Panda's and the iiwa's hands rest in front of their bases
    # along x, so their figure-8 runs in the y-z plane (horizontal -y, to the right seen from the base).
    assert "plane" not in ts.figure8(2.0)
    arm = ts.experiment_config("acc2")
    assert arm["trajectory"]["plane"] == {"horizontal": [1.0, 0.0, 0.0], "vertical": [0.0, 0.0, 1.0]}
    for name in ["panda", "iiwa"]:
        robot = ts.Robot.bundled(name)
        config = ts.experiment_config("acc2", robot=robot, trajectory=SHORT)
        plane = config["trajectory"]["plane"]
        np.testing.assert_allclose(plane["horizontal"], [0.0, -1.0, 0.0], atol=1e-12)
        assert plane["vertical"] == [0.0, 0.0, 1.0]
        r = ts.simulate(config=config)
        assert r.config["trajectory"]["plane"] == plane and r.metrics.diverged_at is None
        np.testing.assert_allclose(r.plane, [plane["horizontal"], plane["vertical"]])
        # A controller of your own gets the same reference, from the task point (the iiwa's 10 cm tool offset
        # included), in the same plane.
        reference = ts.Trajectory.for_robot(robot, ts.figure8(2.0, **SHORT))
        np.testing.assert_allclose(reference.sample(r.t)[0], r.x_d, atol=1e-12)
        # A plane the user gives wins.
        xz = {"horizontal": [1.0, 0.0, 0.0], "vertical": [0.0, 0.0, 1.0]}
        assert ts.experiment_config("acc2", robot=robot, trajectory={"plane": xz})["trajectory"]["plane"] == xz
    with pytest.raises(ts.TaskspaceError, match="trajectory.plane is not given"):
        ts.Trajectory(ts.figure8(2.0), np.zeros(3))
