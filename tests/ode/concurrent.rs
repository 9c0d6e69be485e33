//! Radau's two Newton systems factorised and solved concurrently
//! (`RadauOptions::concurrent_min_unknowns`) compute exactly what the sequential order
//! computes: a damped wave chain of 900 unknowns with couplings reaching 16 cells (bandwidths
//! about 50, wide enough that a factorisation pair takes more than the 1 ms from which Radau
//! tries the concurrent way) integrated both ways gives the same steps and the same solution
//! bit for bit, with and without the condensation of its local unknowns.

use msph::ode::{Advance, OdeSystem, Radau, RadauOptions, RhsError, Tolerance};
use msph::sparse::SparsityPattern;

/// Cells `i` with a wave pair `(u, p)` coupled to the cells within `reach`, and a local
/// relaxation `a' = -k (a - u)` feeding back into `p`.
struct Chain {
    n: usize,
    reach: usize,
}

impl Chain {
    fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        i.saturating_sub(self.reach)..(i + self.reach + 1).min(self.n)
    }
}

impl OdeSystem for Chain {
    fn len(&self) -> usize {
        3 * self.n
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        for i in 0..self.n {
            let (mut du, mut dp) = (0.0, 0.0);
            for j in self.neighbours(i) {
                let w = (j as f64 - i as f64) / (1.0 + (j as f64 - i as f64).abs());
                du += 40.0 * w * y[3 * j + 1] - 0.5 * y[3 * j];
                dp += 40.0 * w * y[3 * j];
            }
            f[3 * i] = du;
            f[3 * i + 1] = dp - y[3 * i + 2];
            f[3 * i + 2] = -1e3 * (y[3 * i + 2] - y[3 * i] * y[3 * i]);
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<SparsityPattern> {
        let rows = (0..3 * self.n).map(|r| {
            let (i, q) = (r / 3, r % 3);
            let mut cols: Vec<usize> = match q {
                2 => vec![3 * i, 3 * i + 2],
                _ => self
                    .neighbours(i)
                    .flat_map(|j| [3 * j, 3 * j + 1])
                    .collect(),
            };
            if q == 1 {
                cols.push(3 * i + 2);
            }
            cols.sort_unstable();
            cols
        });
        SparsityPattern::from_rows(3 * self.n, rows)
    }
}

fn run(concurrent: bool, condense: usize) -> (Vec<f64>, usize, usize, [usize; 2]) {
    let sys = Chain { n: 300, reach: 16 };
    let y0: Vec<f64> = (0..3 * sys.n)
        .map(|k| ((k / 3) as f64 * 0.05).sin() * if k % 3 == 2 { 0.0 } else { 1.0 })
        .collect();
    let mut opts = RadauOptions::with_tolerances(1e-6, Tolerance::Scalar(1e-6));
    opts.condense_max_entries = condense;
    opts.concurrent_min_unknowns = if concurrent { 0 } else { usize::MAX };
    let mut radau = Radau::new(sys, 0.0, &y0, opts).unwrap();
    let Advance::Reached { y, .. } = radau.advance_to(0.05).unwrap() else {
        panic!("no events")
    };
    let s = radau.stats();
    (
        y,
        s.steps,
        s.newton_iters,
        radau.concurrency().factorisations,
    )
}

#[test]
fn concurrent_newton_systems_compute_the_same_bits() {
    for condense in [0, 2] {
        let (ys, steps, newton, f_seq) = run(false, condense);
        let (yc, steps_c, newton_c, f_conc) = run(true, condense);
        assert_eq!(f_seq[1], 0, "concurrency off means none");
        eprintln!("factorisations sequential / concurrent: {f_conc:?}");
        if rayon::current_num_threads() > 1 {
            assert!(
                f_conc[1] >= 1,
                "the concurrent way is tried at least once: {f_conc:?}"
            );
        }
        assert_eq!((steps, newton), (steps_c, newton_c));
        assert!(steps > 10, "a real integration: {steps} steps");
        let same = ys.iter().zip(&yc).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "condense {condense}: solutions differ");
    }
}
