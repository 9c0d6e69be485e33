//! [`Derivative`]: the outputs a build can give, their multi-indices, their coefficients over
//! the Taylor basis and their parities at mirror planes.

use crate::error::{MsphError, Result};
use crate::moments::{first_index, second_index};
use crate::neighbours::Parity;

/// A derivative estimate the operators can give.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Derivative {
    /// The kernel estimate of the value, `F_1` of Eq. 2.9.
    Value,
    /// The first derivative along an axis.
    D(usize),
    /// The second derivative `d^2/dx_a dx_b` (symmetric in `a`, `b`).
    D2(usize, usize),
    /// The Laplacian, the trace of the Hessian (one solve, not the whole Hessian).
    Laplacian,
    /// The partial derivative `d^alpha = d^{alpha_0} / dx^{alpha_0} d^{alpha_1} / dy^{alpha_1}
    /// d^{alpha_2} / dz^{alpha_2}` of the multi-index `alpha` (entries beyond the dimension
    /// zero), of degree `|alpha|` up to the Taylor order. Those of degree at most 2 are the same
    /// outputs as [`Self::Value`], [`Self::D`] and [`Self::D2`] (requested as one).
    Partial([u8; 3]),
}

impl Derivative {
    /// The Taylor order needed: 0, 1, 2, or `|alpha|` for [`Self::Partial`].
    pub fn degree(self) -> usize {
        match self {
            Self::Value => 0,
            Self::D(_) => 1,
            Self::D2(..) | Self::Laplacian => 2,
            Self::Partial(m) => m.iter().map(|&k| k as usize).sum(),
        }
    }

    /// The multi-index of a single partial derivative (`None` for the Laplacian).
    pub fn multi_index(self) -> Option<[u8; 3]> {
        let unit = |a: usize| {
            let mut m = [0u8; 3];
            m[a.min(2)] = 1;
            m
        };
        match self {
            Self::Value => Some([0; 3]),
            Self::D(a) => Some(unit(a)),
            Self::D2(a, b) => {
                let mut m = unit(a);
                m[b.min(2)] += 1;
                Some(m)
            }
            Self::Laplacian => None,
            Self::Partial(m) => Some(m),
        }
    }

    /// The parity across a mirror plane normal to `axis` of this derivative of a field of
    /// parity `field`: the field's times `(-1)^{alpha_axis}` (each derivative along the normal
    /// flips it; the Laplacian keeps it). A field held at `b` on the plane
    /// ([`Parity::OddAbout`]) has derivatives odd about zero, or even after an odd number of
    /// normal derivatives.
    ///
    /// ```
    /// use msph::prelude::{Derivative, Parity};
    /// assert_eq!(Derivative::D(0).parity_across(0, Parity::Even), Parity::Odd);
    /// assert_eq!(Derivative::D(1).parity_across(0, Parity::Even), Parity::Even);
    /// assert_eq!(Derivative::Partial([3, 1, 0]).parity_across(0, Parity::Odd), Parity::Even);
    /// assert_eq!(Derivative::Laplacian.parity_across(1, Parity::OddAbout(2.0)), Parity::Odd);
    /// ```
    pub fn parity_across(self, axis: usize, field: Parity) -> Parity {
        let normal = self
            .multi_index()
            .map_or(0, |m| m.get(axis).copied().unwrap_or(0));
        let flip = normal % 2 == 1;
        match (field, flip) {
            (Parity::OddAbout(_), _) if self.degree() == 0 => field,
            (Parity::Even, false) => Parity::Even,
            (Parity::Even, true) | (_, false) => Parity::Odd,
            (_, true) => Parity::Even,
        }
    }

    pub(crate) fn canonical(self) -> Self {
        match self {
            Self::D2(a, b) if a > b => Self::D2(b, a),
            Self::Partial(m) if self.degree() <= 2 => {
                let axes: Vec<usize> = (0..3)
                    .flat_map(|a| std::iter::repeat_n(a, m[a] as usize))
                    .collect();
                match axes[..] {
                    [] => Self::Value,
                    [a] => Self::D(a),
                    [a, b] => Self::D2(a, b),
                    _ => unreachable!("degree at most 2"),
                }
            }
            d => d,
        }
    }

    pub(crate) fn check(self, dim: usize) -> Result<()> {
        let bad = match self {
            Self::D(a) => (a >= dim).then_some(a),
            Self::D2(a, b) => (a.max(b) >= dim).then_some(a.max(b)),
            Self::Partial(m) => (dim..3).find(|&a| m[a] > 0),
            _ => None,
        };
        bad.map_or(Ok(()), |axis| Err(MsphError::BadAxis { axis, dim }))
    }

    /// The coefficient vector `c` over the basis of [`crate::moments::multi_indices`] such that
    /// the output is `c . F` (the basis of any order: its terms of degree at most 2 come first,
    /// in the order of Eq. 2.9).
    pub(crate) fn coefficients<const N: usize>(self, dim: usize) -> [f64; N] {
        let mut c = [0.0; N];
        match self.canonical() {
            Self::Value => c[0] = 1.0,
            Self::D(a) => c[first_index(a)] = 1.0,
            Self::D2(a, b) => c[second_index(dim, a, b)] = 1.0,
            Self::Laplacian => {
                for a in 0..dim {
                    c[second_index(dim, a, a)] = 1.0;
                }
            }
            Self::Partial(m) => {
                c[crate::moments::basis_index(dim, m).expect("checked against the dimension")] = 1.0
            }
        }
        c
    }
}

impl std::fmt::Display for Derivative {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Value => write!(f, "value"),
            Self::D(a) => write!(f, "first derivative along axis {a}"),
            Self::D2(a, b) => write!(f, "second derivative d2/dx{a}dx{b}"),
            Self::Laplacian => write!(f, "Laplacian"),
            Self::Partial(m) => write!(f, "partial derivative of multi-index {m:?}"),
        }
    }
}
