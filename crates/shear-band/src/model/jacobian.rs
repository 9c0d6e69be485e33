//! The analytic Jacobian of [`ShearBand`] on its pattern (module docs of [`super`],
//! "Jacobian"): the operators' weights and the particle-local couplings of [`LOCAL`](super::LOCAL) between
//! the fields that are unknowns.

use super::{ShearBand, PSI, S, THETA};
use crate::ShearBandError;

impl ShearBand {
    /// The analytic Jacobian `df/du` at `u`, values on [`Self::pattern`] in CSR order.
    ///
    /// # Errors
    /// As [`Self::rhs_into`].
    pub fn jacobian_values(&self, u: &[f64], values: &mut [f64]) -> Result<(), ShearBandError> {
        values.iter_mut().for_each(|x| *x = 0.0);
        let m = &self.material;
        let n = self.particles();
        let ds = self.ops.ds.matrix.values();
        for (k, &p) in self.pos_ds.iter().enumerate() {
            values[p] = ds[k] / m.rho;
        }
        // Pinned velocity rows are zero.
        for i in (0..n).filter(|&i| self.pinned[i]) {
            for k in self.ops.ds.matrix.pattern().row_range(i) {
                values[self.pos_ds[k]] = 0.0;
            }
        }
        for (&p, &w) in self.pos_dv.iter().zip(self.ops.dv.matrix.values()) {
            values[p] += m.mu * w;
        }
        if let Some(lap) = &self.ops.lap {
            for (&p, &w) in self.pos_lap.iter().zip(lap.matrix.values()) {
                values[p] += m.kappa * w;
            }
        }
        if let Some(d) = &self.ops.dissipation {
            let c = m.wave_speed();
            let qv = d.v.pattern();
            for i in (0..n).filter(|&i| !self.pinned[i]) {
                for k in qv.row_range(i) {
                    values[self.pos_qv[k]] += c * d.v.values()[k];
                }
            }
            for (&p, &w) in self.pos_qs.iter().zip(d.s.values()) {
                values[p] += c * w;
            }
        }
        if self.fields.has(THETA) {
            let nl = self.local.len();
            for i in 0..n {
                let all = self.local_jacobian(i, u)?;
                let pos = &self.pos_local[nl * i..nl * (i + 1)];
                for (&k, &p) in self.local.iter().zip(pos) {
                    values[p] += all[k];
                }
            }
        }
        if let Some(i) = self.held_theta {
            let r = self.pattern.row_range(self.fields.at(i, THETA));
            values[r].iter_mut().for_each(|x| *x = 0.0);
        }
        Ok(())
    }

    /// The local couplings of particle `i` at `u`, in the order of [`LOCAL`] (those with a
    /// field that is not an unknown are not used).
    fn local_jacobian(&self, i: usize, u: &[f64]) -> Result<[f64; 16], ShearBandError> {
        let m = &self.material;
        let f = self.flow(i, u)?;
        let s = u[self.fields.at(i, S)];
        let psi = self.fields.index(i, PSI).map_or(0.0, |k| u[k]);
        // d(s phi)/d(s, theta, psi)
        let w_s = f.phi + s * f.d_s;
        let w_t = s * f.d_theta;
        let w_p = s * f.d_psi;
        let hinv = 1.0 / f.hardening;
        let dh_over_h = m.n / (m.psi0 + psi);
        Ok([
            0.0,
            -m.mu * f.d_s,
            -m.mu * f.d_theta,
            -m.mu * f.d_psi,
            w_s,
            w_t,
            w_p,
            w_s * hinv,
            w_t * hinv,
            (w_p - s * f.phi * dh_over_h) * hinv,
            f.d_s,
            f.d_theta,
            f.d_psi,
            0.0,
            0.0,
            0.0,
        ])
    }
}
