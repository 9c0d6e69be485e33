//! Event location shared by the integrators: the earliest sign change of the event functions
//! `g_k(t, y)` over a step, by the Illinois method (a safeguarded regula falsi) on the
//! integrator's dense output.

use super::OdeError;

/// Which sign changes of an event function are events ([`EventKind::direction`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EventDirection {
    /// Both (the default).
    #[default]
    Both,
    /// From negative to non-negative only.
    Rising,
    /// From positive to non-positive only.
    Falling,
}

/// How the integrators treat one event function ([`OdeSystem::event_kind`](super::OdeSystem::event_kind)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventKind {
    /// The sign changes that count (default both).
    pub direction: EventDirection,
    /// Whether `advance_to` stops at the event and returns
    /// [`Advance::Event`](super::Advance::Event) (default `true`). A non-terminal event is
    /// recorded ([`EventRecord`], taken with `take_events`) and the integration goes on to the
    /// output time.
    pub terminal: bool,
}

impl Default for EventKind {
    fn default() -> Self {
        Self {
            direction: EventDirection::Both,
            terminal: true,
        }
    }
}

impl EventKind {
    /// A terminal event of this direction.
    pub fn terminal(direction: EventDirection) -> Self {
        Self {
            direction,
            terminal: true,
        }
    }
    /// A non-terminal (recorded) event of this direction.
    pub fn recorded(direction: EventDirection) -> Self {
        Self {
            direction,
            terminal: false,
        }
    }
    /// Whether the change from `gp` to `gn` is an event of this kind.
    fn counts(self, gp: f64, gn: f64) -> bool {
        let rising = gp < 0.0 && gn >= 0.0;
        let falling = gp > 0.0 && gn <= 0.0;
        match self.direction {
            EventDirection::Both => rising || falling,
            EventDirection::Rising => rising,
            EventDirection::Falling => falling,
        }
    }
}

/// A non-terminal event passed by `advance_to` (see [`EventKind::terminal`]).
#[derive(Clone, Debug, PartialEq)]
pub struct EventRecord {
    /// Index of the event function.
    pub index: usize,
    /// Location of the root.
    pub t: f64,
    /// The solution at `t` (dense output).
    pub y: Vec<f64>,
    /// `true` if `g` went from negative to positive.
    pub rising: bool,
}

/// The event functions' kinds and what the search keeps outside the integrator's state: the
/// recorded non-terminal events, the last terminal one, and the function masked at a restart.
#[derive(Clone, Debug, Default)]
pub(crate) struct EventBook {
    /// [`EventKind`] of each function.
    pub kinds: Vec<EventKind>,
    /// Non-terminal events passed and not yet taken.
    pub log: Vec<EventRecord>,
    /// The last terminal event returned: `(index, t)`.
    pub last: Option<(usize, f64)>,
    /// The function whose reference value is set to 0 when the events are next initialised:
    /// the one on whose root the integration was restarted, so that leaving its root is not
    /// taken for a new sign change.
    pub mask: Option<usize>,
}

impl EventBook {
    /// The kinds of `system`'s event functions.
    pub fn new(system: &(impl super::OdeSystem + ?Sized)) -> Self {
        Self {
            kinds: (0..system.num_events())
                .map(|k| system.event_kind(k))
                .collect(),
            ..Self::default()
        }
    }

    /// Whether event `index` stops `advance_to`.
    pub fn is_terminal(&self, index: usize) -> bool {
        self.kinds.get(index).is_none_or(|k| k.terminal)
    }

    /// Before a restart at `t`: mask the last terminal event if it was at `t`.
    pub fn restart_at(&mut self, t: f64) {
        self.mask = self.last.filter(|&(_, te)| te == t).map(|(k, _)| k);
        self.last = None;
    }

    /// Applies the mask to freshly initialised reference values.
    pub fn apply_mask(&mut self, g: &mut [f64]) {
        if let Some(k) = self.mask.take()
            && k < g.len()
        {
            g[k] = 0.0;
        }
    }
}

/// Refuses non-finite event values at `t`: [`OdeError::NonFiniteEvent`] naming the first.
pub(crate) fn check_finite(g: &[f64], t: f64) -> Result<(), OdeError> {
    match g.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(OdeError::NonFiniteEvent {
            index,
            t,
            value: g[index],
        }),
        None => Ok(()),
    }
}

/// A located root: `(index, t_right, g at t_right, rising)`.
pub(crate) type Root = (usize, f64, Vec<f64>, bool);

/// Evaluates all event functions at a time of the last step into the vector.
pub(crate) type EventEval<'a> = dyn FnMut(f64, &mut Vec<f64>) -> Result<(), OdeError> + 'a;

/// Finds the earliest sign change of `g` in `(t_g, tn]` that is an event of its `kinds[k]`
/// (all directions where `kinds` is shorter), given `g_prev = g(t_g)` and `g_new = g(tn)`;
/// `eval(t, out)` evaluates all event functions at `t` from the dense output. Each root is
/// bracketed to `tol`; the right end of the bracket is returned. A `g_prev[k]` of exactly 0
/// (a function masked at a restart on its root) does not count.
pub(crate) fn locate_first_root(
    t_g: f64,
    g_prev: &[f64],
    tn: f64,
    g_new: &[f64],
    tol: f64,
    kinds: &[EventKind],
    eval: &mut EventEval<'_>,
) -> Result<Option<Root>, OdeError> {
    let crossed = |gp: f64, gn: f64| (gp < 0.0 && gn >= 0.0) || (gp > 0.0 && gn <= 0.0);
    let mut best: Option<Root> = None;
    for k in 0..g_prev.len() {
        let kind = kinds.get(k).copied().unwrap_or_default();
        if !kind.counts(g_prev[k], g_new[k]) {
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
