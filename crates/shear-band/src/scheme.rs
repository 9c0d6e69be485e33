//! The schemes of the elastic pair after the collapse ([`Scheme`], chosen by
//! [`Discretisation::scheme`](super::model::Discretisation::scheme)), and the stability audit of the linearised elastic part
//! ([`ShearOperators::elastic_audit`], on [`msph::audit`]).
//!
//! [`Discretisation::scheme`](super::model::Discretisation::scheme) chooses what is done about the odd-even velocity mode of the
//! collocated pair ([`Scheme`]). [`Scheme::Collocated`] is the paper's (nothing added);
//! [`Scheme::Staggered`] (the default, "Stress points" below) moves the velocity between the
//! particles and, by default, adds a hyperviscosity on the velocity points ("Stress points
//! with dissipation"); [`Scheme::Dissipative`] (the default before them) adds the order-4 hyperviscosity of
//! [`msph::derived::hyperviscosity`] to the velocity and stress equations,
//! `eps Q = -eps M^-1 L^T M H^3 L` with `eps = eps_0 sqrt(mu / rho)`, `L` the MSPH Laplacian
//! (odd parities for `v - y`, even for `s`), `H` the smoothing lengths, `M` the cells of
//! `[0, 1]`. It only removes energy ([`super::model::ShearBand::dissipation_power`], booked in the energy
//! balance), damps the odd-even mode at a rate `~ eps / h`, and vanishes as `h^3` on smooth
//! fields. Measured on the 442 layout (rtol = atol = 1e-7, BDF order 2, to 61.5 us; odd-even
//! RMS of `(v[i-1] - 2 v[i] + v[i+1]) / 4` over the core `y <= 0.003`; `t_peak` the time of the
//! largest plastic strain rate at `y = 0`, from the 0.002 us history; command:
//! `cargo run --release -p shear-band --example shear_band_schemes -- --scheme dissipative
//! --strength <eps_0>`):
//!
//! | scheme | odd-even RMS 61.0 / 61.5 us | `gamma_p(0)` 61.0 / 61.5 us | `t_peak` (us) | t_ASB (us) | steps |
//! |---|---|---|---|---|---|
//! | collocated | 2.99 / 6.18 | 157.1 / 350.4 | still rising at 61.5 | 60.3929 | 6163 |
//! | `eps_0` = 1e-2 | 0.083 / 0.075 | 90.4 / 175.6 | 60.753 | 60.3928 | 5872 |
//! | `eps_0` = 3e-3 | 0.120 / 0.106 | 108.9 / 213.3 | 60.815 | 60.3930 | 5756 |
//! | `eps_0` = 1e-3 | 0.161 / 0.160 | 124.7 / 205.0 | 61.089 | 60.3929 | 6780 |
//! | `eps_0` = 7e-4 (the scheme's default) | 0.363 / 0.170 | 113.6 / 266.3 | 60.917 | 60.3932 | 8329 |
//! | `eps_0` = 5e-4 | 0.390 / 0.177 | 114.6 / 277.3 | 60.917 | 60.3929 | 9419 |
//! | `eps_0` = 3e-4 | 0.409 / 0.355 | 129.1 / 274.6 | 60.892 | 60.3929 | 13365 |
//! | `eps_0` = 1e-4 | 0.654 / 0.480 | 122.5 / 304.1 | 61.048 | 60.3941 | 16922 |
//! | collocated, 442 refined to 4000 | 0.0029 / 0.0033 | 124.5 / 256.1 | 60.926 | 60.4104 | 7668 |
//!
//! With order 8 at `eps_0` = 1e-2 and 1e-3 the plastic strain falls further (80.6 / 159.4,
//! 104.5 / 206.9): the centre's profile is itself at the grid scale of the 442 layout late in
//! the collapse, so no dissipation strong enough to stop the mode leaves it untouched, and
//! `gamma_p(0)` at 61.5 us moves non-monotonically with `eps_0`. The default `7e-4` is the
//! value of this sweep that meets most of the targets against the 4000-particle run: odd-even
//! RMS 0.17 at 61.5 us, `gamma_p(0)` +4.0 % at 61.5 us but -8.8 % at 61.0 us, `t_peak` within
//! 0.01 us; rtol 1e-8 (112.0 / 265.1, 60.921) and BDF order 5 (112.6 / 265.6) agree, so the
//! numbers are the semi-discretisation's. The rate at `y = 0` of the refined runs has two peaks
//! of nearly equal height (2000 particles: 1.30e6 at 60.908 and 1.35e6 at 61.346 us; 4000:
//! 1.28e6 at 60.926 and 1.24e6 at 61.408 us), so which one is the largest flips with the
//! layout; the dissipative scheme's largest, 7.1e5 at 60.916 us, matches the first in time but not in
//! height, and it has no second peak above half of it before 61.5 us. Refined to 4000
//! particles the dissipative scheme gives 124.2 / 255.1 and 60.927 us (collocated 124.5 / 256.1, 60.926):
//! the dissipation's effect vanishes under refinement. `t_ASB` does not depend on the scheme: its 0.017 us
//! below the refined run's is the 442 layout's error before the collapse. The energy residual
//! at 61.5 us is 3.7e-4 of the energy exchanged (collocated 4.1e-4), the dissipation's share
//! -7.4e-6 (energy exchanged 0.0495); `eta_0` over 0-60 us against the FE reference (p = 5)
//! 1.276e-3 (collocated 1.289e-3). The elastic part's audit ([`ShearOperators::elastic_audit`])
//! finds no growing mode for either (spectral abscissa 5.7e-3 and 2.2e-6 against a radius of
//! 9.8e7, round-off), numerical abscissa 5.0e5 against 6.8e5.
//!
//! The dissipation does not lift the BDF order cap: it is scale-selective, so the resolved
//! waves keep their eigenvalues next to the imaginary axis. Of the 874 elastic eigenvalues with
//! `|lambda| >= 1e4` (about one over the step) all lie outside the BDF3-5 sectors of
//! A(alpha)-stability for the collocated pair, 870 outside BDF3's with `eps_0` = 7e-4, 474 with
//! 1e-2 and still 34 with `eps_0` = 1 ([`msph::audit::largest_bdf_order`]: 2 in every case);
//! the run at `max_order` 5 takes 11 666 steps against 8329 at order 2.
//!
//! ## Stress points
//! [`Scheme::Staggered`] is the SPH cure of the paper's refs. 10-11: the stress and the other
//! constitutive fields (`s`, `theta`, `psi`, `gamma_p`) on one set of points, the velocity on
//! another between them, each first derivative taken from one set to the other by a rectangular
//! MSPH operator ([`msph::operators::OperatorBuilder::targets`], same kernel, mirrors and
//! parities). The SPH stress points put the velocity on the particles and the stress
//! between; this is the same staggering with the roles of the two sets swapped, chosen so that
//! the constitutive state and everything measured at `y = 0` (`gamma_p(0)`, `theta(0)`, the
//! criterion `ds/dt(0)`, the events, the history, the FE comparison) stay on a point at `y = 0`:
//! - the `n` particles `y_0 = 0 < ... < y_{n-1} = 1` carry `s`, `theta`, `psi`, `gamma_p`;
//! - the `n` velocity points ([`crate::model::Staggering`]) are `z_i = (y_i + y_{i+1}) / 2`
//!   (free) and `z_{n-1} = 1`, the loaded face, held at `v = 1`; `v(0) = 0` needs no point
//!   (the mirror plane with `v` odd gives it). Particle `i`'s "v" in the interleaved state is the
//!   velocity at `z_i` ([`crate::model::ShearBand::velocity_positions`]), so the state layout,
//!   the banded Jacobian, the checkpoints and the output rows are those of the other schemes;
//!   snapshots carry `y_v` and the CSV its columns `y_v`, `y_v_um`;
//! - `s_y` at the velocity points: MSPH from the particles (`s` even at both planes);
//! - `v_y` at the particles by [`Discretisation::elastic_pair`](super::model::Discretisation::elastic_pair):
//!   [`ElasticPair::Msph`](super::model::ElasticPair::Msph), the rectangular MSPH operator from
//!   the velocity points (`v` odd at 0, odd about 1 at 1); [`ElasticPair::Adjoint`](super::model::ElasticPair::Adjoint),
//!   `-M_s^{-1} (P D_s)^T M_v` ([`msph::derived::negative_adjoint_between`]; `M_s`, `M_v` the
//!   two sets' cells in `[0, 1]`, `P` the free velocity points) plus the offset that makes
//!   `v = y` exact; [`ElasticPair::AdjointConsistent`](super::model::ElasticPair::AdjointConsistent)
//!   (default) plus the row-sum term that makes `v_y` of a constant vanish, spread over the two
//!   velocity points around each particle (linear interpolation), in the rows that reach neither
//!   the held point nor across `y = 0` (where `v` is odd and a constant is not a velocity field);
//! - `theta_yy` on the particles (the collocated second derivative); no dissipation.
//!
//! The kinetic energy is summed over the velocity points with `M_v`, the stored energies over
//! the particles with `M_s` ([`crate::energy`]); in that norm the adjoint pair is skew to
//! round-off (numerical abscissa 5e-8 against a radius of 2e8 on the 442 layout, energy residual
//! 6e-8 of the energy exchanged to 61.5 us).
//!
//! **Smoothing length.** Each point set takes [`msph::cloud::smoothing_lengths_1d`] of its own
//! positions, `h = c Delta` (the velocity point on `y = 1`, squeezed between `z_{n-2}` and its
//! mirror image, takes the particle's `h` there), with the scheme's own `c`
//! ([`STAGGERED_H_FACTOR`] = 1.0), for `theta_yy` too. The collocated schemes' `c` = 1.5 does not
//! work here: the staggered pair at `c` = 1.5 barely sees the grid scale. On the uniform core
//! `D_v D_s (-1)^i = -(kappa Delta)^2 (-1)^i / Delta^2` with `(kappa Delta)^2` = 0.064 at
//! `c` = 1.5, 0.54 at 1.25, 2.5 at 1.0, 3.96 at 0.8 (the two-point staggered difference: 4), and
//! the 442 run at `c` = 1.5 ends with `gamma_p(0)` 37.6 / 384 at 61.0 / 61.5 us and odd-even RMS
//! 2.0 / 1.4. With the pair at `c` = 1.0 and `theta_yy` at 1.25 or 1.5 the band leaves the
//! centre: the plastic flow at particle 0 stops and moves to particle 1, then 2 (`gamma_p(0)`
//! 176 / 240 and 263 / 263). The sweep on the 442 layout, bare (`cargo run --release --example
//! adiabatic_shear -- --staggered-dissipation 0 --staggered-h-factor <c>`, `theta_yy` at the
//! same `c`; measured before the run driver's Newton tolerance changed):
//!
//! | `c` | odd-even RMS 61.0 / 61.5 | `gamma_p(0)` 61.0 / 61.5 | t_ASB (us) | steps |
//! |---|---|---|---|---|
//! | 0.8 | 0.015 / 0.020 | 120.6 / 311.4 | 60.4138 | 1475 |
//! | 0.9 | 0.196 / 0.002 | 119.7 / 229.4 | 60.4110 | 1381 |
//! | 1.0 (the default `c`) | 0.278 / 0.336 | 127.2 / 244.1 | 60.4103 | 1219 |
//! | 1.1 | 0.041 / 0.086 | 165.9 / 283.9 | 60.4077 | 1091 |
//! | 1.25 | 0.418 / 0.305 | 119.5 / 324.1 | 60.4043 | 1756 |
//! | 1.5 | 2.02 / 1.38 | 37.6 / 384.4 | 60.3980 | 4674 |
//!
//! `c` = 1.0 is the one of this sweep that puts `gamma_p(0)` within 5 % of the 4000-particle run
//! (122.7 / 254.5) at both times. The sweep also shows how little the 442 layout resolves after
//! the collapse: between `c` = 0.8 and 1.25 `gamma_p(0)` scatters from -2 % to +35 % at 61.0 us
//! and from -10 % to +27 % at 61.5 us, not monotonically, because the band is one or two
//! particle intervals wide and the plastic flow moves between the particles next to the centre
//! (at `c` = 1.0 it has left particle 0 for particle 1 by 61.0 us and for particle 2 by
//! 61.5 us); t_ASB, set before the collapse, moves by 0.01 us only. On the 442 layout refined to
//! 1000 particles `c` = 0.9 / 1.0 / 1.1 give 126.8 / 266.6, 126.7 / 266.2, 127.5 / 272.2. rtol 1e-8 gives 127.4 /
//! 244.6 (2036 steps) and BDF order 2 127.8 / 244.5 (18244 steps): the numbers are the
//! semi-discretisation's, not the integrator's.
//!
//! **Measured, bare** (no hyperviscosity, `strength` 0; 442 particles, Radau IIA, rtol = atol =
//! 1e-7, to 61.5 us; `cargo run --release -p shear-band --example shear_band_schemes -- --table
//! --eta --layouts 442 --schemes staggered=0,staggered=0:msph,staggered=0:adjoint`, measured
//! before the Newton tolerance of the run driver changed, which moves the first row to 0.277 /
//! 0.333, 127.0 / 243.7 and 1181 steps):
//!
//! | stress points, `v_y` | odd-even RMS 61.0 / 61.5 | `gamma_p(0)` 61.0 / 61.5 | `t_peak` (us) | t_ASB (us) | eta_0 | energy residual | steps |
//! |---|---|---|---|---|---|---|---|
//! | adjoint-consistent | 0.278 / 0.336 | 127.2 / 244.1 | 61.072 | 60.4103 | 6.2e-4 | 1.8e-4 | 1219 |
//! | MSPH `v_y` | 0.273 / 0.312 | 125.8 / 240.5 | 61.064 | 60.4104 | 6.2e-4 | 1.8e-4 | 1208 |
//! | adjoint | 0.273 / 0.315 | 122.8 / 235.2 | 61.065 | 60.4217 | 1.8e-4 | 6e-8 | 1253 |
//!
//! The bare stress points have no alternating mode: the RMS over the core velocity points
//! from the fifth on is 4.7e-5 at 61.0 and 3.5e-4 at 61.5 us, the whole value comes from the
//! first four, where the band's velocity jump (about 15) lies over one or two intervals. But
//! the plastic flow at the centre flickers: the rate at `y = 0` is a plateau of 1.31-1.41e6
//! from 60.70 to 61.12 us with many local maxima (the largest at 61.072 us), the plastic zone
//! moves from particle 0 to particles 1 and 2, and the integrator follows each switch with
//! steps of about 0.85 ns: 1035 of the 1181 steps come after t_ASB (60.41 us), against 146
//! before it.
//!
//! ## Stress points with dissipation
//! [`Scheme::Staggered`] with a `strength` (the default, [`STAGGERED_STRENGTH`] = 1.5e-3) adds
//! the order-4 hyperviscosity of [`msph::derived::hyperviscosity`] to the velocity points,
//! `v' += eps Q_v (v - z)`, `Q_v = -eps_0 M_v^-1 L_v^T M_v H_v^3 L_v`, `eps = eps_0 sqrt(mu /
//! rho)` ([`Dissipation::staggered`]), and nothing to the stress (a `Q_s` as well changes the
//! 442 run by less than 0.1 %: 122.8 / 257.8 against 122.9 / 257.8 at `eps_0` = 1e-3, and
//! widens the Jacobian). `L_v` is the MSPH second derivative on the velocity points with
//! `h = 0.9 Delta` ([`NEAREST_H_FACTOR`]): its support holds the two nearest neighbours, so
//! the moment system gives the three-point second difference, and `Q_v` is five points wide,
//! the reach of the elastic pair (bandwidths 11, as without it; built from the pair's own
//! `h = Delta` the stencil keeps weights of 1e-6 to 1e-3 of its row at the second neighbours
//! on the graded part, `Q_v` is nine points wide and the Jacobian's bandwidths 20, for the
//! same results to five digits). `H_v` is the velocity points' `h = Delta`. It removes energy
//! only (`<f, Q_v f>_{M_v} <= 0` for `f` zero at the held point, which `Q_v` leaves out; the
//! test `staggered_dissipation_only_removes_energy`), takes the odd-even mode at a rate
//! `~ 16 eps / Delta`, and vanishes as `h^3` on smooth fields. Its work is booked in the
//! energy balance ([`super::model::ShearBand::dissipation_power`]).
//!
//! The strength, swept on the 442 layout (`cargo run --release --example adiabatic_shear --
//! --staggered-dissipation <eps_0>`; `t_peak` the largest rate at `y = 0` over the 0.002 us
//! history, "other peaks" the other local maxima above half of it):
//!
//! | `eps_0` | odd-even RMS 61.0 / 61.5 | `gamma_p(0)` 61.0 / 61.5 | `t_peak` (us), rate | other peaks (us) | t_ASB (us) | steps |
//! |---|---|---|---|---|---|---|
//! | 0 (bare) | 0.277 / 0.333 | 127.0 / 243.7 | 61.072, 1.41e6 | 60.702, 60.834, 61.090, 61.108, 61.118 | 60.4103 | 1181 |
//! | 5e-4 | 0.133 / 0.139 | 128.2 / 262.3 | 60.806, 1.10e6 | 60.712, 60.944, 61.106, 61.318 | 60.4103 | 591 |
//! | 1e-3 | 0.077 / 0.117 | 122.9 / 257.8 | 61.108, 8.08e5 | 60.794, 60.926 | 60.4103 | 420 |
//! | 1.1e-3 | 0.202 / 0.116 | 117.4 / 255.9 | 61.092, 7.98e5 | 60.798, 60.906 | 60.4103 | 421 |
//! | 1.2e-3 | 0.100 / 0.126 | 120.8 / 242.7 | 61.268, 7.53e5 | 60.902, 61.044 | 60.4103 | 390 |
//! | 1.3e-3 | 0.100 / 0.133 | 120.3 / 216.6 | 61.472, 7.15e5 | 61.018, 61.204 | 60.4103 | 371 |
//! | 1.4e-3 | 0.100 / 0.097 | 119.7 / 244.4 | 60.994, 5.11e5 | 61.474 | 60.4103 | 334 |
//! | **1.5e-3** | 0.100 / 0.155 | 119.2 / 239.5 | 60.986, 5.08e5 | - | 60.4103 | 344 |
//! | 2e-3 | 0.099 / 0.091 | 116.9 / 237.8 | 60.980, 4.96e5 | - | 60.4103 | 334 |
//! | 3e-3 | 0.098 / 0.091 | 113.2 / 230.1 | 60.962, 4.77e5 | - | 60.4103 | 333 |
//! | 1e-2 | 0.086 / 0.081 | 100.1 / 201.3 | 60.878, 4.14e5 | - | 60.4099 | 330 |
//! | 442 refined to 4000, 1.5e-3 | 0.003 / 0.003 | 122.6 / 253.3 | 60.924, 1.25e6 | 61.412 | 60.4161 | 459 |
//! | 442 refined to 4000, 0 | 0.003 / 0.003 | 122.8 / 254.0 | 60.922, 1.26e6 | 61.408 | 60.4161 | 458 |
//!
//! Below 1.4e-3 the run's measures after the collapse jump with `eps_0` (`gamma_p(0)` at
//! 61.5 us from 216.6 to 262.3, the largest rate from one burst to another at 60.81 ... 61.47
//! us): the plastic flow still flickers between the centre particles, as in the bare run. From
//! 1.5e-3 up the rate has one peak and every measure moves smoothly and monotonically with
//! `eps_0`, the strength only widening the band's centre (`gamma_p(0)` and the peak rate fall,
//! the peak comes earlier). The default is the smallest strength of that regime, 1.5e-3 (at
//! 1.4e-3 a second burst at 61.474 us reaches 97 % of the first). It costs the band's centre
//! (the peak rate at `y = 0` is 5.1e5 against the refined runs' 1.25e6; `gamma_p(0)` 2.8 % /
//! 5.4 % below the 4000-particle run of the same scheme) and buys the step count: 344 steps
//! against 1181, because nothing flickers. The refined runs show the dissipation vanishing:
//! with and without it the 4000-particle runs agree to 0.3 % (122.6 / 253.3 against 122.8 /
//! 254.0, peaks at 60.924 and 60.922 us).
//!
//! Late in the run the 442 layout loses the band's centre with either strength: by 61.5 us
//! the plastic flow has left particle 0 for `y` = 0.15 um (default; 0.10 um bare), where the
//! work hardening `psi` is lower (3.8 against 31.9 at the centre, `theta` within 0.3 %: one
//! core interval, 0.052 um, holds the whole centre of the 4000-particle run's band, where
//! `gamma_p` falls from 253 to 216 over 0.023 um), and the rate at `y = 0` is 5.9e3 (bare 1.9e4) against the
//! 4000-particle run's 8.5e5, which stays largest at the centre (snapshots at 61.5 us; Fig. 6(c)
//! of the demo shows it). `gamma_p(0)` at 61.5 us is the strain gathered until then.
//!
//! The smoothing length moves the edge of that regime, not the values in it. At the default
//! strength (`--staggered-h-factor <c>`): `c` = 0.8 gives 126.1 / 259.2, peak at 60.810 us
//! (flickering, 575 steps), 0.9 119.8 / 257.2 at 60.910 (three bursts, 476 steps), 1.0 the
//! default, 1.1 117.0 / 237.1 at 60.964 (331 steps), 1.25 113.8 / 228.9 at 60.930 (326 steps;
//! t_ASB 60.4044, 0.011 us early). At `c` = 0.9 the strength sweep is chaotic up to 2e-3 (peak
//! at 60.812, 60.910, 61.052, 61.228 us for 1.2e-3, 1.5e-3, 1.8e-3, 2e-3) and smooth from 2.5e-3
//! on (118.7 / 239.1 at 60.976 us, 343 steps): in the smooth regime the 442 run gives
//! `gamma_p(0)` about 119 / 239 and the peak at 60.97-60.99 us whatever `c`, and the values that
//! happen to meet all the targets (`c` = 0.9 at 1.5e-3) lie in the chaotic one.
//!
//! On the coarser paper layouts the same `eps_0` widens the band more (their uniform core is
//! narrower, so the band reaches the graded spacing where `H_v^3` is larger): `gamma_p(0)` at
//! 61.0 / 61.5 us is 94.3 / 184.3 on 198, 113.3 / 218.5 on 267 and 113.8 / 227.7 on 354
//! particles (bare: 117.1 / 238.6, 71.8 / 258.9, 157.1 / 223.1), and on 198 the odd-even RMS
//! at 61.0 us is 0.61 (bare 0.059; again the band's jump over the first core points, 0.012 at
//! 61.5 us). It takes 469 / 806 / 335 steps there (bare 353 / 3753 / 2386). The per-layout
//! table is in the crate's `docs/study/STUDY.md`.
//!
//! ## The default
//! [`Scheme::default`] is [`Scheme::staggered`]: stress points with the hyperviscosity of
//! strength [`STAGGERED_STRENGTH`] on the velocity points (the scenes' `numerics.scheme` and
//! `numerics.staggered_dissipation`, the demo's `--scheme` and `--staggered-dissipation`,
//! [`crate::run::RunConfig::paper`]). Against the targets it was chosen by, on the 442 layout (the
//! 4000-particle run of the same scheme 122.6 / 253.3, peak at 60.924 us; converged t_ASB
//! 60.4153 us):
//!
//! | target | bare stress points | default | dissipative |
//! |---|---|---|---|
//! | odd-even RMS at 61.5 us at most 0.3 | 0.333 (no) | 0.155 | 0.172 |
//! | `gamma_p(0)` 61.0 us within 5 % | 127.0, +3.6 % | 119.2, -2.8 % | 111.7, -8.9 % (no) |
//! | `gamma_p(0)` 61.5 us within 5 % | 243.7, -3.8 % | 239.5, -5.4 % (no) | 264.8, +4.5 % |
//! | peak rate time within 0.05 us | 61.072, +0.148 (no) | 60.986, +0.062 (no) | 60.923, -0.001 |
//! | t_ASB within 0.01 us | 60.4103 | 60.4103 | 60.3987, -0.017 (no) |
//! | eta_0 (0-60 us) at most 1.4e-3 | 6.2e-4 | 6.2e-4 | 1.13e-3 |
//! | energy residual at most 1e-3 | 1.8e-4 | 1.8e-4 | 3.7e-4 |
//! | steps at most 3000 | 1181 | 344 | 509 |
//!
//! The default misses two targets, both by a little and both from the band's centre being
//! widened; the bare stress points miss two by more and take 3.4 times the steps; the
//! dissipative scheme misses two (and is slower per step: its `Q` reaches six neighbours).
//! Both missed targets are measured at the centre after the layout has stopped resolving it:
//! from 60.5 us on the plastic strain rate's peak spans 2.1 to 3.7 particle intervals at half
//! its height with the default (at fewest 1.0 and 2.1 with the bare and dissipative schemes),
//! and refined to 1000 particles (2.8 to 3.2 intervals from 60.8-60.9 us) the default and the
//! dissipative scheme still miss `gamma_p(0)` at 61.5 us against their own 4000-particle runs
//! (-6.9 % and +5.8 %), the bare stress points meeting it by a little (+4.8 %); every run
//! reports it ([`crate::run::RunSummary::band_under_resolved_from_us`]).
//! `--staggered-dissipation 0` (the bare stress points), `--scheme dissipative` and `--scheme
//! collocated` stay selectable; the paper's own run is `--scheme collocated --integrator bdf`.
//!
use super::model::ShearOperators;
use super::{Material, ShearBandError};
use msph::audit::{assemble_blocks, audit, AuditMode, AuditOptions, AuditReport, Block};
use msph::cloud::volumes_1d;
use msph::derived::hyperviscosity;
use msph::neighbours::Parity;
use msph::operators::{Derivative, Operators};
use msph::sparse::{CsrMatrix, SparsityPattern};
use std::sync::Arc;

/// The scheme of the elastic pair after the collapse (module docs). The default is
/// [`Scheme::staggered`] (module docs, "The default").
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Scheme {
    /// The paper's: velocity and stress collocated on the particles, nothing added. Its
    /// defect: the odd-even velocity mode that neither `s_y` nor `v_y` sees grows after the
    /// collapse in the uniform core (`y <= 0.003`; RMS 6.2 at 61.5 us on the 442 layout) and
    /// drives the plastic strain at the centre 37 % above the refined layouts' by 61.5 us.
    Collocated,
    /// The collocated pair plus the order-`order` hyperviscosity of
    /// [`msph::derived::hyperviscosity`] on `v - y` (odd at both planes) and on `s` (even),
    /// with strength `eps = strength * sqrt(mu / rho)` and the smoothing lengths as `h`:
    /// `v' += eps Q_v (v - y)`, `s' += eps Q_s s`. It removes energy only (`<f, Q f>_M <= 0`),
    /// acts on the odd-even mode at the rate `~ eps / h`, and on the band's profile (width
    /// `w`) at `~ eps h^(order-1) / w^order`.
    Dissipative {
        /// The dimensionless strength `eps_0`.
        strength: f64,
        /// The order `2p` (4, 8, ...).
        order: usize,
    },
    /// Stress points: `s`, `theta`, `psi`, `gamma_p` on the particles, the velocity on the
    /// points between them ([`crate::model::Staggering`]), each first derivative taken from one set to the
    /// other by a rectangular MSPH operator ([`msph::operators::OperatorBuilder::targets`]);
    /// `v_y` by [`Discretisation::elastic_pair`](super::model::Discretisation::elastic_pair)
    /// (the rectangular MSPH operator, or the negative adjoint of `s_y` between the two sets'
    /// cells). Nothing added: the odd-even mode of the collocated pair is not in its null
    /// space (module docs, "Stress points").
    Staggered {
        /// `c` in `h = c Delta` of the scheme's operators: the two rectangular first
        /// derivatives (each point set's own spacing, [`crate::model::Staggering::new`]) and
        /// `theta_yy`; it replaces
        /// [`Discretisation::h_factor`](super::model::Discretisation::h_factor), which the
        /// scheme does not use. Default [`STAGGERED_H_FACTOR`] (module docs, "Stress points":
        /// at the collocated schemes' 1.5 the band wanders off the centre).
        h_factor: f64,
        /// The dimensionless strength `eps_0` of the order-4 hyperviscosity on the velocity
        /// points ([`Dissipation::staggered`]; 0: none, the bare stress points). Default
        /// [`STAGGERED_STRENGTH`] (module docs, "Stress points with dissipation").
        strength: f64,
    },
}

impl Default for Scheme {
    fn default() -> Self {
        Self::staggered()
    }
}

impl Scheme {
    /// The dissipative scheme at the strength and order measured best on the 442 layout (see
    /// the module docs, "Schemes").
    pub fn dissipative() -> Self {
        Self::Dissipative {
            strength: DEFAULT_STRENGTH,
            order: 4,
        }
    }

    /// The staggered scheme with the smoothing length measured best (module docs, "Stress
    /// points").
    pub fn staggered() -> Self {
        Self::Staggered {
            h_factor: STAGGERED_H_FACTOR,
            strength: STAGGERED_STRENGTH,
        }
    }

    /// The strength `eps_0` of the scheme's hyperviscosity (0 for [`Scheme::Collocated`] and
    /// the bare stress points).
    pub fn strength(&self) -> f64 {
        match *self {
            Self::Collocated => 0.0,
            Self::Dissipative { strength, .. } | Self::Staggered { strength, .. } => strength,
        }
    }

    /// A short name: `collocated`, `dissipative` or `staggered`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Collocated => "collocated",
            Self::Dissipative { .. } => "dissipative",
            Self::Staggered { .. } => "staggered",
        }
    }
}

/// The default strength `eps_0` of [`Scheme::dissipative`] (module docs, "Schemes").
pub const DEFAULT_STRENGTH: f64 = 7e-4;

/// The default `c` in `h = c Delta` of [`Scheme::staggered`]'s first derivatives (module
/// docs, "Stress points").
pub const STAGGERED_H_FACTOR: f64 = 1.0;

/// The default strength `eps_0` of the hyperviscosity on [`Scheme::staggered`]'s velocity
/// points (module docs, "Stress points with dissipation").
pub const STAGGERED_STRENGTH: f64 = 1.5e-3;

/// `c` in `h = c Delta` of the velocity points' second derivative in
/// [`Dissipation::staggered`]: a support of `1.8 Delta` holds the two nearest neighbours only
/// (adjacent spacings of the Eq. 3.25 layouts and their refinements differ by at most 5 %, so
/// the second neighbours lie beyond `1.95 Delta`; measured: `Q_v` five points wide on 198 to
/// 2000 particles; a layout graded faster keeps more neighbours, a wider `Q_v`), so the MSPH moment
/// system is the three-point second difference, exact for quadratics whatever the kernel, and
/// `Q_v` is five points wide, inside the Jacobian's bandwidth of the elastic pair.
pub const NEAREST_H_FACTOR: f64 = 0.9;

/// The relative size below which a weight of the velocity points' second derivative is
/// dropped before [`Dissipation::staggered`] squares it ([`CsrMatrix::pruned`]): round-off.
const PRUNE: f64 = 1e-12;

/// The hyperviscosity operators of [`Scheme::Dissipative`] and of [`Scheme::Staggered`] with a
/// strength, `eps_0` folded in, without the wave speed `sqrt(mu / rho)` (the model multiplies
/// by it).
#[derive(Clone, Debug)]
pub struct Dissipation {
    /// On `v - y` (odd at both planes), `y` the velocity's positions: the particles, or the
    /// staggered scheme's velocity points.
    pub v: CsrMatrix,
    /// On `s` (even at both planes); an empty matrix (no entries) for the staggered scheme,
    /// whose stress needs none (module docs, "Stress points with dissipation").
    pub s: CsrMatrix,
}

impl Dissipation {
    /// The hyperviscosity of `scheme` on the layout `y` with smoothing lengths `h`, from the
    /// MSPH second derivative in `ops` (`None` for [`Scheme::Collocated`] and
    /// [`Scheme::Staggered`], whose velocity points build theirs with [`Self::staggered`]).
    ///
    /// # Errors
    /// A bad layout, an order that is not a multiple of 4, a negative strength, or a second
    /// derivative that was not built.
    pub fn build(
        ops: &Operators<1>,
        y: &[f64],
        h: &[f64],
        scheme: Scheme,
    ) -> Result<Option<Self>, ShearBandError> {
        let even = [Parity::Even, Parity::Even];
        Ok(match scheme {
            Scheme::Collocated | Scheme::Staggered { .. } => None,
            Scheme::Dissipative { strength, order } => {
                let m = volumes_1d(y, 0.0, 1.0)?;
                let odd = [Parity::Odd, Parity::Odd];
                let lap_v = ops.operator(Derivative::D2(0, 0), &odd)?.matrix;
                let lap_s = ops.operator(Derivative::D2(0, 0), &even)?.matrix;
                Some(Self {
                    v: hyperviscosity(&lap_v, &m, h, order, strength)?,
                    s: hyperviscosity(&lap_s, &m, h, order, strength)?,
                })
            }
        })
    }

    /// The order-4 hyperviscosity of strength `strength` on the velocity points of
    /// [`Scheme::Staggered`], `Q_v = -eps_0 M_v^-1 L_v^T M_v H_v^3 L_v` with `L_v` the MSPH
    /// second derivative `lap_v` on the velocity points (`v - z` odd at both planes), `M_v`
    /// their `cells` and `H_v` their smoothing lengths `h` (its weights below `1e-12` of their
    /// row dropped first: the round-off of the neighbours at the kernel's edge); no term on
    /// the stress. The rows and
    /// columns of the `held` points are left out: `v - z` is zero there, so this changes
    /// nothing that is computed, and leaves `Q_v` negative semidefinite in `M_v` on the
    /// free points (`<f, Q_v f> = -eps_0 |H_v^{3/2} L_v f|^2` for `f` zero at the held
    /// points). `None` for `strength = 0`.
    ///
    /// # Errors
    /// Sizes that do not match, or a negative strength.
    pub fn staggered(
        lap_v: &CsrMatrix,
        cells: &[f64],
        h: &[f64],
        held: &[bool],
        strength: f64,
    ) -> Result<Option<Self>, ShearBandError> {
        if strength == 0.0 {
            return Ok(None);
        }
        let n = lap_v.nrows();
        if held.len() != n {
            return Err(ShearBandError::BadParameter {
                name: "held velocity points",
                value: held.len() as f64,
                why: "one flag per velocity point (a row of the second derivative)",
            });
        }
        // The stencil's neighbours at the edge of the support carry round-off weights only;
        // kept, they would double the reach of Q_v (and the Jacobian's bandwidth) for nothing.
        let lap_v = lap_v.pruned(PRUNE);
        let q = hyperviscosity(&lap_v, cells, h, 4, strength)?;
        let none =
            SparsityPattern::from_rows(n, vec![Vec::new(); n]).expect("empty rows are sorted");
        Ok(Some(Self {
            v: q.retain(|i, j, _| !held[i] && !held[j]),
            s: CsrMatrix::new(Arc::new(none), Vec::new()),
        }))
    }
}

/// The spectrum of the linearised elastic part ([`ShearOperators::elastic_spectrum`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticSpectrum {
    /// The largest real part of an eigenvalue (the spectral abscissa), nondimensional 1/time.
    pub max_re: f64,
    /// The spectral radius.
    pub radius: f64,
}

impl ElasticSpectrum {
    /// Whether no eigenvalue has a real part above `1e-8` times the spectral radius: the
    /// round-off of a dense eigenvalue solve of this non-normal matrix (about `eps ||A||
    /// kappa_V`, with room for an eigenvector condition of `~1e7`). An instability that matters
    /// over a run (growth `e^(Re t)`, `t ~ 0.03`) has `Re > ~100`, i.e. `> 1e-6` of the radius
    /// on the Eq. 3.25 layouts (`rho(A) ~ 1e8`).
    pub fn is_stable(&self) -> bool {
        self.max_re <= 1e-8 * self.radius
    }

    /// The amplification `e^(max_re t)` of the worst mode over the nondimensional time `t`.
    pub fn growth_over(&self, t: f64) -> f64 {
        (self.max_re.max(0.0) * t).exp()
    }
}

impl ShearOperators {
    /// The eigenvalues of the linearised elastic part `v' = s_y / rho`, `s' = mu v_y` with the
    /// velocity held at both ends (the affine offsets do not enter), by a dense eigenvalue solve
    /// of the `2 n x 2 n` matrix: `O(n^3)`, about a second for the 442 particles of Eq. 3.25.
    /// Which pair rule, kernel and `h` give a stable semi-discretisation on a graded layout is
    /// not obvious (module docs); this is the check.
    pub fn elastic_spectrum(&self, material: &Material) -> ElasticSpectrum {
        let report = self
            .elastic_audit(material, AuditOptions::default().mode(AuditMode::Dense))
            .expect("the elastic operator's blocks have matching sizes");
        ElasticSpectrum {
            max_re: report.spectral_abscissa,
            radius: report.spectral_radius,
        }
    }

    /// The linearised elastic part `v' = s_y / rho`, `s' = mu v_y` (velocity held at both
    /// ends, affine offsets left out) as one CSR matrix over `(v, s)`, velocities first.
    /// With a dissipation ([`Scheme::Dissipative`], [`Scheme::Staggered`] with a strength) its
    /// blocks are included.
    pub fn elastic_operator(&self, material: &Material) -> CsrMatrix {
        let n = self.ds.matrix.nrows();
        let ds_free = zero_rows(&self.ds.matrix, &self.held_velocities());
        let c = material.wave_speed();
        let diss = self
            .dissipation
            .as_ref()
            .map(|d| (zero_rows(&d.v, &self.held_velocities()), d.s.clone()));
        let mut blocks = vec![
            Block {
                row: 0,
                col: 1,
                scale: 1.0 / material.rho,
                matrix: &ds_free,
            },
            Block {
                row: 1,
                col: 0,
                scale: material.mu,
                matrix: &self.dv.matrix,
            },
        ];
        if let Some((qv, qs)) = &diss {
            blocks.push(Block {
                row: 0,
                col: 0,
                scale: c,
                matrix: qv,
            });
            blocks.push(Block {
                row: 1,
                col: 1,
                scale: c,
                matrix: qs,
            });
        }
        assemble_blocks(&[n, n], &blocks).expect("square blocks of one size")
    }

    /// The held velocities: the particles on both planes, or with [`Scheme::Staggered`] the
    /// velocity point on `y = 1`.
    pub fn held_velocities(&self) -> Vec<usize> {
        let n = self.ds.matrix.nrows();
        match &self.staggering {
            None => vec![0, n - 1],
            Some(_) => vec![n - 1],
        }
    }

    /// The energy weights of the elastic energy over `(v, s)` on the layout `y` of these
    /// operators: [`Self::elastic_energy_weights`], with the velocity points' cells `M_v` for
    /// `v` when the scheme is staggered (`sum M_v rho v^2 / 2 + sum M_s s^2 / (2 mu)`).
    ///
    /// # Errors
    /// A layout `y` that is not sorted in `[0, 1]`.
    pub fn energy_weights(
        &self,
        y: &[f64],
        material: &Material,
    ) -> Result<Vec<f64>, ShearBandError> {
        let mut w = Self::elastic_energy_weights(y, material)?;
        if let Some(st) = &self.staggering {
            for (wi, &m) in w.iter_mut().zip(&st.cells) {
                *wi = m * material.rho;
            }
        }
        Ok(w)
    }

    /// The energy weights of the elastic energy `sum V_i (rho v_i^2 + s_i^2 / mu) / 2` over
    /// `(v, s)`, with `V` the cells of `[0, 1]` (half cells at the planes), `v` and `s`
    /// collocated (see [`Self::energy_weights`] for the staggered scheme).
    ///
    /// # Errors
    /// A layout `y` that is not sorted in `[0, 1]`.
    pub fn elastic_energy_weights(
        y: &[f64],
        material: &Material,
    ) -> Result<Vec<f64>, ShearBandError> {
        let v = volumes_1d(y, 0.0, 1.0)?;
        Ok(v.iter()
            .map(|&m| m * material.rho)
            .chain(v.iter().map(|&m| m / material.mu))
            .collect())
    }

    /// [`Self::elastic_operator`] in the energy coordinates, `W^{1/2} A W^{-1/2}` with `W` the
    /// energy weights of [`Self::energy_weights`] on the layout `y`: the same eigenvalues, and
    /// the energy norm becomes the Euclidean one. For an energy-conserving pair it is
    /// skew-symmetric, so a dense eigenvalue solve of it is accurate to `eps |A|`, while one of
    /// `A` itself carries the conditioning of `W^{1/2}` (cells from `1e-6` to `1e-2`, `rho` and
    /// `1 / mu` apart by orders of magnitude): on the refined layouts that round-off shows as
    /// a spurious spectral abscissa of `~1e-2` of the radius.
    ///
    /// # Errors
    /// A layout `y` that is not sorted in `[0, 1]`.
    pub fn elastic_operator_in_energy_coordinates(
        &self,
        y: &[f64],
        material: &Material,
    ) -> Result<CsrMatrix, ShearBandError> {
        let w = self.energy_weights(y, material)?;
        let mut a = self.elastic_operator(material);
        for i in 0..a.nrows() {
            let range = a.pattern().row_range(i);
            let cols = a.pattern().row(i).to_vec();
            for (v, &j) in a.values_mut()[range].iter_mut().zip(&cols) {
                *v *= (w[i] / w[j]).sqrt();
            }
        }
        Ok(a)
    }

    /// The stability audit ([`msph::audit`]) of [`Self::elastic_operator`] with `opts` (give
    /// [`Self::energy_weights`] for the numerical abscissa in the energy norm).
    ///
    /// # Errors
    /// Bad weights in `opts`, or a dense eigenvalue solve that failed.
    pub fn elastic_audit(
        &self,
        material: &Material,
        opts: AuditOptions,
    ) -> Result<AuditReport, ShearBandError> {
        Ok(audit(&self.elastic_operator(material), &opts)?)
    }
}

/// `a` with the rows `rows` emptied (their entries set to zero).
pub(crate) fn zero_rows(a: &CsrMatrix, rows: &[usize]) -> CsrMatrix {
    let mut out = a.clone();
    for &i in rows {
        let r = out.pattern().row_range(i);
        out.values_mut()[r].iter_mut().for_each(|v| *v = 0.0);
    }
    out
}

/// The RMS over the interior velocity points (the particles, or the staggered scheme's
/// velocity points) with `y <= y_max` of the odd-even component
/// `(v[i-1] - 2 v[i] + v[i+1]) / 4` of the velocity (a pure mode `c + (-1)^i A` gives `A`; a
/// smooth profile `|v''| Delta^2 / 4`): the measure of the module docs' table, with
/// [`super::run::CORE_Y`] as `y_max`. `NaN` if no interior particle lies there.
pub fn odd_even_rms(snapshot: &super::measure::Snapshot, y_max: f64) -> f64 {
    let (y, v) = (&snapshot.y_v, &snapshot.v);
    let d: Vec<f64> = (1..v.len().saturating_sub(1))
        .take_while(|&i| y[i] <= y_max)
        .map(|i| (v[i - 1] - 2.0 * v[i] + v[i + 1]) / 4.0)
        .collect();
    (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
}
