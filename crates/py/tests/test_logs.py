"""taskspace.logs: joint logs from MCAP, CSV and Parquet, the same numbers from each, and clear errors."""

import numpy as np
import pytest

import taskspace as ts
from taskspace.logs import JointLog, read_log, write_log

SHORT = dict(period=1.0, trajectory={"cycles": 1})


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    log = tmp_path_factory.mktemp("logs") / "run.mcap"
    return ts.simulate("khatib", condition="hydraulic", mcap=str(log), **SHORT), log


def same(a: JointLog, b: JointLog):
    assert a.joint_names == b.joint_names
    for signal in ("t", "q", "v", "tau_cmd", "tau"):
        np.testing.assert_array_equal(getattr(a, signal), getattr(b, signal), err_msg=signal)


def test_an_mcap_log_a_csv_and_a_parquet_file_hold_the_same_log(run, tmp_path):
    result, mcap = run
    from_run = JointLog.from_run(result)
    from_mcap = read_log(mcap, robot=ts.Robot.default_arm())
    same(from_mcap, from_run)
    assert len(from_mcap.t) == len(result.t) > 100 and from_mcap.joint_names == tuple(result_model_names(result))
    for suffix in (".csv", ".parquet"):
        same(read_log(write_log(from_mcap, tmp_path / f"log{suffix}")), from_run)
    assert "samples over" in repr(from_mcap) and "tau_cmd" in repr(from_mcap)


def result_model_names(result):
    return ts.Robot.from_description(result.config["robot"]).model.joint_names


def test_columns_in_another_order_come_back_in_the_robots(run, tmp_path):
    result, _ = run
    frame = JointLog.from_run(result).to_dataframe()
    shuffled = frame[["t"] + list(reversed(frame.columns[1:]))]
    shuffled.to_csv(tmp_path / "shuffled.csv", index=False, float_format="%.17g")
    arm = ts.Robot.default_arm()
    back = read_log(tmp_path / "shuffled.csv", robot=arm)
    assert back.joint_names == tuple(arm.model.joint_names)
    np.testing.assert_array_equal(back.q, result.q_measured)
    assert read_log(tmp_path / "shuffled.csv").joint_names == tuple(reversed(arm.model.joint_names))


def test_what_a_log_lacks_is_named_with_what_it_prevents(run, tmp_path):
    result, _ = run
    frame = JointLog.from_run(result).to_dataframe()
    only_q = frame[[c for c in frame.columns if c == "t" or c.startswith("q.")]]
    only_q.to_parquet(tmp_path / "q.parquet", index=False)
    log = read_log(tmp_path / "q.parquet")
    assert log.v is None and log.tau_cmd is None and log.tau is None
    with pytest.raises(ValueError, match=r"q\.parquet: no commanded torque: the actuator cannot be identified"):
        log.require("tau_cmd", "the actuator cannot be identified")
    np.testing.assert_array_equal(log.q, result.q_measured)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda f: f.drop(columns=["t"]), r"no time column 't'"),
        (lambda f: f.drop(columns=[c for c in f.columns if c.startswith("q.")]), r"no joint position columns"),
        (lambda f: f.drop(columns=["tau.R_EB"]), r"measured torque for some joints only: no column tau\.R_EB"),
        (lambda f: f.assign(extra=1.0), r"not part of the layout .*\['extra'\]"),
        (lambda f: f.assign(t=f["t"].where(f.index != 7, f["t"][6])), r"time does not increase at sample 7"),
        (lambda f: f.assign(**{"v.R_SFE": f["v.R_SFE"].where(f.index != 5, np.nan)}), r"v of joint R_SFE is not finite at sample 5"),
        (lambda f: f.iloc[:1], r"1 samples; a log needs at least 2"),
    ],
)
def test_bad_logs_are_refused_with_what_is_wrong(run, tmp_path, edit, message):
    result, _ = run
    path = tmp_path / "bad.csv"
    edit(JointLog.from_run(result).to_dataframe()).to_csv(path, index=False)
    with pytest.raises(ValueError, match=message):
        read_log(path)


def test_a_log_of_another_robot_and_files_that_are_not_logs_are_refused(run, tmp_path):
    _, mcap = run
    with pytest.raises(ValueError, match=r"not the robot's \(panda\): missing \['panda_joint1'.*not in the robot \['R_SFE'"):
        read_log(mcap, robot=ts.Robot.bundled("panda"))
    with pytest.raises(FileNotFoundError, match="no such log"):
        read_log(tmp_path / "nothing.mcap")
    (tmp_path / "log.txt").write_text("t,q.a\n0,1\n")
    with pytest.raises(ValueError, match=r"expected an \.mcap, \.csv or \.parquet log"):
        read_log(tmp_path / "log.txt")
    with pytest.raises(ValueError, match=r"must end in \.csv or \.parquet"):
        write_log(read_log(mcap), tmp_path / "log.json")
