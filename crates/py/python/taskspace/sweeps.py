"""Many experiments in parallel: law x speed x model-error magnitude x seed ..., on a local pool or on any
``concurrent.futures.Executor`` (a Dask cluster's ``client.get_executor()``, Ray's, a process pool).

Each finished run is written to ``out`` at once (Parquet when pyarrow is installed, else CSV), so an
interrupted sweep loses nothing, and a rerun with the same ``out`` skips the runs already there.

    import taskspace as ts
    runs = ts.grid(law=ts.LAWS, period=ts.PAPER_PERIODS, model_error=[0.0, 0.1, 0.2], seed=range(3))
    frame = ts.sweep(runs, out="sweep.parquet")                     # a local thread pool
    frame = ts.sweep(runs, client.get_executor(), out="sweep.parquet")   # a Dask cluster

The robot is part of every run (``ts.grid(robot=[panda, iiwa], ...)`` or ``ts.sweep(..., robot=panda)``): it is
in each record's ``config`` and ``robot`` column, and in the resume key, so one output holds several robots.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import hashlib
import io
import itertools
import json
import os
import sys
import uuid
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Union

from . import _native
from .sim import Robot, _robot_arg, _same_robot, experiment_config, robot_from_description, robot_label

__all__ = ["COLUMNS", "grid", "run_record", "sweep"]

# The run's metrics a record copies (the Rust `Metrics` fields), and its limit excursions, `metrics["limits"]
# [kind][what]` as the column `{kind}_limit_{what}`.
_METRICS = (
    "rms_error",
    "max_error",
    "null_space_drift",
    "posture_error",
    "torque_rms",
    "high_frequency_effort",
    "diverged_at",
    "divergence",
)
_LIMIT_KEYS = tuple((kind, what) for kind in ("position", "velocity", "torque") for what in ("time", "excess"))
_LIMITS = tuple(f"{kind}_limit_{what}" for kind, what in _LIMIT_KEYS)
#: The columns of a sweep's records, in order.
COLUMNS = (
    *("index", "run_id", "law", "paper_number", "period", "condition", "robot", "model_error", "seed"),
    *_METRICS,
    *_LIMITS,
    "config",
)
_FLOATS = ("period", "model_error", *(m for m in _METRICS if m != "divergence"), *_LIMITS)
_INTS = ("index", "paper_number", "seed")
_PARAMETERS = ("robot", "law", "condition", "period", "trajectory", "gains", "seed", "model_error")
_CONFIG_KEYS = {"law", "trajectory", "condition", "gains", "seed"}
_CONDITION_KEYS = {"name", "control_rate_hz", "plant", "controller_model", "sensors"}


def grid(**axes: Iterable[Any]) -> list:
    """The cartesian product of parameter axes as a list of dicts, the first axis varying slowest:
    ``grid(law=["acc2", "khatib"], seed=range(2))`` gives 4 dicts. The keys are those of
    :func:`taskspace.experiment_config` (``robot``, ``law``, ``condition``, ``period``, ``trajectory``,
    ``gains``, ``seed``, ``model_error``); ``robot`` takes :class:`taskspace.Robot` objects (or descriptions)."""
    unknown = sorted(set(axes) - set(_PARAMETERS))
    if unknown:
        raise _native.TaskspaceError(f"grid: unknown parameter(s) {unknown}; known: {list(_PARAMETERS)}")
    names = list(axes)
    values = [list(v) for v in axes.values()]
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def _full_config(item: Mapping[str, Any], index: int, robot) -> dict:
    """A sweep item as a complete experiment configuration: a complete configuration is checked as it is (on the
    sweep's ``robot`` if it names none), a dict of parameters goes through ``experiment_config`` (with the
    sweep's ``robot`` unless it has its own)."""
    if not isinstance(item, Mapping):
        raise _native.TaskspaceError(f"sweep: configs[{index}] must be a dict, got {type(item).__name__}")
    condition = item.get("condition")
    if _CONFIG_KEYS <= set(item) and isinstance(condition, Mapping) and _CONDITION_KEYS <= set(condition):
        config = dict(item)
        if "robot" not in config and robot is not None:
            config["robot"] = robot.description()
        return json.loads(_native.normalize_config(json.dumps(config, allow_nan=False)))
    unknown = sorted(set(item) - set(_PARAMETERS))
    if unknown:
        raise _native.TaskspaceError(
            f"sweep: configs[{index}] has unknown parameter(s) {unknown}; known: {list(_PARAMETERS)} "
            "(or give a complete experiment configuration)"
        )
    params = dict(item)
    law = params.pop("law", "acc2")
    params.setdefault("robot", robot)
    return experiment_config(law, **params)


def _run_id(config: Mapping[str, Any]) -> str:
    """A stable name of a configuration: the hash of its canonical JSON, with the robot by its identity (URDF
    hash, task frame and offset, rest posture), not by where its URDF file happens to be."""
    robot = {k: v for k, v in config.get("robot", {}).items() if k not in ("urdf", "urdf_text")}
    text = json.dumps({**config, "robot": robot}, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_record(config_text: str, index: int, robot=None) -> dict:
    """Runs one experiment (the JSON of a complete configuration) and returns its record (:data:`COLUMNS`).
    This is what the executor's workers call; it is importable, so that it pickles by reference."""
    if robot is None:
        robot = robot_from_description(json.loads(config_text)["robot"])
    config_out, metrics_text, _series = _native.run_experiment(robot, config_text, None)
    config = json.loads(config_out)
    metrics = json.loads(metrics_text)
    model = config["condition"]["controller_model"]
    numbers = {name: number for name, number, _d, _e in _native.laws()}
    return {
        "index": index,
        "run_id": _run_id(config),
        "law": config["law"],
        "paper_number": numbers[config["law"]],
        "period": config["trajectory"].get("period"),
        "condition": config["condition"]["name"],
        "robot": robot_label(config["robot"]),
        "model_error": model.get("magnitude", 0.0) if model["kind"] in ("perturbed", "exact") else None,
        "seed": config["seed"],
        **{k: metrics.get(k) for k in _METRICS},
        **{column: metrics["limits"][kind][what] for column, (kind, what) in zip(_LIMITS, _LIMIT_KEYS)},
        "config": json.dumps(config, sort_keys=True, allow_nan=False),
    }


class _Store:
    """Where finished runs go: a Parquet dataset directory (one small file per run, written then renamed, so a
    part is complete or absent) or a CSV file (one line per run, flushed and synced)."""

    def __init__(self, out: Union[str, "os.PathLike[str]"], file_format: str):
        path = Path(out)
        if file_format == "auto":
            file_format = "csv" if path.suffix == ".csv" else ("parquet" if _has_pyarrow() else "csv")
        if file_format == "parquet" and not _has_pyarrow():
            raise ImportError("sweep: format='parquet' needs pyarrow (pip install pyarrow), or use format='csv'")
        if file_format == "csv" and path.suffix == ".parquet":
            path = path.with_suffix(".csv")
        if file_format not in ("parquet", "csv"):
            raise _native.TaskspaceError(f"sweep: format must be 'auto', 'parquet' or 'csv', got {file_format!r}")
        self.format = file_format
        self.path = path
        if self.format == "parquet":
            if path.exists() and not path.is_dir():
                raise _native.TaskspaceError(f"sweep: {path} exists and is not a Parquet dataset directory")
            path.mkdir(parents=True, exist_ok=True)

    def read(self) -> list:
        """The records already stored (a part or line cut short by an interruption is skipped)."""
        if self.format == "parquet":
            import pyarrow.parquet as pq

            records = []
            for part in sorted(self.path.glob("part-*.parquet")):
                try:
                    records.extend(pq.read_table(part).to_pylist())
                except Exception:  # noqa: BLE001  (an unreadable part is a run to redo)
                    continue
            return [_typed(r) for r in records]
        if not self.path.exists():
            return []
        text = self.path.read_text()
        if text and not text.endswith("\n"):
            # The last line was cut by an interruption: drop it, so that appending starts on a clean line.
            text = text[: text.rfind("\n") + 1]
            with open(self.path, "w", newline="") as f:
                f.write(text)
        reader = csv.DictReader(io.StringIO(text))
        if reader.fieldnames is not None and tuple(reader.fieldnames) != COLUMNS:
            raise _native.TaskspaceError(
                f"sweep: {self.path} has the columns {reader.fieldnames}, not this version's {list(COLUMNS)}: "
                "resume it with the version that wrote it, or write to a new file"
            )
        rows = list(reader)
        return [_typed(r) for r in rows if None not in r.values() and len(r) == len(COLUMNS)]

    def write(self, record: Mapping[str, Any]) -> None:
        if self.format == "parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            table = pa.Table.from_pylist([{k: record[k] for k in COLUMNS}], schema=_arrow_schema())
            final = self.path / f"part-{record['index']:08d}-{record['run_id']}.parquet"
            tmp = self.path / f".{final.name}.{uuid.uuid4().hex}.tmp"
            pq.write_table(table, tmp)
            os.replace(tmp, final)
            return
        new = not self.path.exists() or self.path.stat().st_size == 0
        with open(self.path, "a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS)
            if new:
                writer.writeheader()
            writer.writerow({k: "" if record[k] is None else record[k] for k in COLUMNS})
            f.flush()
            os.fsync(f.fileno())


def _has_pyarrow() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def _arrow_schema():
    import pyarrow as pa

    types = {k: pa.float64() for k in _FLOATS}
    types.update({k: pa.int64() for k in _INTS})
    return pa.schema([(k, types.get(k, pa.string())) for k in COLUMNS])


def _typed(row: Mapping[str, Any]) -> dict:
    """A stored record with the types of a fresh one (CSV stores text, empty for None)."""
    out = {}
    for k in COLUMNS:
        v = row.get(k)
        if v == "" or v is None:
            out[k] = None
        elif k in _FLOATS:
            out[k] = float(v)
        elif k in _INTS:
            out[k] = int(v)
        else:
            out[k] = str(v)
    return out


def _describes(description: Mapping[str, Any], robot) -> bool:
    """Whether ``description`` is ``robot``'s (its URDF hash, task frame and offset, rest posture)."""
    return _same_robot(description, robot.description())


def sweep(
    configs: Iterable[Mapping[str, Any]],
    executor: Optional[cf.Executor] = None,
    *,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    format: str = "auto",
    robot=None,
    max_workers: Optional[int] = None,
    dataframe: bool = True,
    quiet: bool = False,
):
    """Runs every configuration and returns one record per run, in the order of ``configs``: a pandas DataFrame
    when pandas is installed (and ``dataframe``), else a list of dicts. Columns: :data:`COLUMNS`.

    ``configs``: dicts of :func:`taskspace.experiment_config` parameters (see :func:`grid`) or complete
    configurations. ``executor``: any ``concurrent.futures.Executor``; by default a local thread pool of
    ``max_workers`` (default: the number of CPUs) threads, which run in parallel because each run releases the
    GIL. ``out``: a file to stream the records to as each run finishes (Parquet dataset directory when pyarrow
    is installed, else CSV; ``format`` forces one); runs already in ``out`` (same configuration) are skipped, so
    a rerun resumes an interrupted sweep, and says on stderr how many runs it skipped (unless ``quiet``; the
    DataFrame's ``attrs["skipped"]`` holds the number too). ``robot``: the robot of every run that does not name
    its own (default the bundled arm); a :class:`taskspace.Robot` is pickled to each worker of a distributed
    executor, a run given only a description builds its robot from it on the worker (the URDF file must be
    there, or the description must carry ``urdf_text``).
    """
    items = list(configs)
    if robot is not None:
        robot = _robot_arg("sweep", robot)
    full = [_full_config(item, i, robot) for i, item in enumerate(items)]
    # The robot object each run goes to its worker with: the item's own, else the sweep's if it is that robot.
    robots = []
    for item, config in zip(items, full):
        own = item.get("robot") if isinstance(item.get("robot"), Robot) else robot
        robots.append(own if own is not None and _describes(config["robot"], own) else None)
    texts = [json.dumps(c, allow_nan=False) for c in full]
    ids = [_run_id(c) for c in full]
    store = _Store(out, format) if out is not None else None
    done: dict = {}
    if store is not None:
        for record in store.read():
            done.setdefault(record["run_id"], record)
    results: dict = {}
    todo = []
    for i, run_id in enumerate(ids):
        if run_id in done:
            results[i] = {**done[run_id], "index": i}
        else:
            todo.append(i)
    skipped = len(items) - len(todo)
    if store is not None and skipped and not quiet:
        print(
            f"sweep: {skipped} of {len(items)} runs already in {store.path}, skipped; {len(todo)} to run",
            file=sys.stderr,
            flush=True,
        )

    own_executor = executor is None and todo
    if own_executor:
        executor = cf.ThreadPoolExecutor(max_workers=max_workers or os.cpu_count() or 1)
    try:
        if todo:
            futures = {executor.submit(run_record, texts[i], i, robots[i]): i for i in todo}

            def keep(record):
                if record["index"] not in results:
                    results[record["index"]] = record
                    if store is not None:
                        store.write(record)

            try:
                for future in cf.as_completed(futures):
                    keep(future.result())
            except BaseException:
                # Stop what has not started, and keep every run that did finish before giving up.
                for f in futures:
                    f.cancel()
                for f in futures:
                    if f.done() and not f.cancelled() and f.exception() is None:
                        keep(f.result())
                raise
    finally:
        if own_executor:
            executor.shutdown(wait=True, cancel_futures=True)

    records = [results[i] for i in range(len(items))]
    if dataframe:
        try:
            import pandas as pd
        except ImportError:
            return records
        frame = pd.DataFrame(records, columns=list(COLUMNS))
        frame.attrs["skipped"] = skipped
        return frame
    return records
