//! # msph
//!
//! Meshless differential operators by the modified smoothed-particle hydrodynamics (MSPH)
//! method of Zhang and Batra (Batra and Zhang, J. Comput. Phys. 201, 2004, Sec. 2) on scattered
//! particles in 1D, 2D and 3D, and adaptive stiff integrators (variable-order BDF and Radau IIA
//! of order 5) for the systems they produce. The library holds no application; the paper's
//! shear band study is a separate crate of the workspace that uses this public API.
//!
//! The pipeline, one module a stage:
//! 1. [`cloud`]: positions, volumes `m/rho`, smoothing lengths;
//! 2. [`support`]: who the neighbours are (support rules, k-d tree lists, mirror ghosts:
//!    [`neighbours`]), built once and reusable;
//! 3. [`moments`]: the moment system of Eqs. 2.5-2.10 at Taylor order 0, 1 or 2;
//! 4. [`operators`]: the requested derivatives as sparse weight matrices ([`sparse`]), and
//!    [`derived`] ones: the energy-consistent adjoint pair, scale-selective dissipation;
//! 5. [`audit`]: the stability of a linear or linearised semi-discrete operator (spectral and
//!    numerical abscissa);
//! 6. [`kernel`]: the smoothing kernels, pluggable through a trait;
//! 7. [`ode`]: adaptive stiff integrators for the systems the operators produce, a
//!    variable-order BDF ([`ode::Bdf`]) and Radau IIA of order 5 ([`ode::Radau`]), behind one
//!    trait ([`ode::Integrator`]).
//!
//! Around it: [`krylov`], preconditioned BiCGSTAB and GMRES for the nonsymmetric systems the
//! operators give, with typed stops, [`solve`], their direct solve by sparse LU, [`boundary`],
//! the boundary of a PDE solve (flags and normals, Dirichlet elimination, Neumann rows),
//! [`vtk`], particle fields as legacy VTK files, and [`validation`], the clouds and
//! test function of the validation studies. With the `mpi` feature, `distributed`
//! spreads the cloud, the operators and the Krylov solves over MPI ranks; with the `nalgebra`
//! feature, `interop` converts clouds, vectors and CSR matrices to and from nalgebra's types.
//!
//! ## Layers
//! Each module uses only modules on the rows below its own (the test `tests/layers` reads the
//! `use` paths and fails on an import cycle):
//!
//! ```text
//! distributed  interop                (features mpi, nalgebra) over ranks; nalgebra types
//! boundary                            boundary flags, Dirichlet and Neumann rows
//! operators                           the weight matrices
//! support                             support rules, neighbour lists, built once
//! neighbours  validation              k-d tree lists and mirror ghosts; validation clouds
//! cloud       audit                   positions, volumes, smoothing lengths; stability audit
//! knn  derived  moments  solve  ode   k-nearest distances; derived operators; moment
//!                                     systems; sparse direct solve; stiff integrators
//! krylov                              Krylov solvers
//! monomorphic  sparse                 dimension dispatch; CSR matrices
//! error  kernel  vtk                  errors, kernels, VTK output
//! ```

#![warn(missing_docs)]

pub mod audit;
pub mod boundary;
pub mod cloud;
pub mod derived;
#[cfg(feature = "mpi")]
pub mod distributed;
pub mod error;
#[cfg(feature = "nalgebra")]
pub mod interop;
pub mod kernel;
mod knn;
pub mod krylov;
pub mod moments;
mod monomorphic;
pub mod neighbours;
pub mod ode;
pub mod operators;
pub mod refine;
pub mod solve;
pub mod sparse;
pub mod support;
pub mod validation;
pub mod vtk;

pub use error::{MsphError, Result};

/// The README's code blocks, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The common imports: `use msph::prelude::*` brings the pipeline's types and the integrator's,
/// and leaves `std::result::Result` alone (the crate's alias is [`msph::Result`](crate::Result)).
pub mod prelude {
    pub use crate::cloud::{
        lattice, smoothing_lengths_1d, smoothing_lengths_knn, volumes_1d, volumes_knn, Cloud,
    };
    pub use crate::error::MsphError;
    pub use crate::kernel::{
        kernel_by_name, CubicSpline, GaussianPolynomial, Kernel, KernelExt, QuarticSpline,
        TruncatedExponential,
    };
    pub use crate::neighbours::{MirrorPlane, PairSmoothing, Parity};
    pub use crate::ode::{Advance, Bdf, BdfOptions, OdeError, OdeSystem, RhsError, Tolerance};
    pub use crate::ode::{Integrator, Radau, RadauOptions};
    pub use crate::operators::MomentSystem;
    pub use crate::operators::{
        Adaptive, BuildSummary, Derivative, IllConditioned, Operator, OperatorBuilder, Operators,
        ParticleReport, PoorQuality, Stability,
    };
    pub use crate::sparse::{CsrMatrix, SparsityPattern};
    pub use crate::support::{Support, SupportOptions, SupportRule};
}
