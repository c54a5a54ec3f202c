"""Gains files: tuned gains with their provenance, as JSON (written by :func:`write_gains_file` and
``python -m taskspace tune``, read by :func:`read_gains_file`, ``ts.simulate(..., gains="file.json")`` and
``ts.table(..., gains="file.json")``).

One file holds one law or several (all eight from ``tune --law all``), tuned on one robot under one condition::

    {
      "format": "taskspace-gains/1",
      "library_version": "0.1.0",
      "robot": {"name": ..., "urdf": ..., "urdf_sha256": ..., "task_frame": ..., "task_offset": [...], "rest": [...]},
      "condition": {... the whole condition ...},
      "train_seeds": [1, 2, 3], "heldout_seeds": [101, 102, 103], "periods": [8.0, 4.0, 2.0],
      "trajectory": {}, "trials": 60, "seed": 0, "effort_bound": 0.01, "gain_margin": 1.5,
      "laws": {"acc2": {"gains": {...}, "params": {...}, "score": ..., "constraints": {...}, "binding": {...},
                        "on_edge": {...}, "heldout": {...}, "heldout_default": {...}, "default_score": ...,
                        "least_violating": null}}
    }

A law whose tuning found no trial meeting the constraints has ``"gains": null`` (and its least violating trial):
it cannot be used. Reading checks every field (an unknown one is an error naming its path) and, given a robot,
that the file was tuned for it: the SHA-256 of its URDF text, its task frame, task offset and rest posture.

Bundled gains files (``models/gains/``, compiled into the extension like the bundled URDFs) are named
``bundled:ROBOT-CONDITION`` wherever a path is taken (:data:`BUNDLED_GAINS`; ``models/gains/README.md`` gives the
command that produced each)::

    ts.simulate("khatib", condition="hydraulic", gains="bundled:sarcos-hydraulic")
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Union

from . import _native

__all__ = ["BUNDLED_GAINS", "FORMAT", "gains_for", "read_gains_file", "robot_record", "write_gains_file"]

#: The format tag of a gains file.
FORMAT = "taskspace-gains/1"
#: The names of the bundled gains files (``gains="bundled:NAME"``), ``ROBOT-CONDITION``.
BUNDLED_GAINS = tuple(_native.bundled_gains_names())
_BUNDLED_PREFIX = "bundled:"

_TOP = (
    "format",
    "library_version",
    "robot",
    "condition",
    "train_seeds",
    "heldout_seeds",
    "periods",
    "trajectory",
    "trials",
    "seed",
    "effort_bound",
    "gain_margin",
    "laws",
)
_ROBOT = ("name", "urdf", "urdf_sha256", "task_frame", "task_offset", "rest")
_LAW = (
    "gains",
    "params",
    "score",
    "constraints",
    "binding",
    "on_edge",
    "heldout",
    "heldout_default",
    "default_score",
    "least_violating",
)


def robot_record(robot, urdf: Optional[str] = None) -> dict:
    """What a gains file records of ``robot``: name, where its URDF came from (``urdf``, e.g. a path),
    the SHA-256 of the URDF text, the task frame, the task offset and the rest posture, taken from the robot's
    own description (``Robot.description``), so the file identifies the robot as every experiment does."""
    d = robot.description()
    return {
        "name": d["name"],
        "urdf": urdf if urdf is not None else "",
        **{key: d[key] for key in ("urdf_sha256", "task_frame", "task_offset", "rest")},
    }


def write_gains_file(path: Union[str, "os.PathLike[str]"], results: Iterable[Any], robot, *, urdf: Optional[str] = None) -> dict:
    """Writes the :class:`taskspace.tune.TuneResult` s ``results`` (one tuning setup, one or more laws) for
    ``robot`` to ``path`` (written to a temporary file, then renamed) and returns the file's content."""
    results = list(results)
    if not results:
        raise _native.TaskspaceError("write_gains_file: no tuning results")
    setup = results[0].setup
    keys = ("condition", "train_seeds", "heldout_seeds", "periods", "trajectory", "trials", "seed", "effort_bound", "gain_margin")
    for r in results[1:]:
        if any(r.setup[k] != setup[k] for k in keys):
            raise _native.TaskspaceError(f"write_gains_file: {r.law} was tuned with another setup than {results[0].law}")
    content = {
        "format": FORMAT,
        "library_version": _native.__version__,
        "robot": robot_record(robot, urdf),
        **{k: setup[k] for k in keys},
        "laws": {r.law: r.to_dict() for r in results},
    }
    _check(content, str(path))
    text = json.dumps(content, indent=1, allow_nan=False) + "\n"
    _native.check_gains_file(text, str(path))  # the Rust schema (figure8 --gains) reads it too
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return content


def _unknown(where: str, d: Mapping[str, Any], known: Iterable[str]) -> None:
    if not isinstance(d, Mapping):
        raise _native.TaskspaceError(f"{where}: expected an object, got {type(d).__name__}")
    known = tuple(known)
    extra = sorted(set(d) - set(known))
    if extra:
        raise _native.TaskspaceError(f"{where}.{extra[0]}: unknown field; known: {', '.join(known)}")
    missing = [k for k in known if k not in d]
    if missing:
        raise _native.TaskspaceError(f"{where}.{missing[0]}: missing field")


def _check(content: Mapping[str, Any], source: str) -> None:
    _unknown(source, content, _TOP)
    if content["format"] != FORMAT:
        raise _native.TaskspaceError(f"{source}.format: expected {FORMAT!r}, got {content['format']!r}")
    _unknown(f"{source}.robot", content["robot"], _ROBOT)
    if not isinstance(content["laws"], Mapping) or not content["laws"]:
        raise _native.TaskspaceError(f"{source}.laws: expected an object with at least one law")
    for law, entry in content["laws"].items():
        if _native.law_name(str(law)) != law:
            raise _native.TaskspaceError(f"{source}.laws.{law}: not a law's short name")
        _unknown(f"{source}.laws.{law}", entry, _LAW)
        if entry["gains"] is not None:
            # the gains themselves: every field known and valid (the Rust Gains, deny_unknown_fields)
            try:
                _native.normalize_gains(json.dumps(entry["gains"], allow_nan=False))
            except _native.TaskspaceError as e:
                raise _native.TaskspaceError(f"{source}.laws.{law}.gains: {e}") from None


def read_gains_file(path: Union[str, "os.PathLike[str]"], robot=None) -> dict:
    """The content of a gains file (a path, or ``bundled:NAME``), checked (see the module documentation); with
    ``robot``, also that the file was tuned for it (URDF hash, task frame, rest posture)."""
    if isinstance(path, str) and path.startswith(_BUNDLED_PREFIX):
        text = _native.bundled_gains(path)
    else:
        text = Path(path).read_text()
    try:
        content = json.loads(text)
    except json.JSONDecodeError as e:
        raise _native.TaskspaceError(f"{path}: not JSON: {e}") from None
    _check(content, str(path))
    _native.check_gains_file(text, str(path))
    if robot is not None:
        mine = robot_record(robot)
        theirs = content["robot"]
        for key in ("urdf_sha256", "task_frame", "task_offset", "rest"):
            if theirs[key] != mine[key]:
                raise _native.TaskspaceError(
                    f"{path}: the gains were tuned for another robot ({key} {theirs[key]!r}, this robot's {mine[key]!r}; "
                    f"tuned for {theirs['name']!r} {theirs['urdf']})"
                )
    return content


def gains_for(source: Union[str, "os.PathLike[str]", Mapping[str, Any]], law: str, robot) -> dict:
    """The tuned gains of ``law`` from a gains file (a path, checked against ``robot``, or its content)."""
    content = read_gains_file(source, robot) if not isinstance(source, Mapping) else source
    name = _native.law_name(str(law))
    entry = content["laws"].get(name)
    if entry is None:
        raise _native.TaskspaceError(f"{source}: no gains for {name}; the file has {', '.join(content['laws'])}")
    if entry["gains"] is None:
        raise _native.TaskspaceError(f"{source}: {name} has no tuned gains (no trial met the constraints)")
    return entry["gains"]
