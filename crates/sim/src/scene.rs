//! The 3-D scene of a run for Foxglove's 3-D panel: `foxglove.SceneUpdate` messages (the published JSON schema,
//! `schemas/foxglove/SceneUpdate.json`) that the MCAP log ([`crate::McapLog`]) writes beside the links' `/tf`.
//!
//! - `/scene/robot`: the URDF's visual elements, one entity per link in the link's own frame (`frame_locked`,
//!   so it moves with the link's `/tf`): boxes, cylinders, spheres and capsules as primitives (the visual's
//!   `<material>` colour, or a robot-level material of that name), meshes **by reference** (a
//!   `foxglove.ModelPrimitive` with the file's URL: `package://` and `http(s)://` URLs as written, a relative
//!   path resolved against the URDF's directory when the robot came from a file, an absolute path as `file://`).
//! - `/scene/skeleton`: capsules between the joints, on every link, so an arm shows even when its meshes do not
//!   load (the bundled Panda and iiwa reference meshes they do not ship): on each body, a cylinder from its joint
//!   to every child joint and to every other frame fixed to it (a hand, a tool point), with a sphere at each
//!   joint; the radius is 3 % of the arm's reach at its rest posture (0.5 to 6 cm).
//! - `/scene/task`: the desired and the actual task-point paths as line strips in the root link's frame (one
//!   entity per quarter second of the run, so the paths grow as it plays), and the contact scenario's obstacle box
//!   wherever it is (it is re-sent when it moves).

use std::path::Path;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde_json::{json, Value};
use taskspace_dynamics::{frame_placement, Data, Model};

use crate::contact::Obstacle;
use crate::error::SimError;
use crate::robot::{Robot, BUNDLED_PREFIX};

/// Path points per `/scene/task` path entity (a quarter second at the log's 100 Hz).
pub(crate) const PATH_CHUNK: usize = 25;
/// The colour of a visual without a material's colour.
const DEFAULT_COLOR: [f64; 4] = [0.75, 0.75, 0.78, 1.0];
const SKELETON_COLOR: [f64; 4] = [0.95, 0.55, 0.15, 0.9];
const DESIRED_COLOR: [f64; 4] = [0.2, 0.45, 0.95, 1.0];
const ACTUAL_COLOR: [f64; 4] = [0.9, 0.2, 0.2, 1.0];
const OBSTACLE_COLOR: [f64; 4] = [0.5, 0.5, 0.5, 0.6];

/// A Foxglove `time` (also used for its `duration`).
pub(crate) fn time(t: f64) -> Value {
    let t = t.max(0.0);
    let sec = t.floor();
    json!({"sec": sec as u64, "nsec": ((t - sec) * 1e9).round().min(999_999_999.0) as u64})
}

fn vector(v: &Vector3<f64>) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

pub(crate) fn quaternion(r: &UnitQuaternion<f64>) -> Value {
    json!({"x": r.i, "y": r.j, "z": r.k, "w": r.w})
}

fn pose(position: &Vector3<f64>, rotation: &UnitQuaternion<f64>) -> Value {
    json!({"position": vector(position), "orientation": quaternion(rotation)})
}

fn color(c: [f64; 4]) -> Value {
    json!({"r": c[0], "g": c[1], "b": c[2], "a": c[3]})
}

/// The primitives of one entity.
#[derive(Default)]
struct Parts {
    cubes: Vec<Value>,
    spheres: Vec<Value>,
    cylinders: Vec<Value>,
    lines: Vec<Value>,
    models: Vec<Value>,
}

impl Parts {
    fn is_empty(&self) -> bool {
        self.cubes.is_empty() && self.spheres.is_empty() && self.cylinders.is_empty() && self.lines.is_empty() && self.models.is_empty()
    }

    fn sphere(&mut self, center: &Vector3<f64>, radius: f64, c: [f64; 4]) {
        let d = 2.0 * radius;
        self.spheres.push(json!({"pose": pose(center, &UnitQuaternion::identity()), "size": {"x": d, "y": d, "z": d}, "color": color(c)}));
    }

    /// A cylinder of `radius` along its local z axis, `length` long, centred at `position`.
    fn cylinder(&mut self, position: &Vector3<f64>, rotation: &UnitQuaternion<f64>, radius: f64, length: f64, c: [f64; 4]) {
        let d = 2.0 * radius;
        self.cylinders.push(json!({
            "pose": pose(position, rotation),
            "size": {"x": d, "y": d, "z": length},
            "bottom_scale": 1.0,
            "top_scale": 1.0,
            "color": color(c),
        }));
    }

    /// A capsule from `a` to `b`: a cylinder with a sphere at each end.
    fn capsule(&mut self, a: &Vector3<f64>, b: &Vector3<f64>, radius: f64, c: [f64; 4]) {
        let d = b - a;
        let length = d.norm();
        if length > 1e-9 {
            let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &d)
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
            self.cylinder(&((a + b) / 2.0), &rotation, radius, length, c);
        }
        self.sphere(a, radius, c);
        self.sphere(b, radius, c);
    }

    fn line_strip(&mut self, points: &[Vector3<f64>], c: [f64; 4]) {
        self.lines.push(json!({
            "type": 0,
            "pose": pose(&Vector3::zeros(), &UnitQuaternion::identity()),
            "thickness": 3.0,
            "scale_invariant": true,
            "points": points.iter().map(vector).collect::<Vec<_>>(),
            "color": color(c),
            "colors": [],
            "indices": [],
        }));
    }
}

/// A `foxglove.SceneEntity` with every field the schema requires; it lives until replaced (zero lifetime).
fn entity(t: f64, frame_id: &str, id: &str, frame_locked: bool, parts: Parts) -> Value {
    json!({
        "timestamp": time(t),
        "frame_id": frame_id,
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": frame_locked,
        "metadata": [],
        "arrows": [],
        "cubes": parts.cubes,
        "spheres": parts.spheres,
        "cylinders": parts.cylinders,
        "lines": parts.lines,
        "triangles": [],
        "texts": [],
        "models": parts.models,
    })
}

/// A `foxglove.SceneUpdate` adding or replacing `entities`.
pub(crate) fn update(entities: Vec<Value>) -> Value {
    json!({"deletions": [], "entities": entities})
}

/// The robot's part of the scene: its links' visuals and its skeleton, built once per log.
pub(crate) struct RobotScene {
    links: Vec<Value>,
    skeleton: Vec<Value>,
}

impl RobotScene {
    /// The entities of `robot` (see the module documentation), timestamped at the start of the run.
    pub(crate) fn new(robot: &Robot) -> Result<Self, SimError> {
        let urdf = urdf_rs::read_from_string(robot.urdf_text())
            .map_err(|e| SimError::InvalidConfig(format!("robot '{}': its URDF's visual elements do not parse ({e})", robot.name)))?;
        let directory = match robot.urdf_source.as_str() {
            "" => None,
            s if s.starts_with(BUNDLED_PREFIX) => None,
            s => Path::new(s).parent().map(|d| std::fs::canonicalize(d).unwrap_or_else(|_| d.to_path_buf())),
        };
        let mut links = Vec::new();
        for link in &urdf.links {
            let mut parts = Parts::default();
            for visual in &link.visual {
                add_visual(&mut parts, visual, &urdf.materials, directory.as_deref());
            }
            if !parts.is_empty() {
                links.push(entity(0.0, &link.name, &format!("link/{}", link.name), true, parts));
            }
        }
        Ok(RobotScene { links, skeleton: skeleton(&robot.model, &robot.rest)? })
    }

    /// The `/scene/robot` message.
    pub(crate) fn links(&self) -> Value {
        update(self.links.clone())
    }

    /// The `/scene/skeleton` message.
    pub(crate) fn skeleton(&self) -> Value {
        update(self.skeleton.clone())
    }
}

/// One URDF visual element into `parts`, in its link's frame.
fn add_visual(parts: &mut Parts, visual: &urdf_rs::Visual, materials: &[urdf_rs::Material], directory: Option<&Path>) {
    let (xyz, rpy) = (visual.origin.xyz, visual.origin.rpy);
    let position = Vector3::new(xyz[0], xyz[1], xyz[2]);
    let rotation = UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    let material = material_color(visual.material.as_ref(), materials);
    let c = material.unwrap_or(DEFAULT_COLOR);
    match &visual.geometry {
        urdf_rs::Geometry::Box { size } => parts.cubes.push(json!({
            "pose": pose(&position, &rotation),
            "size": {"x": size[0], "y": size[1], "z": size[2]},
            "color": color(c),
        })),
        urdf_rs::Geometry::Cylinder { radius, length } => parts.cylinder(&position, &rotation, *radius, *length, c),
        urdf_rs::Geometry::Sphere { radius } => parts.sphere(&position, *radius, c),
        urdf_rs::Geometry::Capsule { radius, length } => {
            let half = rotation * Vector3::new(0.0, 0.0, length / 2.0);
            parts.capsule(&(position - half), &(position + half), *radius, c);
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let s = scale.map_or([1.0; 3], |s| [s[0], s[1], s[2]]);
            parts.models.push(json!({
                "pose": pose(&position, &rotation),
                "scale": {"x": s[0], "y": s[1], "z": s[2]},
                "color": color(c),
                // the URDF's colour (inline or a named robot-level material) wins over the mesh's own
                "override_color": material.is_some(),
                "url": mesh_url(filename, directory),
                "media_type": "",
                "data": "",
            }));
        }
    }
}

/// The visual's colour: its material's, or that of the robot-level material it names; `None` without one.
fn material_color(material: Option<&urdf_rs::Material>, materials: &[urdf_rs::Material]) -> Option<[f64; 4]> {
    let m = material?;
    let named = || materials.iter().find(|r| r.name == m.name).and_then(|r| r.color.as_ref());
    m.color.as_ref().or_else(named).map(|c| [c.rgba[0], c.rgba[1], c.rgba[2], c.rgba[3]])
}

/// A mesh's URL for Foxglove (see the module documentation).
fn mesh_url(filename: &str, directory: Option<&Path>) -> String {
    if filename.contains("://") {
        return filename.to_string();
    }
    let path = Path::new(filename);
    match (path.is_absolute(), directory) {
        (true, _) => format!("file://{}", path.display()),
        (false, Some(dir)) => format!("file://{}", dir.join(path).display()),
        (false, None) => filename.to_string(),
    }
}

/// The capsules between the joints (see the module documentation).
fn skeleton(model: &Model, rest: &[f64]) -> Result<Vec<Value>, SimError> {
    // the reach at the rest posture sets the radius
    let mut data = Data::new(model);
    let mut reach: f64 = 0.0;
    for f in model.frames() {
        let id = model.frame_id(&f.name)?;
        reach = reach.max(frame_placement(model, &mut data, rest, id)?.trans.norm());
    }
    let radius = (0.03 * reach).clamp(0.005, 0.06);
    // a body per movable joint (in its child link's frame), and the base (in the root link's frame)
    let bodies = std::iter::once(None).chain((0..model.nv()).map(Some));
    let mut out = Vec::new();
    for body in bodies {
        let frame_name = match body {
            Some(j) => model.joints()[j].child_link.as_str(),
            None => model.frames()[0].name.as_str(),
        };
        let children = model.joints().iter().filter(|k| k.parent == body).map(|k| k.placement.trans);
        let fixed = model.frames().iter().filter(|f| f.joint == body).map(|f| f.placement.trans);
        let mut parts = Parts::default();
        let origin = Vector3::zeros();
        for end in children.chain(fixed).filter(|p| p.norm() > 1e-6) {
            parts.capsule(&origin, &end, radius, SKELETON_COLOR);
        }
        if body.is_some() {
            parts.sphere(&origin, 1.3 * radius, SKELETON_COLOR);
        }
        if !parts.is_empty() {
            out.push(entity(0.0, frame_name, &format!("skeleton/{frame_name}"), true, parts));
        }
    }
    Ok(out)
}

/// Where the contact scenario's obstacle is during a run: its box, the task point at the rest posture and the
/// plane's axes it is placed along ([`Obstacle::center_at`]).
#[derive(Clone, Debug)]
pub struct ObstacleScene {
    /// The obstacle.
    pub obstacle: Obstacle,
    /// The task point at the rest posture (root frame, m).
    pub rest_point: [f64; 3],
    /// The plane's axes (the columns of [`crate::Plane::frame`]).
    pub axes: Matrix3<f64>,
}

/// The task's part of the scene: the paths so far and the obstacle.
pub(crate) struct TaskScene {
    root_frame: String,
    desired: Vec<Vector3<f64>>,
    actual: Vec<Vector3<f64>>,
    chunk: usize,
    obstacle: Option<ObstacleScene>,
    last_center: Option<[f64; 3]>,
}

impl TaskScene {
    pub(crate) fn new(root_frame: &str, obstacle: Option<ObstacleScene>) -> Self {
        TaskScene { root_frame: root_frame.to_string(), desired: Vec::new(), actual: Vec::new(), chunk: 0, obstacle, last_center: None }
    }

    /// Adds the task points at time `t`; returns the `/scene/task` message to write now, if any: a path chunk
    /// when [`PATH_CHUNK`] points have gathered, the obstacle when it has moved (or at the first sample).
    pub(crate) fn sample(&mut self, t: f64, x_d: &Vector3<f64>, x: &Vector3<f64>) -> Option<Value> {
        self.desired.push(*x_d);
        self.actual.push(*x);
        let mut entities = Vec::new();
        if self.desired.len() > PATH_CHUNK {
            entities.extend(self.paths(t));
        }
        if let Some(o) = &self.obstacle {
            let center = o.obstacle.center_at(&o.rest_point, &o.axes, t);
            let moved = self.last_center.is_none_or(|c| (0..3).any(|i| (c[i] - center[i]).abs() > 1e-6));
            if moved {
                self.last_center = Some(center);
                let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(o.axes));
                let h = o.obstacle.half_extents;
                let mut parts = Parts::default();
                parts.cubes.push(json!({
                    "pose": pose(&Vector3::from(center), &rotation),
                    "size": {"x": 2.0 * h[0], "y": 2.0 * h[1], "z": 2.0 * h[2]},
                    "color": color(OBSTACLE_COLOR),
                }));
                entities.push(entity(t, &self.root_frame, "obstacle", false, parts));
            }
        }
        (!entities.is_empty()).then(|| update(entities))
    }

    /// The path points gathered since the last chunk, as the `/scene/task` message of the end of the run.
    pub(crate) fn finish(&mut self, t: f64) -> Option<Value> {
        (self.desired.len() > 1).then(|| update(self.paths(t)))
    }

    /// The pending points as entities `desired/k` and `actual/k`, keeping the last point to start the next chunk.
    fn paths(&mut self, t: f64) -> Vec<Value> {
        let k = self.chunk;
        self.chunk += 1;
        let mut out = Vec::new();
        for (name, points, c) in [("desired", &mut self.desired, DESIRED_COLOR), ("actual", &mut self.actual, ACTUAL_COLOR)] {
            let mut parts = Parts::default();
            parts.line_strip(points, c);
            out.push(entity(t, &self.root_frame, &format!("{name}/{k}"), false, parts));
            let last = points[points.len() - 1];
            points.clear();
            points.push(last);
        }
        out
    }
}
