"""The tuner (taskspace.tune) and gains files (taskspace.gains_file): tiny budgets on short figure-8s, so that
the tests are cheap; the real budget is a benchmark (see the crates/py README)."""

import dataclasses
import json
import subprocess

import numpy as np
import pytest

import taskspace as ts
from conftest import MODELS, ROOT
from taskspace import gains_file, sweeps
from taskspace import tune as tuning
from taskspace.__main__ import main

pytest.importorskip("optuna")

# One fast figure-8 cycle after the start-up: 4 s of simulated time per run.
SHORT = dict(periods=(2.0,), trajectory={"cycles": 1}, condition="hydraulic")


def tuned(law="acc1", trials=6, **kw):
    options = dict(SHORT, train_seeds=(1,), heldout_seeds=(7,), trials=trials, seed=3)
    options.update(kw)
    return tuning.tune(law, **options)


@pytest.fixture(scope="module")
def acc1():
    return tuned("acc1")


def rerun(law, gains, seeds, factor=1.0):
    g = tuning.scaled_gains(gains, factor)
    return [ts.simulate(law, gains=g, seed=s, period=2.0, trajectory={"cycles": 1}, condition="hydraulic").metrics for s in seeds]


def test_the_tuner_improves_on_the_default_gains_and_its_gains_meet_the_constraints(acc1):
    r = acc1
    assert r.feasible and r.gains is not None
    assert r.default.number == 0 and r.default.params == tuning._params_of("acc1", ts.default_gains(), ts.default_gains())
    assert r.best.score < 0.8 * r.default.score, (r.best.score, r.default.score)
    # held out: better than the defaults there too
    assert r.heldout["score"] < r.heldout_default["score"]
    # rerun the returned gains: no divergence, within the effort budget, stable at 1.5 x, the same score
    nominal = rerun("acc1", r.gains, (1,))
    assert all(not m.diverged for m in nominal)
    assert max(m.high_frequency_effort for m in nominal) <= tuning.EFFORT_BOUND
    assert nominal[0].rms_error == pytest.approx(r.best.score, rel=1e-12)
    assert all(not m.diverged for m in rerun("acc1", r.gains, (1,), factor=tuning.GAIN_MARGIN))
    # only the law's own gains are searched, in their ranges; the rest is the default
    assert set(r.best.params) == {"kp", "kd_ratio", "joint_scale", "alpha"}
    for p in tuning.search_space("acc1"):
        assert p.low <= r.best.params[p.name] <= p.high
    assert r.gains["q_rest"] == ts.default_gains()["q_rest"]
    assert "trial" in r.summary() and "binding" in r.summary()


def test_the_gain_margin_runs_are_made_wherever_they_can_change_the_result(acc1):
    # Trial 0 (the defaults) and every trial that meets the other constraints and beats the best feasible
    # trial so far; every trial better than the optimum is among them, so skipping the rest changes nothing.
    best_so_far = None
    for t in acc1.trials:
        nominal_ok = t.diverged == 0 and t.effort is not None and t.effort <= tuning.EFFORT_BOUND
        improves = nominal_ok and (best_so_far is None or t.score < best_so_far)
        assert (t.margin_diverged is not None) == (t.number == 0 or improves), t
        if t.feasible and (best_so_far is None or t.score < best_so_far):
            best_so_far = t.score
        if t.score < acc1.best.score and nominal_ok:
            assert t.margin_diverged is not None and t.margin_diverged > 0, t
    assert best_so_far == acc1.best.score and acc1.best.margin_diverged == 0
    assert any(t.margin_diverged is None for t in acc1.trials)  # the runs it saves


def test_search_spaces_hold_only_the_gains_each_law_uses():
    names = lambda law: [p.name for p in tuning.search_space(law)]  # noqa: E731
    assert names("vel-int") == names("vel") == ["kp", "joint_scale", "alpha"]
    assert names("hsu") == ["kp", "kd_ratio", "kn", "alpha"]
    assert names("dyn2") == ["kp", "kd_ratio", "joint_scale", "alpha"]
    g = tuning.gains_from_params("hsu", {"kp": 400.0, "kd_ratio": 0.5, "kn": 20.0, "alpha": 2.0}, ts.default_gains())
    assert (g["kp"], g["kd"], g["kp_orientation"], g["kn"], g["alpha"]) == (400.0, 20.0, 800.0, [20.0] * 7, 2.0)
    g1 = tuning.gains_from_params("vel-int", {"kp": 50.0, "joint_scale": 2.0, "alpha": 1.0}, ts.default_gains())
    assert g1["kqp"] == [2 * k for k in ts.default_gains()["kqp"]] and g1["kd"] == ts.default_gains()["kd"]
    m = tuning.scaled_gains(g1, 1.5)
    assert m["kp"] == 75.0 and m["kqd"] == [1.5 * k for k in g1["kqd"]] and m["q_rest"] == g1["q_rest"]


def test_the_same_seed_gives_the_same_result_and_an_interrupted_job_resumes_where_it_stopped(tmp_path, monkeypatch):
    reference = tuned("dyn2", trials=4)

    class Stop(Exception):
        pass

    def stop_after_two(done, total, best):
        if done == 2:
            raise Stop

    journal = tmp_path / "dyn2.jsonl"
    with pytest.raises(Stop):
        tuned("dyn2", trials=4, journal=journal, progress=stop_after_two)
    assert len(journal.read_text().splitlines()) == 1 + 2  # the setup and two finished trials
    calls = []
    real = sweeps.sweep
    monkeypatch.setattr(sweeps, "sweep", lambda *a, **k: calls.append(1) or real(*a, **k))
    resumed = tuned("dyn2", trials=4, journal=journal)
    # two trials replayed from the journal, two run (with their gain-margin runs where those are made), and
    # the two held-out evaluations
    margins = sum(t.margin_diverged is not None for t in reference.trials[2:])
    assert len(calls) == 2 + margins + 2
    assert [t.params for t in resumed.trials] == [t.params for t in reference.trials]
    assert [t.score for t in resumed.trials] == [t.score for t in reference.trials]
    assert resumed.gains == reference.gains
    # another setup refuses the journal
    with pytest.raises(ts.TaskspaceError, match="another tuning setup"):
        tuned("dyn2", trials=5, journal=journal)


def test_training_and_heldout_seeds_are_disjoint(acc1):
    assert set(acc1.setup["train_seeds"]).isdisjoint(acc1.setup["heldout_seeds"])
    assert acc1.heldout["seeds"] == acc1.setup["heldout_seeds"] == [7]
    with pytest.raises(ts.TaskspaceError, match="disjoint; both have \\[2\\]"):
        tuning.tune("acc1", train_seeds=(1, 2), heldout_seeds=(2, 3), trials=1)


def test_bad_input_is_refused_before_any_run(monkeypatch, tmp_path):
    monkeypatch.setattr(sweeps, "sweep", lambda *a, **k: pytest.fail("a run started"))
    with pytest.raises(ts.TaskspaceError, match="unknown control law 'khatbi'"):
        tuning.tune("khatbi", trials=1)
    with pytest.raises(ts.TaskspaceError, match="trials must be a positive integer, got 0"):
        tuning.tune("acc1", trials=0)
    with pytest.raises(ts.TaskspaceError, match="gain_margin"):
        tuning.tune("acc1", trials=1, gain_margin=0.5)
    with pytest.raises(ts.TaskspaceError, match="trajectory"):
        tuning.tune("acc1", trials=1, trajectory={"half_width": -1.0})
    with pytest.raises(ts.TaskspaceError, match="beyond its reach"):
        tuning.tune("acc1", trials=1, trajectory={"half_width": 2.0})  # a figure-8 outside the workspace
    panda = ts.Model.from_urdf(str(MODELS / "panda_arm7.urdf"))
    with pytest.raises(ts.TaskspaceError, match="panda_hnd"):
        ts.Robot(panda, "panda_hnd")
    assert main(["tune", "--law", "acc1", "--trials", "0", "--out", str(tmp_path / "g.json")]) == 2
    assert main(["tune", "--law", "acc9", "--out", str(tmp_path / "g.json")]) == 2
    code = main(
        ["tune", "--urdf", str(MODELS / "panda_arm7.urdf"), "--frame", "panda_hnd", "--out", str(tmp_path / "g.json")]
    )
    assert code == 2 and not (tmp_path / "g.json").exists()


def test_when_no_trial_meets_the_constraints_it_says_so_and_returns_no_gains():
    r = tuned("acc2", trials=2, effort_bound=1e-9)
    assert not r.feasible and r.gains is None and r.best is None and r.heldout is None
    assert r.least_violating is not None and r.least_violating.effort > 1e-9
    assert "no trial meets the constraints" in r.summary()
    assert r.to_dict()["gains"] is None


def test_an_infeasible_law_writes_and_reads_back_as_a_gains_file(tmp_path):
    # The least violating trial of an infeasible law may never have had the gain-margin runs (they run only
    # where they can change the result, and always for trial 0, the least violating one here, so the test makes
    # it one without): the file says so with null, which the Rust schema (figure8 --gains) reads too.
    r = tuned("acc2", trials=2, effort_bound=1e-9)
    r = dataclasses.replace(r, least_violating=dataclasses.replace(r.least_violating, number=1, margin_diverged=None))
    path = tmp_path / "g.json"
    gains_file.write_gains_file(path, [r], ts.Robot.default_arm())
    content = gains_file.read_gains_file(path, ts.Robot.default_arm())
    assert content["laws"]["acc2"]["gains"] is None
    assert content["laws"]["acc2"]["least_violating"]["margin_diverged"] is None


def test_warm_start_gains_are_tried_right_after_the_defaults(acc1):
    # A map cell starts from its neighbours' tuned gains: trial 1 is acc1's optimum, so with a budget of 2 the
    # result is at least as good as that optimum on its training seed (the same runs).
    r = tuned("acc1", trials=2, warm_start=[acc1.gains])
    assert r.trials[1].params == pytest.approx(acc1.best.params, rel=1e-12)
    assert r.trials[1].score == pytest.approx(acc1.best.score, rel=1e-12)
    assert r.best.score <= acc1.best.score
    assert r.setup["warm_start"] == [r.trials[1].params]
    # a point queued already (the same gains twice, or the default gains) is not queued again
    again = tuned("acc1", trials=2, warm_start=[acc1.gains, acc1.gains, ts.default_gains()], heldout_runs=False)
    assert again.setup["warm_start"] == [r.trials[1].params]
    assert again.heldout is None and again.heldout_default is None and "held-out seeds not run" in again.summary()
    # clipped into the search range, like the default gains
    far = dict(acc1.gains, kp=1e7)
    assert tuned("acc1", trials=2, warm_start=[far]).trials[1].params["kp"] == tuning.PARAMETERS["kp"].high


def test_a_posture_given_in_the_base_gains_is_kept():
    # The tuner used to overwrite q_rest with the robot's rest posture, whatever the base gains said.
    q_rest = [0.1, -0.4, 0.0, 1.5, 0.0, 0.1, 0.0]
    r = tuned("acc2", trials=2, base_gains=dict(ts.default_gains(), q_rest=q_rest))
    assert r.setup["base_gains"]["q_rest"] == q_rest and r.default.gains["q_rest"] == q_rest
    assert r.gains is None or r.gains["q_rest"] == q_rest


def test_the_summary_says_when_the_default_gains_break_a_constraint(acc1):
    # Law 4 from K_p = 10^4: its default trial chatters far over the effort budget and diverges at 1.5 x the
    # gains (and on the held-out seed); a feasible trial is tuned all the same.
    base = dict(ts.default_gains(), kp=1e4)
    r = tuned("acc1", trials=4, base_gains=base)
    d = r.default
    assert r.feasible and not d.feasible and d.margin_diverged == 1 and d.effort > tuning.EFFORT_BOUND
    summary = r.summary()
    broken = f"infeasible: 1 of 1 runs diverged at x1.5 gains, effort {d.effort:.4f} over the bound {tuning.EFFORT_BOUND}"
    assert f"(default {1e3 * d.score:.3f} mm, {broken})" in summary, summary
    assert r.heldout_default["diverged"] == 1 and "mm, 1 of 1 runs diverged)" in summary, summary
    # a feasible default is not called infeasible
    assert acc1.default.feasible and "infeasible" not in acc1.summary() and "runs diverged" not in acc1.summary()


def test_a_gains_file_runs_its_laws_and_refuses_another_robot_or_unknown_fields(acc1, tmp_path):
    path = tmp_path / "gains.json"
    robot = ts.Robot.default_arm()
    content = gains_file.write_gains_file(path, [acc1], robot, urdf="models/sarcos_master_arm.urdf")
    assert content["robot"]["urdf_sha256"] == gains_file.robot_record(robot)["urdf_sha256"]
    assert content["laws"]["acc1"]["gains"] == acc1.gains and content["trials"] == 6
    assert content["library_version"] == ts.__version__ and content["train_seeds"] == [1]
    # simulate and table with the file use the tuned gains
    a = ts.simulate("acc1", gains=str(path), condition="hydraulic", period=2.0, trajectory={"cycles": 1})
    b = ts.simulate("acc1", gains=acc1.gains, condition="hydraulic", period=2.0, trajectory={"cycles": 1})
    assert a.metrics == b.metrics and a.config == b.config
    t = ts.table("hydraulic", laws=["acc1"], periods=[2.0], gains=str(path))
    # (as Rust read them: serde_json's default float parser can be one ulp off Python's)
    assert t._data["gains_by_law"]["acc1"] == json.loads(ts._native.normalize_gains(json.dumps(acc1.gains)))
    assert t.get("acc1", 2.0).rms_error == ts.table("hydraulic", laws=["acc1"], periods=[2.0], gains=acc1.gains).get("acc1", 2.0).rms_error
    assert "acc1" in t.to_markdown()
    with pytest.raises(ts.TaskspaceError, match="no gains for khatib"):
        ts.table("hydraulic", laws=["khatib"], gains=str(path))
    # another robot: refused by hash
    panda = ts.Robot(ts.Model.from_urdf(str(MODELS / "panda_arm7.urdf")), "panda_hand_tcp", np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]))
    with pytest.raises(ts.TaskspaceError, match="tuned for another robot \\(urdf_sha256"):
        ts.simulate("acc1", robot=panda, gains=str(path))
    # unknown fields, anywhere: refused with their path
    for where, edit in [
        ("gains.json.seeed", lambda c: c.update(seeed=1)),
        ("gains.json.robot.hash", lambda c: c["robot"].update(hash="x")),
        ("gains.json.laws.acc1.scor", lambda c: c["laws"]["acc1"].update(scor=1)),
        ("gains.json.laws.acc1.gains", lambda c: c["laws"]["acc1"]["gains"].update(k_p=1)),
    ]:
        bad = json.loads(path.read_text())
        edit(bad)
        (tmp_path / "bad").mkdir(exist_ok=True)
        bad_path = tmp_path / "bad" / "gains.json"
        bad_path.write_text(json.dumps(bad))
        with pytest.raises(ts.TaskspaceError, match=where.replace(".", "\\.")):
            ts.simulate("acc1", gains=str(bad_path))


def test_figure8_runs_with_a_gains_file_and_refuses_a_wrong_one(acc1, examples, tmp_path):
    path = tmp_path / "acc1.json"
    content = gains_file.write_gains_file(path, [acc1], ts.Robot.default_arm())
    figure8 = lambda *args: subprocess.run(  # noqa: E731
        [examples["figure8"], *args], cwd=ROOT, capture_output=True, text=True, timeout=900
    )
    run = ["--speed", "fast", "--condition", "hydraulic", "--seed", "7"]
    done = figure8("acc1", *run, "--gains", str(path))
    assert done.returncode == 0, done.stderr
    # the Rust example runs the file's gains: Python's run with the same file, not the default gains
    tuned = ts.simulate("acc1", gains=str(path), condition="hydraulic", period=2.0, seed=7).metrics.rms_error
    default = ts.simulate("acc1", condition="hydraulic", period=2.0, seed=7).metrics.rms_error
    assert f"| {1e3 * tuned:.3f} |" in done.stdout and f"{1e3 * default:.3f}" not in done.stdout, done.stdout
    assert f"acc1: gains from {path} (tuned under `hydraulic`" in done.stderr
    # a file for another robot, for a law that does not run, with an unknown field: errors naming file and field
    other = figure8("acc1", *run, "--robot", "panda", "--gains", str(path))
    assert other.returncode == 1 and other.stderr.startswith(f"error: {path}: "), other.stderr
    assert "the gains file was tuned for another robot (robot.urdf_sha256 differs)" in other.stderr
    missing = figure8("khatib", *run, "--gains", str(path))
    assert missing.returncode == 1 and f"no gains file holds laws.khatib: {path} holds acc1" in missing.stderr, missing.stderr
    vel = tmp_path / "vel.json"
    vel.write_text(json.dumps(dict(content, laws={"vel": content["laws"]["acc1"]})))
    unused = figure8("acc1", *run, "--gains", str(path), "--gains", str(vel))
    assert unused.returncode == 1 and f"error: {vel}: laws: holds vel only, no law that runs" in unused.stderr, unused.stderr
    both = figure8("acc1", *run, "--gains", str(path), "--gains", str(path))
    assert both.returncode == 1 and "laws.acc1 is in more than one gains file" in both.stderr
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(dict(content, trails=60)))
    unknown = figure8("acc1", *run, "--gains", str(bad))
    assert unknown.returncode == 1 and f"gains file {bad}: unknown field `trails`" in unknown.stderr, unknown.stderr
    assert figure8("acc1", *run, "--gains", str(path), "--kp", "100").returncode == 2  # one or the other


def test_the_bundled_gains_reproduce_their_heldout_results_in_python_and_rust(examples, tmp_path):
    name = "bundled:sarcos-hydraulic"
    assert gains_file.BUNDLED_GAINS == ("sarcos-hydraulic", "sarcos-identified-consistent", "panda-hydraulic", "iiwa-hydraulic")
    content = gains_file.read_gains_file(name, ts.Robot.default_arm())
    # tuned under the preset as it is today (every field written out as Rust reads it)
    assert json.loads(ts._native.normalize_condition(json.dumps(content["condition"]))) == ts.condition("hydraulic")
    assert content["heldout_seeds"] == [101, 102, 103]
    assert set(content["train_seeds"]).isdisjoint(content["heldout_seeds"]) and content["trials"] == 60
    law = "khatib"
    entry = content["laws"][law]
    # the held-out median at 2 s per cycle, recomputed from the bundled gains by simulate ...
    runs = {s: ts.simulate(law, gains=name, condition="hydraulic", period=2.0, seed=s).metrics for s in content["heldout_seeds"]}
    assert np.median([m.rms_error for m in runs.values()]) == pytest.approx(entry["heldout"]["rms_by_period"]["2.0"], rel=1e-12)
    # ... by table, and by the Rust example from the same name
    t = ts.table("hydraulic", laws=[law], periods=[2.0], gains=name, seed=101)
    assert t.get(law, 2.0).rms_error == runs[101].rms_error
    log = tmp_path / "khatib.mcap"
    done = subprocess.run(
        [examples["figure8"], law, "--speed", "fast", "--condition", "hydraulic", "--seed", "101", "--gains", name, "--mcap", str(log)],
        cwd=ROOT, capture_output=True, text=True, timeout=900,
    )
    assert done.returncode == 0, done.stderr
    assert ts.read_mcap(log).config["gains"] == t._data["gains_by_law"][law]
    assert f"| {1e3 * runs[101].rms_error:.3f} |" in done.stdout
    with pytest.raises(ts.TaskspaceError, match="unknown bundled gains file 'sarcos-ideal'"):
        ts.simulate(law, gains="bundled:sarcos-ideal")


@pytest.mark.parametrize("robot, condition", [("panda", "hydraulic"), ("iiwa", "hydraulic"), ("sarcos", "identified-consistent")])
def test_the_other_bundled_gains_fit_their_robot_only_and_reproduce_their_heldout_results(robot, condition):
    arm = ts.Robot.bundled(robot)
    name = f"bundled:{robot}-{condition}"
    content = gains_file.read_gains_file(name, arm)
    assert content["robot"]["urdf"] == f"bundled:{robot}" and content["trials"] == 60
    assert json.loads(ts._native.normalize_condition(json.dumps(content["condition"]))) == ts.condition(condition)
    other = ts.Robot.bundled("iiwa" if robot == "panda" else "panda")
    with pytest.raises(ts.TaskspaceError, match="urdf_sha256"):
        ts.simulate("acc2", robot=other, gains=name, condition=condition)
    law = "acc2"
    rms = [
        ts.simulate(law, robot=arm, gains=name, condition=condition, period=2.0, seed=s).metrics.rms_error
        for s in content["heldout_seeds"]
    ]
    assert np.median(rms) == pytest.approx(content["laws"][law]["heldout"]["rms_by_period"]["2.0"], rel=1e-12)


def test_closed_loop_gains_by_meaning_from_python():
    robot = ts.Robot.default_arm()
    conv = ts.closed_loop_gains("khatib", task_bandwidth=12.0, null_bandwidth=4.0, null_damping=0.8)
    m = ts.crba(robot.model, np.asarray(robot.rest))
    assert conv["law"] == "khatib" and conv["gains"]["kp"] == 144.0 and conv["realised"]["null_damping"] == 0.8
    assert np.allclose(conv["gains"]["kqd"], 2 * 0.8 * 4.0 * np.diag(m))
    assert np.allclose(conv["posture_stiffness"], 16.0 * np.diag(m))
    hsu = ts.closed_loop_gains("hsu", null_bandwidth=4.0, null_damping=0.8)
    assert hsu["realised"]["null_damping"] == 1.0  # Hsu's null space has real poles only
    r = ts.simulate("vel", gains=ts.closed_loop_gains("vel")["gains"], period=2.0, trajectory={"cycles": 1})
    assert not r.metrics.diverged and r.config["gains"]["kp"] == 10.0
    with pytest.raises(ts.TaskspaceError, match="unknown field `task_bandwith`"):
        ts.closed_loop_gains("khatib", task_bandwith=3.0)
    with pytest.raises(ts.TaskspaceError, match="closed_loop.task_damping"):
        ts.closed_loop_gains("khatib", task_damping=0.0)



def test_the_tune_command_writes_a_gains_file_and_resumes(tmp_path, capsys):
    out = tmp_path / "gains.json"
    args = ["tune", "--law", "acc1", "vel", "--trials", "2", "--periods", "2", "--cycles", "1"]
    args += ["--train-seeds", "1", "--heldout-seeds", "2", "--out", str(out)]
    assert main(args) == 0
    content = gains_file.read_gains_file(out, ts.Robot.default_arm())
    assert list(content["laws"]) == ["acc1", "vel"] and content["trials"] == 2
    assert (tmp_path / "gains.json.trials" / "acc1.jsonl").exists()
    captured = capsys.readouterr()
    assert "acc1" in captured.out and "2/2" in captured.err
    # a rerun replays the journals: the same file
    first = out.read_text()
    assert main(args) == 0
    assert out.read_text() == first


def test_a_diverged_run_scores_at_the_divergence_limit_of_its_own_trajectory():
    # The simulator's limit is 2.5 x the trajectory's size (at least 0.1 x the reach): 0.5 m on the default
    # figure-8, 1 m on one twice as wide; the score of a diverged run follows it (it was 0.5 m for any size).
    arm = ts.Robot.default_arm()
    assert tuning.diverged_error(arm, ts.figure8(2.0)) == pytest.approx(0.5, rel=1e-12)
    assert tuning.diverged_error(arm, ts.figure8(2.0, half_width=0.2)) == pytest.approx(1.0, rel=1e-12)
    tiny = tuning.diverged_error(arm, ts.figure8(2.0, half_width=0.001, half_height=0.001))
    assert 0.1 < tiny < 0.4, tiny  # the floor: 0.25 x the default arm's reach
    runs = [
        {"kind": "nominal", "seed": 1, "period": p, "rms_error": rms, "diverged_at": at, "high_frequency_effort": None}
        for p, rms, at in ((2.0, None, 0.7), (4.0, 0.002, None))
    ]
    r = tuning._evaluate(0, {}, {}, runs, (1,), (2.0, 4.0), tuning.EFFORT_BOUND, 1.0)
    assert r.score == pytest.approx((1.0 + 0.002) / 2) and r.diverged == 1 and not r.feasible
    assert tuning._heldout(runs, (1,), (2.0, 4.0), 1.0)["score"] == pytest.approx((1.0 + 0.002) / 2)
