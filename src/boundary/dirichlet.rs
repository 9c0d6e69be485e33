//! Dirichlet boundary particles by elimination.

use super::BoundaryFlags;
use crate::error::{check_len, Result};
use crate::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

/// A square operator `L` split at held (Dirichlet) particles `B` and unknown ones `I`:
/// for an unknown particle `i`,
///
/// `(s L u)_i = (s L_II u_I)_i + (s L_IB g_B)_i`,
///
/// with `g` the held values and `s` a scale ([`Dirichlet::scaled`]: `-1` for `-Lap`, a
/// diffusivity). The problem `s L u = f` on `I`, `u = g` on `B`, becomes
/// `A u_I = f_I - s L_IB g_B` with `A = s L_II` ([`Dirichlet::matrix`],
/// [`Dirichlet::rhs`]); the semi-discrete `u' = s L u`, `u = g(t)` on `B`, becomes
/// `u_I' = A u_I + s L_IB g_B(t)` ([`Dirichlet::coupling`]). The unknowns keep the particles'
/// order; [`Dirichlet::scatter`] puts a solution back on the whole cloud.
#[derive(Clone, Debug)]
pub struct Dirichlet {
    interior: CsrMatrix,
    coupling: CsrMatrix,
    unknowns: Vec<usize>,
    held: Vec<bool>,
}

impl Dirichlet {
    /// Splits the `n x n` operator `l` at the particles with `held[i]` (scale 1).
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`](crate::MsphError::LengthMismatch) if `l` is not square or `held` not of its size.
    pub fn new(l: &CsrMatrix, held: &[bool]) -> Result<Self> {
        let n = l.nrows();
        check_len("operator columns (a square operator)", n, l.ncols())?;
        check_len("held mask (one per particle)", n, held.len())?;
        let mut index = vec![usize::MAX; n];
        let mut unknowns = Vec::new();
        for i in 0..n {
            if !held[i] {
                index[i] = unknowns.len();
                unknowns.push(i);
            }
        }
        let m = unknowns.len();
        let (mut ii_ptr, mut ii_col, mut ii_val) = (vec![0], Vec::new(), Vec::new());
        let (mut ib_ptr, mut ib_col, mut ib_val) = (vec![0], Vec::new(), Vec::new());
        for &i in &unknowns {
            let (cols, vals) = l.row(i);
            for (&j, &w) in cols.iter().zip(vals) {
                if held[j] {
                    ib_col.push(j);
                    ib_val.push(w);
                } else {
                    // Columns stay sorted: `index` is increasing on the unknowns.
                    ii_col.push(index[j]);
                    ii_val.push(w);
                }
            }
            ii_ptr.push(ii_col.len());
            ib_ptr.push(ib_col.len());
        }
        let ii = SparsityPattern::new(m, m, ii_ptr, ii_col).expect("rows stay sorted");
        let ib = SparsityPattern::new(m, n, ib_ptr, ib_col).expect("rows stay sorted");
        Ok(Self {
            interior: CsrMatrix::new(Arc::new(ii), ii_val),
            coupling: CsrMatrix::new(Arc::new(ib), ib_val),
            unknowns,
            held: held.to_vec(),
        })
    }

    /// Splits `l` at the boundary particles of `flags` (a Dirichlet condition on the whole
    /// boundary).
    ///
    /// # Errors
    /// As [`Dirichlet::new`].
    pub fn on_boundary<const D: usize>(l: &CsrMatrix, flags: &BoundaryFlags<D>) -> Result<Self> {
        Self::new(l, &flags.boundary_mask())
    }

    /// The same split of `s L`: both blocks multiplied by `s`.
    pub fn scaled(mut self, s: f64) -> Self {
        self.interior.values_mut().iter_mut().for_each(|v| *v *= s);
        self.coupling.values_mut().iter_mut().for_each(|v| *v *= s);
        self
    }

    /// The interior block `s L_II`, `n_I x n_I` in the order of [`Dirichlet::unknowns`].
    pub fn matrix(&self) -> &CsrMatrix {
        &self.interior
    }
    /// The interior block, taken.
    pub fn into_matrix(self) -> CsrMatrix {
        self.interior
    }
    /// The boundary block `s L_IB`, `n_I x n` (columns: particle indices; entries only in
    /// the held particles' columns).
    pub fn boundary_block(&self) -> &CsrMatrix {
        &self.coupling
    }
    /// The particle index of each unknown, increasing.
    pub fn unknowns(&self) -> &[usize] {
        &self.unknowns
    }
    /// The held mask.
    pub fn held(&self) -> &[bool] {
        &self.held
    }
    /// The number of particles.
    pub fn particles(&self) -> usize {
        self.held.len()
    }

    /// `s L_IB g_B`, one value per unknown: what the held values add to `(s L u)_I`. `g` has
    /// one value per particle; only the held ones are read.
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`](crate::MsphError::LengthMismatch) if `g` is not one per particle.
    pub fn coupling(&self, g: &[f64]) -> Result<Vec<f64>> {
        check_len(
            "held values g (one per particle)",
            self.particles(),
            g.len(),
        )?;
        Ok(self.coupling.mul_vec(g))
    }

    /// The right-hand side contribution `-s L_IB g_B` of the held values, one per unknown.
    ///
    /// # Errors
    /// As [`Dirichlet::coupling`].
    pub fn boundary_rhs(&self, g: &[f64]) -> Result<Vec<f64>> {
        let mut c = self.coupling(g)?;
        c.iter_mut().for_each(|v| *v = -*v);
        Ok(c)
    }

    /// The right-hand side `f_I - s L_IB g_B` of `s L_II u_I = ...` for the problem `s L u = f`
    /// on the unknowns and `u = g` on the held particles; `f` and `g` have one value per
    /// particle (`f` is read at the unknowns, `g` at the held ones).
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`](crate::MsphError::LengthMismatch) for `f` or `g` not one per particle.
    pub fn rhs(&self, f: &[f64], g: &[f64]) -> Result<Vec<f64>> {
        check_len(
            "right-hand side f (one per particle)",
            self.particles(),
            f.len(),
        )?;
        let c = self.coupling(g)?;
        Ok(self
            .unknowns
            .iter()
            .zip(&c)
            .map(|(&i, ci)| f[i] - ci)
            .collect())
    }

    /// The values of a per-particle field at the unknowns.
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`](crate::MsphError::LengthMismatch) if `full` is not one per particle.
    pub fn gather(&self, full: &[f64]) -> Result<Vec<f64>> {
        check_len("field (one per particle)", self.particles(), full.len())?;
        Ok(self.unknowns.iter().map(|&i| full[i]).collect())
    }

    /// The per-particle field with `x` at the unknowns and `g` at the held particles.
    ///
    /// # Errors
    /// [`MsphError::LengthMismatch`](crate::MsphError::LengthMismatch) if `x` is not one per unknown or `g` not one per
    /// particle.
    pub fn scatter(&self, x: &[f64], g: &[f64]) -> Result<Vec<f64>> {
        check_len("unknowns x (one per unknown)", self.unknowns.len(), x.len())?;
        check_len(
            "held values g (one per particle)",
            self.particles(),
            g.len(),
        )?;
        let mut u = g.to_vec();
        for (&i, &xi) in self.unknowns.iter().zip(x) {
            u[i] = xi;
        }
        Ok(u)
    }
}
