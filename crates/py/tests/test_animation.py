"""python -m taskspace animate and taskspace.animation: a non-empty GIF of the robot that ran, under Agg."""

import shutil
import sys

import matplotlib
import numpy as np
import pytest

import taskspace as ts
from taskspace.__main__ import main
from taskspace.animation import animate, skeleton

matplotlib.use("Agg")
SHORT = dict(period=1.0, trajectory={"cycles": 1})


def frames(path):
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "GIF"
        return im.n_frames


def test_a_run_and_its_mcap_log_animate_alike(tmp_path):
    log = tmp_path / "run.mcap"
    r = ts.simulate("khatib", condition="hydraulic", mcap=str(log), **SHORT)
    from_run = animate(r, tmp_path / "run.gif", fps=10, speed=2.0)
    from_log = animate(log, tmp_path / "log.gif", fps=10, speed=2.0)
    duration = r.t[-1] - r.t[0]
    assert frames(from_run) == frames(from_log) == len(np.arange(r.t[0], r.t[-1], 0.2)) > 5, duration
    assert from_run.stat().st_size > 10_000 and from_log.stat().st_size > 10_000
    # drawn on a Figure of its own: no pyplot figure is left open, the backend is the user's
    assert "matplotlib.pyplot" not in sys.modules or not sys.modules["matplotlib.pyplot"].get_fignums()


def test_the_figure_is_the_robot_that_ran():
    """The segments end at the joint origins of forward kinematics and at the task point, for the Panda too."""
    panda = ts.Robot.bundled("panda")
    r = ts.simulate("acc1", robot=panda, condition="ideal", **SHORT)
    model = panda.model
    picks = [0, len(r.t) // 2, len(r.t) - 1]
    task_joint = model.frames[model.frame_id(panda.task_frame)].joint
    segments = skeleton(model, r.q[picks], r.x[picks], task_joint)
    placements = ts.forward_kinematics(model, r.q[picks])
    np.testing.assert_allclose(segments[:, : model.nv, 1], placements[:, :, :3, 3])
    np.testing.assert_allclose(segments[:, 1 : model.nv, 0], placements[:, : model.nv - 1, :3, 3])  # a chain
    np.testing.assert_allclose(segments[:, 0, 0], 0.0)
    np.testing.assert_allclose(segments[:, -1, 1], r.x[picks])
    # the task point hangs off the hand: its segment is the tool's length, not a jump across the figure
    assert np.all(np.linalg.norm(segments[:, -1, 1] - segments[:, -1, 0], axis=1) < 0.3)


def test_the_command_writes_a_gif(tmp_path, capsys):
    out = tmp_path / "vel.gif"
    args = ["animate", "--law", "vel", "--condition", "ideal", "--period", "1", "--out", str(out), "--fps", "5", "--speed", "4"]
    assert main(args) == 0
    assert frames(out) > 1 and out.stat().st_size > 5_000
    assert f"animation written to {out}" in capsys.readouterr().err


def test_bad_requests_are_refused(tmp_path, capsys):
    r = ts.simulate("vel", condition="ideal", **SHORT)
    with pytest.raises(ValueError, match=r"must end in one of \.gif, \.mp4"):
        animate(r, tmp_path / "run.png")
    with pytest.raises(ValueError, match="fps and speed must be positive"):
        animate(r, tmp_path / "run.gif", speed=0.0)
    if shutil.which("ffmpeg") is None:
        with pytest.raises(ValueError, match="needs ffmpeg"):
            animate(r, tmp_path / "run.mp4")
    assert main(["animate", "--mcap", str(tmp_path / "missing.mcap"), "--out", str(tmp_path / "x.gif")]) == 2
    assert "missing.mcap" in capsys.readouterr().err
    # an option of a new run beside a log would be ignored: refused instead
    log = tmp_path / "run.mcap"
    ts.simulate("vel", condition="ideal", mcap=str(log), **SHORT)
    assert main(["animate", "--mcap", str(log), "--condition", "sarcos", "--law", "dyn1", "--out", str(tmp_path / "x.gif")]) == 2
    assert "--law, --condition do not apply" in capsys.readouterr().err
    assert not (tmp_path / "x.gif").exists()
