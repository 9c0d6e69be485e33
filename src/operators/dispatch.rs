//! The builder's pipeline compiled once per dimension (see `crate::monomorphic`): the generic
//! [`OperatorBuilder::build`] erases the kernel to `&dyn Kernel` and calls [`build_1d`],
//! [`build_2d`] or [`build_3d`], which are not generic and so are compiled in this crate only.

use super::builder::{OperatorBuilder, Serial};
use super::settings::Builder;
use super::Operators;
use crate::error::Result;
use crate::kernel::{AsDynKernel, Kernel};
use crate::monomorphic::{cast_points, cast_ref};

pub(super) fn build_1d(b: OperatorBuilder<'_, dyn Kernel + '_, 1>) -> Result<Operators<1>> {
    b.build_concrete()
}

pub(super) fn build_2d(b: OperatorBuilder<'_, dyn Kernel + '_, 2>) -> Result<Operators<2>> {
    b.build_concrete()
}

pub(super) fn build_3d(b: OperatorBuilder<'_, dyn Kernel + '_, 3>) -> Result<Operators<3>> {
    b.build_concrete()
}

impl<'a, K: Kernel + AsDynKernel + ?Sized, const D: usize> OperatorBuilder<'a, K, D> {
    /// The same builder with the kernel as a trait object, spelled at dimension `E`, which
    /// must equal `D`.
    pub(super) fn erased_at_dim<const E: usize>(self) -> OperatorBuilder<'a, dyn Kernel + 'a, E> {
        let Builder { settings, stage } = self;
        let Serial {
            cloud,
            kernel,
            pair,
            rule,
            support,
            adaptive,
            poor,
            poor_set,
            targets,
            threads,
        } = stage;
        Builder {
            settings,
            stage: Serial {
                cloud: cast_ref(cloud),
                kernel: kernel.as_dyn(),
                pair,
                rule,
                support: support.map(cast_ref),
                adaptive,
                poor,
                poor_set,
                targets: targets.map(|(x, h)| (cast_points::<D, E>(x), h)),
                threads,
            },
        }
    }
}
