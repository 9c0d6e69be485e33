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

#[cfg(test)]
mod tests {
    use crate::error::MsphError;
    use crate::prelude::*;
    use crate::validation::{random_points, TestFunction};

    /// `gamma_k = k u / (1 - k u)`, the bound of a `k`-term sum's relative round-off.
    fn gamma(k: usize, u: f64) -> f64 {
        k as f64 * u / (1.0 - k as f64 * u)
    }

    /// On a 3D random cloud with a mirror plane: every stored f32 weight is its f64 weight
    /// rounded to nearest, the build's records are kept, and the folded operator's product
    /// moves by no more than the weights' rounding bound, `u sum_j |w_ij f_j|` over the
    /// unfolded entries (`u = 2^-24`), plus the f64 sums' round-off.
    #[test]
    fn f32_operators_are_the_rounded_f64_ones_within_the_rounding_bound() {
        let n = 3000;
        let p = random_points::<3>(n, 11);
        let h = smoothing_lengths_knn(&p, 1.0).unwrap();
        let cloud = Cloud::new(p, vec![1.0 / n as f64; n], h).unwrap();
        let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
            .mirror(MirrorPlane::new(2, 0.0))
            .gradient()
            .request(Derivative::Laplacian)
            .build()
            .unwrap();
        let ops32: Operators<3, f32> = ops.to_scalar().unwrap();
        assert_eq!(ops32.reports(), ops.reports());
        assert_eq!(ops32.ghosts(), ops.ghosts());
        assert_eq!(ops32.pattern(), ops.pattern());
        assert_eq!(2 * ops32.weight_bytes(), ops.weight_bytes());
        let f: Vec<f64> = cloud
            .positions()
            .iter()
            .map(|x| TestFunction.value(x))
            .collect();
        let (u32_, u64_) = (0.5 * f64::from(f32::EPSILON), 0.5 * f64::EPSILON);
        let parity = [Parity::Even];
        let mut seen = 0.0f64;
        for d in ops.derivatives().collect::<Vec<_>>() {
            let (w64, w32) = (ops.weights(d).unwrap(), ops32.weights(d).unwrap());
            assert!(w64.iter().zip(w32).all(|(&a, &b)| a as f32 == b), "{d}");
            let (y64, y32) = (
                ops.operator(d, &parity).unwrap().apply(&f),
                ops32.operator(d, &parity).unwrap().apply(&f),
            );
            let raw = ops.raw(d).unwrap();
            for i in 0..n {
                let (c, w) = raw.row(i);
                let col = |j: usize| if j < n { j } else { ops.ghosts()[j - n].source };
                let s: f64 = c.iter().zip(w).map(|(&j, &v)| (v * f[col(j)]).abs()).sum();
                let bound = u32_ * s + 3.0 * gamma(2 * c.len(), u64_) * s;
                let diff = (y32[i] - y64[i]).abs();
                assert!(diff <= bound, "{d}, particle {i}: {diff:e} > {bound:e}");
                seen = seen.max(diff / (u32_ * s));
            }
        }
        // The rounding is seen: the bound is not vacuous.
        assert!(seen > 0.05, "{seen}");
        // Back to f64 is exact.
        let back: Operators<3> = ops32.to_scalar().unwrap();
        let d = Derivative::Laplacian;
        assert!(back
            .weights(d)
            .unwrap()
            .iter()
            .zip(ops32.weights(d).unwrap())
            .all(|(&a, &b)| a == f64::from(b)));
    }

    /// A cloud of size 1e-20: its Laplacian weights (`~ h^-2 = 1e40`) are beyond f32, and the
    /// conversion names a particle and a neighbour instead of storing an infinity.
    #[test]
    fn weights_beyond_f32_are_an_error_naming_the_particle() {
        let n = 400;
        let p: Vec<[f64; 2]> = random_points::<2>(n, 3)
            .into_iter()
            .map(|x| [x[0] * 1e-20, x[1] * 1e-20])
            .collect();
        let h = smoothing_lengths_knn(&p, 1.3).unwrap();
        let cloud = Cloud::new(p, vec![1e-40 / n as f64; n], h).unwrap();
        let ops = OperatorBuilder::new(&cloud, &GaussianPolynomial)
            .request(Derivative::Laplacian)
            .build()
            .unwrap();
        let e = ops.to_scalar::<f32>().unwrap_err();
        let MsphError::WeightOutOfRange {
            row,
            column,
            value,
            scalar,
        } = e.clone()
        else {
            panic!("{e}");
        };
        assert!(row < n && ops.pattern().find(row, column).is_some(), "{e}");
        assert!(value.abs() > f64::from(f32::MAX) && scalar == "f32", "{e}");
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!("row {row} (the particle")),
            "{msg}"
        );
    }
}
