//! Which keys a scene's choices read: a key (or option) that the chosen scheme, integrator,
//! layout or perturbation does not read is refused ([`SceneError::NotRead`]), naming the key
//! that applies, instead of leaving the run unchanged without a word.
//!
//! | key (option) | read by | otherwise |
//! |---|---|---|
//! | `numerics.h_factor` (`--h-factor`) | the collocated and dissipative schemes | the staggered scheme reads `staggered_h_factor` |
//! | `numerics.dissipation` (`--dissipation`) | the dissipative scheme | the staggered scheme reads `staggered_dissipation` |
//! | `numerics.staggered_h_factor`, `numerics.staggered_dissipation` | the staggered scheme | the others read `h_factor`, `dissipation` |
//! | `numerics.max_order` (`--max-order`) | BDF | Radau IIA is of order 5 |
//! | `numerics.layout_file` (`--layout-file`) | `layout = "file"` | |
//! | `initial.perturbation_width_m` | `perturbation = "gaussian"` | |
//! | `numerics.refine_*` | `refine = true` | |
//!
//! A scene file is checked against its own choices ([`Scene::from_toml`]); the command line
//! against the choices after it is laid over the file, and a key of the file that a scheme
//! chosen on the command line does not read is dropped from the run ([`Scene::not_read`]
//! lists it, the demo says so). The resolved scene ([`Scene::resolve`]) holds only the keys its
//! choices read, so that it reruns.

use super::*;

/// One key that the scene's choices do not read.
#[derive(Clone, Debug, PartialEq)]
pub struct NotRead {
    /// The key, `section.key`.
    pub key: &'static str,
    /// The command-line option of the key.
    pub option: &'static str,
    /// Which choice does not read it, e.g. `the staggered scheme (numerics.scheme)`.
    pub by: String,
    /// What applies instead, and how to make the key count.
    pub instead: &'static str,
}

impl std::fmt::Display for NotRead {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` ({}) is not read by {}: {}",
            self.key, self.option, self.by, self.instead
        )
    }
}

/// The choices that decide which keys are read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choices {
    /// The scheme after the collapse.
    pub scheme: SchemeChoice,
    /// The time integrator.
    pub integrator: TimeIntegrator,
    /// The layout.
    pub layout: LayoutChoice,
    /// The perturbation's shape.
    pub perturbation: PerturbationShape,
    /// Whether the band is refined as it narrows.
    pub refine: bool,
}

impl Scene {
    /// The choices of this scene, its defaults ([`Scene::paper`]) where it leaves one open.
    pub fn choices(&self) -> Choices {
        let (nu, d) = (&self.numerics, Scene::paper().numerics);
        Choices {
            scheme: nu
                .scheme
                .or(d.scheme)
                .expect("the paper's scene sets every key"),
            integrator: nu.integrator.unwrap_or(TimeIntegrator::Radau),
            layout: nu.layout.unwrap_or(LayoutChoice::Paper),
            perturbation: self
                .initial
                .perturbation
                .unwrap_or(PerturbationShape::Paper),
            refine: nu.refine.or(d.refine).unwrap_or(false),
        }
    }

    /// The keys set in this scene that `choices` do not read (module docs).
    pub fn not_read(&self, choices: &Choices) -> Vec<NotRead> {
        let nu = &self.numerics;
        let scheme = |s: SchemeChoice| format!("the {} scheme (numerics.scheme)", name(s));
        let mut out = Vec::new();
        let mut push = |set: bool, key, option, by: String, instead| {
            if set {
                out.push(NotRead {
                    key,
                    option,
                    by,
                    instead,
                });
            }
        };
        let staggered = choices.scheme == SchemeChoice::Staggered;
        push(
            staggered && nu.h_factor.is_some(),
            "numerics.h_factor",
            "--h-factor",
            scheme(choices.scheme),
            "its smoothing length is `numerics.staggered_h_factor` (--staggered-h-factor); \
             --h-factor is the collocated and dissipative schemes' (--scheme collocated)",
        );
        push(
            choices.scheme != SchemeChoice::Dissipative && nu.dissipation.is_some(),
            "numerics.dissipation",
            "--dissipation",
            scheme(choices.scheme),
            "the staggered scheme's hyperviscosity is `numerics.staggered_dissipation` \
             (--staggered-dissipation); --dissipation is the dissipative scheme's \
             (--scheme dissipative)",
        );
        for (set, key, option) in [
            (
                nu.staggered_h_factor.is_some(),
                "numerics.staggered_h_factor",
                "--staggered-h-factor",
            ),
            (
                nu.staggered_dissipation.is_some(),
                "numerics.staggered_dissipation",
                "--staggered-dissipation",
            ),
        ] {
            push(
                !staggered && set,
                key,
                option,
                scheme(choices.scheme),
                "this scheme's smoothing length is `numerics.h_factor` (--h-factor) and its \
                 strength `numerics.dissipation` (--dissipation); the staggered ones are read \
                 with --scheme staggered",
            );
        }
        push(
            choices.integrator == TimeIntegrator::Radau && nu.max_order.is_some(),
            "numerics.max_order",
            "--max-order",
            "Radau IIA (numerics.integrator)".into(),
            "it is of order 5; the largest order is BDF's (--integrator bdf)",
        );
        push(
            choices.layout != LayoutChoice::File && nu.layout_file.is_some(),
            "numerics.layout_file",
            "--layout-file",
            "the layout chosen (numerics.layout)".into(),
            "a layout file is read with layout = \"file\" (--layout file)",
        );
        push(
            choices.perturbation != PerturbationShape::Gaussian
                && self.initial.perturbation_width_m.is_some(),
            "initial.perturbation_width_m",
            "--perturbation-width-m",
            "the perturbation's shape (initial.perturbation)".into(),
            "only a Gaussian perturbation has a width (--perturbation gaussian)",
        );
        for (set, key, option) in [
            (
                nu.refine_peak_intervals.is_some(),
                "numerics.refine_peak_intervals",
                "--refine-peak-intervals",
            ),
            (
                nu.refine_min_spacing_um.is_some(),
                "numerics.refine_min_spacing_um",
                "--refine-min-spacing-um",
            ),
        ] {
            push(
                !choices.refine && set,
                key,
                option,
                "the fixed layout (numerics.refine = false)".into(),
                "the refinement's bounds are read with refine = true (--refine true)",
            );
        }
        out
    }

    /// This scene without the keys `choices` do not read.
    pub fn without_not_read(mut self, choices: &Choices) -> Self {
        for k in self.not_read(choices) {
            let (nu, i) = (&mut self.numerics, &mut self.initial);
            match k.key {
                "numerics.h_factor" => nu.h_factor = None,
                "numerics.dissipation" => nu.dissipation = None,
                "numerics.staggered_h_factor" => nu.staggered_h_factor = None,
                "numerics.staggered_dissipation" => nu.staggered_dissipation = None,
                "numerics.max_order" => nu.max_order = None,
                "numerics.layout_file" => nu.layout_file = None,
                "initial.perturbation_width_m" => i.perturbation_width_m = None,
                "numerics.refine_peak_intervals" => nu.refine_peak_intervals = None,
                "numerics.refine_min_spacing_um" => nu.refine_min_spacing_um = None,
                other => unreachable!("not_read lists only the keys above: {other}"),
            }
        }
        self
    }

    /// Refuses a key set in this scene that `choices` do not read.
    ///
    /// # Errors
    /// [`SceneError::NotRead`] for the first such key.
    pub fn check_read(&self, choices: &Choices) -> Result<(), SceneError> {
        match self.not_read(choices).into_iter().next() {
            Some(k) => Err(SceneError::NotRead(Box::new(k))),
            None => Ok(()),
        }
    }
}

fn name(s: SchemeChoice) -> &'static str {
    match s {
        SchemeChoice::Collocated => "collocated",
        SchemeChoice::Dissipative => "dissipative",
        SchemeChoice::Staggered => "staggered",
    }
}
