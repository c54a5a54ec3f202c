"""The report: the reduced study (``--quick``) runs every stage and writes a complete, self-consistent report;
the verdicts follow the data; bad arguments fail before any run."""

import copy
import csv
import json

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

import taskspace as ts  # noqa: E402
from taskspace.__main__ import main  # noqa: E402
from taskspace.report import QUICK, build_report  # noqa: E402
from taskspace.report.claims import check_claims, law_scores, paper_order, ranking  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"
SECTIONS = ("## Summary", "## Setup", "## Table I", "## Figures 2 and 3", "## Discussion", "## Sensitivity", "## Null-space motion", "## Contact and windup", "## Identification", "## Settings")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    (out / "notes.txt").write_text("mine")
    path = build_report(out, quick=True)
    return out, path.read_text(), json.loads((out / "data" / "study.json").read_text())


def test_every_section_and_figure_is_there(report):
    out, text, _study = report
    for heading in SECTIONS:
        assert heading in text, heading
    links = [line.split("](")[1].rstrip(")") for line in text.splitlines() if line.startswith("![")]
    assert len(links) >= 8
    for link in links:
        data = (out / link).read_bytes()
        assert data[:8] == PNG and len(data) > 10_000, link
    assert (out / "notes.txt").read_text() == "mine", "a file the user put there must survive"
    assert "--quick" in text and "reduced study" in text


def test_the_limits_and_the_posture_error_are_in_the_data_and_the_text(report):
    out, text, study = report
    record = study["tables"]["hydraulic"]["cells"]["khatib"]["2.0"][0]
    for key in ("posture_error", "position_limit_time", "velocity_limit_excess", "torque_limit_time"):
        assert record[key] is not None, key
    row = next(csv.DictReader((out / "data" / "table_i.csv").open()))
    assert float(row["posture_error"]) > 0.0 and row["velocity_limit_time"] != ""
    line = next(line for line in text.splitlines() if line.startswith("Joint limits over the whole run"))
    for name in ("ideal", "hydraulic", "identified-ls", "identified-consistent"):
        assert f"`{name}`: " in line, line
    assert "not recorded" not in line, line


def test_data_files_hold_every_run(report):
    out, _text, study = report
    rows = list(csv.DictReader((out / "data" / "table_i.csv").open()))
    assert len(rows) == 4 * 8 * 3 * len(QUICK.table_seeds)
    assert {r["condition"] for r in rows} == {"ideal", "hydraulic", "identified-ls", "identified-consistent"}
    sweep_rows = list(csv.DictReader((out / "data" / "sensitivity.csv").open()))
    assert len(sweep_rows) == sum(len(a.values) for a in QUICK.sweeps) * 8 * len(QUICK.sweep_seeds)
    # Every condition's complete configuration is recorded, per seed.
    for name, table in study["tables"].items():
        assert len(table["conditions"]) == len(QUICK.table_seeds)
        assert table["conditions"][0]["name"] == name
    assert study["settings"]["table_seeds"] == list(QUICK.table_seeds)


def test_the_markdown_shows_the_measured_numbers(report):
    _out, text, study = report
    rms = study["tables"]["hydraulic"]["cells"]["acc2"]["2.0"][0]["rms_error"]
    row = next(line for line in text.split("condition `hydraulic`")[1].splitlines() if line.startswith("| fast (2 s)"))
    assert f"{1e3 * rms:.2f}" in row.split("|")[6]
    # The table agrees with a run of its own.
    again = ts.simulate("acc2", condition="hydraulic", period=2.0, seed=1)
    assert again.metrics.rms_error == pytest.approx(rms, rel=1e-12)
    # The identification section is the identification's.
    ls = next(e for e in study["identification"]["evaluations"] if e["name"] == "least-squares")
    assert f"{ls['torque_rms']:.4f}" in text


def test_every_paper_conclusion_gets_a_verdict(report):
    _out, text, study = report
    keys = [c["key"] for c in study["claims"]]
    assert keys == ["exact_model", "law5_best", "hsu_hardest", "skew", "null_space", "model_sensitivity", "noise_sensitivity", "ordering"]
    for c in study["claims"]:
        assert c["verdict"].split(":")[0].split(",")[0] in ("reproduced", "partly reproduced", "not reproduced"), c["verdict"]
        assert f"**{c['verdict']}**" in text


def test_the_paper_order_is_that_of_its_table():
    # Table I of the paper, mean over the three speeds (mm): 5 13.0, 1 18.5, 6 19.3, 2 23.1, 7 27.6, 8 28.8, 4 29.7, 3 56.1.
    assert paper_order() == "5, 1, 6, 2, 7, 8, 4, 3"


def test_verdicts_follow_the_data(report):
    _out, _text, study = report
    better = copy.deepcopy(study)
    worse = copy.deepcopy(study)
    for name in ("hydraulic", "identified-ls", "identified-consistent"):
        for period, records in better["tables"][name]["cells"]["acc2"].items():
            for r in records:
                r["rms_error"] = 1e-6
        for period, records in worse["tables"][name]["cells"]["hsu"].items():
            for r in records:
                r["rms_error"] = 1e-7
    assert {c["key"]: c["verdict"] for c in check_claims(better)}["law5_best"] == "reproduced"
    assert ranking(law_scores(better["tables"]["hydraulic"]))[0] == "acc2"
    assert {c["key"]: c["verdict"] for c in check_claims(worse)}["hsu_hardest"] == "not reproduced"
    # A diverged run ranks last.
    diverged = copy.deepcopy(study)
    diverged["tables"]["hydraulic"]["cells"]["vel-int"]["4.0"][0].update(rms_error=None, diverged_at=1.0)
    assert ranking(law_scores(diverged["tables"]["hydraulic"]))[-1] == "vel-int"


def test_bad_arguments_fail_before_running(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("keep")
    assert main(["report", "--out", str(target), "--quick"]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert target.read_text() == "keep"
    assert main(["report", "--out", str(tmp_path / "r"), "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
