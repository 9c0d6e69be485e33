//! The operators' weights in another scalar: solved in `f64`, stored in `f32` where asked.

use super::Operators;
use crate::error::Result;
use crate::sparse::{round_values, Scalar};

impl<const D: usize, T: Scalar> Operators<D, T> {
    /// The same operators with every weight rounded to nearest in `S` (the pattern, reports
    /// and ghosts shared or copied unchanged): `f32` halves the weights' memory, each weight
    /// moving by at most `2^-24` of itself, so that a product `sum_j w_ij f_j` moves by at most
    /// `2^-24 sum_j |w_ij f_j|` (the module [`crate::sparse`] states the two mat-vecs' bounds).
    /// Back to `f64` is exact.
    ///
    /// ```
    /// use msph::prelude::*;
    /// use msph::validation::{random_points, TestFunction};
    ///
    /// let p = random_points::<2>(2000, 7);
    /// let h = smoothing_lengths_knn(&p, 1.3)?;
    /// let cloud = Cloud::new(p, vec![1.0 / 2000.0; 2000], h)?;
    /// let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
    ///     .request(Derivative::Laplacian)
    ///     .build()?;
    /// let ops32: Operators<2, f32> = ops.to_scalar()?;
    /// let (w64, w32) = (ops.weights(Derivative::Laplacian)?, ops32.weights(Derivative::Laplacian)?);
    /// assert!(w64.iter().zip(w32).all(|(&a, &b)| a as f32 == b));
    /// // The Laplacian of a smooth field from the f32 weights, summed in f64: within the
    /// // rounding floor 2^-24 sum_j |w_ij f_j| (plus f64 round-off) of the f64 weights'.
    /// let f: Vec<f64> = cloud.positions().iter().map(|x| TestFunction.value(x)).collect();
    /// let (l64, l32) = (ops.matrix(Derivative::Laplacian)?, ops32.matrix(Derivative::Laplacian)?);
    /// let (y64, y32) = (l64.mul_vec(&f), l32.mul_vec(&f));
    /// for i in 0..f.len() {
    ///     let (c, w) = l64.row(i);
    ///     let s: f64 = c.iter().zip(w).map(|(&j, &wj)| (wj * f[j]).abs()).sum();
    ///     assert!((y32[i] - y64[i]).abs() <= (0.5 * f64::from(f32::EPSILON) + 1e-13) * s);
    /// }
    /// # Ok::<(), msph::MsphError>(())
    /// ```
    ///
    /// # Errors
    /// [`crate::MsphError::WeightOutOfRange`] for a weight beyond the range of `S`, naming its
    /// particle (or target) and neighbour column over the extended cloud.
    pub fn to_scalar<S: Scalar>(&self) -> Result<Operators<D, S>> {
        let mut weights = Vec::with_capacity(self.weights.len());
        for (d, w) in &self.weights {
            let rounded = round_values::<T, S>(w)
                .map_err(|(k, value)| self.pattern.out_of_range::<S>(k, value))?;
            weights.push((*d, rounded));
        }
        Ok(Operators {
            n_rows: self.n_rows,
            n_real: self.n_real,
            ghosts: self.ghosts.clone(),
            planes: self.planes.clone(),
            pattern: self.pattern.clone(),
            weights,
            reports: self.reports.clone(),
            order: self.order,
            summary: self.summary.clone(),
        })
    }

    /// The bytes of the stored weights of all outputs (the shared pattern not counted: its
    /// [`crate::sparse::SparsityPattern::nnz`] column indices of 8 bytes are one output's
    /// `f64` weights again).
    pub fn weight_bytes(&self) -> usize {
        self.weights
            .iter()
            .map(|(_, w)| w.len() * std::mem::size_of::<T>())
            .sum()
    }
}
