//! The boundary of a PDE solve on a cloud: which particles carry a boundary condition, the
//! Dirichlet elimination and Neumann rows built from the operators.
//!
//! - [`BoundaryFlags`]: a [`Flag`] per particle beside a [`Cloud`](crate::cloud::Cloud),
//!   `Interior` or `Boundary { normal }` (the outward unit normal), for any cloud:
//!   [`BoundaryFlags::new`], [`BoundaryFlags::from_fn`], [`BoundaryFlags::for_box`];
//! - [`BoundaryCloud`]: a cloud with its flags; [`BoundaryCloud::unit_box`] builds the
//!   validation's scattered clouds (random, Halton, clustered: [`Scatter`]) in the unit box
//!   with boundary points at spacing `n^(-1/D)` on its faces, [`BoundaryCloud::lattice`] its
//!   lattice clouds (uniform, jittered, graded);
//! - [`Dirichlet`]: a square operator `L` split at the held particles into the interior block
//!   `L_II` (the matrix a solve or an integrator sees) and the boundary block `L_IB`, whose
//!   product with the held values moves to the right-hand side; and back
//!   ([`Dirichlet::scatter`]);
//! - [`neumann_rows`]: an operator whose rows at chosen boundary particles are the normal
//!   derivative `n . grad` built from the gradient's rows ([`normal_derivative`]).
//!
//! [`Scatter`]: crate::validation::Scatter
//!
//! # Poisson on a random cloud
//! `-Lap u = f` in the unit square, `u = g` on its edges, with the exact solution
//! `u = exp(q.x) sin(k.x + phi)` ([`TestFunction`](crate::validation::TestFunction)), on 900
//! uniformly random interior points and 128 edge points, by the default Laplacian; solved by
//! the direct sparse LU ([`SparseLu`](crate::solve::SparseLu)) and by GMRES with ILU(0):
//!
//! ```
//! use msph::boundary::{BoundaryCloud, Dirichlet};
//! use msph::krylov::{gmres, Ilu0, KrylovOptions};
//! use msph::prelude::*;
//! use msph::solve::SparseLu;
//! use msph::validation::{Scatter, TestFunction};
//!
//! let bc = BoundaryCloud::<2>::unit_box(Scatter::Random { seed: 7 }, 900)?;
//! let lap = OperatorBuilder::new(&bc.cloud, &GaussianPolynomial)
//!     .request(Derivative::Laplacian)
//!     .build()?
//!     .matrix(Derivative::Laplacian)?;
//! let exact = TestFunction;
//! let x = bc.positions();
//! let u: Vec<f64> = x.iter().map(|p| exact.value(p)).collect();
//! let f: Vec<f64> = x.iter().map(|p| -exact.laplacian(p)).collect();
//! // -L_II u_I = f_I + L_IB g_B, with g = u on the edges.
//! let dirichlet = Dirichlet::on_boundary(&lap, &bc.flags)?.scaled(-1.0);
//! let rhs = dirichlet.rhs(&f, &u)?;
//! let a = dirichlet.matrix();
//!
//! let lu = SparseLu::factor(a)?;
//! let u_lu = dirichlet.scatter(&lu.solve(&rhs)?, &u)?;
//! let err = u_lu.iter().zip(&u).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
//! // The Laplacian's truncation error on a random cloud is O(h) (h = 1/31) with a constant
//! // of order one: 5e-2 accepted.
//! assert!(err < 5e-2, "{err}");
//!
//! let mut x_k = vec![0.0; rhs.len()];
//! let stats = gmres(a, &rhs, &mut x_k, &Ilu0::new(a)?, &KrylovOptions::default())?;
//! assert!(stats.residual_norm <= 1e-10 * stats.rhs_norm && stats.iterations < 300);
//! let u_k = dirichlet.scatter(&x_k, &u)?;
//! let diff = u_k.iter().zip(&u_lu).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
//! assert!(diff < 1e-6, "{diff}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # The heat equation on a random cloud
//! `u_t = Lap u` in the unit square, `u = 0` on the edges, `u(x, 0) = sin(pi x) sin(pi y)`
//! (exact: `exp(-2 pi^2 t) sin(pi x) sin(pi y)`), by the method of lines: the unknowns are the
//! interior particles, `u_I' = L_II u_I`, integrated by BDF with the constant Jacobian
//! `L_II` on its sparsity pattern (the same system runs with [`Radau`](crate::ode::Radau)):
//!
//! ```
//! use msph::boundary::{BoundaryCloud, Dirichlet};
//! use msph::ode::{Advance, Bdf, BdfOptions, OdeSystem, RhsError, Tolerance};
//! use msph::prelude::*;
//! use msph::validation::Scatter;
//! use std::f64::consts::PI;
//!
//! /// `u' = A u`, with its constant Jacobian `A`.
//! struct Linear(CsrMatrix);
//! impl OdeSystem for Linear {
//!     fn len(&self) -> usize {
//!         self.0.nrows()
//!     }
//!     fn rhs(&mut self, _t: f64, u: &[f64], dudt: &mut [f64]) -> Result<(), RhsError> {
//!         self.0.mul_vec_into(u, dudt);
//!         Ok(())
//!     }
//!     fn jacobian_pattern(&self) -> Option<SparsityPattern> {
//!         Some(self.0.pattern().clone())
//!     }
//!     fn jacobian(&mut self, _t: f64, _u: &[f64], v: &mut [f64]) -> Result<bool, RhsError> {
//!         v.copy_from_slice(self.0.values());
//!         Ok(true)
//!     }
//! }
//!
//! let bc = BoundaryCloud::<2>::unit_box(Scatter::Random { seed: 3 }, 900)?;
//! let lap = OperatorBuilder::new(&bc.cloud, &GaussianPolynomial)
//!     .request(Derivative::Laplacian)
//!     .build()?
//!     .matrix(Derivative::Laplacian)?;
//! let dirichlet = Dirichlet::on_boundary(&lap, &bc.flags)?;
//! let mode = |p: &[f64; 2]| (PI * p[0]).sin() * (PI * p[1]).sin();
//! let u0: Vec<f64> = bc.positions().iter().map(mode).collect();
//! let opts = BdfOptions::default()
//!     .rtol(1e-6)
//!     .atol(Tolerance::Scalar(1e-9));
//! let y0 = dirichlet.gather(&u0)?;
//! let mut bdf = Bdf::new(Linear(dirichlet.matrix().clone()), 0.0, &y0, opts)?;
//! let t = 0.05;
//! let Advance::Reached { y, .. } = bdf.advance_to(t)? else { unreachable!("no events") };
//! let u = dirichlet.scatter(&y, &vec![0.0; bc.len()])?;
//! let decay = (-2.0 * PI * PI * t).exp();
//! let err = u
//!     .iter()
//!     .zip(&u0)
//!     .map(|(a, m)| (a - decay * m).abs())
//!     .fold(0.0, f64::max);
//! // Relative to the peak, decay = 0.37: the space error at this resolution (O(h), h = 1/31)
//! // and the time error (rtol 1e-6): 5 % of the peak accepted.
//! assert!(err < 0.05 * decay, "{err}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod dirichlet;
mod flags;
mod neumann;
#[cfg(test)]
mod tests;

pub use dirichlet::Dirichlet;
pub use flags::{BoundaryCloud, BoundaryFlags, Flag, FACE_MARGIN};
pub use neumann::{neumann_rows, normal_derivative};
