//! Events as users expect: direction and terminal flags, a state change at an event continued
//! in the same integrator ([`Integrator::reset`]), and non-finite event values refused.

use msph::ode::{
    Advance, Bdf, BdfOptions, EventDirection, EventKind, Integrator, OdeError, OdeSystem, Radau,
    RadauOptions, RhsError, Tolerance,
};

const G: f64 = 9.81;
/// Coefficient of restitution.
const E: f64 = 0.8;
const H0: f64 = 10.0;

/// A falling ball: `h' = v`, `v' = -g`; event `g_0 = h`, terminal, of `direction`.
#[derive(Clone, Copy)]
struct Ball(EventDirection);

impl OdeSystem for Ball {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = y[1];
        f[1] = -G;
        Ok(())
    }
    fn num_events(&self) -> usize {
        1
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
    fn event_kind(&self, _index: usize) -> EventKind {
        EventKind::terminal(self.0)
    }
}

/// The exact impact times: `t_1 = sqrt(2 h0 / g)`, then flights of `2 v_k / g` with the
/// impact speed `v_k = E^k sqrt(2 g h0)`.
fn exact_impacts(n: usize) -> Vec<f64> {
    let v1 = (2.0 * G * H0).sqrt();
    let mut t = (2.0 * H0 / G).sqrt();
    let mut out = vec![t];
    for k in 1..n {
        t += 2.0 * v1 * E.powi(k as i32) / G;
        out.push(t);
    }
    out
}

/// Ten bounces in one integrator: at each terminal event the velocity is reversed and scaled
/// by `E`, the height set to 0, and the same integrator continues with `reset`.
fn bounce(integ: &mut dyn Integrator<System = Ball>, t_end: f64) -> Vec<(f64, bool)> {
    let mut impacts = Vec::new();
    loop {
        match integ.advance_to(t_end).unwrap() {
            Advance::Reached { .. } => return impacts,
            Advance::Event { t, y, rising, .. } => {
                impacts.push((t, rising));
                integ.reset(t, &[0.0, -E * y[1]]).unwrap();
            }
        }
    }
}

/// The motion is a parabola, which BDF (order >= 2) and Radau integrate exactly but for
/// round-off and the corrector's tolerance; impacts are located to ~4 uround |t| on the dense
/// output. Against the exact times, 1e-6 leaves a wide margin at rtol 1e-8 (measured: below
/// 1e-9). Each impact is reported once, falling, in both directions' settings: leaving the
/// ground at a restart is not an event.
#[test]
fn bouncing_ball_ten_bounces_in_one_integrator() {
    let exact = exact_impacts(10);
    let t_end = 0.5 * (exact[9] + exact[9] + 2.0 * (2.0 * G * H0).sqrt() * E.powi(10) / G);
    for direction in [EventDirection::Falling, EventDirection::Both] {
        let ball = Ball(direction);
        let atol = Tolerance::Scalar(1e-10);
        let bdf_opts = BdfOptions::default().rtol(1e-8).atol(atol.clone());
        let mut bdf = Bdf::new(ball, 0.0, &[H0, 0.0], bdf_opts).unwrap();
        let mut radau = Radau::new(
            ball,
            0.0,
            &[H0, 0.0],
            RadauOptions::with_tolerances(1e-8, atol),
        )
        .unwrap();
        for integ in [&mut bdf as &mut dyn Integrator<System = Ball>, &mut radau] {
            let impacts = bounce(integ, t_end);
            assert_eq!(
                impacts.len(),
                10,
                "{} ({direction:?}): impacts {impacts:?}",
                integ.method()
            );
            for (k, ((t, rising), te)) in impacts.iter().zip(&exact).enumerate() {
                assert!(!rising, "{}: impact {k} reported rising", integ.method());
                assert!(
                    (t - te).abs() <= 1e-6,
                    "{} ({direction:?}): impact {k} at {t}, exact {te}",
                    integ.method()
                );
            }
            let worst = impacts
                .iter()
                .zip(&exact)
                .map(|((t, _), te)| (t - te).abs())
                .fold(0.0, f64::max);
            eprintln!(
                "{} ({direction:?}): worst impact time error {worst:.1e}, {} steps",
                integ.method(),
                integ.stats().steps
            );
        }
    }
}

/// The oscillator `x'' = -x` with event `x`: rising zeros at `3π/2 + 2kπ`, falling at
/// `π/2 + 2kπ`. A recorded (non-terminal) rising event does not stop `advance_to`.
#[derive(Clone, Copy)]
struct Osc(EventKind);

impl OdeSystem for Osc {
    fn len(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = y[1];
        f[1] = -y[0];
        Ok(())
    }
    fn num_events(&self) -> usize {
        1
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
    fn event_kind(&self, _index: usize) -> EventKind {
        self.0
    }
}

/// Rising zeros of cos t in (0, 20): 3π/2, 3π/2 + 2π, 3π/2 + 4π, recorded without stopping;
/// at rtol 1e-10 each is within 1e-7 (the global error of the solution, ~1e-9, over |g'| = 1).
#[test]
fn recorded_rising_events_do_not_stop() {
    let pi = std::f64::consts::PI;
    let kind = EventKind::recorded(EventDirection::Rising);
    let opts = BdfOptions::default()
        .rtol(1e-10)
        .atol(Tolerance::Scalar(1e-12));
    let mut bdf = Bdf::new(Osc(kind), 0.0, &[1.0, 0.0], opts).unwrap();
    let ropts = RadauOptions::with_tolerances(1e-10, Tolerance::Scalar(1e-12));
    let mut radau = Radau::new(Osc(kind), 0.0, &[1.0, 0.0], ropts).unwrap();
    for integ in [&mut bdf as &mut dyn Integrator<System = Osc>, &mut radau] {
        let Advance::Reached { t, .. } = integ.advance_to(20.0).unwrap() else {
            panic!("{}: a recorded event stopped advance_to", integ.method())
        };
        assert_eq!(t, 20.0);
        let ev = integ.take_events();
        assert_eq!(ev.len(), 3, "{}: {ev:?}", integ.method());
        for (k, e) in ev.iter().enumerate() {
            let exact = 1.5 * pi + 2.0 * pi * k as f64;
            assert!(
                e.rising && (e.t - exact).abs() < 1e-7,
                "{}: {e:?}",
                integ.method()
            );
        }
        assert!(integ.take_events().is_empty());
    }
}

/// An event function that is NaN past `t = 1` is an error naming the function and a time
/// at or after 1, not a missed root.
#[derive(Clone, Copy)]
struct NanEvent;

impl OdeSystem for NanEvent {
    fn len(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = 1.0;
        Ok(())
    }
    fn num_events(&self) -> usize {
        2
    }
    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = 1.0;
        g[1] = if t > 1.0 { f64::NAN } else { y[0] - 2.0 };
    }
}

#[test]
fn nan_event_is_an_error_naming_it() {
    let mut bdf = Bdf::new(NanEvent, 0.0, &[0.0], BdfOptions::default()).unwrap();
    let mut radau = Radau::new(NanEvent, 0.0, &[0.0], RadauOptions::default()).unwrap();
    for integ in [
        &mut bdf as &mut dyn Integrator<System = NanEvent>,
        &mut radau,
    ] {
        let e = integ.advance_to(5.0).unwrap_err();
        let OdeError::NonFiniteEvent { index, t, value } = e else {
            panic!("{}: {e}", integ.method())
        };
        assert_eq!(index, 1);
        assert!(t > 1.0 && value.is_nan(), "t = {t}");
        assert!(e.to_string().contains("event function 1"));
    }
}
