//! One compiled copy of the heavy stages, whatever crate calls them.
//!
//! The support search, the neighbour lists and the moment systems are generic over the
//! dimension `D` and the kernel. Rust compiles a generic function in the crate that names its
//! concrete types, so every example, test and application using `OperatorBuilder<K, 2>` would
//! otherwise compile the whole pipeline (k-d tree, rayon, sorting, the moment solves) again.
//! The public generic entry points therefore dispatch on `D` to non-generic functions of this
//! crate, with the kernel as `&dyn Kernel`: the pipeline is compiled once, here, for
//! `D = 1, 2, 3`, and a caller compiles only the dispatch. A kernel call through `dyn` costs one
//! indirect call per kernel evaluation, next to the moment solve of each stencil.
//!
//! The casts below move a value between two spellings of one type (`Cloud<D>` with `D == 2` is
//! `Cloud<2>`) through [`std::any::Any`], so they are checked, not assumed.

use crate::error::MsphError;
use std::any::Any;

/// `t` as `U`, which must be the same type as `T` (`Operators<D>` as `Operators<2>` when
/// `D == 2`). Panics otherwise: a bug in this crate, not a user error.
pub(crate) fn cast<T: 'static, U: 'static>(t: T) -> U {
    match (Box::new(t) as Box<dyn Any>).downcast::<U>() {
        Ok(u) => *u,
        Err(_) => unreachable!("monomorphic::cast between different types"),
    }
}

/// `&T` as `&U`, which must be the same type.
pub(crate) fn cast_ref<T: 'static, U: 'static>(t: &T) -> &U {
    match (t as &dyn Any).downcast_ref::<U>() {
        Some(u) => u,
        None => unreachable!("monomorphic::cast_ref between different types"),
    }
}

/// Points `[f64; D]` as points `[f64; E]`, for `D == E`.
pub(crate) fn cast_points<const D: usize, const E: usize>(x: &[[f64; D]]) -> &[[f64; E]] {
    assert_eq!(D, E, "monomorphic::cast_points between dimensions");
    // `as_chunks` of a flattened `D == E` slice has no remainder: the same points, reborrowed.
    x.as_flattened().as_chunks::<E>().0
}

/// Refuses a dimension other than 1, 2 or 3 (the moment systems hold at most the 10 terms of a
/// 3D quadratic basis).
pub(crate) fn check_dimension(d: usize) -> Result<(), MsphError> {
    match d {
        1..=3 => Ok(()),
        _ => Err(unsupported_dimension(d)),
    }
}

/// The error for a dimension other than 1, 2 or 3.
pub(crate) fn unsupported_dimension(d: usize) -> MsphError {
    MsphError::BadParameter {
        name: "dimension",
        value: d as f64,
        why: "clouds are 1D, 2D or 3D",
    }
}

/// Calls the non-generic `$f1`, `$f2` or `$f3` for `D = 1, 2, 3` and casts the result back to
/// dimension `D`. The arguments are written once and cast by inference from the called
/// function's signature: `dispatch!(D, new_1d, new_2d, new_3d, (cast_ref(cloud), r))`.
macro_rules! dispatch {
    ($d:expr, $f1:path, $f2:path, $f3:path, ($($arg:expr),* $(,)?)) => {
        match $d {
            1 => $crate::monomorphic::cast($f1($($arg),*)),
            2 => $crate::monomorphic::cast($f2($($arg),*)),
            3 => $crate::monomorphic::cast($f3($($arg),*)),
            d => Err($crate::monomorphic::unsupported_dimension(d)),
        }
    };
}
pub(crate) use dispatch;
