//! # msph
//!
//! Meshless differential operators by the modified smoothed-particle hydrodynamics (MSPH)
//! method of Zhang and Batra, as used by Batra and Zhang (J. Comput. Phys. 201, 2004) for
//! adiabatic shear bands.

#![warn(missing_docs)]

pub mod error;
pub mod kernel;
pub mod ode;
pub mod sparse;

pub use error::{MsphError, Result};
