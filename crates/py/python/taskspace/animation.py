"""Animations of a run: the arm as a stick-and-capsule figure with the desired and the actual task paths.

``animate(run, "run.gif")`` takes a :class:`taskspace.SimResult` (from :func:`taskspace.simulate`), an
:class:`taskspace.McapLog` or the path of an MCAP log written by ``--mcap``, and writes a GIF (with Pillow, which
matplotlib brings) or an MP4 (with ffmpeg, when it is on the PATH). The robot comes from the run's own
configuration, so the figure is always the robot that ran: each joint's origin is placed by forward kinematics of
the recorded ``q``, the links are drawn as thick round-capped segments between the origins of a joint and its
parent (from the base at the world origin), and one more reaches from the joint that moves the task frame to the
task point. The desired path is drawn
whole (dashed), the actual one as the trail up to the current frame. Used by ``python -m taskspace animate``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Union

import numpy as np

from . import _native

#: The output formats, by suffix.
FORMATS = (".gif", ".mp4")


def _series(run):
    """(config, t, q, x, x_d) of a SimResult, an McapLog or an MCAP path."""
    if isinstance(run, (str, os.PathLike)):
        from .mcap_log import read_mcap

        run = read_mcap(run)
    config = run.config
    if not config:
        raise ValueError("animate: the log has no run configuration (a taskspace.run metadata record): the robot is unknown")
    series = {name: np.asarray(getattr(run, name)) for name in ("t", "q", "x", "x_d")}
    if len(series["t"]) < 2:
        raise ValueError(f"animate: the run has {len(series['t'])} samples; at least 2 are needed")
    lengths = {name: len(a) for name, a in series.items()}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"animate: the recorded series differ in length ({lengths}); cannot pair them by time")
    return config, series["t"], series["q"], series["x"], series["x_d"]


def skeleton(model: _native.Model, q: np.ndarray, task_point: np.ndarray, task_joint) -> np.ndarray:
    """The figure's segments for the configurations ``q`` (F, n): an array (F, n + 1, 2, 3) of (start, end)
    points, one per joint from its parent's origin (the world origin for a root joint) to its own, and one from the
    origin of ``task_joint`` (the joint that moves the task frame; None: the base) to the task point
    ``task_point`` (F, 3)."""
    from .dynamics import forward_kinematics

    origins = forward_kinematics(model, np.ascontiguousarray(q))[..., :3, 3]  # (F, n, 3)
    frames, n = origins.shape[0], model.nv
    segments = np.zeros((frames, n + 1, 2, 3))
    for i, joint in enumerate(model.joints):
        segments[:, i, 0] = 0.0 if joint.parent is None else origins[:, joint.parent]
        segments[:, i, 1] = origins[:, i]
    segments[:, n, 0] = 0.0 if task_joint is None else origins[:, task_joint]
    segments[:, n, 1] = task_point
    return segments


def animate(run, out: Union[str, "os.PathLike[str]"], *, fps: int = 20, speed: float = 1.0, dpi: int = 72) -> Path:
    """Writes the animation of ``run`` to ``out`` (``.gif`` or ``.mp4``) at ``fps`` frames per second, ``speed``
    times real time; returns the path. See the module documentation."""
    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        raise ValueError(f"animate: {out} must end in one of {', '.join(FORMATS)}")
    if not (fps > 0 and speed > 0):
        raise ValueError(f"animate: fps and speed must be positive, got fps={fps}, speed={speed}")
    from matplotlib import animation

    from .analysis import _figure_class

    if out.suffix.lower() == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise ValueError("animate: an .mp4 needs ffmpeg on the PATH; write a .gif instead")
    config, t, q, x, x_d = _series(run)
    robot = _native.Robot.from_description(config["robot"])
    model = robot.model
    if q.shape[1] != model.nv:
        raise ValueError(f"animate: the run's q has {q.shape[1]} columns, its robot {robot.name} has {model.nv} joints")
    frame_times = np.arange(t[0], t[-1], speed / fps)
    pick = np.minimum(np.searchsorted(t, frame_times), len(t) - 1)
    task_joint = model.frames[model.frame_id(robot.task_frame)].joint
    segments = skeleton(model, q[pick], x[pick], task_joint)

    points = np.concatenate([segments.reshape(-1, 3), x_d, np.zeros((1, 3))])
    centre, half = 0.5 * (points.max(0) + points.min(0)), 0.55 * float((points.max(0) - points.min(0)).max())
    # A Figure of its own, without pyplot: the user's backend and figures are left alone.
    fig = _figure_class()(figsize=(5, 5), dpi=dpi)
    ax = fig.add_subplot(projection="3d")
    # Look at the task plane (the desired path's normal, from its principal axes) from 30 degrees aside and above.
    normal = np.linalg.svd(x_d - x_d.mean(0), full_matrices=False)[2][-1]
    ax.view_init(elev=20.0, azim=float(np.degrees(np.arctan2(normal[1], normal[0]))) + 30.0)
    ax.set_box_aspect((1, 1, 1))
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.plot(*x_d.T, "--", color="0.4", linewidth=1, label="desired")
    trail, = ax.plot([], [], [], color="tab:red", linewidth=1.5, label="actual")
    links = [ax.plot([], [], [], color="tab:blue", linewidth=7, solid_capstyle="round", alpha=0.8)[0] for _ in range(segments.shape[1])]
    joints, = ax.plot([], [], [], "o", color="k", markersize=4)
    title = ax.set_title("")
    ax.legend(loc="upper left", fontsize=8)
    law, condition = config.get("law", "?"), config.get("condition", {}).get("name", "?")

    def draw(k):
        for link, segment in zip(links, segments[k]):
            link.set_data_3d(*segment.T)
        ends = segments[k, :-1, 1]
        joints.set_data_3d(*ends.T)
        trail.set_data_3d(*x[: pick[k] + 1].T)
        title.set_text(f"{robot.name}: {law} under {condition}, t = {t[pick[k]]:.2f} s")
        return [*links, joints, trail, title]

    movie = animation.FuncAnimation(fig, draw, frames=len(pick), blit=False)
    writer = animation.PillowWriter(fps=fps) if out.suffix.lower() == ".gif" else animation.FFMpegWriter(fps=fps)
    out.parent.mkdir(parents=True, exist_ok=True)
    movie.save(out, writer=writer, dpi=dpi)
    return out
