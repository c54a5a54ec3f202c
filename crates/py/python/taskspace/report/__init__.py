"""The report: the paper's study (Table I under four conditions, Figs. 2 and 3, sensitivity sweeps, null-space
motion, contact and windup, identification) rerun in simulation and written as Markdown with its figures::

    python -m taskspace report --out docs/report                          # the committed report
    python -m taskspace report --out /tmp/report --quick                  # the reduced study of the test suite
    python -m taskspace report --out big --scale full --scheduler HOST:8786   # at cluster scale, on Dask

Stages: :mod:`.study` runs the experiments (with :mod:`.tuned`, Table I at each law's tuned gains, and
:mod:`.maps`, the regime maps), :mod:`.claims` checks the paper's conclusions against them, :mod:`.figures`
draws, :mod:`.document` and :mod:`.document_tuned` write. Needs matplotlib and Optuna (``pip install ".[all]"``).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Optional, Union

from .. import _native
from .claims import check_claims, check_tuned_claims
from .document import render
from .study import COMMITTED, FULL, METRIC_KEYS, QUICK, SCALES, StudySettings, run_study

__all__ = ["COMMITTED", "FULL", "QUICK", "SCALES", "StudySettings", "build_report"]

#: The report's Markdown, in its directory (next to `figures/` and `data/`).
REPORT_FILE = "README.md"
#: The folder in the report's directory that keeps the tuning journals and the held-out runs while the report
#: runs: a report interrupted and started again with the same ``--out`` resumes from them; a complete report
#: removes it.
WORK_DIR = ".report-work"


def _csv(columns: tuple, rows) -> str:
    """CSV text: ``columns`` then, per row, its values followed by its record's :data:`METRIC_KEYS` (empty for None)."""
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow((*columns, *METRIC_KEYS))
    for values, record in rows:
        writer.writerow((*values, *("" if record[k] is None else record[k] for k in METRIC_KEYS)))
    return buf.getvalue()


def _table_csv(study: dict) -> str:
    rows = (
        ((name, law, period, seed), r)
        for name, table in study["tables"].items()
        for law, cells in table["cells"].items()
        for period, records in cells.items()
        for seed, r in zip(table["seeds"], records)
    )
    return _csv(("condition", "law", "period", "seed"), rows)


def _sweep_csv(study: dict) -> str:
    rows = (((name, r["value"], r["law"], r["seed"]), r) for name, sweep in study["sweeps"].items() for r in sweep["records"])
    return _csv(("sweep", "value", "law", "seed"), rows)


def _tuned_csv(study: dict) -> str:
    """The held-out runs of the tuned Table I: one row per setup, gains (default or tuned), law, period, seed."""
    rows = (
        ((key, kind, law, period, seed), r)
        for key, setup in study["tuned"].items()
        for kind in ("default", "tuned")
        for law, cells in setup[kind]["cells"].items()
        if cells is not None
        for period, records in cells.items()
        for seed, r in zip(setup[kind]["seeds"], records)
    )
    return _csv(("setup", "gains", "law", "period", "seed"), rows)


def _maps_csv(study: dict) -> str:
    """Every map cell's tuned held-out score per law (empty: no gains met the constraints, or a held-out run
    diverged: ``heldout_diverged`` counts them), and its winner."""
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(("map", "x", "x_value", "y", "y_value", "law", "heldout_score", "heldout_diverged", "winner", "winner_3_8"))
    for name, regime in study["maps"].items():
        for i, column in enumerate(regime["cells"]):
            for j, c in enumerate(column):
                for law, entry in c["laws"].items():
                    score = "" if entry["score"] is None else entry["score"]
                    writer.writerow((
                        name, regime["x"]["name"], regime["x"]["values"][i], regime["y"]["name"], regime["y"]["values"][j],
                        law, score, entry["heldout_diverged"], c["winner"] or "", c["model_based"]["winner"] or "",
                    ))
    return buf.getvalue()


def _stamp(settings: StudySettings) -> dict:
    """What the working files of a report depend on: the settings and the code (the package's version and the
    SHA-256 of its native library and Python sources)."""
    package = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted([*package.rglob("*.py"), *package.glob("_native*")]):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return {"settings": settings.to_dict(), "taskspace": _native.__version__, "code_sha256": digest.hexdigest()}


def _check_stamp(work: Path, settings: StudySettings, progress) -> None:
    """Resumes from ``work`` only if the same settings and code wrote it: else refuses, naming the folder (the
    trials and runs there belong to another study)."""
    stamp = json.loads(json.dumps(_stamp(settings)))
    path = work / "stamp.json"
    if work.exists():
        try:
            found = json.loads(path.read_text())
        except (OSError, ValueError):
            found = None
        if found != stamp:
            if not isinstance(found, dict) or set(found) != set(stamp):
                what = f"no readable stamp ({path} is missing or not a report's), so its runs cannot be trusted"
            elif found["settings"] != stamp["settings"]:
                changed = sorted(k for k in stamp["settings"] if found["settings"].get(k) != stamp["settings"][k])
                what = f"the unfinished runs of a report with other settings ({', '.join(changed)} differ)"
            else:
                what = "the unfinished runs of a report made by another version of taskspace"
            raise _native.TaskspaceError(
                f"report: {work} holds {what}; delete that folder to start over, or finish that report with the "
                "command and version that began it"
            )
        if progress:
            progress(f"resuming from the finished tuning trials and runs in {work}")
        return
    work.mkdir(parents=True)
    path.write_text(json.dumps(stamp, indent=1) + "\n")


def build_report(
    out: Union[str, "os.PathLike[str]"],
    settings: Optional[StudySettings] = None,
    *,
    quick: bool = False,
    scale: Optional[str] = None,
    executor=None,
    progress: Optional[Callable[[str], None]] = None,
) -> Path:
    """Runs the study and writes the report into the directory ``out``: ``README.md``, ``figures/*.png`` and
    ``data/`` (``study.json``, ``table_i.csv``, ``sensitivity.csv``, ``tuned_table_i.csv``, ``maps.csv``). ``settings`` default to those of ``scale``
    (:data:`SCALES`: ``committed``, the default, ``quick`` or ``full``; ``quick=True`` is ``scale="quick"``).
    ``executor``: where the tuner's and the maps' runs go (see :func:`.study.run_study`). The tuning journals and
    held-out runs are kept in ``out/.report-work`` while the report runs (:data:`WORK_DIR`), so that a report
    interrupted and run again with the same ``out`` resumes from them, and removed when the report is complete.
    The report is assembled in a temporary directory and moved into ``out`` only when complete, replacing the
    files of an earlier report and leaving every other file there alone. Returns the path of the report's
    Markdown."""
    from ..analysis import _figure_class  # fail early, before minutes of runs, when matplotlib or Optuna is missing
    from ..tune import _optuna

    _figure_class()
    _optuna()
    given = os.fspath(out)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"report: --out {out} exists and is not a directory")
    if quick and scale not in (None, "quick"):
        raise ValueError(f"report: quick=True contradicts scale={scale!r}")
    scale = "quick" if quick else (scale or "committed")
    if scale not in SCALES:
        raise ValueError(f"report: scale must be one of {sorted(SCALES)}, got {scale!r}")
    settings = settings or SCALES[scale]
    work = out / WORK_DIR
    _check_stamp(work, settings, progress)
    study, runs = run_study(settings, progress=progress, work=work, executor=executor)
    claims = check_claims(study)
    study["claims"] = claims
    tuned_claims = {kind: check_tuned_claims(study, kind) for kind in ("default", "tuned")}
    study["tuned_claims"] = tuned_claims
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".report-", dir=out.parent) as tmp:
        staged = Path(tmp)
        if progress:
            progress("figures")
        from .figures import draw_figures

        figures = draw_figures(study, runs, staged / "figures")
        (staged / "data").mkdir()
        (staged / "data" / "study.json").write_text(json.dumps(study, indent=1, allow_nan=False) + "\n")
        (staged / "data" / "table_i.csv").write_text(_table_csv(study))
        (staged / "data" / "sensitivity.csv").write_text(_sweep_csv(study))
        (staged / "data" / "tuned_table_i.csv").write_text(_tuned_csv(study))
        (staged / "data" / "maps.csv").write_text(_maps_csv(study))
        (staged / REPORT_FILE).write_text(render(study, claims, figures, scale=scale, out=given, tuned_claims=tuned_claims))
        out.mkdir(parents=True, exist_ok=True)
        for path in sorted(p for p in staged.rglob("*") if p.is_file()):
            target = out / path.relative_to(staged)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(path), str(target))
    shutil.rmtree(work, ignore_errors=True)
    return out / REPORT_FILE
