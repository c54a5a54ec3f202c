//! The eight task-space control laws of Nakanishi, Cory, Mistry, Peters & Schaal, "Comparative experiments on
//! task space control with redundancy resolution" (IROS 2005), Section III, for redundant arms modelled by
//! [`taskspace_dynamics`].
//!
//! Every law is a [`TaskController`]: a stateful object holding *its own* [`Model`](taskspace_dynamics::Model) of
//! the robot (which may differ from the plant's: that difference is the point of the study) and a preallocated
//! workspace, stepped at the control rate with the measured joint state, the task reference and the sampling
//! period ([`StepInput`]). One step allocates nothing, and returns a typed [`ControlError`] instead of
//! panicking or producing a non-finite torque. A caller that already has the dynamics and task kinematics of the
//! measured state (MuJoCo's `mj_fullM` and `qfrc_bias`, a robot's own model) passes them with
//! [`StepInput::with_terms`] ([`DynamicsTerms`]), and the law then computes none of its own (all but law 1).
//!
//! ```
//! use taskspace_controllers::{Gains, Law, StepInput, Task};
//! use taskspace_dynamics::Model;
//!
//! let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/sarcos_master_arm.urdf"))?;
//! let mut controller = "acc2".parse::<Law>()?.build(model, Task::default(), Gains::default())?;
//! let q = [0.0, -0.3, 0.0, 1.57, 0.0, 0.0, 0.0];
//! let x_d = [0.40, 0.44, 0.02];
//! let mut tau = [0.0; 7];
//! controller.step(&StepInput::new(&q, &[0.0; 7], &x_d, &[0.0; 3], &[0.0; 3], 0.002), &mut tau)?;
//! assert!(tau.iter().all(|t| t.is_finite()));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # The laws
//!
//! | # | [`Law`] | type | paper | file |
//! |---|---|---|---|---|
//! | 1 | `vel-int` | [`VelInt`] | velocity based with joint velocity integration, (10)-(14) | `vel_int.rs` |
//! | 2 | `vel` | [`Vel`] | velocity based without integration, (15)-(19) | `vel.rs` |
//! | 3 | `hsu` | [`Hsu`] | Hsu's acceleration based control, (20)-(31) | `hsu.rs` |
//! | 4 | `acc1` | [`Acc1`] | simplified acceleration based, variation 1, (32)-(36) | `acc1.rs` |
//! | 5 | `acc2` | [`Acc2`] | simplified acceleration based, variation 2, (37)-(42) | `acc2.rs` |
//! | 6 | `khatib` | [`Khatib`] | Khatib's operational space control, (43)-(54) | `khatib.rs` |
//! | 7 | `dyn1` | [`Dyn1`] | dynamical decoupling, variation 1, (55)-(59) | `dyn1.rs` |
//! | 8 | `dyn2` | [`Dyn2`] | dynamical decoupling, variation 2, (60)-(65) | `dyn2.rs` |
//!
//! The printed equations' errata (shared/notes/controllers.md) are handled in each law's file: (20) `J̇ q̇`,
//! (30) `- α K_w q̇`, (42) the sign of the posture term, (48) `K_d`.
//!
//! # Shared building blocks
//!
//! | piece | item |
//! |---|---|
//! | damped least-squares `J† = Jᵀ(JJᵀ + λ²I)⁻¹`, `N = I - J†J`, `J̇†` | [`DampedPinv`] |
//! | `J̄ = M_λ⁻¹Jᵀ(J M_λ⁻¹ Jᵀ + λ_x I)⁻¹`, `M̄`, `I - Jᵀ J̄ᵀ` | [`InertiaWeightedPinv`] |
//! | Cholesky with the continuous damping schedule on preallocated storage | [`SpdFactor`] |
//! | the spectral floor of `M` (Jacobi eigen-decomposition) | [`SpectralFloor`] |
//! | posture cost (9), `∇g`, `d/dt ∇g` | [`posture_cost_and_gradient`], [`posture_gradient_rate`] |
//! | one set of gains for all laws, the regularisation | [`Gains`], [`Regularization`] |
//! | gains by meaning: bandwidths and damping ratios converted per law | [`ClosedLoopSpec`], [`Conversion`] |
//! | task spaces: point position, pose with quaternion error | [`Task`], [`orientation_error`] |
//!
//! # Beyond the eight laws: module [`stack`]
//!
//! | piece | item |
//! |---|---|
//! | several tasks (frame position, pose, orientation, joint posture, user `J`, `J̇ q̇`, `ẍ_r`) with strict priorities, at acceleration level or at torque level with dynamically consistent projectors | [`TaskStack`], [`StackTask`], [`StackLevel`] |
//! | any law with torque, velocity and position limits as constraints of a small QP (Clarabel) closest to its command in its own metric | [`Constrained`], [`Limits`] |
//! | the Gauss-principle law of the paper's ref. \[16\] with metric `W = M⁻¹`, `M⁻²` or `I`: laws 4, 6, 7, 8 as special cases | [`MetricLaw`], [`Metric`], [`Nominal`] |
//!
//! Per step each law calls the dynamics library as few times as the law allows: one forward kinematics, from
//! whose joint placements one pass along the task frame's support chain gives `x`, `J`, `J̇ q̇` (and `J̇` for law
//! 3); `τ = M q̈ + C + g` is then one RNEA call (laws 1-5, 8), and only the laws that invert `M` (6-8) form it
//! with CRBA. RNEA, CRBA and `nle` at the measured `q` reuse the joint placements of the step's forward kinematics
//! (a [`taskspace_dynamics::Data`] remembers the configuration they belong to), so each step computes them once;
//! law 1 alone evaluates its dynamics at another configuration, `q_r`. On the default arm one step costs
//! (same-run ratio to one RNEA call, `cargo run --release -p taskspace-controllers --example law_ratios`, 2026-12-24,
//! load 1.3): laws 2 and 4 2.35x, laws 1 and 5 2.65x, law 3 3.45x, laws 6-8 4.0-4.1x (khatib 1181 ns, one RNEA
//! 296 ns). Law 6 executes about 21,300 instructions per step (callgrind, Panda): the CRBA pass 5,200, the
//! factorisations of `M` and `J M⁻¹ Jᵀ` with their regularisation checks 5,200, `nle` 3,500, forward kinematics
//! 2,400, the task kinematics 2,000; one RNEA is about 5,100.
//!
//! # Notation
//!
//! | symbol | meaning |
//! |---|---|
//! | `n`, `m` | joints, task rows (3 for a point, 6 for a pose) |
//! | `q`, `q̇`, `τ` | measured joint positions and velocities, joint torques (the dynamics library's joint order) |
//! | `M`, `C`, `g` | the controller's inertia matrix, Coriolis/centrifugal *vector* `C(q, q̇)` and gravity vector |
//! | `x`, `J`, `J̇ q̇` | task position, world-aligned Jacobian, classical bias acceleration |
//! | `e`, `ė` | `x_d - x`, `ẋ_d - ẋ` (orientation rows: [`orientation_error`], `ω_d - ω`) |
//! | `ẋ_r`, `ẍ_r` | `ẋ_d + K_p e` (10); `ẍ_d + K_d ė + K_p e` (21) |
//! | `g(q)`, `∇g` | posture cost (9) and its gradient `K_w (q - q_rest)` |
//! | `J†`, `N` | damped least-squares pseudoinverse, `I - J†J` |
//! | `J̄`, `M̄` | inertia-weighted pseudoinverse (54), task-space inertia (44) |

#![warn(missing_docs)]

mod acc1;
mod acc2;
mod cholesky;
mod closed_loop;
mod controller;
mod dyn1;
mod dyn2;
mod eigen;
mod error;
mod gains;
mod hsu;
mod inertia_pinv;
mod khatib;
mod law;
mod linalg;
mod pinv;
mod posture;
mod retune;
mod spectral_floor;
pub mod stack;
mod task;
mod vel;
mod vel_int;
mod workspace;

pub use acc1::Acc1;
pub use acc2::Acc2;
pub use cholesky::{Damping, SpdFactor};
pub use closed_loop::{ClosedLoopSpec, Conversion};
pub use controller::{DynamicsTerms, StepInput, StepReport, TaskController, TaskFeedback};
pub use dyn1::Dyn1;
pub use dyn2::Dyn2;
pub use error::ControlError;
pub use gains::{Gains, PinvRate, Regularization};
pub use hsu::Hsu;
pub use inertia_pinv::InertiaWeightedPinv;
pub use khatib::Khatib;
pub use law::Law;
pub use pinv::DampedPinv;
pub use posture::{posture_cost_and_gradient, posture_gradient_rate};
pub use spectral_floor::{floored_eigenvalue, SpectralFloor};
pub use stack::{Constrained, Limits, Metric, MetricLaw, Nominal, StackInput, StackLevel, StackTask, TaskReference, TaskResolution, TaskStack};
pub use task::{orientation_error, Task};
pub use vel::Vel;
pub use vel_int::VelInt;
