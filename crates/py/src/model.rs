//! `taskspace.Model`, `taskspace.Joint` and `taskspace.Frame`: the robot model loaded from a URDF.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, TryLockError};

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};
use taskspace_dynamics::{Data, FrameId, JointKind, Model, Transform};

use crate::arrays::{fixed_vector, write_transform};
use crate::errors::{dynamics_error, guard, read_file, TaskspaceError};

/// A 4 x 4 homogeneous matrix `[[R, p], [0, 1]]` as a numpy array.
pub(crate) fn transform_array<'py>(py: Python<'py>, t: &Transform) -> Bound<'py, PyArray2<f64>> {
    let mut buf = [0.0; 16];
    write_transform(t, &mut buf);
    // A flat (16,) array viewed as (4, 4): from_slice then reshape never fails for 16 elements.
    let flat = PyArray1::from_slice(py, &buf);
    match flat.reshape([4, 4]) {
        Ok(a) => a,
        Err(_) => PyArray2::zeros(py, [4, 4], false),
    }
}

fn matrix3_array<'py>(py: Python<'py>, m: &nalgebra::Matrix3<f64>) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = (0..3).map(|i| (0..3).map(|j| m[(i, j)]).collect()).collect();
    PyArray2::from_vec2(py, &rows).unwrap_or_else(|_| PyArray2::zeros(py, [3, 3], false))
}

/// A robot: an immutable fixed-base kinematic tree loaded from a URDF (Rust `taskspace_dynamics::Model`).
///
/// Joints are numbered depth-first from the root link, child joints in file order; `q`, `v`, `a` and `tau`
/// have one entry per movable joint in that order. Fixed joints are merged into their movable parent and every
/// link stays a frame. Gravity is (0, 0, -9.81) unless `with_gravity` says otherwise.
///
/// The algorithms are module functions (`taskspace.rnea(model, q, v, a)`, ...). Each model owns one reusable
/// workspace; calls from several threads at once are safe (a busy workspace is replaced by a fresh one).
/// Models pickle (by their URDF text), so they can be sent to worker processes.
#[pyclass(frozen, name = "Model", module = "taskspace")]
pub struct PyModel {
    pub(crate) model: Model,
    /// `frame_ids[i]` is the handle of frame `i` (Rust only builds handles from names).
    pub(crate) frame_ids: Vec<FrameId>,
    data: Mutex<Data>,
    /// The URDF text the model was built from, for pickling.
    pub(crate) urdf: Arc<str>,
    /// The file it came from, if any.
    pub(crate) path: Option<PathBuf>,
    /// What a model computed in Rust (not loaded from a URDF) is, e.g. a condition's perturbed controller
    /// model: it has no URDF text, so it neither pickles nor has `urdf`.
    derived: Option<String>,
}

impl PyModel {
    /// A Python model from a Rust one and the URDF text it came from (kept for pickling).
    pub(crate) fn from_parts(model: Model, urdf: Arc<str>, path: Option<PathBuf>) -> PyResult<Self> {
        let frame_ids = model
            .frames()
            .iter()
            .map(|f| model.frame_id(&f.name))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| dynamics_error("Model", &e))?;
        let data = Mutex::new(Data::new(&model));
        Ok(PyModel { model, frame_ids, data, urdf, path, derived: None })
    }

    /// A Python model of a model computed in Rust (no URDF text); `what` says what it is, for the errors of
    /// `urdf` and pickling.
    pub(crate) fn derived(model: Model, what: String) -> PyResult<Self> {
        Ok(PyModel { derived: Some(what), ..PyModel::from_parts(model, Arc::from(""), None)? })
    }

    fn not_derived(&self, what: &str) -> PyResult<()> {
        match &self.derived {
            Some(model) => Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "Model.{what}: {model} is computed, not loaded from a URDF: it has no URDF text and does not pickle"
            ))),
            None => Ok(()),
        }
    }

    /// Runs `f` with this model's workspace, or with a fresh one if another thread holds it.
    pub(crate) fn with_data<R>(&self, f: impl FnOnce(&mut Data) -> R) -> R {
        match self.data.try_lock() {
            Ok(mut data) => f(&mut data),
            // A panic while the workspace was held (caught by `guard`): the buffers are scratch, overwritten by
            // every algorithm, so they are still usable.
            Err(TryLockError::Poisoned(poisoned)) => {
                let mut data = poisoned.into_inner();
                let r = f(&mut data);
                drop(data);
                self.data.clear_poison();
                r
            }
            Err(TryLockError::WouldBlock) => f(&mut Data::new(&self.model)),
        }
    }

    /// A frame given by index (int) or name (str).
    pub(crate) fn frame_arg(&self, func: &str, frame: &Bound<'_, PyAny>) -> PyResult<FrameId> {
        if let Ok(name) = frame.cast::<PyString>() {
            let name = name.to_cow()?;
            let name: &str = &name;
            return self.model.frame_id(name).map_err(|_| {
                TaskspaceError::new_err(format!(
                    "{func}: no frame named '{name}' in robot '{}' (every link is a frame; frames: {})",
                    self.model.name(),
                    self.model.frames().iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(", ")
                ))
            });
        }
        match frame.extract::<i64>() {
            Ok(i) if i >= 0 && (i as usize) < self.frame_ids.len() => Ok(self.frame_ids[i as usize]),
            Ok(i) => Err(TaskspaceError::new_err(format!(
                "{func}: frame index {i} is out of range: robot '{}' has {} frames (0..{})",
                self.model.name(),
                self.frame_ids.len(),
                self.frame_ids.len()
            ))),
            Err(_) => Err(PyValueError::new_err(format!(
                "{func}: frame must be a frame name (str) or index (int), got {}",
                frame.get_type().name().map(|n| n.to_string()).unwrap_or_default()
            ))),
        }
    }

    fn limits_array<'py>(&self, py: Python<'py>, f: impl Fn(&taskspace_dynamics::JointLimits) -> f64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.model.joints().iter().map(|j| f(&j.limits)))
    }
}

#[pymethods]
impl PyModel {
    /// Loads a robot from a URDF file (`str` or `os.PathLike`). Raises `FileNotFoundError` for a missing file and
    /// `UrdfError` (a `ValueError`) for an invalid robot, naming the file and the link or joint at fault.
    #[staticmethod]
    fn from_urdf(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let text = String::from_utf8(read_file("URDF", &path)?).map_err(|e| {
            crate::errors::UrdfError::new_err(format!("cannot read URDF file {}: not UTF-8 text ({e})", path.display()))
        })?;
        let model = py
            .detach(|| guard("Model.from_urdf", || Model::from_urdf_file(&path)))?
            .map_err(|e| dynamics_error("", &e))?;
        PyModel::from_parts(model, Arc::from(text), Some(path))
    }

    /// Loads a robot from URDF text. Raises `UrdfError` (a `ValueError`) for an invalid robot.
    #[staticmethod]
    fn from_urdf_string(py: Python<'_>, text: &str) -> PyResult<Self> {
        let model = py
            .detach(|| guard("Model.from_urdf_string", || Model::from_urdf_str(text)))?
            .map_err(|e| dynamics_error("", &e))?;
        PyModel::from_parts(model, Arc::from(text), None)
    }

    /// The same robot under another gravity vector (3,), in the root link's frame.
    fn with_gravity(&self, gravity: &Bound<'_, PyAny>) -> PyResult<Self> {
        let g = fixed_vector("Model.with_gravity", "gravity", gravity, 3)?;
        if let Some(i) = g.iter().position(|x| !x.is_finite()) {
            return Err(TaskspaceError::new_err(format!(
                "Model.with_gravity: gravity[{i}] is not finite ({})",
                g[i]
            )));
        }
        let model = self.model.clone().with_gravity(nalgebra::Vector3::new(g[0], g[1], g[2]));
        Ok(PyModel { derived: self.derived.clone(), ..PyModel::from_parts(model, self.urdf.clone(), self.path.clone())? })
    }

    /// The same robot with rotor inertias (n,) (N m s²/rad, or kg for a prismatic joint; each finite and >= 0),
    /// added to M's diagonal as MuJoCo's joint `armature` and Pinocchio's `model.armature` are: `crba`, `rnea`,
    /// `aba`, the energies and every controller built from the model include them. A `Robot` (and so every
    /// experiment and `Plant`) takes a model as its URDF gives it, since its results name it by the URDF's hash:
    /// a model with rotor inertias (or another gravity) is refused there, saying so.
    fn with_armature(&self, armature: &Bound<'_, PyAny>) -> PyResult<Self> {
        let a = fixed_vector("Model.with_armature", "armature", armature, self.model.nv())?;
        let model = self.model.clone().with_armature(&a).map_err(|e| dynamics_error("Model.with_armature", &e))?;
        Ok(PyModel { derived: self.derived.clone(), ..PyModel::from_parts(model, self.urdf.clone(), self.path.clone())? })
    }

    /// The rotor inertias (n,), zero for a model loaded from a URDF (see `with_armature`).
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.model.joints().iter().map(|j| j.armature))
    }

    /// The robot name from the URDF.
    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }

    /// Number of degrees of freedom (the length of q, v, a and tau).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// Number of configuration variables; equal to `nv` (a continuous joint's angle is a plain angle).
    #[getter]
    fn nq(&self) -> usize {
        self.model.nv()
    }

    /// The URDF file the model was loaded from, or None.
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// The movable joint names, in q/v order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names().into_iter().map(str::to_string).collect()
    }

    /// The frame names (one per URDF link), in frame-index order.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// The movable joints, in q/v order.
    #[getter]
    fn joints(&self) -> Vec<PyJoint> {
        self.model.joints().iter().enumerate().map(|(i, j)| PyJoint::new(i, j)).collect()
    }

    /// The frames (one per URDF link), in frame-index order.
    #[getter]
    fn frames(&self) -> Vec<PyFrame> {
        self.model.frames().iter().enumerate().map(|(i, f)| PyFrame::new(i, f)).collect()
    }

    /// Lower position limits (n,), rad or m (`-inf` for a continuous joint).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.limits_array(py, |l| l.lower)
    }

    /// Upper position limits (n,), rad or m (`inf` for a continuous joint).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.limits_array(py, |l| l.upper)
    }

    /// Velocity limits (n,), rad/s or m/s.
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.limits_array(py, |l| l.velocity)
    }

    /// Effort limits (n,), N m or N.
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.limits_array(py, |l| l.effort)
    }

    /// Gravity (3,) in the root link's frame, m/s².
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.model.gravity().as_slice())
    }

    /// Total mass of all links, including those fixed to the base (kg).
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// Mass of the links the joints move (kg).
    #[getter]
    fn moving_mass(&self) -> f64 {
        self.model.moving_mass()
    }

    /// The index of the frame (link) called `name`.
    fn frame_id(&self, name: &Bound<'_, PyAny>) -> PyResult<usize> {
        Ok(self.frame_arg("Model.frame_id", name)?.index())
    }

    /// The index, in q/v order, of the movable joint called `name`.
    fn joint_index(&self, name: &str) -> PyResult<usize> {
        self.model.joint_index(name).map_err(|_| {
            TaskspaceError::new_err(format!(
                "Model.joint_index: no movable joint named '{name}' in robot '{}' (joints: {})",
                self.model.name(),
                self.model.joint_names().join(", ")
            ))
        })
    }

    /// The URDF text the model was built from (a `TypeError` for a computed model, e.g. `Plant.controller_model`).
    #[getter]
    fn urdf(&self) -> PyResult<&str> {
        self.not_derived("urdf")?;
        Ok(&self.urdf)
    }

    fn __repr__(&self) -> String {
        format!("Model('{}', nv={}, frames={})", self.model.name(), self.model.nv(), self.model.frames().len())
    }

    /// Pickling: rebuilt from the URDF text, gravity and rotor inertias.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let this = slf.get();
        this.not_derived("__reduce__")?;
        let rebuild = py.get_type::<PyModel>().getattr("_from_state")?;
        let g = this.model.gravity();
        let args = PyTuple::new(
            py,
            [
                this.urdf.to_string().into_pyobject(py)?.into_any(),
                vec![g.x, g.y, g.z].into_pyobject(py)?.into_any(),
                this.path.clone().into_pyobject(py)?.into_any(),
                this.model.armature().into_pyobject(py)?.into_any(),
            ],
        )?;
        Ok((rebuild, args))
    }

    /// Rebuilds a pickled model.
    #[staticmethod]
    #[pyo3(signature = (urdf, gravity, path=None, armature=None))]
    fn _from_state(py: Python<'_>, urdf: &str, gravity: [f64; 3], path: Option<PathBuf>, armature: Option<Vec<f64>>) -> PyResult<Self> {
        let mut model = py
            .detach(|| guard("Model._from_state", || Model::from_urdf_str(urdf)))?
            .map_err(|e| dynamics_error("", &e))?
            .with_gravity(nalgebra::Vector3::from(gravity));
        if let Some(a) = armature {
            model = model.with_armature(&a).map_err(|e| dynamics_error("Model._from_state", &e))?;
        }
        PyModel::from_parts(model, Arc::from(urdf), path)
    }
}

/// A movable joint and the rigid body it moves (the child link and every link fixed to it).
#[pyclass(frozen, name = "Joint", module = "taskspace")]
pub struct PyJoint {
    index: usize,
    joint: taskspace_dynamics::Joint,
}

impl PyJoint {
    fn new(index: usize, joint: &taskspace_dynamics::Joint) -> Self {
        PyJoint { index, joint: joint.clone() }
    }
}

#[pymethods]
impl PyJoint {
    /// The URDF joint name.
    #[getter]
    fn name(&self) -> &str {
        &self.joint.name
    }

    /// The joint's index in q/v order.
    #[getter]
    fn index(&self) -> usize {
        self.index
    }

    /// "revolute" (also for URDF continuous joints) or "prismatic".
    #[getter]
    fn kind(&self) -> &'static str {
        match self.joint.kind {
            JointKind::Revolute { .. } => "revolute",
            JointKind::Prismatic { .. } => "prismatic",
        }
    }

    /// True for a URDF continuous joint (revolute without position limits).
    #[getter]
    fn continuous(&self) -> bool {
        self.joint.continuous
    }

    /// The unit axis (3,) in the joint frame.
    #[getter]
    fn axis<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.joint.kind.axis().as_slice())
    }

    /// Index of the parent movable joint, None if the body hangs from the fixed base.
    #[getter]
    fn parent(&self) -> Option<usize> {
        self.joint.parent
    }

    /// Placement (4, 4) of the joint frame in the parent joint's frame at q = 0.
    #[getter]
    fn placement<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        transform_array(py, &self.joint.placement)
    }

    /// Lower position limit.
    #[getter]
    fn lower(&self) -> f64 {
        self.joint.limits.lower
    }

    /// Upper position limit.
    #[getter]
    fn upper(&self) -> f64 {
        self.joint.limits.upper
    }

    /// Velocity limit.
    #[getter]
    fn velocity_limit(&self) -> f64 {
        self.joint.limits.velocity
    }

    /// Effort limit.
    #[getter]
    fn effort_limit(&self) -> f64 {
        self.joint.limits.effort
    }

    /// Viscous damping from the URDF `<dynamics>` (data only; the dynamics algorithms do not use it).
    #[getter]
    fn damping(&self) -> f64 {
        self.joint.damping
    }

    /// Coulomb friction from the URDF `<dynamics>` (data only).
    #[getter]
    fn friction(&self) -> f64 {
        self.joint.friction
    }

    /// The rotor inertia reflected to the joint (`Model.with_armature`; 0 from a URDF).
    #[getter]
    fn armature(&self) -> f64 {
        self.joint.armature
    }

    /// The URDF child link.
    #[getter]
    fn child_link(&self) -> &str {
        &self.joint.child_link
    }

    /// Mass of the body, lumped over the links fixed to it (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.joint.inertia.mass
    }

    /// Centre of mass (3,) of the body in the joint frame (m).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.joint.inertia.com().as_slice())
    }

    /// Rotational inertia (3, 3) about the centre of mass, joint axes (kg m²).
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix3_array(py, &self.joint.inertia.inertia_about_com())
    }

    fn __repr__(&self) -> String {
        format!(
            "Joint('{}', index={}, kind='{}', lower={}, upper={})",
            self.joint.name,
            self.index,
            self.kind(),
            self.joint.limits.lower,
            self.joint.limits.upper
        )
    }
}

/// A frame of the robot: one per URDF link, fixed on a body or on the base.
#[pyclass(frozen, name = "Frame", module = "taskspace")]
pub struct PyFrame {
    index: usize,
    frame: taskspace_dynamics::Frame,
}

impl PyFrame {
    fn new(index: usize, frame: &taskspace_dynamics::Frame) -> Self {
        PyFrame { index, frame: frame.clone() }
    }
}

#[pymethods]
impl PyFrame {
    /// The link name.
    #[getter]
    fn name(&self) -> &str {
        &self.frame.name
    }

    /// The frame index (what the algorithms accept in place of the name).
    #[getter]
    fn index(&self) -> usize {
        self.index
    }

    /// The movable joint whose body carries the frame, None for frames on the fixed base.
    #[getter]
    fn joint(&self) -> Option<usize> {
        self.frame.joint
    }

    /// Placement (4, 4) of the frame in its joint's frame (or in the root link's frame).
    #[getter]
    fn placement<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        transform_array(py, &self.frame.placement)
    }

    fn __repr__(&self) -> String {
        let joint = self.frame.joint.map_or_else(|| "None".to_string(), |j| j.to_string());
        format!("Frame('{}', index={}, joint={joint})", self.frame.name, self.index)
    }
}
