//! The heat equation `y' = kappa L_II y` of `examples/heat_plate.rs` and its exact solutions.

use msph::ode::{OdeSystem, RhsError};
use msph::sparse::{CsrMatrix, SparsityPattern};
use std::f64::consts::PI;

/// `y' = A y` with `A = kappa L_II`, and its constant Jacobian.
pub struct Heat {
    a: CsrMatrix,
}

impl Heat {
    /// The system with the matrix `A`.
    pub fn new(a: CsrMatrix) -> Self {
        Self { a }
    }
}

impl OdeSystem for Heat {
    fn len(&self) -> usize {
        self.a.nrows()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        self.a.mul_vec_into(y, dydt);
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        Some(self.a.pattern().clone())
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], values: &mut [f64]) -> Result<bool, RhsError> {
        values.copy_from_slice(self.a.values());
        Ok(true)
    }
}

/// The exact temperature.
pub fn exact(initial: &str, x: &[f64; 2], kt: f64) -> f64 {
    match initial {
        "sine" => (-2.0 * PI * PI * kt).exp() * (PI * x[0]).sin() * (PI * x[1]).sin(),
        _ => {
            let mut s = 0.0;
            let mut m = 1;
            loop {
                let mut n = 1;
                let mut any = false;
                loop {
                    let c = 16.0 / (PI * PI * (m * n) as f64)
                        * (-((m * m + n * n) as f64) * PI * PI * kt).exp();
                    if c < 1e-17 {
                        break;
                    }
                    any = true;
                    s += c * (m as f64 * PI * x[0]).sin() * (n as f64 * PI * x[1]).sin();
                    n += 2;
                }
                if !any {
                    break;
                }
                m += 2;
            }
            s
        }
    }
}
