//! # msph
//!
//! Meshless differential operators by the modified smoothed-particle hydrodynamics (MSPH)
//! method of Zhang and Batra, as used by Batra and Zhang (J. Comput. Phys. 201, 2004) for
//! adiabatic shear bands.
//!
//! The pipeline, one module a stage:
//! 1. [`cloud`]: positions, volumes `m/rho`, smoothing lengths;
//! 2. [`support`]: who the neighbours are (support rules, k-d tree lists, mirror ghosts:
//!    [`neighbours`]), built once and reusable;
//! 3. [`moments`]: the moment system of Eqs. 2.5-2.10 at Taylor order 0, 1 or 2;
//! 4. [`operators`]: the requested derivatives as sparse weight matrices ([`sparse`]);
//! 5. [`kernel`]: the smoothing kernels, pluggable through a trait;
//! 6. [`ode`]: an adaptive variable-order BDF integrator for the stiff systems the operators
//!    produce;
//!
//! Around it: [`krylov`], preconditioned BiCGSTAB and GMRES for the nonsymmetric systems the
//! operators give, [`vtk`], particle fields as legacy VTK files, and [`validation`], the clouds and
//! test function of the validation studies.

#![warn(missing_docs)]

pub mod cloud;
pub mod error;
pub mod kernel;
pub mod krylov;
pub mod moments;
pub mod neighbours;
pub mod ode;
pub mod operators;
pub mod sparse;
pub mod support;
pub mod validation;
pub mod vtk;

pub use error::{MsphError, Result};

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
    pub use crate::operators::{
        Adaptive, BuildSummary, Derivative, IllConditioned, Operator, OperatorBuilder, Operators,
        ParticleReport, PoorQuality,
    };
    pub use crate::sparse::{CsrMatrix, SparsityPattern};
    pub use crate::support::{Support, SupportOptions, SupportRule};
}
