//! The small QP of a constrained law, on Clarabel (Goulart & Chen, "Clarabel: an interior-point solver for conic
//! programs with quadratic objectives", 2024): [`LimitQp`].
//!
//! ```text
//! minimise_q̈   ½ (q̈ - q̈₀)ᵀ P (q̈ - q̈₀)
//! subject to   -τ_max ≤ M q̈ + C + g ≤ τ_max       (joints with a torque limit)
//!              lo ≤ q̈,  q̈ ≤ hi                    (each side a joint's velocity or position limits bound, [`crate::Limits`])
//! ```
//!
//! The sparsity of `P` (its dense upper triangle) and of the constraint matrix (the dense rows of `M` and the
//! unit rows of the bounds) is fixed when the law is built, so each step only overwrites the values in place
//! (Clarabel's data updating; presolve and zero dropping are off so that it is allowed). An interior-point
//! method cannot be warm-started: each solve starts from Clarabel's own initial point. Equilibration and
//! iterative refinement are off (they cost a third of the solve on these 7 x 28 problems; the untightened
//! limits are checked on the result in any case). Each bound is tightened by
//! a margin of `1e-6 (1 + |bound|)` so that the solver's tolerance (1e-7 on the duality gap and feasibility)
//! does not cross the limit; the caller checks the untightened limits on the result.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

use crate::error::ControlError;
use crate::stack::limits::Limits;

/// The solver's tolerances (duality gap, feasibility; Clarabel's default is 1e-8).
const TOLERANCE: f64 = 1e-7;

/// The relative margin by which every bound is tightened, ten times the tolerance.
const MARGIN: f64 = 1e-6;

/// The QP's fixed structure and Clarabel's solver, created once.
pub(crate) struct LimitQp {
    n: usize,
    solver: DefaultSolver<f64>,
    /// The joints with a torque limit, with an acceleration bound above and with one below, in row order.
    torque_rows: Vec<usize>,
    upper_rows: Vec<usize>,
    lower_rows: Vec<usize>,
    p_values: Vec<f64>,
    q_values: Vec<f64>,
    a_values: Vec<f64>,
    b_values: Vec<f64>,
}

impl std::fmt::Debug for LimitQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LimitQp").field("n", &self.n).field("torque_rows", &self.torque_rows).field("upper_rows", &self.upper_rows).field("lower_rows", &self.lower_rows).finish()
    }
}

impl LimitQp {
    /// The structure for `n` joints and `limits` (validated).
    pub(crate) fn new(n: usize, limits: &Limits) -> Result<Self, ControlError> {
        let torque_rows: Vec<usize> = (0..n).filter(|&i| limits.torque[i].is_finite()).collect();
        let lower_rows: Vec<usize> = (0..n).filter(|&i| limits.bounds_acceleration(i).0).collect();
        let upper_rows: Vec<usize> = (0..n).filter(|&i| limits.bounds_acceleration(i).1).collect();
        let (nt, nu) = (torque_rows.len(), upper_rows.len());
        let rows = 2 * nt + nu + lower_rows.len();
        // P: dense upper triangle, column by column
        let mut p_colptr = vec![0];
        let mut p_rowval = Vec::new();
        for j in 0..n {
            p_rowval.extend(0..=j);
            p_colptr.push(p_rowval.len());
        }
        let p_values: Vec<f64> = (0..n).flat_map(|j| (0..=j).map(move |i| if i == j { 1.0 } else { 0.0 })).collect();
        // A: rows [M_t; -M_t; E_u; -E_l] (t: torque-limited joints, u, l: joints bounded above, below)
        let mut a_colptr = vec![0];
        let mut a_rowval = Vec::new();
        for j in 0..n {
            a_rowval.extend(0..2 * nt);
            if let Some(k) = upper_rows.iter().position(|&b| b == j) {
                a_rowval.push(2 * nt + k);
            }
            if let Some(k) = lower_rows.iter().position(|&b| b == j) {
                a_rowval.push(2 * nt + nu + k);
            }
            a_colptr.push(a_rowval.len());
        }
        let a_values = vec![1.0; a_rowval.len()];
        let b_values = vec![1.0; rows];
        let q_values = vec![0.0; n];
        let p = CscMatrix::new(n, n, p_colptr, p_rowval, p_values.clone());
        let a = CscMatrix::new(rows, n, a_colptr, a_rowval, a_values.clone());
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(100)
            .equilibrate_enable(false)
            .iterative_refinement_enable(false)
            .tol_gap_abs(TOLERANCE)
            .tol_gap_rel(TOLERANCE)
            .tol_feas(TOLERANCE)
            .build()
            .expect("valid Clarabel settings");
        let cones = [SupportedConeT::NonnegativeConeT(rows)];
        let solver = DefaultSolver::new(&p, &q_values, &a, &b_values, &cones, settings)
            .map_err(|e| ControlError::LimitQp { status: format!("setup failed: {e}") })?;
        Ok(LimitQp { n, solver, torque_rows, upper_rows, lower_rows, p_values, q_values, a_values, b_values })
    }

    /// Solves for `q̈` (into `qddot`) with the metric `metric` (`None`: `P = I`; `Some(M)`: `P = M`), the
    /// unconstrained `q̈₀`, the controller's `mass` and `bias = C + g`, and the acceleration bounds `(lo, hi)`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        metric: Option<&DMatrix<f64>>,
        qddot0: &[f64],
        mass: &DMatrix<f64>,
        bias: &[f64],
        limits: &Limits,
        (lo, hi): (&[f64], &[f64]),
        qddot: &mut [f64],
    ) -> Result<(), ControlError> {
        let n = self.n;
        let mut k = 0;
        for j in 0..n {
            for i in 0..=j {
                self.p_values[k] = match metric {
                    Some(w) => w[(i, j)],
                    None => f64::from(u8::from(i == j)),
                };
                k += 1;
            }
        }
        for i in 0..n {
            // q = -P q̈₀
            self.q_values[i] = -(0..n).map(|j| metric.map_or(f64::from(u8::from(i == j)), |w| w[(i, j)]) * qddot0[j]).sum::<f64>();
        }
        let (nt, nu) = (self.torque_rows.len(), self.upper_rows.len());
        let mut k = 0;
        for j in 0..n {
            for &t in &self.torque_rows {
                self.a_values[k] = mass[(t, j)];
                k += 1;
            }
            for &t in &self.torque_rows {
                self.a_values[k] = -mass[(t, j)];
                k += 1;
            }
            if self.upper_rows.contains(&j) {
                self.a_values[k] = 1.0;
                k += 1;
            }
            if self.lower_rows.contains(&j) {
                self.a_values[k] = -1.0;
                k += 1;
            }
        }
        let tighten = |x: f64| x - MARGIN * (1.0 + x.abs());
        for (r, &t) in self.torque_rows.iter().enumerate() {
            // M q̈ ≤ τ_max - h, -M q̈ ≤ τ_max + h
            self.b_values[r] = tighten(limits.torque[t] - bias[t]);
            self.b_values[nt + r] = tighten(limits.torque[t] + bias[t]);
        }
        for (r, &j) in self.upper_rows.iter().enumerate() {
            self.b_values[2 * nt + r] = tighten(hi[j]);
        }
        for (r, &j) in self.lower_rows.iter().enumerate() {
            self.b_values[2 * nt + nu + r] = tighten(-lo[j]);
        }
        let update = |e: clarabel::solver::DataUpdateError| ControlError::LimitQp { status: format!("data update failed: {e}") };
        self.solver.update_P(&self.p_values).map_err(update)?;
        self.solver.update_q(&self.q_values).map_err(update)?;
        self.solver.update_A(&self.a_values).map_err(update)?;
        self.solver.update_b(&self.b_values).map_err(update)?;
        self.solver.solve();
        match self.solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                qddot.copy_from_slice(&self.solver.solution.x);
                Ok(())
            }
            status => Err(ControlError::LimitQp { status: format!("{status:?}") }),
        }
    }
}
