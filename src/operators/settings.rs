//! The options of an operator build that do not depend on where it runs: the Taylor order, the
//! outputs, the mirror planes, the moment system, the stability pass and the policies. One
//! [`BuildSettings`] is held by both builders, the single-process [`super::OperatorBuilder`] and
//! the distributed one (`msph::distributed::DistributedOperatorBuilder`, with the `mpi` feature),
//! as the `settings` of a [`Builder`]: the setters, their defaults and their checks are written
//! here once, and each builder adds the options of its own stage.

use super::stencil::MAX_UNKNOWNS;
use super::{Derivative, IllConditioned, MomentSystem, Stability};
use crate::error::{MsphError, Result};
use crate::moments::basis::BASIS_ORDER_MAX;
use crate::moments::system_size;
use crate::neighbours::MirrorPlane;

/// The options shared by the builders (see [`Builder`] for the setters and their defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct BuildSettings {
    pub(crate) order: usize,
    pub(crate) planes: Vec<MirrorPlane>,
    pub(crate) requests: Vec<Derivative>,
    pub(crate) policy: IllConditioned,
    pub(crate) condition_limit: f64,
    /// `None`: [`BuildSettings::quality_limit_for`]'s default.
    pub(crate) quality_limit: Option<f64>,
    pub(crate) system: MomentSystem,
    /// `None`: [`BuildSettings::stability_for`]'s default.
    pub(crate) stability: Option<Stability>,
}

impl BuildSettings {
    /// The defaults of a `dim`-dimensional build: order 2, no mirror planes, no outputs,
    /// [`IllConditioned::Error`], a condition limit of `1e10`, a quality limit of 10,
    /// [`MomentSystem::default_for`] and [`Stability::default_for`] the dimension.
    pub fn new(dim: usize) -> Self {
        Self {
            order: 2,
            planes: Vec::new(),
            requests: Vec::new(),
            policy: IllConditioned::Error,
            condition_limit: 1e10,
            quality_limit: None,
            system: MomentSystem::default_for(dim),
            stability: None,
        }
    }

    /// The quality limit of the build: the one set, else [`Self::QUALITY_LIMIT`] at orders 0-2
    /// and [`Self::QUALITY_LIMIT_HIGH`] above.
    pub fn quality_limit_for(&self) -> f64 {
        match self.quality_limit {
            Some(q) => q,
            None if self.order <= 2 => Self::QUALITY_LIMIT,
            None => Self::QUALITY_LIMIT_HIGH,
        }
    }

    /// The default quality limit at orders 0-2: 10 (lattice stencils, boundary ones included,
    /// are below 4, graded ones below 7; on uniformly random clouds a few stencils in a
    /// thousand exceed 10 and are enlarged).
    pub const QUALITY_LIMIT: f64 = 10.0;

    /// The default quality limit at orders 3 and more: 1000. Measured on 2D random clouds of
    /// 1e4 and 1e5 points (docs/ORDERS.md): with 10 the builds at order 3 and 4 fail (stencils
    /// of quality 17-27 after the adaptive step's full growth); 30 and 100 enlarge 5-20 % more
    /// stencils and give a Laplacian max error 2-7 times larger than 1000 does (the enlarged
    /// stencils' bound falls, their error does not); above 1000 nothing changes.
    pub const QUALITY_LIMIT_HIGH: f64 = 1000.0;

    /// The stability pass of a `dim`-dimensional build: the one set, else
    /// [`Stability::default_for`] the dimension at orders 0-2 and [`Stability::Report`] above
    /// (the positive refit reproduces the quadratics only: at order 3 and more it would lower
    /// the refitted rows' accuracy to second order).
    pub fn stability_for(&self, dim: usize) -> Stability {
        match self.stability {
            Some(s) => s,
            None if self.order <= 2 => Stability::default_for(dim),
            None => Stability::Report,
        }
    }

    /// The Taylor order.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The outputs asked for, each once, in the order asked.
    pub fn requests(&self) -> &[Derivative] {
        &self.requests
    }

    /// Checks the options of a `dim`-dimensional build.
    pub(crate) fn check(&self, dim: usize) -> Result<()> {
        if self.order > BASIS_ORDER_MAX || system_size(dim, self.order) > MAX_UNKNOWNS {
            return Err(MsphError::BadParameter {
                name: "order",
                value: self.order as f64,
                why: "the Taylor order must be at most 15 with at most 84 unknowns (order 6 in \
                      3D, 11 in 2D): lower the order",
            });
        }
        if self.condition_limit.is_nan() || self.condition_limit <= 1.0 {
            return Err(MsphError::BadParameter {
                name: "condition limit",
                value: self.condition_limit,
                why: "must exceed 1",
            });
        }
        let q = self.quality_limit_for();
        if q.is_nan() || q < 1.0 {
            return Err(MsphError::BadParameter {
                name: "quality limit",
                value: q,
                why: "must be at least 1 (the lattice value)",
            });
        }
        self.system.check()?;
        for &d in &self.requests {
            d.check(dim)?;
            if d.degree() > self.order {
                return Err(MsphError::OrderTooLow {
                    requested: d.to_string(),
                    needed: d.degree(),
                    order: self.order,
                });
            }
        }
        Ok(())
    }
}

/// The inputs of one kind of build (the cloud, the kernel and the options only that kind has).
pub trait Stage {
    /// The dimension of the build.
    const DIM: usize;
}

/// An operator builder: the shared [`BuildSettings`] and the inputs of its [`Stage`] (the
/// single-process stage of [`super::OperatorBuilder`], the distributed one of
/// `DistributedOperatorBuilder`). The setters here are those of both builders.
#[derive(Clone)]
pub struct Builder<S> {
    pub(crate) settings: BuildSettings,
    pub(crate) stage: S,
}

impl<S: Stage> Builder<S> {
    /// A builder of the given stage with the defaults of [`BuildSettings::new`].
    pub(crate) fn with_stage(stage: S) -> Self {
        Self {
            settings: BuildSettings::new(S::DIM),
            stage,
        }
    }

    /// The shared options as they stand.
    pub fn settings(&self) -> &BuildSettings {
        &self.settings
    }

    /// What to do with Laplacian rows whose Gershgorin disc reaches into the right half-plane
    /// (default [`BuildSettings::stability_for`]: at orders 0-2 reported in 1D, replaced by the
    /// positive least-norm stencil in 2D and 3D; reported at higher orders). How many rows
    /// were refitted is in
    /// [`super::Operators::summary`], which ones in [`super::ParticleReport::positive`].
    pub fn stability(mut self, stability: Stability) -> Self {
        self.settings.stability = Some(stability);
        self
    }
    /// The moment system of the stencils (default [`MomentSystem::default_for`] the dimension:
    /// Eq. 2.5 in 1D, least squares where the support is truncated in 2D and 3D). How many
    /// stencils were solved by least squares is in [`super::Operators::summary`], which ones in
    /// [`super::ParticleReport::least_squares`].
    pub fn moment_system(mut self, system: MomentSystem) -> Self {
        self.settings.system = system;
        self
    }
    /// The Taylor order `p`: 0 (SPH, Shepard-normalised value), 1 (CSPM), 2 (MSPH; the
    /// default), or higher: the basis of the `C(p + D, D)` monomials of degree at most `p`
    /// (at most 84 unknowns). Above 2 the paper's system needs a kernel smooth to order `p`
    /// ([`crate::kernel::Kernel::max_order`]; else [`MsphError::KernelOrder`]), the
    /// least-squares form does not.
    pub fn order(mut self, order: usize) -> Self {
        self.settings.order = order;
        self
    }
    /// Adds a mirror plane (ghost particles across it). It must bound the cloud.
    pub fn mirror(mut self, plane: MirrorPlane) -> Self {
        self.settings.planes.push(plane);
        self
    }
    /// The largest acceptable stencil quality (truncation bound over its lattice value, see
    /// [`super::ParticleReport::quality`]); default [`BuildSettings::quality_limit_for`]: 10 at
    /// orders 0-2, 1000 above.
    pub fn quality_limit(mut self, limit: f64) -> Self {
        self.settings.quality_limit = Some(limit);
        self
    }
    /// Asks for an output. Only what is asked for is solved and stored.
    pub fn request(mut self, d: Derivative) -> Self {
        let d = d.canonical();
        if !self.settings.requests.contains(&d) {
            self.settings.requests.push(d);
        }
        self
    }
    /// Asks for several outputs.
    pub fn requests(mut self, ds: impl IntoIterator<Item = Derivative>) -> Self {
        for d in ds {
            self = self.request(d);
        }
        self
    }
    /// Asks for the gradient: the `D` first derivatives
    /// ([`super::Operators::gradient`] returns them together).
    pub fn gradient(self) -> Self {
        self.requests((0..S::DIM).map(Derivative::D))
    }
    /// The policy for stencils that are singular, ill-conditioned or short of neighbours after
    /// enlargement (default [`IllConditioned::Error`]).
    pub fn on_ill_conditioned(mut self, policy: IllConditioned) -> Self {
        self.settings.policy = policy;
        self
    }
    /// The largest acceptable 1-norm condition estimate of a moment matrix (default `1e10`).
    pub fn condition_limit(mut self, limit: f64) -> Self {
        self.settings.condition_limit = limit;
        self
    }
}
