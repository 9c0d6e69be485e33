//! Particle layouts on `[0, 1]`: the graded layouts of Eq. 3.25 and user layouts.
//!
//! Eq. 3.25 gives spacings `Delta y_I`: a fine constant spacing for `I <= I1`, a geometric
//! growth `Delta y_I = 1.05 Delta y_{I-1}` for `I1 < I < I2`, and a coarse constant spacing for
//! `I2 <= I <= N`. Our reading: `y_1 = 0` and `y_I = y_{I-1} + Delta y_I` for `I = 2..N`
//! (`Delta y_1` is unused). Summed as printed this ends past `y = 1` by 0.00037 (198), 0.00083
//! (267), 0.00086 (354) and 0.00171 (442), as NOTES says. We close the layout at `y = 1` by
//! shrinking the coarse spacings (`I2 <= I <= N`) uniformly, so that `y_N = 1` exactly; the fine
//! and graded parts, where the band forms, are as printed. The coarse spacing shrinks by 0.2 %
//! at most (442 particles).

use super::ShearBandError;

/// The parameters of one graded layout of Eq. 3.25.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradedLayout {
    /// Number of particles `N`.
    pub particles: usize,
    /// The fine spacing, for `I <= fine_until`.
    pub fine: f64,
    /// `I1`: the last index (1-based) of the fine spacing.
    pub fine_until: usize,
    /// The growth ratio for `I1 < I < I2` (1.05).
    pub ratio: f64,
    /// `I2`: the first index (1-based) of the coarse spacing.
    pub coarse_from: usize,
    /// The coarse spacing, for `I >= I2` (before closing at `y = 1`).
    pub coarse: f64,
}

impl GradedLayout {
    /// The four layouts of Eq. 3.25, for 198, 267, 354 and 442 particles.
    ///
    /// # Errors
    /// [`ShearBandError::BadParameter`] for another number of particles.
    pub fn paper(particles: usize) -> Result<Self, ShearBandError> {
        let (fine, fine_until, coarse_from, coarse) = match particles {
            198 => (6.0e-5, 50, 170, 2.0e-2),
            267 => (4.0e-5, 75, 190, 1.0e-2),
            354 => (3.0e-5, 100, 210, 6.0e-3),
            442 => (2.0e-5, 150, 264, 5.0e-3),
            _ => {
                return Err(ShearBandError::BadParameter {
                    name: "particles",
                    value: particles as f64,
                    why: "Eq. 3.25 gives layouts for 198, 267, 354 and 442 particles only",
                })
            }
        };
        Ok(Self {
            particles,
            fine,
            fine_until,
            ratio: 1.05,
            coarse_from,
            coarse,
        })
    }

    /// The spacings `Delta y_I`, `I = 1..N`, as printed (index 0 is `Delta y_1`).
    pub fn spacings(&self) -> Vec<f64> {
        let mut d = Vec::with_capacity(self.particles);
        for i in 1..=self.particles {
            let di = if i <= self.fine_until {
                self.fine
            } else if i < self.coarse_from {
                self.ratio * d[i - 2]
            } else {
                self.coarse
            };
            d.push(di);
        }
        d
    }

    /// How far the layout summed as printed ends past `y = 1`.
    pub fn overshoot(&self) -> f64 {
        self.spacings()[1..].iter().sum::<f64>() - 1.0
    }

    /// The positions, closed at `y = 1` (module docs).
    ///
    /// # Errors
    /// [`ShearBandError::BadLayout`] if the indices are inconsistent or the fine and graded
    /// parts alone reach `y = 1`.
    pub fn positions(&self) -> Result<Vec<f64>, ShearBandError> {
        let n = self.particles;
        if !(2 <= self.fine_until && self.fine_until < self.coarse_from && self.coarse_from <= n) {
            return Err(ShearBandError::BadLayout {
                particle: self.coarse_from,
                why: "need 2 <= I1 < I2 <= N".into(),
            });
        }
        let d = self.spacings();
        let mut y = Vec::with_capacity(n);
        y.push(0.0);
        for &di in &d[1..self.coarse_from - 1] {
            y.push(y.last().copied().unwrap_or(0.0) + di);
        }
        let y_graded = *y.last().unwrap_or(&0.0);
        let n_coarse = n + 1 - self.coarse_from;
        if y_graded >= 1.0 {
            return Err(ShearBandError::BadLayout {
                particle: y.len() - 1,
                why: format!("the fine and graded parts end at y = {y_graded} >= 1"),
            });
        }
        let dc = (1.0 - y_graded) / n_coarse as f64;
        for k in 1..=n_coarse {
            y.push(if k == n_coarse {
                1.0
            } else {
                y_graded + k as f64 * dc
            });
        }
        validate(&y)?;
        Ok(y)
    }
}

/// The paper's layout with `particles` particles (198, 267, 354 or 442), closed at `y = 1`.
///
/// # Errors
/// As [`GradedLayout::paper`].
pub fn paper_layout(particles: usize) -> Result<Vec<f64>, ShearBandError> {
    GradedLayout::paper(particles)?.positions()
}

/// Checks a user layout: at least 3 particles, finite, strictly increasing, the first at
/// `y = 0` and the last at `y = 1` (the symmetry plane and the loaded face, Eq. 3.21).
///
/// # Errors
/// [`ShearBandError::BadLayout`] naming the first offending particle.
pub fn validate(y: &[f64]) -> Result<(), ShearBandError> {
    if y.len() < 3 {
        return Err(ShearBandError::BadLayout {
            particle: y.len(),
            why: format!("{} particles; at least 3 are needed", y.len()),
        });
    }
    for (i, &yi) in y.iter().enumerate() {
        if !yi.is_finite() {
            return Err(ShearBandError::BadLayout {
                particle: i,
                why: format!("y = {yi} is not finite"),
            });
        }
        if i > 0 && yi <= y[i - 1] {
            return Err(ShearBandError::BadLayout {
                particle: i,
                why: format!("y = {yi} does not exceed the previous {}", y[i - 1]),
            });
        }
    }
    if y[0] != 0.0 {
        return Err(ShearBandError::BadLayout {
            particle: 0,
            why: format!("the first particle is at y = {}, not 0", y[0]),
        });
    }
    let last = y.len() - 1;
    if y[last] != 1.0 {
        return Err(ShearBandError::BadLayout {
            particle: last,
            why: format!("the last particle is at y = {}, not 1", y[last]),
        });
    }
    Ok(())
}

/// `n` equally spaced particles on `[0, 1]`.
///
/// # Errors
/// [`ShearBandError::BadLayout`] for `n < 3`.
pub fn uniform(n: usize) -> Result<Vec<f64>, ShearBandError> {
    if n < 3 {
        return Err(ShearBandError::BadLayout {
            particle: n,
            why: format!("{n} particles; at least 3 are needed"),
        });
    }
    let mut y: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    y[n - 1] = 1.0;
    Ok(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The overshoots NOTES quotes (0.0004 to 0.0017), to the printed digits.
    #[test]
    fn paper_layouts_close_at_one() {
        for (n, over) in [
            (198, 0.00037),
            (267, 0.00083),
            (354, 0.00086),
            (442, 0.00171),
        ] {
            let g = GradedLayout::paper(n).unwrap();
            assert!(
                (g.overshoot() - over).abs() < 5e-6,
                "{n}: {}",
                g.overshoot()
            );
            let y = g.positions().unwrap();
            assert_eq!(y.len(), n);
            assert_eq!(y[0], 0.0);
            assert_eq!(y[n - 1], 1.0);
            // The fine part is as printed.
            assert!((y[10] - 10.0 * g.fine).abs() < 1e-15);
        }
        assert!(GradedLayout::paper(100).is_err());
    }

    #[test]
    fn bad_layouts_are_named() {
        assert!(matches!(
            validate(&[0.0, 0.5, 0.5, 1.0]),
            Err(ShearBandError::BadLayout { particle: 2, .. })
        ));
        assert!(matches!(
            validate(&[0.0, 0.5, 0.9]),
            Err(ShearBandError::BadLayout { particle: 2, .. })
        ));
        assert!(validate(&[0.0, 1.0]).is_err());
    }
}
