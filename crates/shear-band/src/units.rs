//! Units: the conversions from the nondimensional variables of Eq. 3.12 to physical units at
//! the paper's scales (average strain rate 500 1/s, `H = 2.58 mm`, so that 60.55 us is
//! `t = 0.030275`), and the [`Scales`] of any other problem. The bottom layer of the crate: a
//! run reports in its own scene's scales, carried by the model.

/// The average strain rate, 1/s.
pub const STRAIN_RATE: f64 = 500.0;
/// Micrometres per unit of `y` (`H = 2.58 mm`).
pub const UM_PER_Y: f64 = 2580.0;
/// Degrees Celsius per unit of `theta` (Sec. 3.2).
pub const C_PER_THETA: f64 = 89.6;
/// Metres per second per unit of `v` (`H` times the strain rate).
pub const M_S_PER_V: f64 = 1.29;
/// Microseconds from nondimensional time: `t_physical = t / 500 s`.
pub fn t_us(t: f64) -> f64 {
    t / STRAIN_RATE * 1e6
}
/// Nondimensional time from microseconds.
pub fn t_from_us(us: f64) -> f64 {
    us * 1e-6 * STRAIN_RATE
}

/// The paper's physical constants (Sec. 3.1-3.2): Eq. 3.22 in SI units for a steel density of
/// 7860 kg/m^3 at 500 1/s and H = 2.58 mm.
pub(crate) mod paper {
    pub const DENSITY: f64 = 7860.0;
    pub const YIELD_STRESS: f64 = 332_989_460.285_132_4;
    pub const SHEAR_MODULUS: f64 = 80_017_367_306.517_32;
    pub const SPECIFIC_HEAT: f64 = 472.824_456_284_550_54;
    pub const CONDUCTIVITY: f64 = 49.203_576_622_835_37;
    pub const SOFTENING_A: f64 = 0.005_550_223_214_285_715;
    pub const STRAIN_RATE: f64 = 500.0;
    pub const HALF_HEIGHT: f64 = 2.58e-3;
}

/// The scales of Eq. 3.12 that turn physical values into the equations' and back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// The half height `H`, m.
    pub length_m: f64,
    /// The nominal strain rate `g0`, 1/s: times are in units of `1 / g0`.
    pub strain_rate_per_s: f64,
    /// The temperature unit `T_ref = k0 / (rho c)`, K.
    pub temperature_k: f64,
    /// The stress unit `k0`, Pa.
    pub stress_pa: f64,
}

impl Default for Scales {
    fn default() -> Self {
        Self::paper()
    }
}

impl Scales {
    /// The paper's scales (Sec. 3.2): `H = 2.58 mm`, 500 1/s, 89.6 K and the yield stress of
    /// `Scene::paper` (333 MPa).
    pub fn paper() -> Self {
        Self {
            length_m: paper::HALF_HEIGHT,
            strain_rate_per_s: paper::STRAIN_RATE,
            temperature_k: C_PER_THETA,
            stress_pa: paper::YIELD_STRESS,
        }
    }
    /// Micrometres per unit of `y`.
    pub fn um_per_y(&self) -> f64 {
        self.length_m * 1e6
    }
    /// Kelvin (degrees C of temperature rise) per unit of `theta`.
    pub fn k_per_theta(&self) -> f64 {
        self.temperature_k
    }
    /// The plastic strain rate in 1/s of a nondimensional one.
    pub fn per_s(&self, rate: f64) -> f64 {
        rate * self.strain_rate_per_s
    }
    /// Microseconds of a nondimensional time.
    pub fn t_us(&self, t: f64) -> f64 {
        t / self.strain_rate_per_s * 1e6
    }
    /// The nondimensional time of `us` microseconds.
    pub fn t_from_us(&self, us: f64) -> f64 {
        us * 1e-6 * self.strain_rate_per_s
    }
    /// Metres per second per unit of velocity, `H g0`.
    pub fn velocity_m_s(&self) -> f64 {
        self.length_m * self.strain_rate_per_s
    }
}
