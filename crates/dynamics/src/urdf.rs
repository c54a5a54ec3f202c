//! Building a [`Model`] from a URDF, with the validation that urdf-rs does not do.
//!
//! urdf-rs parses the XML; this module rejects what it accepts silently (missing or duplicate links and joints,
//! cycles, several roots, unphysical masses and inertias, bad axes, missing limits, a root element that is not
//! `<robot>`), walks the tree depth-first from the root link, and merges every link attached by a fixed joint
//! into its nearest movable ancestor (mass, centre of mass and inertia lumped; the link kept as a frame).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::error::{Error, Result};
use crate::model::{Frame, Joint, JointKind, JointLimits, KinematicsId, Model, STANDARD_GRAVITY};
use crate::spatial::{Inertia, Transform};

impl Model {
    /// Loads a model from a URDF file. Errors name the file.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::FileUnreadable { path: path.to_path_buf(), reason: e.to_string() })?;
        Model::from_urdf_str(&text).map_err(|e| Error::InFile { path: path.to_path_buf(), source: Box::new(e) })
    }

    /// Loads a model from URDF text.
    pub fn from_urdf_str(text: &str) -> Result<Model> {
        check_root_element(text)?;
        let robot = urdf_rs::read_from_string(text).map_err(|e| Error::Malformed(e.to_string()))?;
        build(&robot)
    }
}

/// urdf-rs reads any root element as an empty robot: look at the first element ourselves.
fn check_root_element(text: &str) -> Result<()> {
    let mut rest = text.trim_start_matches('\u{feff}');
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("<?") {
            rest = r.split_once("?>").map(|(_, r)| r).ok_or_else(|| Error::Malformed("unterminated <?".into()))?;
        } else if let Some(r) = rest.strip_prefix("<!--") {
            rest = r.split_once("-->").map(|(_, r)| r).ok_or_else(|| Error::Malformed("unterminated comment".into()))?;
        } else if let Some(r) = rest.strip_prefix("<!") {
            rest = r.split_once('>').map(|(_, r)| r).ok_or_else(|| Error::Malformed("unterminated <!".into()))?;
        } else if let Some(r) = rest.strip_prefix('<') {
            let name: String = r.chars().take_while(|c| !c.is_whitespace() && *c != '>' && *c != '/').collect();
            return if name == "robot" { Ok(()) } else { Err(Error::NotARobot(name)) };
        } else {
            return Err(Error::Malformed("no XML element found".into()));
        }
    }
}

/// Checks that a body is physically consistent: finite non-negative mass, and an inertia about the centre of
/// mass that is symmetric positive semi-definite and obeys the triangle inequalities of its principal moments
/// (a point mass or a thin rod, with zero principal moments, is allowed as the consistent limit it is; so is a
/// massless link with no inertia, the URDF meaning of a link without `<inertial>`).
pub(crate) fn check_inertia(link: &str, mass: f64, inertia_com: &Matrix3<f64>) -> Result<()> {
    if !mass.is_finite() || mass < 0.0 {
        return Err(Error::InvalidMass { link: link.to_string(), mass });
    }
    let invalid = |reason: String| Error::InvalidInertia { link: link.to_string(), reason };
    if inertia_com.iter().any(|x| !x.is_finite()) {
        return Err(invalid("it has non-finite entries".into()));
    }
    let scale = inertia_com.trace().abs().max(f64::MIN_POSITIVE);
    let tol = 1e-9 * scale;
    let m = SymmetricEigen::new(*inertia_com).eigenvalues;
    let mut p = [m[0], m[1], m[2]];
    p.sort_by(f64::total_cmp);
    if p[0] < -tol {
        return Err(invalid(format!("it is not positive definite (principal moments {:.6e}, {:.6e}, {:.6e})", p[0], p[1], p[2])));
    }
    if p[0] + p[1] < p[2] - tol {
        return Err(invalid(format!(
            "its principal moments {:.6e}, {:.6e}, {:.6e} violate the triangle inequality I1 + I2 >= I3",
            p[0], p[1], p[2]
        )));
    }
    Ok(())
}

fn pose(p: &urdf_rs::Pose) -> Option<Transform> {
    let (xyz, rpy) = (*p.xyz, *p.rpy);
    (xyz.iter().chain(rpy.iter()).all(|v| v.is_finite())).then(|| Transform::from_xyz_rpy(xyz, rpy))
}

/// The inertia of one URDF link, in the link frame.
fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia> {
    let i = &link.inertial;
    let mass = i.mass.value;
    let t = &i.inertia;
    let i_com = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    check_inertia(&link.name, mass, &i_com)?;
    let origin = pose(&i.origin).ok_or_else(|| Error::InvalidInertia {
        link: link.name.clone(),
        reason: "its <inertial><origin> is not finite".into(),
    })?;
    // The URDF gives the inertia about the COM in the inertial frame: I_link = R I Rᵀ, about c = origin.xyz.
    let rotated = origin.rot * i_com * origin.rot.transpose();
    Ok(Inertia::from_com(mass, origin.trans, rotated))
}

fn movable_kind(joint: &urdf_rs::Joint) -> Result<Option<(JointKind, bool)>> {
    use urdf_rs::JointType as T;
    let axis = || -> Result<Vector3<f64>> {
        let a = Vector3::from(*joint.axis.xyz);
        let n = a.norm();
        if !n.is_finite() || n == 0.0 {
            return Err(Error::InvalidAxis { joint: joint.name.clone(), axis: *joint.axis.xyz });
        }
        Ok(a / n)
    };
    Ok(match joint.joint_type {
        T::Fixed => None,
        T::Revolute => Some((JointKind::Revolute { axis: axis()? }, false)),
        T::Continuous => Some((JointKind::Revolute { axis: axis()? }, true)),
        T::Prismatic => Some((JointKind::Prismatic { axis: axis()? }, false)),
        T::Floating | T::Planar | T::Spherical => {
            return Err(Error::UnsupportedJoint {
                joint: joint.name.clone(),
                kind: format!("{:?}", joint.joint_type).to_lowercase(),
            })
        }
    })
}

fn limits(joint: &urdf_rs::Joint, continuous: bool) -> Result<JointLimits> {
    let l = &joint.limit;
    let kind = format!("{:?}", joint.joint_type).to_lowercase();
    let invalid = |reason: String| Error::InvalidLimit { joint: joint.name.clone(), reason };
    if continuous {
        // A continuous joint's <limit>, when present, gives only effort and velocity.
        let present = *l != urdf_rs::JointLimit::default();
        let (effort, velocity) = if present { (l.effort, l.velocity) } else { (f64::INFINITY, f64::INFINITY) };
        if effort.is_nan() || velocity.is_nan() || effort < 0.0 || velocity < 0.0 {
            return Err(invalid(format!("effort {effort} and velocity {velocity} must be >= 0")));
        }
        return Ok(JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity, effort });
    }
    if *l == urdf_rs::JointLimit::default() {
        return Err(Error::MissingLimit { joint: joint.name.clone(), kind });
    }
    if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
        return Err(invalid(format!("lower {} must not exceed upper {}", l.lower, l.upper)));
    }
    if l.effort.is_nan() || l.velocity.is_nan() || l.effort < 0.0 || l.velocity < 0.0 {
        return Err(invalid(format!("effort {} and velocity {} must be >= 0", l.effort, l.velocity)));
    }
    Ok(JointLimits { lower: l.lower, upper: l.upper, velocity: l.velocity, effort: l.effort })
}

/// Validates the link/joint graph and returns, per link, the indices of its child joints (file order), and the
/// root link.
fn tree(robot: &urdf_rs::Robot) -> Result<(HashMap<&str, Vec<usize>>, usize)> {
    if robot.links.is_empty() {
        return Err(Error::EmptyRobot);
    }
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(Error::DuplicateLink(l.name.clone()));
        }
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (j, joint) in robot.joints.iter().enumerate() {
        if joint_names.insert(joint.name.as_str(), ()).is_some() {
            return Err(Error::DuplicateJoint(joint.name.clone()));
        }
        for (role, link) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
            if !link_index.contains_key(link.as_str()) {
                return Err(Error::MissingLink { joint: joint.name.clone(), role, link: link.clone() });
            }
        }
        let child = link_index[joint.child.link.as_str()];
        if let Some(first) = parent_joint[child] {
            return Err(Error::SeveralParents {
                link: joint.child.link.clone(),
                first: robot.joints[first].name.clone(),
                second: joint.name.clone(),
            });
        }
        parent_joint[child] = Some(j);
        children.entry(joint.parent.link.as_str()).or_default().push(j);
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&i| parent_joint[i].is_none()).collect();
    match roots.len() {
        // Every link has a parent: the graph must contain a cycle.
        0 => return Err(Error::Cycle(robot.links[0].name.clone())),
        1 => {}
        _ => {
            // Several roots, or one root plus a detached cycle: report the cycle if a parentless walk finds one.
            if let Some(link) = find_cycle(robot, &link_index, &parent_joint) {
                return Err(Error::Cycle(link));
            }
            return Err(Error::SeveralRoots(roots.iter().map(|&i| robot.links[i].name.clone()).collect()));
        }
    }
    if let Some(link) = find_cycle(robot, &link_index, &parent_joint) {
        return Err(Error::Cycle(link));
    }
    Ok((children, roots[0]))
}

/// Follows parent joints from every link; a walk longer than the number of links is a cycle.
fn find_cycle(robot: &urdf_rs::Robot, link_index: &HashMap<&str, usize>, parent_joint: &[Option<usize>]) -> Option<String> {
    for start in 0..robot.links.len() {
        let mut link = start;
        for _ in 0..=robot.links.len() {
            match parent_joint[link] {
                None => break,
                Some(j) => link = link_index[robot.joints[j].parent.link.as_str()],
            }
        }
        if parent_joint[link].is_some() {
            return Some(robot.links[link].name.clone());
        }
    }
    None
}

/// Where a link sits: on which movable body (`None`: the fixed base) and at which placement in its frame.
#[derive(Clone, Copy)]
struct Attachment {
    body: Option<usize>,
    placement: Transform,
}

fn build(robot: &urdf_rs::Robot) -> Result<Model> {
    let (children, root) = tree(robot)?;
    let link_by_name: HashMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();

    let mut joints: Vec<Joint> = Vec::new();
    let mut frames: Vec<Frame> = Vec::new();
    let mut base_mass = 0.0;

    // Depth-first walk with an explicit stack (children pushed in reverse so they pop in file order). A movable
    // joint is numbered when its child link is popped, not when its parent is expanded, so that the q order is
    // the depth-first pre-order even where fixed joints sit between a link and some of its movable descendants.
    let root_link = &robot.links[root];
    let mut stack: Vec<(&urdf_rs::Link, Attachment, Option<Joint>)> =
        vec![(root_link, Attachment { body: None, placement: Transform::IDENTITY }, None)];
    while let Some((link, mut at, pending_joint)) = stack.pop() {
        if let Some(joint) = pending_joint {
            joints.push(joint);
            at = Attachment { body: Some(joints.len() - 1), placement: Transform::IDENTITY };
        }
        let inertia = at.placement.act_inertia(&link_inertia(link)?);
        match at.body {
            Some(b) => joints[b].inertia += inertia,
            None => base_mass += inertia.mass,
        }
        // Finite but huge numbers (a COM or a fixed-joint origin at 1e308) overflow in the parallel-axis terms.
        let body = at.body.map_or(inertia, |b| joints[b].inertia);
        if !(body.mass.is_finite() && body.first_moment.iter().chain(body.rotational.iter()).all(|x| x.is_finite())) {
            return Err(Error::InvalidInertia { link: link.name.clone(), reason: "its spatial inertia overflows".into() });
        }
        frames.push(Frame { name: link.name.clone(), joint: at.body, placement: at.placement });
        let Some(child_joints) = children.get(link.name.as_str()) else { continue };
        let mut pending = Vec::with_capacity(child_joints.len());
        for &j in child_joints {
            let uj = &robot.joints[j];
            let origin = pose(&uj.origin).ok_or_else(|| Error::InvalidOrigin(uj.name.clone()))?;
            let child = link_by_name[uj.child.link.as_str()];
            let placement = at.placement.compose(&origin);
            if placement.trans.iter().any(|x| !x.is_finite()) {
                return Err(Error::InvalidOrigin(uj.name.clone()));
            }
            let (attachment, joint) = match movable_kind(uj)? {
                None => (Attachment { body: at.body, placement }, None),
                Some((kind, continuous)) => {
                    let (damping, friction) = uj.dynamics.as_ref().map_or((0.0, 0.0), |d| (d.damping, d.friction));
                    if !damping.is_finite() || !friction.is_finite() {
                        return Err(Error::InvalidLimit {
                            joint: uj.name.clone(),
                            reason: format!("<dynamics> damping {damping} and friction {friction} must be finite"),
                        });
                    }
                    let joint = Joint {
                        name: uj.name.clone(),
                        kind,
                        continuous,
                        parent: at.body,
                        placement,
                        inertia: Inertia::ZERO,
                        limits: limits(uj, continuous)?,
                        damping,
                        friction,
                        armature: 0.0,
                        child_link: child.name.clone(),
                    };
                    // The attachment is replaced by the joint's own body when the child is popped.
                    (Attachment { body: None, placement: Transform::IDENTITY }, Some(joint))
                }
            };
            pending.push((child, attachment, joint));
        }
        stack.extend(pending.into_iter().rev());
    }
    Ok(Model { kinematics_id: KinematicsId::fresh(), name: robot.name.clone(), joints, frames, gravity: STANDARD_GRAVITY, base_mass })
}
