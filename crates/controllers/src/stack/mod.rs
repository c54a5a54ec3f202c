//! Beyond the paper's eight laws: several tasks with strict priorities ([`TaskStack`]), the unified view of
//! the paper's ref. \[16\], a law parameterised by the metric of Gauss' principle ([`MetricLaw`]), and limits
//! as constraints of any law ([`Constrained`]).
//!
//! | piece | file |
//! |---|---|
//! | tasks of a stack and their per-step references | `task.rs` ([`StackTask`], [`TaskReference`]) |
//! | the recursive null-space resolution with exact projectors and damped tasks | `priority.rs` ([`TaskResolution`]) |
//! | the stack at acceleration or torque level | `task_stack.rs` ([`TaskStack`], [`StackLevel`], [`StackInput`]) |
//! | the Gauss-principle law with metric `W` | `metric.rs` ([`MetricLaw`], [`Metric`], [`Nominal`]) |
//! | joint limits as acceleration bounds that brake in time | `limits.rs` ([`Limits`]) |
//! | the small QP on Clarabel | `qp.rs` |
//! | any law with its command kept within the limits, a [`crate::TaskController`] | `constrained.rs` ([`Constrained`]) |
//!
//! The stack and the metric law do not implement [`crate::TaskController`]: its [`crate::TaskController::law`] names one of the eight
//! laws and its [`crate::StepInput`] carries one task reference, while a stack has several tasks and references
//! and a metric law is a family that contains five of the eight. Both step like a law (measured state in,
//! torques out, no allocation, typed errors, `τ` written only on success) and reuse the laws' building blocks
//! (task kinematics, the spectral floor on `M` and the continuous damping schedule of [`crate::Regularization`],
//! relative to the robot).

mod constrained;
mod limits;
mod metric;
mod priority;
mod qp;
mod task;
mod task_stack;

pub use constrained::Constrained;
pub use limits::Limits;
pub use metric::{Metric, MetricLaw, Nominal};
pub use priority::TaskResolution;
pub use task::{StackTask, TaskReference};
pub use task_stack::{StackInput, StackLevel, TaskStack};
