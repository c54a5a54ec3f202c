"""The 3-D scene of an MCAP log for Foxglove (`/tf` and the `/scene/*` foxglove.SceneUpdate channels): every
message is valid against Foxglove's published JSON schema (the one the file carries, which is the vendored copy of
@foxglove/schemas), strictly; the scene shows what the run had (the URDF's visuals, a skeleton on every link, the
paths that the task channel recorded, the contact scenario's obstacle where the plant had it); and the committed
layout names only topics and fields a log has."""

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader

import taskspace as ts
from conftest import ROOT

SCHEMAS = ROOT / "crates" / "sim" / "schemas" / "foxglove"
LAYOUT = ROOT / "docs" / "foxglove-layout.json"
SHORT = dict(period=1.0, trajectory={"cycles": 1})


def strict(schema):
    """The schema with no property allowed that it does not name (the published one allows any), so that a misspelt
    field fails instead of being ignored by Foxglove."""
    if isinstance(schema, dict):
        schema = {k: strict(v) for k, v in schema.items()}
        if schema.get("type") == "object" and "properties" in schema:
            schema["additionalProperties"] = False
        return schema
    if isinstance(schema, list):
        return [strict(s) for s in schema]
    return schema


def read(path: Path):
    """(schemas by channel topic, messages by topic)."""
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
        messages = {topic: [] for topic in schemas}
        for _schema, channel, message in reader.iter_messages():
            messages[channel.topic].append((message.log_time, json.loads(message.data)))
    return schemas, messages


def validate_foxglove_channels(schemas, messages):
    vendored = {name: json.loads((SCHEMAS / f"{name}.json").read_text()) for name in ("SceneUpdate", "FrameTransform")}
    checked = 0
    for topic, schema in schemas.items():
        if not schema.name.startswith("foxglove."):
            continue
        published = vendored[schema.name.removeprefix("foxglove.")]
        assert schema.encoding == "jsonschema" and json.loads(schema.data) == published, f"{topic}: not the published schema"
        validator = jsonschema.Draft7Validator(strict(published))
        for _t, body in messages[topic]:
            errors = sorted(validator.iter_errors(body), key=str)
            assert not errors, f"{topic}: {errors[0].message} at {list(errors[0].absolute_path)}"
            checked += 1
    return checked


def entities(messages, topic):
    return [e for _t, body in messages[topic] for e in body["entities"]]


def test_every_scene_message_is_valid_and_shows_the_default_arm(tmp_path):
    path = tmp_path / "run.mcap"
    ts.simulate("khatib", condition="ideal", mcap=str(path), **SHORT)
    schemas, messages = read(path)
    assert validate_foxglove_channels(schemas, messages) > 100
    arm = ts.Robot.default_arm()
    links = {f.name for f in arm.model.frames}
    # the default arm's URDF draws its links with boxes, cylinders and a sphere: each becomes its link's entity
    robot = entities(messages, "/scene/robot")
    assert robot and all(e["frame_locked"] and e["frame_id"] in links for e in robot)
    assert sum(len(e["cubes"]) for e in robot) == 2 and sum(len(e["cylinders"]) for e in robot) == 6
    assert sum(len(e["spheres"]) for e in robot) == 1
    # the skeleton: a capsule on every moving body, in frames that /tf places
    skeleton = entities(messages, "/scene/skeleton")
    tf_frames = {body["child_frame_id"] for _t, body in messages["/tf"]}
    assert {e["frame_id"] for e in skeleton} <= tf_frames | {arm.model.frames[0].name}
    bodies = {j.child_link for j in arm.model.joints}
    assert bodies <= {e["frame_id"] for e in skeleton}
    # the paths: every /tf instant's desired and actual points, end to end, equal to what /task recorded
    task = {round(b["t"], 9): b for _t, b in messages["/task"]}
    tf_times = sorted({round(t / 1e9, 9) for t, _b in messages["/tf"]})
    for name, field in (("desired", "x_d"), ("actual", "x")):
        chunks = sorted((e for e in entities(messages, "/scene/task") if e["id"].startswith(name + "/")),
                        key=lambda e: int(e["id"].split("/")[1]))
        points = [chunks[0]["lines"][0]["points"][0]] + [p for c in chunks for p in c["lines"][0]["points"][1:]]
        assert len(points) == len(tf_times), name
        got = np.array([[p["x"], p["y"], p["z"]] for p in points])
        want = np.array([task[t][field] for t in tf_times])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12, err_msg=name)
    assert not any(e["id"] == "obstacle" for e in entities(messages, "/scene/task")), "no obstacle without contact"


def test_an_arm_with_meshes_gets_them_by_reference_and_the_skeleton(tmp_path):
    """The Panda's URDF draws its links with meshes it does not ship: they are referenced by their package URL,
    and the skeleton still shows the arm."""
    path = tmp_path / "panda.mcap"
    ts.simulate("dyn2", robot=ts.Robot.bundled("panda"), condition="ideal", mcap=str(path), **SHORT)
    schemas, messages = read(path)
    validate_foxglove_channels(schemas, messages)
    models = [m for e in entities(messages, "/scene/robot") for m in e["models"]]
    assert models and all(m["url"].startswith("package://") and m["url"].endswith(".dae") for m in models)
    skeleton = entities(messages, "/scene/skeleton")
    assert {j.child_link for j in ts.Robot.bundled("panda").model.joints} <= {e["frame_id"] for e in skeleton}


def test_the_contact_scenarios_obstacle_is_where_the_plant_has_it(tmp_path):
    path = tmp_path / "contact.mcap"
    ts.simulate("acc1", condition="contact", mcap=str(path), period=4.0, trajectory={"cycles": 2})
    schemas, messages = read(path)
    validate_foxglove_channels(schemas, messages)
    obstacle = [(t / 1e9, e) for t, body in messages["/scene/task"] for e in body["entities"] if e["id"] == "obstacle"]
    condition = ts.condition("contact")["obstacle"]
    first, last = obstacle[0][1]["cubes"][0], obstacle[-1][1]["cubes"][0]
    assert first["size"] == {k: 2 * h for k, h in zip("xyz", condition["half_extents"])}
    # static until the release, then 0.3 m away along the figure's horizontal axis (+x on the default arm)
    assert obstacle[0][0] == 0.0 and all(t <= condition["release_time"] + condition["retreat_duration"] + 0.011 for t, _ in obstacle)
    moved = np.array([last["pose"]["position"][k] - first["pose"]["position"][k] for k in "xyz"])
    np.testing.assert_allclose(moved, [0.3, 0.0, 0.0], atol=1e-9)
    rest = ts.frame_placement(ts.Robot.default_arm().model, ts.Robot.default_arm().rest, "hand")[:3, 3]
    centre = np.array([first["pose"]["position"][k] for k in "xyz"])
    np.testing.assert_allclose(centre - rest, condition["offset"], atol=1e-9)


def test_the_layout_names_only_what_a_log_has(tmp_path):
    layout = json.loads(LAYOUT.read_text())
    path = tmp_path / "run.mcap"
    ts.simulate("khatib", condition="ideal", mcap=str(path), **SHORT)
    _schemas, messages = read(path)
    panels = layout["configById"]
    assert set(panels) >= {"3D!taskspace", "Plot!error", "Plot!torque"}
    assert set(panels["3D!taskspace"]["topics"]) == {"/scene/robot", "/scene/skeleton", "/scene/task"} <= set(messages)

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
    for name, panel in panels.items():
        for plot in panel.get("paths", []):
            topic, field = plot["value"].split(".", 1)
            key, _, index = field.partition("[")
            body = messages[topic][0][1]
            assert key in body, f"{name}: {plot['value']}"
            if index:
                assert int(index.rstrip("]")) < len(body[key]), f"{name}: {plot['value']}"
