//! Radau's static condensation of local unknowns (`RadauOptions::condense_max_entries`): a
//! chain of cells, each with a damped wave pair `(u, p)` coupled to its neighbours and two internal
//! variables `(a, b)` that only its own cell sees (a stiff relaxation `a' = -k (a - u^2)` that
//! feeds back into `p`, and an accumulator `b' = a p`), so `a` and `b` are eliminated. The
//! condensed and the full Newton solves are the same solve up to round-off, so both runs take
//! the same steps and agree to a few hundred ulps of the solution.

use msph::ode::{Advance, LinearSolverKind, OdeSystem, Radau, RadauOptions, RhsError, Tolerance};
use msph::sparse::SparsityPattern;

struct Cells {
    n: usize,
    k: f64,
}

impl OdeSystem for Cells {
    fn len(&self) -> usize {
        4 * self.n
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        let n = self.n;
        let c = 50.0 * n as f64;
        for i in 0..n {
            let (u, p, a) = (y[4 * i], y[4 * i + 1], y[4 * i + 2]);
            let at =
                |j: Option<usize>, q: usize| j.filter(|&j| j < n).map_or(0.0, |j| y[4 * j + q]);
            let (l, r) = (i.checked_sub(1), Some(i + 1));
            let lap = |q: usize| at(l, q) - 2.0 * y[4 * i + q] + at(r, q);
            f[4 * i] = c * (p - at(l, 1)) + c * lap(0);
            f[4 * i + 1] = c * (at(r, 0) - u) + c * lap(1) - a;
            f[4 * i + 2] = -self.k * (a - u * u);
            f[4 * i + 3] = a * p;
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        let n = self.n;
        let rows = (0..4 * n).map(|r| {
            let (i, q) = (r / 4, r % 4);
            let mut cols = match q {
                0 => vec![4 * i, 4 * i + 1],
                1 => vec![4 * i, 4 * i + 1, 4 * i + 2],
                2 => vec![4 * i, 4 * i + 2],
                _ => vec![4 * i + 1, 4 * i + 2],
            };
            if q < 2 {
                // The neighbours' u and p (the wave pair and the diffusion).
                for j in [i.wrapping_sub(1), i + 1].into_iter().filter(|&j| j < n) {
                    cols.extend([4 * j, 4 * j + 1]);
                }
            }
            cols.sort_unstable();
            cols
        });
        SparsityPattern::from_rows(4 * n, rows)
    }
}

fn run(condense: usize, solver: LinearSolverKind) -> (Vec<f64>, usize, usize) {
    let n = 60;
    let mut y0 = vec![0.0; 4 * n];
    for i in 0..n {
        let x = (i as f64 + 0.5) / n as f64;
        y0[4 * i] = (-40.0 * (x - 0.5) * (x - 0.5)).exp();
    }
    let mut o = RadauOptions::with_tolerances(1e-7, Tolerance::Scalar(1e-9));
    o.condense_max_entries = condense;
    o.common.linear_solver = solver;
    let mut r = Radau::new(Cells { n, k: 1e6 }, 0.0, &y0, o).unwrap();
    let Advance::Reached { y, .. } = r.advance_to(0.05).unwrap() else {
        unreachable!("no events")
    };
    (y, r.stats().steps, r.condensed_unknowns())
}

#[test]
fn condensed_newton_solves_are_the_full_ones() {
    for solver in [LinearSolverKind::Auto, LinearSolverKind::SparseLu] {
        let (full, steps_full, none) = run(0, solver);
        let (cond, steps_cond, eliminated) = run(3, solver);
        assert_eq!(none, 0);
        // a and b of every cell: their rows and columns hold at most 3 entries; u and p are
        // coupled to the neighbours (at least 4).
        assert_eq!(eliminated, 2 * 60, "{solver:?}");
        assert_eq!(steps_full, steps_cond, "{solver:?}");
        let scale = full.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = full
            .iter()
            .zip(&cond)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        // Round-off of two orderings of the same eliminations, amplified by the iteration over
        // a few hundred steps (not the tolerance: the steps are the same).
        assert!(diff <= 1e-10 * scale, "{solver:?}: {diff:e} of {scale:e}");
    }
}
