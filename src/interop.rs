//! Conversions between msph's types and nalgebra's (the `nalgebra` feature).
//!
//! - Clouds from nalgebra points or vectors: [`Cloud::from_points`],
//!   [`Cloud::from_vectors`] (volumes and smoothing lengths estimated as by
//!   [`Cloud::from_positions`]), [`Cloud::from_points_with`] (given), and back:
//!   [`Cloud::points`].
//! - Operators applied to a [`DVector`]: [`CsrMatrix::mul_dvector`],
//!   [`Operator::apply_dvector`], [`Operators::apply_dvector`], each checking the lengths
//!   ([`MsphError::LengthMismatch`]).
//! - CSR matrices to and from [`nalgebra_sparse::CsrMatrix`]: `From<&CsrMatrix>` (a copy of
//!   the arrays; both formats keep each row's columns sorted and unique, so the layout is the
//!   same) and `From<nalgebra_sparse::CsrMatrix<f64>>` (the arrays moved, not copied).
//!
//! ```
//! use msph::prelude::*;
//! use nalgebra::{DVector, Point2};
//!
//! // A 21 x 21 lattice of the unit square as nalgebra points.
//! let pts: Vec<Point2<f64>> = (0..441)
//!     .map(|k| Point2::new((k % 21) as f64 / 20.0, (k / 21) as f64 / 20.0))
//!     .collect();
//! let cloud = Cloud::from_points(&pts)?;
//! let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
//!     .request(Derivative::Laplacian)
//!     .build()?;
//! // Laplacian of x^2 + y^2 as a DVector: 4 everywhere, up to round-off.
//! let f = DVector::from_iterator(441, pts.iter().map(|p| p.coords.norm_squared()));
//! let lap = ops.apply_dvector(Derivative::Laplacian, &f)?;
//! assert!(lap.iter().all(|&v| (v - 4.0).abs() < 1e-6));
//! // The same operator as a nalgebra-sparse matrix: the same product, up to the round-off of
//! // another summation (weights ~1/h^2 ~ 1e3 on values ~1).
//! let a = nalgebra_sparse::CsrMatrix::from(&ops.matrix(Derivative::Laplacian)?);
//! assert!((&a * &f - &lap).amax() < 1e-9);
//! # Ok::<(), msph::MsphError>(())
//! ```

use crate::cloud::Cloud;
#[cfg(doc)]
use crate::error::MsphError;
use crate::error::{check_len, Result};
use crate::operators::{Derivative, Operator, Operators};
use crate::sparse::{CsrMatrix, SparsityPattern};
use nalgebra::{DVector, Point, SVector};
use std::sync::Arc;

fn to_array<const D: usize>(v: &SVector<f64, D>) -> [f64; D] {
    std::array::from_fn(|k| v[k])
}

impl<const D: usize> Cloud<D> {
    /// A cloud from nalgebra points, with the volumes and smoothing lengths of
    /// [`Cloud::from_positions`].
    ///
    /// ```
    /// use msph::cloud::Cloud;
    /// use nalgebra::Point3;
    ///
    /// let pts: Vec<Point3<f64>> = (0..125)
    ///     .map(|k| Point3::new((k % 5) as f64, (k / 5 % 5) as f64, (k / 25) as f64))
    ///     .collect();
    /// let cloud = Cloud::from_points(&pts)?;
    /// assert_eq!(cloud.len(), 125);
    /// assert_eq!(cloud.points()[7], pts[7]);
    /// // A NaN coordinate is an error naming the particle and the axis.
    /// let mut bad = pts.clone();
    /// bad[3].y = f64::NAN;
    /// assert!(Cloud::from_points(&bad).unwrap_err().to_string().starts_with("particle 3: coordinate 1"));
    /// # Ok::<(), msph::MsphError>(())
    /// ```
    ///
    /// # Errors
    /// As [`Cloud::from_positions`].
    pub fn from_points(points: &[Point<f64, D>]) -> Result<Self> {
        Self::from_positions(points.iter().map(|p| to_array(&p.coords)).collect())
    }

    /// A cloud from nalgebra vectors (the points' coordinates), with the volumes and smoothing
    /// lengths of [`Cloud::from_positions`].
    ///
    /// ```
    /// use msph::cloud::Cloud;
    /// use nalgebra::Vector2;
    ///
    /// let v: Vec<Vector2<f64>> = (0..100).map(|k| Vector2::new((k % 10) as f64, (k / 10) as f64)).collect();
    /// let cloud = Cloud::from_vectors(&v)?;
    /// // Interior lattice points: the density estimate of a unit spacing, within its spread.
    /// assert!((cloud.volumes()[55] - 1.0).abs() < 0.3);
    /// # Ok::<(), msph::MsphError>(())
    /// ```
    ///
    /// # Errors
    /// As [`Cloud::from_positions`].
    pub fn from_vectors(vectors: &[SVector<f64, D>]) -> Result<Self> {
        Self::from_positions(vectors.iter().map(to_array).collect())
    }

    /// A cloud from nalgebra points with the volumes and smoothing lengths given.
    ///
    /// ```
    /// use msph::cloud::Cloud;
    /// use nalgebra::{DVector, Point1};
    ///
    /// let pts: Vec<Point1<f64>> = (0..11).map(|i| Point1::new(i as f64 / 10.0)).collect();
    /// let cloud = Cloud::from_points_with(&pts, &DVector::repeat(11, 0.1), &DVector::repeat(11, 0.15))?;
    /// assert_eq!(cloud.smoothing_lengths()[4], 0.15);
    /// // One smoothing length short: a typed error.
    /// assert!(Cloud::from_points_with(&pts, &DVector::repeat(11, 0.1), &DVector::repeat(10, 0.15)).is_err());
    /// # Ok::<(), msph::MsphError>(())
    /// ```
    ///
    /// # Errors
    /// As [`Cloud::new`].
    pub fn from_points_with(
        points: &[Point<f64, D>],
        volumes: &DVector<f64>,
        h: &DVector<f64>,
    ) -> Result<Self> {
        Self::new(
            points.iter().map(|p| to_array(&p.coords)).collect(),
            volumes.as_slice().to_vec(),
            h.as_slice().to_vec(),
        )
    }

    /// The positions as nalgebra points (a copy).
    pub fn points(&self) -> Vec<Point<f64, D>> {
        self.positions().iter().map(|&p| Point::from(p)).collect()
    }
}

impl CsrMatrix {
    /// `A x` for a [`DVector`].
    ///
    /// ```
    /// use msph::sparse::{CsrMatrix, SparsityPattern};
    /// use nalgebra::DVector;
    /// use std::sync::Arc;
    ///
    /// let p = SparsityPattern::from_rows(3, vec![vec![0, 2], vec![1]]).unwrap();
    /// let a = CsrMatrix::new(Arc::new(p), vec![1.0, 2.0, 3.0]);
    /// assert_eq!(a.mul_dvector(&DVector::from_vec(vec![1.0, 1.0, 1.0]))?, DVector::from_vec(vec![3.0, 3.0]));
    /// assert!(a.mul_dvector(&DVector::zeros(2)).is_err());
    /// # Ok::<(), msph::MsphError>(())
    /// ```
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`] if `x` does not have one entry per column.
    pub fn mul_dvector(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        let mut y = DVector::zeros(self.nrows());
        self.try_mul_vec_into(x.as_slice(), y.as_mut_slice())?;
        Ok(y)
    }
}

impl Operator {
    /// `matrix f + offset` for a [`DVector`] `f`.
    ///
    /// ```
    /// use msph::prelude::*;
    /// use nalgebra::{DVector, Point1};
    ///
    /// // u = 1 + y on [0, 1], held at 1 on the mirror plane y = 0: its derivative is 1.
    /// let pts: Vec<Point1<f64>> = (0..21).map(|i| Point1::new(i as f64 / 20.0)).collect();
    /// let y: Vec<f64> = pts.iter().map(|p| p.x).collect();
    /// let cloud = Cloud::from_points_with(
    ///     &pts,
    ///     &DVector::from_vec(volumes_1d(&y, 0.0, 1.0)?),
    ///     &DVector::from_vec(smoothing_lengths_1d(&y, 1.5)?),
    /// )?;
    /// let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
    ///     .mirror(MirrorPlane::new(0, 0.0))
    ///     .request(Derivative::D(0))
    ///     .build()?;
    /// let d = ops.operator(Derivative::D(0), &[Parity::OddAbout(1.0)])?;
    /// let u = DVector::from_iterator(21, y.iter().map(|y| 1.0 + y));
    /// assert!(d.apply_dvector(&u)?.iter().all(|&g| (g - 1.0).abs() < 1e-10));
    /// # Ok::<(), msph::MsphError>(())
    /// ```
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`] if `f` does not have one entry per source.
    pub fn apply_dvector(&self, f: &DVector<f64>) -> Result<DVector<f64>> {
        let mut out = self.matrix.mul_dvector(f)?;
        out += DVector::from_column_slice(&self.offset);
        Ok(out)
    }
}

impl<const D: usize> Operators<D> {
    /// `W f` for the output `d` and a [`DVector`] `f`, without copying the weights, for
    /// operators built without mirror planes (see [`Operators::apply_into`]; the module's
    /// example uses it).
    ///
    /// # Errors
    /// As [`Operators::apply_into`]: `d` not requested, mirror planes present, or `f` not one
    /// entry per source.
    pub fn apply_dvector(&self, d: Derivative, f: &DVector<f64>) -> Result<DVector<f64>> {
        check_len("field values (one per source)", self.n_sources(), f.len())?;
        let mut out = DVector::zeros(self.len());
        self.apply_into(d, f.as_slice(), out.as_mut_slice())?;
        Ok(out)
    }
}

impl From<&CsrMatrix> for nalgebra_sparse::CsrMatrix<f64> {
    /// The same matrix in nalgebra-sparse's CSR (the arrays copied).
    ///
    /// ```
    /// use msph::sparse::{CsrMatrix, SparsityPattern};
    /// use std::sync::Arc;
    ///
    /// let p = SparsityPattern::from_rows(3, vec![vec![2, 0], vec![], vec![1]]).unwrap();
    /// let a = CsrMatrix::new(Arc::new(p), vec![1.0, 2.0, 3.0]);
    /// let n = nalgebra_sparse::CsrMatrix::from(&a);
    /// assert_eq!((n.nrows(), n.ncols(), n.nnz()), (3, 3, 3));
    /// assert_eq!(n.row_offsets(), a.pattern().row_ptr());
    /// assert_eq!(n.col_indices(), a.pattern().col_idx());
    /// // And back: the same matrix, bit for bit.
    /// assert_eq!(CsrMatrix::from(n), a);
    /// ```
    fn from(a: &CsrMatrix) -> Self {
        let p = a.pattern();
        Self::try_from_csr_data(
            p.nrows(),
            p.ncols(),
            p.row_ptr().to_vec(),
            p.col_idx().to_vec(),
            a.values().to_vec(),
        )
        .expect("msph's CSR invariants (sorted, unique, in-range columns) are nalgebra-sparse's")
    }
}

impl From<nalgebra_sparse::CsrMatrix<f64>> for CsrMatrix {
    /// The same matrix in msph's CSR, its arrays moved (see the example of the converse).
    fn from(a: nalgebra_sparse::CsrMatrix<f64>) -> Self {
        let (nrows, ncols) = (a.nrows(), a.ncols());
        let (row_ptr, col_idx, values) = a.disassemble();
        let pattern = SparsityPattern::new(nrows, ncols, row_ptr, col_idx)
            .expect("nalgebra-sparse's CSR invariants (sorted, unique columns) are msph's");
        CsrMatrix::new(Arc::new(pattern), values)
    }
}

impl From<&nalgebra_sparse::CsrMatrix<f64>> for CsrMatrix {
    /// The same matrix in msph's CSR (the arrays copied).
    fn from(a: &nalgebra_sparse::CsrMatrix<f64>) -> Self {
        Self::from(a.clone())
    }
}
