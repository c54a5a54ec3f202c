"""taskspace.recommend and ``python -m taskspace recommend``: from a log of a simulated arm whose parameters the
pipeline is not told (a seeded random true plant) to a recommended law, checked against the truth: the twin's
friction, valve lag and delay against the true plant's, and the recommended law on the true plant against the
best law tuned on the true plant itself (the oracle the pipeline never sees). Tiny budgets (one short figure-8
cycle, one training seed); scripts/check-recommend.sh runs the oracle check at a real budget."""

import copy
import dataclasses
import json
import statistics
from pathlib import Path

import numpy as np
import pytest

import taskspace as ts
from conftest import MODELS
from taskspace import recommend as recommend_module
from taskspace import sweeps
from taskspace import tune as tuning
from taskspace.__main__ import main
from taskspace.logs import read_log, write_log
from taskspace.recommend import LawScore, Recommendation, base_friction, draw_twin, simulable, twin_condition, twin_misfits
from taskspace.twin import Estimate, identify_twin, plant_rate
from test_twin import excited_log, true_friction, within

pytest.importorskip("optuna")

#: The tests' budget: one fast figure-8 cycle, one training seed, eight held-out draws (the controller model error that each seed draws varies the score by a factor of 2 between seeds, so fewer draws rank by luck).
BUDGET = dict(trials=12, train_seeds=(1,), heldout_draws=8, periods=(2.0,), trajectory={"cycles": 1}, seed=0)
#: Seeds of the true plant on which the recommended and the oracle's laws are compared (neither tuner saw them).
TRUTH_SEEDS = tuple(range(201, 209))
HYDRAULIC_FLOOR = {"coulomb": 0.002, "viscous": 0.01}


def true_plant(seed):
    """A random true plant (the hydraulic condition with its friction floor, a random friction scale, valve lag,
    sensor noise and delay), and its parameters."""
    rng = np.random.default_rng(seed)
    truth = dict(
        friction_scale=float(rng.uniform(0.8, 2.0)),
        valve=float(rng.uniform(0.003, 0.012)),
        q_noise=float(rng.uniform(3e-5, 2e-4)),
        v_noise=float(rng.uniform(0.003, 0.02)),
        delay=int(rng.integers(0, 4)),
    )
    condition = ts.condition(
        "hydraulic",
        plant={"valve_time_constant": truth["valve"], "friction_scale": truth["friction_scale"]},
        sensors={"q_noise_std": truth["q_noise"], "v_noise_std": truth["v_noise"], "delay_periods": truth["delay"]},
    )
    return condition, truth


def true_hydraulic_plant(seed):
    """A random true hydraulic plant (the ``sarcos`` condition with a random servo bandwidth, friction scale, sensor
    noise and delay), and its parameters."""
    rng = np.random.default_rng(seed)
    truth = dict(
        bandwidth_hz=float(rng.uniform(15.0, 50.0)),
        friction_scale=float(rng.uniform(0.8, 2.0)),
        q_noise=float(rng.uniform(3e-5, 2e-4)),
        delay=int(rng.integers(0, 4)),
    )
    condition = ts.condition(
        "sarcos",
        plant={"actuator": {"kind": "hydraulic", "torque_bandwidth_hz": truth["bandwidth_hz"]}, "friction_scale": truth["friction_scale"]},
        sensors={"q_noise_std": truth["q_noise"], "delay_periods": truth["delay"]},
    )
    return condition, truth


def true_scores(robot, condition, gains_by_law, periods, trajectory, seeds=TRUTH_SEEDS):
    """Each law's score on the true plant: the median over ``seeds`` of the mean over the speeds of the RMS task
    error, a divergence counting as the tuner's divergence error (the tuner's own held-out score)."""
    configs = [
        ts.experiment_config(law, robot=robot, condition=condition, period=p, trajectory=trajectory, gains=g, seed=s)
        for law, g in gains_by_law.items()
        for s in seeds
        for p in periods
    ]
    records = iter(ts.sweep(configs, robot=robot, max_workers=1, dataframe=False))
    diverged_as = tuning.diverged_error(robot, configs[0]["trajectory"])
    out = {}
    for law in gains_by_law:
        per_seed = []
        for _ in seeds:
            runs = [next(records) for _ in periods]
            per_seed.append(statistics.fmean(diverged_as if r["diverged_at"] is not None else r["rms_error"] for r in runs))
        out[law] = statistics.median(per_seed)
    return out


def oracle(robot, condition, budget, base_gains=None):
    """Every law tuned on the true plant by the same procedure and budget, scored on :data:`TRUTH_SEEDS`
    (``base_gains``: the tuner's starting gains, default the robot's; recommend starts from the nominal arm's)."""
    tuned = {}
    for law in ts.LAWS:
        r = tuning.tune(
            law,
            condition=condition,
            robot=robot,
            base_gains=base_gains,
            trials=budget["trials"],
            train_seeds=budget["train_seeds"],
            heldout_seeds=TRUTH_SEEDS,
            periods=budget["periods"],
            trajectory=budget["trajectory"],
            seed=budget["seed"],
            heldout_runs=False,
            max_workers=1,
        )
        if r.feasible:
            tuned[law] = r.gains
    return true_scores(robot, condition, tuned, budget["periods"], budget["trajectory"])


def cli(log_path, out, *extra):
    b = BUDGET
    return main(
        ["recommend", str(log_path), "--out", str(out), "--trials", str(b["trials"]), "--train-seeds", *map(str, b["train_seeds"]),
         "--heldout-draws", str(b["heldout_draws"]), "--periods", *map(str, b["periods"]), "--cycles", str(b["trajectory"]["cycles"]),
         "--seed", str(b["seed"]), "--workers", "1", *extra]
    )


ARM = ts.Robot.default_arm()
TRUE_CONDITION, TRUTH = true_plant(19)
URDF_OPTIONS = ("--urdf", str(MODELS / "sarcos_master_arm.urdf"), "--frame", "hand", "--rest", ",".join(map(repr, map(float, ARM.rest))))


@pytest.fixture(scope="module")
def log_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "arm.csv"
    write_log(excited_log(ARM, TRUE_CONDITION), path)
    return path


@pytest.fixture(scope="module")
def run(log_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("recommend")
    assert cli(log_file, out, *URDF_OPTIONS) == 0
    return out


def test_the_command_writes_the_twin_the_gains_and_a_report_ranking_every_law(run):
    for name in ("twin/condition.json", "twin/robot.urdf", "twin/estimate.json", "recommendation.json", "report.md", "ranking.png", "twin.png"):
        assert (run / name).stat().st_size > 0, name
    result = json.loads((run / "recommendation.json").read_text())
    # the true plant's valve is a first-order lag: its twin reproduces the log, so the verdict stands
    assert result["unreliable"] == [] and result["verdict"].startswith("Recommended: ")
    rows = {r["law"]: r for r in result["rows"]}
    assert sorted(rows) == sorted(ts.LAWS)
    for law, r in rows.items():
        content = ts.gains_file.read_gains_file(run / r["gains_file"])
        assert list(content["laws"]) == [law] and content["condition"]["name"] == "twin"
        assert (content["laws"][law]["gains"] is None) == (not r["feasible"])
    feasible = [r for r in result["rows"] if r["feasible"]]
    assert feasible, "no law is feasible on the twin"
    # ranked 1..k in the order of (diverged, median), infeasible laws unranked and last
    assert [r["rank"] for r in feasible] == list(range(1, len(feasible) + 1))
    assert [(r["diverged_draws"] > 0, r["median"]) for r in feasible] == sorted((r["diverged_draws"] > 0, r["median"]) for r in feasible)
    assert all(r["rank"] is None and r["median"] is None for r in result["rows"] if not r["feasible"])
    assert result["recommended"] == feasible[0]["law"]
    for r in feasible:
        assert len(r["scores"]) == BUDGET["heldout_draws"] and r["low"] <= r["median"] <= r["high"]
    if len(feasible) > 1:
        assert result["margin"] == pytest.approx(feasible[1]["median"] - feasible[0]["median"])
        assert result["significant"] == (not feasible[0]["low"] <= feasible[1]["median"] <= feasible[0]["high"])
    report = (run / "report.md").read_text()
    assert result["verdict"] in report and "ranking.png" in report and "twin.png" in report
    assert "its own inertias (the log gave none" in report and "too few for the inertias" in report and "trials: `12`" in report
    for law in ts.LAWS:
        assert f"| {law}" in report


def test_a_log_that_excites_everything_gets_no_excitation(run):
    report = (run / "report.md").read_text()
    assert "## What the log could not excite" not in report and "taskspace excite" not in report
    assert not (run / "excitation").exists()


def test_what_the_log_could_not_excite_is_reported_with_an_excitation_for_it(tmp_path):
    """A log in which R_WR stands still: the report lists its friction under "What the log could not excite",
    and ``excitation/`` holds an excitation of R_WR alone with the command line that designs it again."""
    wrist = ARM.model.joint_names.index("R_WR")
    log = excited_log(ARM, TRUE_CONDITION, seconds=1.5, amplitude=np.where(np.arange(7) == wrist, 0.0, 0.2))
    with pytest.warns(ts.twin.TwinWarning, match="joint R_WR barely moves"):
        twin = identify_twin(log, ARM, replicates=50)
    row = LawScore("vel", "gains/vel.json", True, {}, scores=(0.030, 0.035), rank=1)
    settings = {"heldout_draws": 2, "draw_seeds": [101, 102], "trajectory": {"cycles": 1}}
    out = tmp_path / "out"
    out.mkdir()
    rec = Recommendation(twin=twin, condition={}, robot_urdf=Path("twin/robot.urdf"), rows=(row,), draw_seeds=(101, 102),
                         recommended="vel", runner_up=None, margin=None, significant=None, wins=None, settings=settings,
                         warnings=twin.warnings, out=out)
    recommend_module._write_report(rec, ARM, ts.condition("hydraulic"))
    report = (out / "report.md").read_text()
    section = report.split("## What the log could not excite")[1].split("## Warnings")[0]
    assert "| R_WR viscous friction | joint R_WR barely moves: " in section and "| R_WR Coulomb friction |" in section
    assert "R_SFE" not in section and "condition number" in section
    command = f"python -m taskspace excite --robot sarcos --joints R_WR --rate 500 --out {out / 'excitation'}"
    assert f"```sh\n{command}\n```" in section
    written = json.loads((out / "excitation/excitation.json").read_text())
    assert written["moving"] == ["R_WR"] and written["command"] == command
    assert (out / "excitation/excitation.csv").read_text().startswith("t,q.R_SFE,")
    # the command designs the same excitation again
    assert main(command.split()[3:]) == 0
    again = json.loads((out / "excitation/excitation.json").read_text())
    assert again["a"] == written["a"] and again["offset"] == written["offset"] and again["command"] == command


def test_the_twin_carries_the_true_plants_friction_valve_and_delay(run):
    estimate = json.loads((run / "twin/estimate.json").read_text())
    urdf = ts.Model.from_urdf(run / "twin/robot.urdf")
    viscous, coulomb = true_friction(ARM.model, TRUTH["friction_scale"], HYDRAULIC_FLOOR)
    for joint, identified, b, f in zip(urdf.joints, estimate["friction"]["joints"], viscous, coulomb):
        assert identified["joint"] == joint.name and identified["viscous"]["determined"]
        # the URDF holds exactly the identified numbers, and they are the truth's
        assert joint.damping == identified["viscous"]["value"] and joint.friction == identified["coulomb"]["value"]
        assert within(joint.damping, b, 0.1, 0.01) and within(joint.friction, f, 0.1, 0.01), (joint.name, joint.damping, b, joint.friction, f)
    # 2 s of log are too few for the inertias: the twin keeps the nominal URDF's (test_inertia.py writes identified
    # ones through twin_urdf)
    assert estimate["inertia"] is None and "too few" in estimate["not_identified"]["inertia"]
    assert [j.mass for j in urdf.joints] == [j.mass for j in ARM.model.joints]
    condition = ts.condition(json.loads((run / "twin/condition.json").read_text()))
    assert condition["plant"]["friction_scale"] == 1.0 and condition["plant"]["friction_floor"] is None
    assert within(condition["plant"]["valve_time_constant"], TRUTH["valve"], 0.02)
    assert condition["sensors"]["delay_periods"] == TRUTH["delay"]
    assert within(condition["sensors"]["q_noise_std"], TRUTH["q_noise"], 0.1)
    assert condition["controller_model"] == ts.condition("hydraulic")["controller_model"]
    # the plant of the twin uses the URDF's friction as it is: a run on it is a run on the identified numbers
    twin_arm = ts.Robot(urdf, "hand", ARM.rest, ARM.task_offset)
    assert ts.simulate("acc2", robot=twin_arm, condition=condition, period=2.0, trajectory={"cycles": 1}).metrics.rms_error is not None


def test_the_recommended_law_on_the_true_plant_is_within_10_percent_of_the_oracle(run):
    result = json.loads((run / "recommendation.json").read_text())
    law = result["recommended"]
    gains = ts.gains_file.gains_for(run / f"gains/{law}.json", law, ts.Robot(ts.Model.from_urdf(run / "twin/robot.urdf"), "hand", ARM.rest))
    mine = true_scores(ARM, TRUE_CONDITION, {law: gains}, BUDGET["periods"], BUDGET["trajectory"])[law]
    best = oracle(ARM, TRUE_CONDITION, BUDGET)
    best_law = min(best, key=best.get)
    print(f"recommended {law}: {1e3 * mine:.3f} mm on the true plant; oracle {best_law}: {1e3 * best[best_law]:.3f} mm; {best}")
    assert mine <= 1.1 * best[best_law], (law, mine, best_law, best[best_law])


def test_a_rerun_replays_every_trial_and_heldout_run(run, log_file, monkeypatch):
    before = (run / "recommendation.json").read_text()
    journals = {p.name: p.read_text() for p in (run / "journals").iterdir()}
    runs = []
    real = sweeps.run_record
    monkeypatch.setattr(sweeps, "run_record", lambda *a, **k: runs.append(a) or real(*a, **k))
    assert cli(log_file, run, *URDF_OPTIONS) == 0
    assert runs == []
    assert {p.name: p.read_text() for p in (run / "journals").iterdir()} == journals
    assert (run / "recommendation.json").read_text() == before


def test_draws_spread_what_was_determined_and_keep_the_base_for_the_rest(log_file):
    log = ts.logs.read_log(log_file, robot=ARM)
    twin = identify_twin(log, ARM, replicates=50)
    nominal = twin_condition(twin)
    a, friction_a = draw_twin(twin, ARM, "hydraulic", 101)
    b, _ = draw_twin(twin, ARM, "hydraulic", 102)
    assert draw_twin(twin, ARM, "hydraulic", 101) == (a, friction_a)  # seeded
    assert a["plant"]["valve_time_constant"] != nominal["plant"]["valve_time_constant"]
    assert a["sensors"]["q_noise_std"] != b["sensors"]["q_noise_std"]
    se = twin.sensors.q_noise_std.std_error
    assert abs(a["sensors"]["q_noise_std"] - twin.sensors.q_noise_std.value) < 5 * se
    # an undetermined valve lag and joint friction are the base's in every draw
    why = "not excited"
    j0 = twin.friction.joints[0]
    undetermined = dataclasses.replace(
        twin,
        actuator=dataclasses.replace(twin.actuator, time_constant=Estimate.undetermined(0.5, why)),
        friction=dataclasses.replace(
            twin.friction,
            joints=(dataclasses.replace(j0, viscous=Estimate.undetermined(9.0, why), coulomb=Estimate.undetermined(9.0, why)), *twin.friction.joints[1:]),
        ),
    )
    c, friction_c = draw_twin(undetermined, ARM, "hydraulic", 101)
    assert c["plant"]["valve_time_constant"] == ts.condition("hydraulic")["plant"]["valve_time_constant"]
    assert friction_c[j0.joint] == base_friction(ARM, "hydraulic")[j0.joint]


def test_bad_logs_unknown_frames_and_other_joints_are_clear_errors(log_file, tmp_path, capsys):
    log = ts.logs.read_log(log_file)
    bad = dataclasses.replace(log, tau=np.where(np.arange(len(log.t))[:, None] == 30, np.nan, log.tau))
    write_log(bad, tmp_path / "bad.csv")
    assert cli(tmp_path / "bad.csv", tmp_path / "out", *URDF_OPTIONS) == 2
    assert "tau of joint R_SFE is not finite at sample 30" in capsys.readouterr().err
    assert cli(log_file, tmp_path / "out", "--urdf", str(MODELS / "sarcos_master_arm.urdf"), "--frame", "nope") == 2
    assert "no frame named 'nope'" in capsys.readouterr().err
    assert cli(log_file, tmp_path / "out", "--robot", "panda") == 2
    err = capsys.readouterr().err
    assert "the log's joints are not the robot's" in err and "panda_joint1" in err
    assert cli(tmp_path / "missing.csv", tmp_path / "out") == 2
    assert "no such log" in capsys.readouterr().err


def test_a_law_ranked_first_for_not_diverging_says_so_not_a_negative_margin():
    """The ranking puts the laws that diverged on no draw first; when the runner-up has the lower median but
    diverged, the verdict says why the first is first instead of a margin 'better' by a negative amount."""
    robust = LawScore("vel", "gains/vel.json", True, {}, scores=(0.030, 0.035, 0.040), diverged_draws=0, rank=1)
    fragile = LawScore("vel-int", "gains/vel-int.json", True, {}, scores=(0.002, 0.003, 0.5), diverged_draws=1, rank=2)
    rec = Recommendation(twin=None, condition={}, robot_urdf=Path("twin/robot.urdf"), rows=(robust, fragile),
                         draw_seeds=(101, 102, 103), recommended="vel", runner_up="vel-int",
                         margin=fragile.median - robust.median, significant=None, wins=1, settings={})
    verdict = rec.verdict()
    assert "diverged on no draw" in verdict and "vel-int has a median 32.000 mm lower" in verdict, verdict
    assert "better than the runner-up" not in verdict, verdict
    # a twin that does not reproduce its log says so first, whatever its numbers
    doubtful = dataclasses.replace(rec, unreliable=("the twin's actuator leaves 94% unexplained",))
    assert doubtful.verdict() == f"Unreliable (the twin's actuator leaves 94% unexplained): {verdict}"
    # ranked by the medians (neither diverged): the margin as before
    calm = dataclasses.replace(fragile, scores=(0.036, 0.038, 0.05), diverged_draws=0)
    rec = dataclasses.replace(rec, rows=(robust, calm), margin=calm.median - robust.median, significant=False, wins=3)
    assert "3.000 mm better than the runner-up vel-int (not significant" in rec.verdict(), rec.verdict()


def test_an_identified_condition_is_made_one_the_simulator_runs():
    """A real log's rate drifts by ppm and need not divide the plant's; an ideal source's round-off lag is below
    one plant step: the twin's condition snaps, re-rates and zeroes them, saying so, and the simulator takes it."""
    base = ts.condition("hydraulic")
    drifted, notes = simulable({**base, "control_rate_hz": 999.997})
    assert drifted["control_rate_hz"] == 1000.0 and drifted["plant"]["rate_hz"] == base["plant"]["rate_hz"]
    assert notes == ["the log's rate of 999.997 Hz is taken as 1000 Hz"]
    odd, notes = simulable({**base, "control_rate_hz": 333.0})
    assert odd["plant"]["rate_hz"] == 7 * 333.0 and "7 steps per control period" in notes[0]
    quick = copy.deepcopy(base)
    quick["plant"]["valve_time_constant"] = 5e-5
    ideal, notes = simulable(quick)
    assert ideal["plant"]["valve_time_constant"] == 0.0 and "ideal torque source" in notes[0]
    for cond in (drifted, odd, ideal):
        run = ts.simulate("khatib", condition=cond, period=1.0, trajectory={"cycles": 1})
        assert not run.metrics.diverged
    assert simulable(base) == (base, [])


def test_a_twin_whose_actuator_is_no_first_order_lag_is_unreliable(log_file):
    twin = identify_twin(read_log(log_file, robot=ARM), ARM)
    assert twin_misfits(twin) == () and twin.actuator_kind == "valve" and twin.hydraulic is None
    servo = dataclasses.replace(twin, actuator=dataclasses.replace(twin.actuator, relative_misfit=0.94))
    (why,) = twin_misfits(servo)
    assert "94% of the delivered torque's changes unexplained" in why


@pytest.fixture(scope="module")
def hydraulic_twin():
    condition, truth = true_hydraulic_plant(29)
    log = excited_log(ARM, condition, seconds=2.0)
    with pytest.warns(ts.twin.TwinWarning, match="not a first-order lag"):
        return identify_twin(log, ARM, replicates=50), truth


def test_a_hydraulic_log_gets_a_hydraulic_twin_at_its_bandwidth_whatever_the_base(hydraulic_twin):
    twin, truth = hydraulic_twin
    h = twin.hydraulic
    print(f"true {truth}; identified {h.bandwidth_hz}, replay misfit {h.replay_misfit:.3f} (first-order {h.first_order_replay_misfit:.3f}), window {h.window}")
    assert twin.actuator_kind == "hydraulic" and twin_misfits(twin) == ()
    assert within(h.bandwidth_hz.value, truth["bandwidth_hz"], 0.05) and 0.0 < h.bandwidth_hz.std_error < 0.1 * h.bandwidth_hz.value
    assert h.replay_misfit < 0.5 * h.first_order_replay_misfit
    for base in ("hydraulic", "sarcos", "ideal"):
        cond = twin_condition(twin, base)
        assert cond["plant"]["actuator"] == {**ts.condition("sarcos")["plant"]["actuator"], "torque_bandwidth_hz": h.bandwidth_hz.value}
        assert cond["plant"]["valve_time_constant"] == 0.0 and cond["sensors"]["delay_periods"] == truth["delay"]
    # a servo that replays its log badly makes the verdict unreliable
    (why,) = twin_misfits(dataclasses.replace(twin, hydraulic=dataclasses.replace(h, replay_misfit=0.31)))
    assert "leaves 31% of the torque an ideal source would" in why
    # and a valve twin on a hydraulic base gets the valve, not the base's servo
    valve = dataclasses.replace(twin, hydraulic=None)
    cond = twin_condition(valve, "sarcos")
    assert cond["plant"]["actuator"] == {"kind": "valve"} and cond["plant"]["valve_time_constant"] == twin.actuator.time_constant.value


def test_hydraulic_draws_spread_the_bandwidth(hydraulic_twin):
    twin, _ = hydraulic_twin
    h = twin.hydraulic.bandwidth_hz
    drawn = [draw_twin(twin, ARM, "hydraulic", s)[0]["plant"]["actuator"]["torque_bandwidth_hz"] for s in (101, 102, 103)]
    assert len(set(drawn)) == 3 and all(abs(f - h.value) < 5 * h.std_error for f in drawn)
    assert all(draw_twin(twin, ARM, "hydraulic", 101)[0]["plant"]["valve_time_constant"] == 0.0 for _ in range(1))


def test_the_twins_plant_rate_is_a_multiple_of_the_logs_and_the_servos():
    assert plant_rate(2000.0, 500.0, 2000.0) == 2000.0
    assert plant_rate(2000.0, 300.0) == 2100.0
    assert plant_rate(2000.0, 400.0, 2000.0) == 2000.0
    assert plant_rate(2000.0, 600.0, 2000.0) == 6000.0
    with pytest.raises(ValueError, match="no plant rate of up to .* steps per control period"):
        plant_rate(2000.0, 333.3, 2000.0)
