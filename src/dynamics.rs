//! Torsional dynamic model of the pair (the seed paper's model) and its
//! fixed-step RK4 solver.
//!
//! Equations (seed paper, with gear-physics.md §3.2 and §7 for the projection
//! and the friction signs), in deviation coordinates `x_i = θ_i − Ω_i t`:
//!
//! ```text
//! I_p ẍ1 = T_p − r_b1 F − M_1
//! I_g ẍ2 = r_b2 F − T_g + M_2
//! δ = r_b1 x1 − r_b2 x2 − e(t)       (dynamic transmission error, transverse)
//! F = k_t(θ) δ + c_m δ̇               (in contact; 0 when δ < 0, back flank past the backlash)
//! M_i = μ F A_i(θ)                    (Coulomb friction, signed load-weighted arms)
//! ```
//!
//! `k_t` is the stiffness along the transverse line of action from
//! [`crate::stiffness`]: with `k_n` the normal stiffness, `k_t = k_n cos² β_b`,
//! which is the cos β projection of the paper applied exactly once (the paper
//! writes `cos β`; for β = 14° the difference between cos² β_b and the paper's
//! single cos β on a normal stiffness is 4 %).
//! Mesh damping `c_m = 2 ζ_m √(k̄ m_e)` with `m_e = (r_b1²/I_p + r_b2²/I_g)⁻¹`.
//! Static transmission error `e(t) = e_1 sin(2π f_m t)`.
//!
//! Solver: classical RK4 with the step an integer fraction of the mesh period.
//! The stiffness is evaluated at each stage time, clamped to the inside of the
//! step (`t + ε`, `t + h/2`, `t + h − ε`), so a stiffness jump that falls on a
//! step boundary is taken from the step's own side: a stepped stiffness whose
//! jumps are step-aligned keeps fourth order, and a smooth one keeps it too.
//! The output sample rate is the step rate.

use std::f64::consts::PI;

/// What the mesh provides at a pinion angle:
/// `[k (N/m), w_a, X1_a (m), w_r, X1_r (m)]`: the stiffness, then the load
/// fraction and load-weighted mean distance from T1 of the slices before the
/// pitch point (approach) and after it (recess).
pub trait MeshExcitation {
    fn at(&self, theta: f64) -> [f64; 5];
    /// Mean stiffness (for the damping coefficient and the step choice).
    fn mean_stiffness(&self) -> f64;
    fn max_stiffness(&self) -> f64;
    /// Period of the excitation in pinion angle: a whole number of revolutions.
    fn period_rad(&self) -> f64 {
        2.0 * PI
    }
}

impl MeshExcitation for crate::stiffness::StiffnessCurve {
    fn at(&self, theta: f64) -> [f64; 5] {
        crate::stiffness::StiffnessCurve::at(self, theta)
    }
    fn mean_stiffness(&self) -> f64 {
        self.mean()
    }
    fn max_stiffness(&self) -> f64 {
        self.max()
    }
    fn period_rad(&self) -> f64 {
        2.0 * PI * self.revolutions as f64
    }
}

/// A constant or analytic excitation (tests, what-if studies).
pub struct FnExcitation<F: Fn(f64) -> [f64; 5]> {
    pub f: F,
    pub mean: f64,
    pub max: f64,
}

impl<F: Fn(f64) -> [f64; 5]> MeshExcitation for FnExcitation<F> {
    fn at(&self, theta: f64) -> [f64; 5] {
        (self.f)(theta)
    }
    fn mean_stiffness(&self) -> f64 {
        self.mean
    }
    fn max_stiffness(&self) -> f64 {
        self.max
    }
}

/// Parameters of the torsional model, SI.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Torsional {
    pub pinion_inertia_kg_m2: f64,
    pub gear_inertia_kg_m2: f64,
    pub base_radius_m: [f64; 2],
    pub pinion_torque_nm: f64,
    /// Load torque on the gear without friction, `T_p r_b2 / r_b1`; the solver
    /// uses the friction-balanced value it reports in [`Response::gear_torque_nm`].
    pub gear_torque_nm: f64,
    pub pinion_speed_rad_s: f64,
    pub teeth_pinion: u32,
    pub mesh_damping_ratio: f64,
    pub friction_coefficient: f64,
    pub ste_amplitude_m: f64,
    /// Backlash along the line of action (back-flank contact beyond it).
    pub backlash_m: f64,
    /// Length of the line of action between the tangency points T1 and T2.
    pub line_of_action_m: f64,
}

impl Torsional {
    pub fn from_case(case: &crate::config::Case, inertia: [f64; 2]) -> Torsional {
        let p = &case.pair;
        let rb = [p.gears[0].base_radius_m, p.gears[1].base_radius_m];
        let d = &case.dynamics;
        Torsional {
            pinion_inertia_kg_m2: inertia[0],
            gear_inertia_kg_m2: inertia[1],
            base_radius_m: rb,
            pinion_torque_nm: case.operating.pinion_torque_nm,
            gear_torque_nm: case.operating.pinion_torque_nm * rb[1] / rb[0],
            pinion_speed_rad_s: case.operating.pinion_speed_rad_s,
            teeth_pinion: p.gears[0].teeth,
            mesh_damping_ratio: d.mesh_damping_ratio,
            friction_coefficient: d.friction_coefficient,
            ste_amplitude_m: d.ste_amplitude_m,
            // Zero-backlash design: take a nominal 0.1 m_n so that back-flank
            // contact is possible but only after a real separation.
            backlash_m: p.backlash_base_m.max(0.1 * p.normal_module_m),
            line_of_action_m: p.line_of_action_m,
        }
    }

    /// Equivalent mass along the line of action.
    pub fn equivalent_mass_kg(&self) -> f64 {
        let [r1, r2] = self.base_radius_m;
        1.0 / (r1 * r1 / self.pinion_inertia_kg_m2 + r2 * r2 / self.gear_inertia_kg_m2)
    }

    pub fn mesh_frequency_hz(&self) -> f64 {
        self.teeth_pinion as f64 * self.pinion_speed_rad_s / (2.0 * PI)
    }
}

/// Solver settings.
#[derive(Debug, Clone, Copy)]
pub struct SolverOptions {
    /// Steps per mesh period; `None`: from the highest natural frequency.
    pub steps_per_mesh: Option<u32>,
    /// Pinion revolutions to record after the transient; `None`: enough for 1 Hz resolution.
    pub record_revolutions: Option<u32>,
    /// Largest number of revolutions spent settling.
    pub max_settle_revolutions: u32,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            steps_per_mesh: None,
            record_revolutions: None,
            max_settle_revolutions: 40,
        }
    }
}

/// Why a simulation stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// The state became NaN/∞ or grew without bound.
    #[error(
        "the dynamic response diverged at t = {time_s:.6} s (|δ| = {dte_m:.3e} m); hint: raise dynamics.steps_per_mesh_period or check the torque and damping"
    )]
    Diverged { time_s: f64, dte_m: f64 },
    /// The step is too coarse for the highest natural frequency.
    #[error(
        "dynamics.steps_per_mesh_period = {given}: too coarse for the highest natural frequency {fn_hz:.0} Hz; use at least {needed}"
    )]
    StepTooCoarse { given: u32, needed: u32, fn_hz: f64 },
}

/// Recorded response.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Response {
    pub dt_s: f64,
    pub steps_per_mesh: u32,
    /// Time from the start of recording.
    pub time_s: Vec<f64>,
    /// Dynamic transmission error δ, m.
    pub dte_m: Vec<f64>,
    /// δ̇, m/s.
    pub velocity_m_s: Vec<f64>,
    /// δ̈, m/s².
    pub acceleration_m_s2: Vec<f64>,
    /// Mesh force F, N.
    pub force_n: Vec<f64>,
    /// Stiffness used in each step, N/m.
    pub stiffness_n_per_m: Vec<f64>,
    /// Pinion angle (nominal) at each sample, rad.
    pub pinion_angle_rad: Vec<f64>,
    /// Friction power (≤ 0), W.
    pub friction_power_w: Vec<f64>,
    /// Load torque used: balances T_p and the mean friction moments.
    pub gear_torque_nm: f64,
    /// Speed deviations of pinion and gear from the nominal speeds, rad/s.
    pub speed_deviation_rad_s: [Vec<f64>; 2],
    /// Time spent settling before recording.
    pub settle_time_s: f64,
    /// Revolution-to-revolution change of the DTE when recording began.
    pub settle_change: f64,
    /// Recorded samples with δ < 0 (tooth separation).
    pub separated_samples: usize,
    /// Recorded samples in back-flank contact.
    pub back_contact_samples: usize,
    /// Static deflection at the start, F0/k(0).
    pub static_dte_m: f64,
    /// Natural frequency `√(k_max/m_e)/2π`.
    pub natural_frequency_hz: f64,
    pub mesh_damping_n_s_per_m: f64,
}

/// Steps per mesh period so that the highest natural period has ≥ 20 steps,
/// rounded up to a power of two, at least 32.
pub fn auto_steps(model: &Torsional, k_max: f64) -> u32 {
    let fnat = (k_max / model.equivalent_mass_kg()).sqrt() / (2.0 * PI);
    let need = (20.0 * fnat / model.mesh_frequency_hz()).ceil() as u32;
    need.next_power_of_two().max(32)
}

/// Integrate the model.
pub fn simulate(
    model: &Torsional,
    mesh: &impl MeshExcitation,
    opts: &SolverOptions,
) -> Result<Response, DynamicsError> {
    let me = model.equivalent_mass_kg();
    let k_mean = mesh.mean_stiffness();
    let k_max = mesh.max_stiffness();
    let fnat = (k_max / me).sqrt() / (2.0 * PI);
    let fm = model.mesh_frequency_hz();
    let min_steps = (6.0 * fnat / fm).ceil() as u32;
    let steps = match opts.steps_per_mesh {
        Some(n) if n < min_steps => {
            return Err(DynamicsError::StepTooCoarse {
                given: n,
                needed: min_steps,
                fn_hz: fnat,
            });
        }
        Some(n) => n,
        None => auto_steps(model, k_max),
    };
    let z1 = model.teeth_pinion;
    let steps_per_rev = steps as u64 * z1 as u64;
    let dt = 1.0 / (fm * steps as f64);
    let omega = model.pinion_speed_rad_s;
    let [rb1, rb2] = model.base_radius_m;
    let (ip, ig) = (model.pinion_inertia_kg_m2, model.gear_inertia_kg_m2);
    let cm = 2.0 * model.mesh_damping_ratio * (k_mean * me).sqrt();
    let mu = model.friction_coefficient;
    let bl = model.backlash_m;
    let ste = |t: f64| -> (f64, f64) {
        if model.ste_amplitude_m == 0.0 {
            return (0.0, 0.0);
        }
        let w = 2.0 * PI * fm;
        (
            model.ste_amplitude_m * (w * t).sin(),
            model.ste_amplitude_m * w * (w * t).cos(),
        )
    };
    // Mesh force for deflection d, rate dd, stiffness k.
    let force = |d: f64, dd: f64, k: f64| -> f64 {
        if d > 0.0 {
            (k * d + cm * dd).max(0.0)
        } else if d < -bl {
            (k * (d + bl) + cm * dd).min(0.0)
        } else {
            0.0
        }
    };
    let loa = model.line_of_action_m;
    let omega2 = omega * rb1 / rb2;
    // Friction moments (M1, M2) per unit normal force and the friction power factor,
    // with the sliding direction λ = sign(ω1 X1 − ω2 X2) from the actual speeds
    // of each group (approach, recess): power = −μ F Σ w |v_s| ≤ 0.
    let friction = |y: &[f64; 4], ex: &[f64; 5]| -> (f64, f64, f64) {
        let (w1, w2) = (omega + y[2], omega2 + y[3]);
        let (mut m1, mut m2, mut p) = (0.0, 0.0, 0.0);
        for (w, x1) in [(ex[1], ex[2]), (ex[3], ex[4])] {
            if w > 0.0 {
                let x2 = loa - x1;
                let vs = w1 * x1 - w2 * x2;
                let lam = vs.signum();
                m1 += lam * w * x1;
                m2 += lam * w * x2;
                p -= w * vs.abs();
            }
        }
        (m1, m2, p)
    };
    // The mesh excitation at the three stage times of every step of one
    // excitation period, tabulated once: the step is an integer fraction of the
    // mesh period, so step i and step i + period see the same mesh angles.
    let eps = 1e-9 * dt;
    let period_steps = ((mesh.period_rad() / omega / dt).round() as u64).max(1);
    let table: Vec<[[f64; 5]; 3]> = (0..period_steps)
        .map(|i| {
            let t = i as f64 * dt;
            [
                mesh.at(omega * (t + eps)),
                mesh.at(omega * (t + 0.5 * dt)),
                mesh.at(omega * (t + dt - eps)),
            ]
        })
        .collect();
    // Load torque that balances the input torque and the mean friction moments
    // at the nominal speeds, so the rigid-body motion keeps its nominal speed
    // (a speed-controlled drive): with Ā_i the mean signed friction arms per unit
    // normal force, F̄ = T_p / (r_b1 + μ Ā1) and T_g = r_b2 F̄ + μ F̄ Ā2.
    let (a1_mean, a2_mean) = {
        let (mut s1, mut s2) = (0.0, 0.0);
        for row in &table {
            let (a1, a2, _) = friction(&[0.0; 4], &row[1]);
            s1 += a1;
            s2 += a2;
        }
        (s1 / table.len() as f64, s2 / table.len() as f64)
    };
    let f_mean = model.pinion_torque_nm / (rb1 + mu * a1_mean);
    let gear_torque = rb2 * f_mean + mu * f_mean * a2_mean;
    // State [x1, x2, v1, v2]; k and friction arms from the excitation at the stage time,
    // clamped inside the step so a jump on a step boundary is taken from the step's own side.
    let rhs = |t: f64, y: &[f64; 4], ex: &[f64; 5]| -> [f64; 4] {
        let (e, de) = ste(t);
        let d = rb1 * y[0] - rb2 * y[1] - e;
        let dd = rb1 * y[2] - rb2 * y[3] - de;
        let f = force(d, dd, ex[0]);
        let (a1, a2, _) = friction(y, ex);
        let m1 = mu * f.abs() * a1;
        let m2 = mu * f.abs() * a2;
        [
            y[2],
            y[3],
            (model.pinion_torque_nm - rb1 * f - m1) / ip,
            (rb2 * f - gear_torque + m2) / ig,
        ]
    };
    // Static start: δ0 = F̄/k(0) carried by the pinion deviation.
    let k0 = mesh.at(0.0)[0].max(k_mean * 1e-3);
    let f0 = f_mean;
    let static_dte = f0 / k0;
    let mut y = [static_dte / rb1 + ste(0.0).0 / rb1, 0.0, 0.0, 0.0];
    let mut t = 0.0;
    let mut step: u64 = 0;
    let scale = static_dte.abs().max(1e-9);
    let advance = |y: &mut [f64; 4], t: f64, step: u64| -> [f64; 5] {
        let [ex0, exm, ex1] = table[(step % period_steps) as usize];
        let k1 = rhs(t, y, &ex0);
        let y2 = add(y, &k1, 0.5 * dt);
        let k2 = rhs(t + 0.5 * dt, &y2, &exm);
        let y3 = add(y, &k2, 0.5 * dt);
        let k3 = rhs(t + 0.5 * dt, &y3, &exm);
        let y4 = add(y, &k3, dt);
        let k4 = rhs(t + dt, &y4, &ex1);
        let ex = ex1;
        for i in 0..4 {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        ex
    };
    let dte_of = |y: &[f64; 4], t: f64| rb1 * y[0] - rb2 * y[1] - ste(t).0;
    // Settle: compare one revolution of DTE with the previous one.
    let mut prev_rev: Vec<f64> = Vec::new();
    let mut settle_change = f64::INFINITY;
    let mut revs = 0;
    while revs < opts.max_settle_revolutions.max(2) {
        let mut this_rev = Vec::with_capacity(steps_per_rev as usize);
        for _ in 0..steps_per_rev {
            advance(&mut y, t, step);
            step += 1;
            t = step as f64 * dt;
            let d = dte_of(&y, t);
            if !d.is_finite() || d.abs() > 1e4 * scale + 1.0 {
                return Err(DynamicsError::Diverged {
                    time_s: t,
                    dte_m: d,
                });
            }
            this_rev.push(d);
        }
        revs += 1;
        if !prev_rev.is_empty() {
            let num = this_rev
                .iter()
                .zip(&prev_rev)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let den = this_rev
                .iter()
                .map(|a| a.abs())
                .fold(0.0, f64::max)
                .max(1e-300);
            settle_change = num / den;
            if settle_change < 1e-6 && revs >= 2 {
                break;
            }
        }
        prev_rev = this_rev;
    }
    let settle_time = t;
    let fr = omega / (2.0 * PI);
    let rec_revs = opts
        .record_revolutions
        .unwrap_or_else(|| fr.ceil() as u32)
        .max(1);
    let n = (steps_per_rev * rec_revs as u64) as usize;
    let mut r = Response {
        dt_s: dt,
        steps_per_mesh: steps,
        settle_time_s: settle_time,
        settle_change,
        static_dte_m: static_dte,
        natural_frequency_hz: fnat,
        mesh_damping_n_s_per_m: cm,
        gear_torque_nm: gear_torque,
        ..Default::default()
    };
    for v in [
        &mut r.time_s,
        &mut r.dte_m,
        &mut r.velocity_m_s,
        &mut r.acceleration_m_s2,
        &mut r.force_n,
        &mut r.stiffness_n_per_m,
        &mut r.pinion_angle_rad,
        &mut r.friction_power_w,
    ] {
        v.reserve(n);
    }
    for v in r.speed_deviation_rad_s.iter_mut() {
        v.reserve(n);
    }
    let t_rec0 = t;
    for _ in 0..n {
        let ex = advance(&mut y, t, step);
        step += 1;
        t = step as f64 * dt;
        let (e, de) = ste(t);
        let d = rb1 * y[0] - rb2 * y[1] - e;
        let dd = rb1 * y[2] - rb2 * y[3] - de;
        if !d.is_finite() || d.abs() > 1e4 * scale + 1.0 {
            return Err(DynamicsError::Diverged {
                time_s: t,
                dte_m: d,
            });
        }
        let a = rhs(t, &y, &ex);
        // δ̈ = r_b1 ẍ1 − r_b2 ẍ2 − ë
        let w = 2.0 * PI * fm;
        let dd2 = rb1 * a[2] - rb2 * a[3] + model.ste_amplitude_m * w * w * (w * t).sin();
        let f = force(d, dd, ex[0]);
        if d < -bl {
            r.back_contact_samples += 1;
        } else if d < 0.0 {
            r.separated_samples += 1;
        }
        // Friction power −M1 ω1 + M2 ω2 = −μ F Σ w |v_s|.
        let (a1, a2, _) = friction(&y, &ex);
        let pf = -mu * f.abs() * a1 * (omega + y[2]) + mu * f.abs() * a2 * (omega2 + y[3]);
        r.time_s.push(t - t_rec0);
        r.dte_m.push(d);
        r.velocity_m_s.push(dd);
        r.acceleration_m_s2.push(dd2);
        r.force_n.push(f);
        r.stiffness_n_per_m.push(ex[0]);
        r.pinion_angle_rad.push(omega * t);
        r.friction_power_w.push(pf);
        r.speed_deviation_rad_s[0].push(y[2]);
        r.speed_deviation_rad_s[1].push(y[3]);
    }
    Ok(r)
}

fn add(y: &[f64; 4], k: &[f64; 4], h: f64) -> [f64; 4] {
    [
        y[0] + h * k[0],
        y[1] + h * k[1],
        y[2] + h * k[2],
        y[3] + h * k[3],
    ]
}

/// Headline figures of a response.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Peaks {
    pub max_dte_m: f64,
    pub max_velocity_m_s: f64,
    pub max_acceleration_m_s2: f64,
    pub max_force_n: f64,
    /// Peak-to-peak DTE.
    pub dte_pp_m: f64,
}

impl Response {
    pub fn peaks(&self) -> Peaks {
        let mx = |v: &[f64]| v.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let (lo, hi) = self
            .dte_m
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        Peaks {
            max_dte_m: mx(&self.dte_m),
            max_velocity_m_s: mx(&self.velocity_m_s),
            max_acceleration_m_s2: mx(&self.acceleration_m_s2),
            max_force_n: mx(&self.force_n),
            dte_pp_m: hi - lo,
        }
    }

    pub fn sample_rate_hz(&self) -> f64 {
        1.0 / self.dt_s
    }

    /// Times of the largest |acceleration| in each pinion revolution, and the
    /// mean spacing between them (the impulse period).
    pub fn impulse_spacing(&self, pinion_speed_rad_s: f64) -> Option<f64> {
        let per_rev = (2.0 * PI / pinion_speed_rad_s / self.dt_s).round() as usize;
        if per_rev == 0 || self.acceleration_m_s2.len() < 2 * per_rev {
            return None;
        }
        let times: Vec<f64> = self
            .acceleration_m_s2
            .chunks_exact(per_rev)
            .enumerate()
            .map(|(c, chunk)| {
                let (i, _) = chunk.iter().enumerate().fold((0, 0.0), |(bi, bv), (i, v)| {
                    if v.abs() > bv { (i, v.abs()) } else { (bi, bv) }
                });
                self.time_s[c * per_rev + i]
            })
            .collect();
        let n = times.len();
        Some((times[n - 1] - times[0]) / (n - 1) as f64)
    }
}
