//! A second physics engine behind [`Plant`]: rapier (`rapier3d-f64`), a reduced-coordinate multibody built
//! from the same [`Model`], with contact.
//!
//! The chain: one rapier body per movable joint, in the joint's frame, with the model's mass, centre of mass
//! and inertia (`MassProperties::with_inertia_matrix`), hung from a fixed base body by a revolute multibody
//! joint whose frames reproduce `placement_i · X_J(q_i)` exactly, so rapier's joint coordinate is the project's
//! `q_i` (same order, same sign, same zero). Rapier's default joint damping (0.1 a DOF), friction and armature
//! are set to zero: the plant's friction is the project's own.
//!
//! The actuators are [`crate::actuator`]'s, shared with [`crate::NativePlant`]: the held command is saturated,
//! the joint receives `τ_net = τ - friction + τ_limit` from the torque at the step's start, and the actuator
//! advances itself after the step (the valve by its exact exponential, the hydraulic servo over the step's joint
//! motion).
//! Rapier has no "apply joint torque": `+τ_net a` on the child body and `-τ_net a` on the parent body (`a` the
//! joint axis in the world) is exactly a generalised force `τ_net` on joint i and nothing on the others.
//!
//! Integration: rapier's semi-implicit Euler (velocity first, Coriolis linearly implicit) at the plant rate,
//! with rapier's default 4 solver substeps a step. This is a second engine to cross-validate against and to
//! simulate contact, not a reference solution: the tests in `tests/rapier.rs` state the agreement measured.
//!
//! Contact: with an [`Obstacle`], a sphere of `contact_radius` around the task point collides with a kinematic
//! box whose pose follows the obstacle's schedule; with a [`Push`], a force acts on a link's body for a window.
//! Nothing else collides (the links have no other colliders, the joints have contacts disabled).

use nalgebra::{DVector, Vector3};
use rapier3d_f64::prelude::{
    ColliderBuilder, ColliderHandle, GenericJointBuilder, JointAxesMask, MassProperties, MultibodyIndex, PhysicsWorld,
    RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::math::{Mat3, Pose, Rotation, Vector};
use taskspace_dynamics::{Data, JointKind, Model, Transform};

use crate::actuator::{whole_steps, Actuator, HydraulicSignals, Joints};
use crate::contact::{Obstacle, Push};
use crate::error::SimError;
use crate::plant::{Plant, PlantConfig};

/// Index of the free angular coordinate of a revolute joint in rapier's 6-entry joint coordinates (angular X).
const REVOLUTE_COORD: usize = 3;

fn vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn rot(m: &nalgebra::Matrix3<f64>) -> Rotation {
    let c = |j: usize| Vector::new(m[(0, j)], m[(1, j)], m[(2, j)]);
    Rotation::from_mat3(&Mat3::from_cols(c(0), c(1), c(2))).normalize()
}

fn pose(t: &Transform) -> Pose {
    Pose::from_parts(vec(&t.trans), rot(&t.rot))
}

/// A rotation taking the x axis onto the unit vector `a` (rapier's revolute joints turn about their frame's x).
fn x_onto(a: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    let x = Vector3::x();
    let c = x.dot(a);
    if c > 1.0 - 1e-12 {
        nalgebra::Matrix3::identity()
    } else if c < -1.0 + 1e-12 {
        // Half a turn about z.
        nalgebra::Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0)
    } else {
        nalgebra::Rotation3::rotation_between(&x, a).expect("not antiparallel").into_inner()
    }
}

/// The contact scene: the end-effector sphere, the obstacle body and the pushed body.
struct Scene {
    sphere: ColliderHandle,
    /// The obstacle's body, the obstacle, the task point at the rest posture it is placed from and the axes.
    obstacle: Option<(RigidBodyHandle, Obstacle, [f64; 3], nalgebra::Matrix3<f64>)>,
    push: Option<(RigidBodyHandle, Push)>,
}

/// The rapier plant; see the [module documentation](self).
pub struct RapierPlant {
    model: Model,
    config: PlantConfig,
    joints: Joints,
    actuator: Actuator,
    world: PhysicsWorld,
    /// The body each joint moves, in joint order.
    bodies: Vec<RigidBodyHandle>,
    /// The body of each joint's parent (the base for the first joint).
    parents: Vec<RigidBodyHandle>,
    /// Whether each joint's parent is a moving body (not the fixed base).
    parent_moves: Vec<bool>,
    /// Rapier link id of each joint in the multibody.
    links: Vec<usize>,
    multibody: MultibodyIndex,
    scene: Option<Scene>,
    time: f64,
    q: DVector<f64>,
    v: DVector<f64>,
    /// Torque the valves deliver.
    tau: DVector<f64>,
    /// Saturated command being held.
    command: DVector<f64>,
    /// Contact force on the end-effector over the last step (N).
    contact_force: f64,
    data: Data,
    /// The joint state at the start of the step, for an actuator that integrates over the joint's motion.
    q_start: DVector<f64>,
    v_start: DVector<f64>,
}

impl RapierPlant {
    /// A plant of the true `model` at rest at `q = 0` (call [`Plant::reset`] to place it). Revolute joints only.
    pub fn new(model: Model, config: PlantConfig) -> Result<Self, SimError> {
        config.validate()?;
        let n = model.nv();
        let mut world = PhysicsWorld::new();
        let g = model.gravity();
        world.gravity = vec(&g);
        world.integration_parameters.dt = 1.0 / config.rate_hz;
        let base = world.bodies.insert(RigidBodyBuilder::fixed().build());
        let mut bodies = Vec::with_capacity(n);
        let mut parents = Vec::with_capacity(n);
        let mut world_pose: Vec<Transform> = Vec::with_capacity(n);
        for joint in model.joints() {
            let JointKind::Revolute { axis } = joint.kind else {
                return Err(SimError::InvalidConfig(format!("the rapier plant supports revolute joints only, not '{}'", joint.name)));
            };
            let (parent, parent_pose) = match joint.parent {
                Some(p) => (bodies[p], world_pose[p]),
                None => (base, Transform::IDENTITY),
            };
            let at_zero = parent_pose.compose(&joint.placement);
            let inertia = &joint.inertia;
            let com = inertia.com();
            let mprops = MassProperties::with_inertia_matrix(vec(&com), inertia.mass, {
                let i = inertia.inertia_about_com();
                let c = |j: usize| Vector::new(i[(0, j)], i[(1, j)], i[(2, j)]);
                Mat3::from_cols(c(0), c(1), c(2))
            });
            let body = world.bodies.insert(
                RigidBodyBuilder::dynamic().pose(pose(&at_zero)).additional_mass_properties(mprops).can_sleep(false).build(),
            );
            // body_to_parent = frame1 · Rx(q) · frame2⁻¹ = placement · R_a Rx(q) R_aᵀ = placement · X_J(q)
            let align = x_onto(&axis);
            let frame1 = Transform::new(joint.placement.rot * align, joint.placement.trans);
            let frame2 = Transform::new(align, Vector3::zeros());
            let data = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(pose(&frame1))
                .local_frame2(pose(&frame2))
                .contacts_enabled(false)
                .build();
            world
                .multibody_joints
                .insert(parent, body, data, true)
                .ok_or_else(|| SimError::InvalidConfig(format!("rapier refused the joint '{}'", joint.name)))?;
            bodies.push(body);
            parents.push(parent);
            world_pose.push(at_zero);
        }
        let parent_moves = model.joints().iter().map(|j| j.parent.is_some()).collect();
        let (multibody, links) = match bodies.first() {
            Some(&first) => {
                let id = *world.multibody_joints.rigid_body_link(first).expect("the first body is in the multibody");
                let links = bodies.iter().map(|b| world.multibody_joints.rigid_body_link(*b).expect("every body is a link").id).collect();
                (id.multibody, links)
            }
            None => return Err(SimError::InvalidConfig("the model has no joints".into())),
        };
        let joints = Joints::new(&model, &config);
        let actuator = Actuator::new(&model, &config)?;
        let data = Data::new(&model);
        let mut plant = RapierPlant {
            model,
            config,
            joints,
            actuator,
            world,
            bodies,
            parents,
            parent_moves,
            links,
            multibody,
            scene: None,
            time: 0.0,
            q: DVector::zeros(n),
            v: DVector::zeros(n),
            tau: DVector::zeros(n),
            command: DVector::zeros(n),
            contact_force: 0.0,
            data,
            q_start: DVector::zeros(n),
            v_start: DVector::zeros(n),
        };
        {
            let PhysicsWorld { bodies, multibody_joints, .. } = &mut plant.world;
            let mb = multibody_joints.get_multibody_mut(multibody).expect("the multibody exists");
            // The fixed base makes the root a fixed joint: this drops the 6 root DOFs rapier starts with.
            mb.forward_kinematics(bodies, true);
            mb.damping_mut().fill(0.0);
            mb.frictions_mut().fill(0.0);
            mb.armature_mut().fill(0.0);
            if mb.ndofs() != n {
                return Err(SimError::InvalidConfig(format!("rapier multibody has {} DOFs, the model {n}", mb.ndofs())));
            }
        }
        plant.reset(&vec![0.0; n], &vec![0.0; n], &vec![0.0; n])?;
        Ok(plant)
    }

    /// The same plant with an obstacle that blocks the task point (`task_offset` in `task_frame`) and/or a push
    /// on a link; the obstacle is placed relative to `rest_point`, the task point at the rest posture (base frame),
    /// along the columns of `axes` (the trajectory plane's [`crate::Plane::frame`], a rotation).
    pub fn with_contact(
        mut self,
        task_frame: &str,
        task_offset: [f64; 3],
        rest_point: [f64; 3],
        axes: nalgebra::Matrix3<f64>,
        obstacle: Option<Obstacle>,
        push: Option<Push>,
    ) -> Result<Self, SimError> {
        let frame = self.model.frame(self.model.frame_id(task_frame)?).clone();
        let Some(joint) = frame.joint else {
            return Err(SimError::InvalidConfig(format!("the task frame '{task_frame}' is on the fixed base")));
        };
        let radius = obstacle.as_ref().map_or(0.02, |o| o.contact_radius);
        let mut task_point = frame.placement.clone();
        task_point.trans = frame.placement.act_point(&Vector3::from(task_offset));
        let sphere = ColliderBuilder::ball(radius).density(0.0).friction(0.0).position(pose(&task_point)).build();
        let sphere = self.world.colliders.insert_with_parent(sphere, self.bodies[joint], &mut self.world.bodies);
        let obstacle = match obstacle {
            Some(o) => {
                o.validate()?;
                let c = o.center_at(&rest_point, &axes, 0.0);
                let body = self.world.bodies.insert(
                    RigidBodyBuilder::kinematic_position_based()
                        .pose(Pose::from_parts(Vector::new(c[0], c[1], c[2]), rot(&axes)))
                        .build(),
                );
                let [hx, hy, hz] = o.half_extents;
                let collider = ColliderBuilder::cuboid(hx, hy, hz).friction(0.0).build();
                self.world.colliders.insert_with_parent(collider, body, &mut self.world.bodies);
                Some((body, o, rest_point, axes))
            }
            None => None,
        };
        let push = match push {
            Some(p) => {
                p.validate()?;
                let f = self.model.frame(self.model.frame_id(&p.link)?);
                let Some(j) = f.joint else {
                    return Err(SimError::InvalidConfig(format!("the pushed link '{}' is on the fixed base", p.link)));
                };
                Some((self.bodies[j], p))
            }
            None => None,
        };
        self.scene = Some(Scene { sphere, obstacle, push });
        Ok(self)
    }

    /// The true model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The plant step `h = 1 / rate`.
    pub fn step_size(&self) -> f64 {
        1.0 / self.config.rate_hz
    }

    /// Total mechanical energy `T + U` of the true model at rapier's state (for tests and diagnostics).
    pub fn energy(&mut self) -> Result<f64, SimError> {
        let t = taskspace_dynamics::kinetic_energy(&self.model, &mut self.data, self.q.as_slice(), self.v.as_slice())?;
        let u = taskspace_dynamics::potential_energy(&self.model, &mut self.data, self.q.as_slice())?;
        Ok(t + u)
    }

    /// One plant step of size `h` under the held command.
    fn step(&mut self, h: f64) -> Result<(), SimError> {
        // τ_net from the state at the start of the step (as semi-implicit Euler evaluates v̇)
        if self.actuator.needs_step_start() {
            self.q_start.copy_from(&self.q);
            self.v_start.copy_from(&self.v);
        }
        for b in &self.bodies {
            let rb = &mut self.world.bodies[*b];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        for i in 0..self.bodies.len() {
            let (delivered, _) = self.actuator.stage(i, self.command[i], self.tau[i], self.v[i]);
            let net = self.joints.net_torque(&self.config, &self.model, i, self.q[i], self.v[i], delivered, self.time)?;
            let JointKind::Revolute { axis } = self.model.joints()[i].kind else { unreachable!("checked in new") };
            let rb = &mut self.world.bodies[self.bodies[i]];
            // The child body is the joint frame after X_J(q): the axis is the same in both frames.
            let axis_world = *rb.rotation() * vec(&axis);
            rb.add_torque(axis_world * net, true);
            if self.parent_moves[i] {
                self.world.bodies[self.parents[i]].add_torque(-axis_world * net, true);
            }
        }
        if let Some(scene) = &self.scene {
            let t_next = self.time + h;
            if let Some((body, o, rest_point, axes)) = &scene.obstacle {
                let c = o.center_at(rest_point, axes, t_next);
                self.world.bodies[*body].set_next_kinematic_translation(Vector::new(c[0], c[1], c[2]));
            }
            if let Some((body, p)) = &scene.push {
                if p.active(self.time) {
                    self.world.bodies[*body].add_force(Vector::new(p.force[0], p.force[1], p.force[2]), true);
                }
            }
        }
        self.world.step();
        self.time += h;
        self.read_state();
        self.actuator.finish_step(
            h,
            false,
            self.command.as_slice(),
            (self.q_start.as_slice(), self.v_start.as_slice()),
            (self.q.as_slice(), self.v.as_slice()),
            self.tau.as_mut_slice(),
        );
        self.contact_force = match &self.scene {
            Some(scene) => {
                let impulse: Vector = self.world.narrow_phase.contact_pairs_with(scene.sphere).map(|p| p.total_impulse()).sum();
                impulse.length() / h
            }
            None => 0.0,
        };
        if let Some(i) = self.q.iter().chain(self.v.iter()).position(|x| !x.is_finite()) {
            return Err(SimError::Diverged { time: self.time, reason: format!("state entry {i} is not finite") });
        }
        Ok(())
    }

    /// q and q̇ from rapier's joint coordinates, in the project's joint order.
    fn read_state(&mut self) {
        let mb = self.world.multibody_joints.get_multibody(self.multibody).expect("the multibody exists");
        let velocities = mb.generalized_velocity();
        for (i, &id) in self.links.iter().enumerate() {
            let link = mb.link(id).expect("the link exists");
            self.q[i] = link.joint().coords()[REVOLUTE_COORD];
            self.v[i] = velocities[link.assembly_id()];
        }
    }
}

impl Plant for RapierPlant {
    fn nv(&self) -> usize {
        self.model.nv()
    }

    fn reset(&mut self, q: &[f64], v: &[f64], tau: &[f64]) -> Result<(), SimError> {
        let n = self.model.nv();
        for (what, x) in [("q", q), ("v", v), ("tau", tau)] {
            crate::error::check_input(what, x, n)?;
        }
        let PhysicsWorld { bodies, multibody_joints, .. } = &mut self.world;
        let mb = multibody_joints.get_multibody_mut(self.multibody).expect("the multibody exists");
        // Rapier sets coordinates only by displacement: add q - q_now to every joint.
        let mut displacement = vec![0.0; mb.ndofs()];
        for (i, &id) in self.links.iter().enumerate() {
            let link = mb.link(id).expect("the link exists");
            displacement[link.assembly_id()] = q[i] - link.joint().coords()[REVOLUTE_COORD];
        }
        mb.apply_displacements(&displacement);
        for (i, &id) in self.links.iter().enumerate() {
            let at = mb.link(id).expect("the link exists").assembly_id();
            mb.generalized_velocity_mut()[at] = v[i];
        }
        mb.forward_kinematics(bodies, false);
        mb.update_rigid_bodies(bodies, true);
        self.tau.copy_from_slice(tau);
        self.command.copy_from_slice(tau);
        self.time = 0.0;
        self.contact_force = 0.0;
        self.read_state();
        let (q_now, v_now) = (self.q.clone(), self.v.clone());
        self.actuator.reset(q_now.as_slice(), v_now.as_slice(), self.tau.as_mut_slice());
        if let Some(Scene { obstacle: Some((body, o, rest_point, axes)), .. }) = &self.scene {
            let c = o.center_at(rest_point, axes, 0.0);
            self.world.bodies[*body].set_translation(Vector::new(c[0], c[1], c[2]), true);
        }
        Ok(())
    }

    fn advance(&mut self, tau_cmd: &[f64], duration: f64) -> Result<(), SimError> {
        crate::error::check_input("tau_cmd", tau_cmd, self.model.nv())?;
        self.joints.saturate(tau_cmd, self.command.as_mut_slice());
        let h = self.step_size();
        for _ in 0..whole_steps(duration, h)? {
            self.step(h)?;
        }
        Ok(())
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn q(&self) -> &[f64] {
        self.q.as_slice()
    }

    fn v(&self) -> &[f64] {
        self.v.as_slice()
    }

    fn applied_torque(&self) -> &[f64] {
        self.tau.as_slice()
    }

    fn contact_force(&self) -> f64 {
        self.contact_force
    }

    fn hydraulic(&self) -> Option<HydraulicSignals<'_>> {
        self.actuator.hydraulic().map(|h| h.signals())
    }
}
