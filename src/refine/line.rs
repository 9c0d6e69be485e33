//! Refinement of a sorted layout on a line by a graded spacing function.
//!
//! With `L_k = x_{k+1} - x_k` the old intervals and `r_k = max(min(t_k, t_{k+1}), s_min)` the
//! spacing asked for on interval `k` (the finer of its two particles' requests, never below
//! [`LineOptions::min_spacing`]), the graded request is
//! `r(y) = min_k (r_k + (g - 1) dist(y, I_k))` over the intervals that ask for less than
//! their length (`g` the [`LineOptions::grading`]), and the spacing function
//! `d(y) = min(d_old(y), r(y))`, `d_old` the old spacing interpolated linearly between the
//! particles (each particle's spacing the mean of its two intervals). Every maximal run of
//! intervals where `r < L` somewhere, widened by one interval at each end, is laid out anew:
//! its end particles are kept, and its `M = round(int dy / d)` intervals equidistribute
//! `int dy / d` (trapezoidal rule on 64 points an old interval). The spacing inside then
//! follows `d` to the factor `int / M`, within `1 +- 1 / (2 M)`; since `d` grows by at most
//! `g - 1` per unit length, neighbouring spacings differ by at most about `g` inside, and at the
//! kept ends `d = d_old` meets the old layout.

use crate::error::{MsphError, Result};

/// Options of [`refine_line`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineOptions {
    /// The largest ratio of neighbouring spacings the graded request allows, `g > 1`
    /// (default 1.1).
    pub grading: f64,
    /// The smallest spacing made (default 0: the request's own).
    pub min_spacing: f64,
}

impl Default for LineOptions {
    fn default() -> Self {
        Self {
            grading: 1.1,
            min_spacing: 0.0,
        }
    }
}

/// What [`refine_line`] made.
#[derive(Clone, Debug, PartialEq)]
pub struct LineRefinement {
    /// The new positions, sorted.
    pub positions: Vec<f64>,
    /// For each new particle, the old one it is (`None`: inserted).
    pub origin: Vec<Option<usize>>,
    /// The particles added (new minus old).
    pub added: usize,
    /// The stretches laid out anew, `(first, last)` old particle of each (both kept).
    pub stretches: Vec<(usize, usize)>,
}

/// The layout `x` (sorted, at least two particles) refined where the spacing `target[i]`
/// asked for at particle `i` is finer than the layout's (module docs). Where nothing asks,
/// the layout is returned as it is (`added = 0`).
///
/// # Errors
/// [`MsphError::LengthMismatch`] for a `target` of another length or fewer than two
/// particles; [`MsphError::BadParameter`] for unsorted or non-finite positions, a target that
/// is not positive, or a grading not above 1.
pub fn refine_line(x: &[f64], target: &[f64], opts: &LineOptions) -> Result<LineRefinement> {
    check(x, target, opts)?;
    let n = x.len();
    let slope = opts.grading - 1.0;
    let asked: Vec<(usize, f64)> = (0..n - 1)
        .map(|k| (k, target[k].min(target[k + 1]).max(opts.min_spacing)))
        .filter(|&(k, r)| r < x[k + 1] - x[k])
        .collect();
    if asked.is_empty() {
        return Ok(LineRefinement {
            positions: x.to_vec(),
            origin: (0..n).map(Some).collect(),
            added: 0,
            stretches: Vec::new(),
        });
    }
    let request = |y: f64| {
        asked
            .iter()
            .map(|&(k, r)| {
                let dist = (x[k] - y).max(y - x[k + 1]).max(0.0);
                r + slope * dist
            })
            .fold(f64::INFINITY, f64::min)
    };
    let node_spacing = |i: usize| match i {
        0 => x[1] - x[0],
        i if i == n - 1 => x[n - 1] - x[n - 2],
        i => 0.5 * (x[i + 1] - x[i - 1]),
    };
    // An interval is laid out anew where the graded request is finer than it somewhere (the
    // request is piecewise linear: its minimum over an interval is at an end or inside an
    // interval that asks).
    let active: Vec<bool> = (0..n - 1)
        .map(|k| {
            let len = x[k + 1] - x[k];
            let inside = asked.iter().any(|&(j, _)| j == k);
            inside || request(x[k]).min(request(x[k + 1])) < len
        })
        .collect();
    let mut stretches = Vec::new();
    let mut k = 0;
    while k < n - 1 {
        if !active[k] {
            k += 1;
            continue;
        }
        let start = k;
        while k < n - 1 && active[k] {
            k += 1;
        }
        stretches.push((start.saturating_sub(1), (k + 1).min(n - 1)));
    }
    // Merge stretches that touch after widening.
    let mut merged: Vec<(usize, usize)> = Vec::new();
    for s in stretches {
        match merged.last_mut() {
            Some(last) if s.0 <= last.1 => last.1 = last.1.max(s.1),
            _ => merged.push(s),
        }
    }
    let mut positions = Vec::with_capacity(n);
    let mut origin = Vec::with_capacity(n);
    let mut next = 0;
    for &(a, b) in &merged {
        for i in next..a {
            positions.push(x[i]);
            origin.push(Some(i));
        }
        let spacing = |y: f64| {
            // d_old interpolated between the particles of the interval holding y.
            let j = x[a..=b].partition_point(|&p| p <= y).clamp(1, b - a) + a - 1;
            let w = ((y - x[j]) / (x[j + 1] - x[j])).clamp(0.0, 1.0);
            let old = (1.0 - w) * node_spacing(j) + w * node_spacing(j + 1);
            old.min(request(y))
        };
        let inner = lay_out(&x[a..=b], &spacing);
        positions.push(x[a]);
        origin.push(Some(a));
        for y in inner {
            positions.push(y);
            origin.push(None);
        }
        next = b;
    }
    for i in next..n {
        positions.push(x[i]);
        origin.push(Some(i));
    }
    Ok(LineRefinement {
        added: positions.len() - n,
        positions,
        origin,
        stretches: merged,
    })
}

/// The interior points of the stretch `x[0] .. x[last]` equidistributing `int dy / d(y)`.
fn lay_out(x: &[f64], d: &dyn Fn(f64) -> f64) -> Vec<f64> {
    const SUB: usize = 64;
    let mut ys = vec![x[0]];
    for w in x.windows(2) {
        for s in 1..=SUB {
            ys.push(w[0] + (w[1] - w[0]) * s as f64 / SUB as f64);
        }
    }
    let mut cum = vec![0.0];
    for w in ys.windows(2) {
        let c = cum.last().expect("starts at zero")
            + 0.5 * (w[1] - w[0]) * (1.0 / d(w[0]) + 1.0 / d(w[1]));
        cum.push(c);
    }
    let total = *cum.last().expect("at least one sample");
    let m = total.round().max(1.0) as usize;
    (1..m)
        .map(|j| {
            let c = total * j as f64 / m as f64;
            let k = cum.partition_point(|&v| v < c).clamp(1, cum.len() - 1);
            let w = (c - cum[k - 1]) / (cum[k] - cum[k - 1]);
            ys[k - 1] + w * (ys[k] - ys[k - 1])
        })
        .collect()
}

fn check(x: &[f64], target: &[f64], opts: &LineOptions) -> Result<()> {
    if x.len() < 2 {
        return Err(MsphError::LengthMismatch {
            what: "refine_line: positions (at least two)",
            expected: 2,
            found: x.len(),
        });
    }
    if target.len() != x.len() {
        return Err(MsphError::LengthMismatch {
            what: "refine_line: target spacings (one per particle)",
            expected: x.len(),
            found: target.len(),
        });
    }
    if let Some(i) = (0..x.len()).find(|&i| !x[i].is_finite() || (i > 0 && x[i] <= x[i - 1])) {
        return Err(MsphError::BadParameter {
            name: "refine_line: positions (finite and strictly increasing)",
            value: x[i],
            why: "each position must be finite and above the one before it",
        });
    }
    if let Some(&t) = target.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(MsphError::BadParameter {
            name: "refine_line: target spacing",
            value: t,
            why: "must be positive and finite (use a large value where nothing is asked)",
        });
    }
    if !(opts.grading.is_finite() && opts.grading > 1.0) {
        return Err(MsphError::BadParameter {
            name: "refine_line: grading",
            value: opts.grading,
            why: "the largest ratio of neighbouring spacings must be finite and above 1",
        });
    }
    if !(opts.min_spacing.is_finite() && opts.min_spacing >= 0.0) {
        return Err(MsphError::BadParameter {
            name: "refine_line: min_spacing",
            value: opts.min_spacing,
            why: "must be zero or positive, and finite",
        });
    }
    Ok(())
}
