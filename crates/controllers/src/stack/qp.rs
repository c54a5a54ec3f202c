//! The small QP of a constrained law, on Clarabel (Goulart & Chen, "Clarabel: an interior-point solver for conic
//! programs with quadratic objectives", 2024): [`LimitQp`].
//!
//! The QP of [`crate::Constrained`] in `q̈` is solved in the torque offset `u = τ - C - g = M q̈` (`M`: the law's
//! `M_λ`), where the law's metric on `q̈` is the torque metric `W` of [`crate::Metric`] (`P = I`: `W = M⁻²`;
//! `P = M`: `W = M⁻¹`) and the torque limits, the ones that bind in most constrained steps, bound the variables:
//!
//! ```text
//! minimise_u   ½ (u - u₀)ᵀ W (u - u₀)                  (u₀ = τ₀ - C - g, the law's own command)
//! subject to   -τ_max - (C + g) ≤ u ≤ τ_max - (C + g)    (joints with a torque limit: unit rows)
//!              lo ≤ (M⁻¹ u)_i,  (M⁻¹ u)_i ≤ hi_i          (each side a joint's velocity or position limits bound,
//!                                                          [`crate::Limits`]: rows of M⁻¹)
//! ```
//!
//! Where the law's own command keeps the acceleration bounds (it breaks torque limits only) it is solved in two
//! stages. The first has the torque limits only (on the default arm 14 unit rows: about 5 iterations and a
//! third of the time of the full problem, whose acceleration bounds, mostly far from binding, cost the
//! interior-point method 8 to 9 iterations on its dense rows); where its solution keeps the acceleration bounds
//! too (untightened, see below), it is the full problem's solution (the optimum of a relaxation that is feasible
//! for the full problem), and only where it does not is the full problem solved. Where the law's command breaks
//! an acceleration bound, that bound is likely to bind, and the full problem is solved directly. Both structures are built
//! with the law: the sparsity of `W` (its dense upper triangle) and of the constraint matrices is fixed, so each
//! step only overwrites the values in place (Clarabel's data updating; presolve and zero dropping are off so that
//! it is allowed). An interior-point method cannot be warm-started: each solve starts from Clarabel's own
//! initial point. Equilibration and iterative refinement are off (they cost a third of the solve on these
//! problems; the untightened limits are checked on the result in any case). Each iteration steps 0.995 of the
//! way to the cone's boundary instead of Clarabel's 0.99: 0.3 to 0.8 fewer iterations per solve in closed loop
//! on the default arm (0.999 saves more but fails to converge on some of the tests' random draws). Each bound
//! is tightened by a margin of `1e-6 (1 + |bound|)` so that the solver's tolerance (1e-7 on the duality gap and
//! feasibility) does not cross the limit; the caller checks the untightened limits on the result.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

use crate::cholesky::SpdFactor;
use crate::error::ControlError;
use crate::stack::limits::Limits;
use crate::stack::metric::Metric;

/// The solver's tolerances (duality gap, feasibility; Clarabel's default is 1e-8).
const TOLERANCE: f64 = 1e-7;

/// The relative margin by which every bound is tightened, ten times the tolerance.
const MARGIN: f64 = 1e-6;

/// The fraction of the step to the boundary of the cone that an iteration takes (Clarabel's default is 0.99).
const STEP_FRACTION: f64 = 0.995;

/// The QP's fixed structure, the two stages' solvers and the step's `M⁻¹` and `W`, created once.
pub(crate) struct LimitQp {
    n: usize,
    /// The torque limits only; `None` where they are the whole problem or there are none.
    relaxed: Option<Stage>,
    full: Stage,
    /// `M⁻¹` and (for `W = M⁻²`) `W` of the step.
    inverse: DMatrix<f64>,
    squared: DMatrix<f64>,
    /// `W`'s upper triangle column by column, and `-W u₀`.
    p_values: Vec<f64>,
    q_values: Vec<f64>,
}

/// One Clarabel problem in `u` with the torque rows of `torque_rows` and the acceleration bound rows of
/// `upper_rows` and `lower_rows` (in row order), and its constraint values.
struct Stage {
    solver: DefaultSolver<f64>,
    torque_rows: Vec<usize>,
    upper_rows: Vec<usize>,
    lower_rows: Vec<usize>,
    a_values: Vec<f64>,
    b_values: Vec<f64>,
}

impl std::fmt::Debug for LimitQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let full = &self.full;
        f.debug_struct("LimitQp")
            .field("n", &self.n)
            .field("relaxed", &self.relaxed.is_some())
            .field("torque_rows", &full.torque_rows)
            .field("upper_rows", &full.upper_rows)
            .field("lower_rows", &full.lower_rows)
            .finish()
    }
}

impl LimitQp {
    /// The structure for `n` joints and `limits` (validated).
    pub(crate) fn new(n: usize, limits: &Limits) -> Result<Self, ControlError> {
        let torque_rows: Vec<usize> = (0..n).filter(|&i| limits.torque[i].is_finite()).collect();
        let lower_rows: Vec<usize> = (0..n).filter(|&i| limits.bounds_acceleration(i).0).collect();
        let upper_rows: Vec<usize> = (0..n).filter(|&i| limits.bounds_acceleration(i).1).collect();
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
            .max_step_fraction(STEP_FRACTION)
            .build()
            .expect("valid Clarabel settings");
        let bounded = !upper_rows.is_empty() || !lower_rows.is_empty();
        let relaxed = match !torque_rows.is_empty() && bounded {
            true => Some(Stage::new(n, torque_rows.clone(), Vec::new(), Vec::new(), settings.clone())?),
            false => None,
        };
        Ok(LimitQp {
            n,
            relaxed,
            full: Stage::new(n, torque_rows, upper_rows, lower_rows, settings)?,
            inverse: DMatrix::zeros(n, n),
            squared: DMatrix::zeros(n, n),
            p_values: vec![0.0; n * (n + 1) / 2],
            q_values: vec![0.0; n],
        })
    }

    /// Solves for `q̈` (into `qddot`) with the law's torque metric `metric`, the factor of the controller's `M_λ`,
    /// the law's `u₀ = τ₀ - C - g` (`offset0`), `bias = C + g` and the acceleration bounds `(lo, hi)`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        metric: Metric,
        factor: &SpdFactor,
        offset0: &[f64],
        bias: &[f64],
        limits: &Limits,
        (lo, hi): (&[f64], &[f64]),
        qddot: &mut [f64],
    ) -> Result<(), ControlError> {
        let n = self.n;
        self.inverse.fill(0.0);
        for (j, column) in self.inverse.as_mut_slice().chunks_exact_mut(n).enumerate() {
            column[j] = 1.0;
            factor.solve_in_place(column);
        }
        if metric == Metric::InverseInertiaSquared {
            self.inverse.mul_to(&self.inverse, &mut self.squared);
        }
        let w = |i: usize, j: usize| match metric {
            Metric::InverseInertia => self.inverse[(i, j)],
            Metric::InverseInertiaSquared => self.squared[(i, j)],
            Metric::Identity => f64::from(u8::from(i == j)),
        };
        let mut k = 0;
        for j in 0..n {
            for i in 0..=j {
                self.p_values[k] = w(i, j);
                k += 1;
            }
        }
        for i in 0..n {
            self.q_values[i] = -(0..n).map(|j| w(i, j) * offset0[j]).sum::<f64>();
        }
        let problem = Problem { p_values: &self.p_values, q_values: &self.q_values, inverse: &self.inverse, bias, limits };
        let keeps_bounds = |qddot: &[f64]| (0..n).all(|i| lo[i] <= qddot[i] && qddot[i] <= hi[i]);
        // the law's own q̈₀ first: where it breaks an acceleration bound, that bound is likely to bind
        accelerations(&self.inverse, offset0, qddot);
        if let Some(relaxed) = self.relaxed.as_mut().filter(|_| keeps_bounds(qddot)) {
            accelerations(&self.inverse, relaxed.solve(&problem, (lo, hi))?, qddot);
            if keeps_bounds(qddot) {
                return Ok(());
            }
        }
        accelerations(&self.inverse, self.full.solve(&problem, (lo, hi))?, qddot);
        Ok(())
    }
}

/// `q̈ = M⁻¹ u`.
fn accelerations(inverse: &DMatrix<f64>, offset: &[f64], qddot: &mut [f64]) {
    for (i, a) in qddot.iter_mut().enumerate() {
        *a = offset.iter().enumerate().map(|(j, u)| inverse[(i, j)] * u).sum();
    }
}

/// A step's data, shared by the stages.
struct Problem<'a> {
    p_values: &'a Vec<f64>,
    q_values: &'a Vec<f64>,
    inverse: &'a DMatrix<f64>,
    bias: &'a [f64],
    limits: &'a Limits,
}

impl Stage {
    /// The structure: rows `[E_t; -E_t; (M⁻¹)_u; -(M⁻¹)_l]` (`t`: torque-limited joints, `u`, `l`: joints whose
    /// acceleration is bounded above, below); `W` a dense upper triangle.
    fn new(
        n: usize,
        torque_rows: Vec<usize>,
        upper_rows: Vec<usize>,
        lower_rows: Vec<usize>,
        settings: DefaultSettings<f64>,
    ) -> Result<Self, ControlError> {
        let nt = torque_rows.len();
        let rows = 2 * nt + upper_rows.len() + lower_rows.len();
        let mut p_colptr = vec![0];
        let mut p_rowval = Vec::new();
        for j in 0..n {
            p_rowval.extend(0..=j);
            p_colptr.push(p_rowval.len());
        }
        let p_values: Vec<f64> = (0..n).flat_map(|j| (0..=j).map(move |i| if i == j { 1.0 } else { 0.0 })).collect();
        let mut a_colptr = vec![0];
        let mut a_rowval = Vec::new();
        for j in 0..n {
            if let Some(r) = torque_rows.iter().position(|&t| t == j) {
                a_rowval.extend([r, nt + r]);
            }
            a_rowval.extend(2 * nt..rows);
            a_colptr.push(a_rowval.len());
        }
        let a_values = vec![1.0; a_rowval.len()];
        let b_values = vec![1.0; rows];
        let p = CscMatrix::new(n, n, p_colptr, p_rowval, p_values);
        let a = CscMatrix::new(rows, n, a_colptr, a_rowval, a_values.clone());
        let cones = [SupportedConeT::NonnegativeConeT(rows)];
        let solver = DefaultSolver::new(&p, &vec![0.0; n], &a, &b_values, &cones, settings)
            .map_err(|e| ControlError::LimitQp { status: format!("setup failed: {e}") })?;
        Ok(Stage { solver, torque_rows, upper_rows, lower_rows, a_values, b_values })
    }

    /// Overwrites the values with `problem`'s and solves; the optimal `u`.
    fn solve(&mut self, problem: &Problem<'_>, (lo, hi): (&[f64], &[f64])) -> Result<&[f64], ControlError> {
        let n = problem.inverse.nrows();
        let mut k = 0;
        for j in 0..n {
            if self.torque_rows.contains(&j) {
                self.a_values[k] = 1.0;
                self.a_values[k + 1] = -1.0;
                k += 2;
            }
            for &i in &self.upper_rows {
                self.a_values[k] = problem.inverse[(i, j)];
                k += 1;
            }
            for &i in &self.lower_rows {
                self.a_values[k] = -problem.inverse[(i, j)];
                k += 1;
            }
        }
        let tighten = |x: f64| x - MARGIN * (1.0 + x.abs());
        let (nt, nu) = (self.torque_rows.len(), self.upper_rows.len());
        let (torque, bias) = (&problem.limits.torque, problem.bias);
        for (r, &t) in self.torque_rows.iter().enumerate() {
            // u ≤ τ_max - h, -u ≤ τ_max + h
            self.b_values[r] = tighten(torque[t] - bias[t]);
            self.b_values[nt + r] = tighten(torque[t] + bias[t]);
        }
        for (r, &j) in self.upper_rows.iter().enumerate() {
            self.b_values[2 * nt + r] = tighten(hi[j]);
        }
        for (r, &j) in self.lower_rows.iter().enumerate() {
            self.b_values[2 * nt + nu + r] = tighten(-lo[j]);
        }
        let update = |e: clarabel::solver::DataUpdateError| ControlError::LimitQp { status: format!("data update failed: {e}") };
        self.solver.update_P(problem.p_values).map_err(update)?;
        self.solver.update_q(problem.q_values).map_err(update)?;
        self.solver.update_A(&self.a_values).map_err(update)?;
        self.solver.update_b(&self.b_values).map_err(update)?;
        self.solver.solve();
        match self.solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(&self.solver.solution.x),
            status => Err(ControlError::LimitQp { status: format!("{status:?}") }),
        }
    }
}
