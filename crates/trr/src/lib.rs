#![doc = include_str!("../README.md")]
// Dense linear algebra on small vectors reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod argmin_solver;
mod core;
mod error;
mod fd;
mod linearization;
mod lm;
mod loss;
mod options;
mod problem;
mod report;
mod solver;
mod subproblem;
mod svd;

pub use argmin_solver::{TrrSolver, TrrState};
pub use error::{Error, Result};
pub use options::{FiniteDiff, Loss, Method, Options, XScale};
pub use problem::{Bounds, Problem};
pub use report::{Report, Status};
pub use solver::least_squares;

/// Internal SVD exposed for the comparison bench against faer (`benches/svd.rs`); not part
/// of the API.
#[doc(hidden)]
pub mod __bench {
    /// The solver's QR + Jacobi SVD of a column-major `rows x n` matrix.
    pub struct SmallSvd(crate::svd::Svd);

    impl SmallSvd {
        /// Workspace for `rows x n`, `rows >= n`.
        pub fn new(rows: usize, n: usize) -> Self {
            Self(crate::svd::Svd::new(rows, n))
        }
        /// Factor `a` (column-major) with right-hand side `f`; returns the singular values.
        pub fn factor(&mut self, a: &[f64], f: &[f64]) -> &[f64] {
            self.0.a.copy_from_slice(a);
            self.0.f.copy_from_slice(f);
            self.0.factor();
            &self.0.s
        }
    }
}
