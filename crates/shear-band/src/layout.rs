//! Particle layouts on `[0, 1]`: the graded layouts of Eq. 3.25 and user layouts.
//!
//! Eq. 3.25 gives spacings `Delta y_I`: a fine constant spacing for `I <= I1`, a geometric
//! growth `Delta y_I = 1.05 Delta y_{I-1}` for `I1 < I < I2`, and a coarse constant spacing for
//! `I2 <= I <= N`. Our reading: `y_1 = 0` and `y_I = y_{I-1} + Delta y_I` for `I = 2..N`
//! (`Delta y_1` is unused). Summed as printed this ends past `y = 1` by 0.00037 (198), 0.00083
//! (267), 0.00086 (354) and 0.00171 (442): the last particle belongs at `y = 1`. We close the layout at `y = 1` by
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

/// A layout of `n` points that refines (or coarsens) `base` while keeping its grading smooth:
/// the spacing is taken as a function of a continuous particle index `xi` in `[0, N - 1]`
/// (`N = base.len()`), `ln Delta(xi)` interpolated linearly between the midpoints of `base`'s
/// intervals (constant beyond the first and last midpoint), and the `n` points are placed at
/// `y(xi_k) = int_0^xi_k Delta`, `xi_k = k (N - 1) / (n - 1)`, scaled so that the last is at
/// `y = 1`. On a part of `base` where the spacing grows by the ratio `r` per particle, the
/// refined layout's grows by `r^((N - 1) / (n - 1))`: `n ~ 2 N` halves the spacings and takes
/// the square root of the ratios.
///
/// The ratio matters as much as the spacing. Subdividing every interval into `k` equal parts
/// halves the spacings too but keeps the jumps of the ratio 1.05 of Eq. 3.25 at every `k`-th
/// particle, and the adjoint-consistent velocity derivative
/// ([`super::model::ElasticPair::AdjointConsistent`]) has a consistency error of the order of
/// `r - 1` at such jumps, whatever the spacing: with subdivided layouts (883 and 1765 points)
/// `t_ASB` moved away from the converged value instead of towards it (60.106 and 60.255 us
/// against 60.393 at 442), with these refined layouts it converges (1000 points: 60.407, 2000:
/// 60.411).
///
/// # Errors
/// A `base` that [`validate`] refuses; `n < 3`.
pub fn refined(base: &[f64], n: usize) -> Result<Vec<f64>, ShearBandError> {
    validate(base)?;
    if n < 3 {
        return Err(ShearBandError::BadLayout {
            particle: n,
            why: format!("{n} particles; at least 3 are needed"),
        });
    }
    let m = base.len() - 1;
    let ln_d: Vec<f64> = base.windows(2).map(|w| (w[1] - w[0]).ln()).collect();
    // Integral of Delta from the continuous index a to b (a <= b): ln Delta is linear between
    // the interval midpoints k + 1/2 and constant outside [1/2, m - 1/2], so the integral is
    // exact piece by piece.
    let piece = |a: f64, b: f64| -> f64 {
        // Breakpoints inside (a, b).
        let mut x = a;
        let mut sum = 0.0;
        while x < b {
            let next_mid = ((x - 0.5).floor() + 1.0) + 0.5;
            let x1 = next_mid.min(b);
            let ln_at = |xi: f64| -> f64 {
                let p = (xi - 0.5).clamp(0.0, (m - 1) as f64);
                let k = (p.floor() as usize).min(m.saturating_sub(2));
                let w = p - k as f64;
                if m == 1 {
                    ln_d[0]
                } else {
                    (1.0 - w) * ln_d[k] + w * ln_d[k + 1]
                }
            };
            let (l0, l1) = (ln_at(x), ln_at(x1));
            let slope = (l1 - l0) / (x1 - x);
            sum += if slope.abs() < 1e-12 {
                0.5 * (l0.exp() + l1.exp()) * (x1 - x)
            } else {
                (l1.exp() - l0.exp()) / slope
            };
            x = x1;
        }
        sum
    };
    let step = m as f64 / (n - 1) as f64;
    let mut y = Vec::with_capacity(n);
    y.push(0.0);
    let mut acc = 0.0;
    for k in 1..n {
        acc += piece((k - 1) as f64 * step, k as f64 * step);
        y.push(acc);
    }
    let total = acc;
    for v in y.iter_mut() {
        *v /= total;
    }
    y[n - 1] = 1.0;
    validate(&y)?;
    Ok(y)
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

    /// The overshoots of the layouts summed as printed (0.0004 to 0.0017), to the printed digits.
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

    /// Refining the 442 layout to 883 points (twice the intervals) halves the fine and coarse
    /// spacings to 0.1 % (the closing at y = 1 rescales) and takes the square root of the
    /// growth ratio 1.05; refining to its own size returns it to round-off (the exact piecewise
    /// integral of the interpolated spacing reproduces every interval where the ratio is
    /// constant, and the two ratio corners move the points by a fraction of a spacing).
    #[test]
    fn refinement_keeps_the_grading() {
        let y = paper_layout(442).unwrap();
        let z = refined(&y, 883).unwrap();
        assert_eq!(z.len(), 883);
        let d = |v: &[f64], i: usize| v[i + 1] - v[i];
        assert!((d(&z, 10) / (0.5 * d(&y, 10)) - 1.0).abs() < 1e-3);
        assert!((d(&z, 870) / (0.5 * d(&y, 435)) - 1.0).abs() < 1e-3);
        let ratio = d(&z, 400) / d(&z, 399);
        assert!((ratio - 1.05f64.sqrt()).abs() < 1e-9, "{ratio}");
        let max_ratio = (1..z.len() - 1)
            .map(|i| d(&z, i) / d(&z, i - 1))
            .fold(0.0, f64::max);
        assert!(max_ratio < 1.0247, "{max_ratio}");
        let same = refined(&y, 442).unwrap();
        let worst = y
            .iter()
            .zip(&same)
            .enumerate()
            .map(|(i, (a, b))| (a - b).abs() / d(&y, i.min(440)))
            .fold(0.0, f64::max);
        assert!(worst < 0.1, "{worst}");
        assert!(refined(&y, 2).is_err());
        assert!(refined(&[0.0, 0.5, 0.4, 1.0], 10).is_err());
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
