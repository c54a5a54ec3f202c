"""The report: the paper's study (Table I under four conditions, Figs. 2 and 3, sensitivity sweeps, null-space
motion, contact and windup, identification) rerun in simulation and written as Markdown with its figures::

    python -m taskspace report --out docs/report           # the committed report
    python -m taskspace report --out /tmp/report --quick   # the reduced study of the test suite

Stages: :mod:`.study` runs the experiments, :mod:`.claims` checks the paper's conclusions against them,
:mod:`.figures` draws, :mod:`.document` writes. Needs matplotlib (``pip install .[plot]``).
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Optional, Union

from .claims import check_claims
from .document import COMMAND, render
from .study import FULL, METRIC_KEYS, QUICK, StudySettings, run_study

__all__ = ["COMMAND", "FULL", "QUICK", "StudySettings", "build_report"]

#: The report's Markdown, in its directory (next to `figures/` and `data/`).
REPORT_FILE = "README.md"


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


def build_report(
    out: Union[str, "os.PathLike[str]"],
    settings: Optional[StudySettings] = None,
    *,
    quick: bool = False,
    progress: Optional[Callable[[str], None]] = None,
) -> Path:
    """Runs the study and writes the report into the directory ``out``: ``README.md``, ``figures/*.png`` and
    ``data/`` (``study.json``, ``table_i.csv``, ``sensitivity.csv``). ``settings`` default to :data:`FULL`
    (:data:`QUICK` with ``quick``). The report is assembled in a temporary directory and moved into ``out`` only
    when complete, replacing the files of an earlier report and leaving every other file there alone. Returns
    the path of the report's Markdown."""
    from ..analysis import _figure_class  # fails early, before minutes of runs, when matplotlib is missing

    _figure_class()
    given = os.fspath(out)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"report: --out {out} exists and is not a directory")
    settings = settings or (QUICK if quick else FULL)
    study, runs = run_study(settings, progress=progress)
    claims = check_claims(study)
    study["claims"] = claims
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
        (staged / REPORT_FILE).write_text(render(study, claims, figures, quick=quick, out=given))
        out.mkdir(parents=True, exist_ok=True)
        for path in sorted(p for p in staged.rglob("*") if p.is_file()):
            target = out / path.relative_to(staged)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(path), str(target))
    return out / REPORT_FILE
