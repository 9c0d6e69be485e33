//! Event location shared by the integrators: the earliest sign change of the event functions
//! `g_k(t, y)` over a step, by the Illinois method (a safeguarded regula falsi) on the
//! integrator's dense output.

use super::OdeError;

/// A located root: `(index, t_right, g at t_right, rising)`.
pub(crate) type Root = (usize, f64, Vec<f64>, bool);

/// Evaluates all event functions at a time of the last step into the vector.
pub(crate) type EventEval<'a> = dyn FnMut(f64, &mut Vec<f64>) -> Result<(), OdeError> + 'a;

/// Finds the earliest sign change of `g` in `(t_g, tn]`, given `g_prev = g(t_g)` and
/// `g_new = g(tn)`; `eval(t, out)` evaluates all event functions at `t` from the dense output.
/// Each root is bracketed to `tol`; the right end of the bracket is returned.
pub(crate) fn locate_first_root(
    t_g: f64,
    g_prev: &[f64],
    tn: f64,
    g_new: &[f64],
    tol: f64,
    eval: &mut EventEval<'_>,
) -> Result<Option<Root>, OdeError> {
    let crossed = |gp: f64, gn: f64| (gp < 0.0 && gn >= 0.0) || (gp > 0.0 && gn <= 0.0);
    let mut best: Option<Root> = None;
    for k in 0..g_prev.len() {
        if !crossed(g_prev[k], g_new[k]) {
            continue;
        }
        let tmax = best.as_ref().map_or(tn, |b| b.1);
        let (mut ta, mut ga) = (t_g, g_prev[k]);
        let (mut tb, mut gb) = (tn, g_new[k]);
        let mut gbv = g_new.to_vec();
        let mut side = 0i32;
        let mut g = Vec::new();
        for _ in 0..200 {
            if tb - ta <= tol || gb == 0.0 {
                break;
            }
            let mut tc = tb - gb * (tb - ta) / (gb - ga);
            if !(tc > ta && tc < tb) {
                tc = 0.5 * (ta + tb);
            }
            // Keep away from the ends so the bracket shrinks.
            let margin = 0.5 * tol;
            tc = tc.clamp(ta + margin, tb - margin);
            eval(tc, &mut g)?;
            let gc = g[k];
            if crossed(ga, gc) {
                tb = tc;
                gb = gc;
                gbv.clone_from(&g);
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            } else {
                ta = tc;
                ga = gc;
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
            }
        }
        if tb <= tmax && best.as_ref().is_none_or(|b| tb < b.1) {
            best = Some((k, tb, gbv, g_prev[k] < 0.0));
        }
    }
    Ok(best)
}
