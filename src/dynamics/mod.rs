//! Dynamic models of the pair and their solvers.
//!
//! Three models share one mesh law (stiffness, damping, STE, backlash, friction):
//! the seed paper's **torsional** model (two rotations), a
//! **lateral–torsional–axial** model (each gear also moves on its bearings
//! along the line of action and axially) and a **single-dof** model (the
//! relative coordinate only, friction-free: the torsional model's vibrating
//! part when μ = 0, and the reference for the solver's speed).
//!
//! Drivetrain equations (seed paper, with gear-physics.md §3.2 and §7 for the
//! projection and the friction signs), in deviation coordinates `x_i = θ_i − Ω_i t`:
//!
//! ```text
//! I_p ẍ1 = T_p − r_b1 F − M_1
//! I_g ẍ2 = r_b2 F − T_g + M_2
//! δ = r_b1 x1 − r_b2 x2 − e(t)       (dynamic transmission error, transverse)
//! F = Σ_ij k_ij max(δ − g_ij + τ δ̇ min(1, (δ − g_ij)/ramp), 0) over δ > g_ij   (loaded law, θ actual)
//! F = (k_t(Ω t) δ + c_m δ̇)⁺                                                   (nominal-path law)
//! M_i = μ F_n A_i(θ)                  (Coulomb friction on the normal load, signed load-weighted arms)
//! ```
//!
//! The loaded law (default, gear-physics.md §9.4, [`crate::stiffness::loaded`])
//! takes the no-load gaps `g_ij` of every pair and slice, also outside the
//! path of contact, with damping `c_ij = τ k_ij` (τ = c_m / k̄) carried by the
//! slices in contact only, at the actual pinion angle; the back flanks carry
//! beyond the backlash with their own gaps.
//!
//! `k_t` is the stiffness along the transverse line of action from
//! [`crate::stiffness`]: with `k_n` the normal stiffness, `k_t = k_n cos² β_b`,
//! which is the cos β projection of the paper applied exactly once (the paper
//! writes `cos β`; for β = 14° the difference between cos² β_b and the paper's
//! single cos β on a normal stiffness is 4 %).
//! Mesh damping `c_m = 2 ζ_m √(k̄ m_e)` with `m_e = (r_b1²/I_p + r_b2²/I_g)⁻¹`.
//! Static transmission error `e(t) = e_0 + Σ_h e_h sin(2π h f_m t)`, h = 1..4
//! (defaults all zero: the paper gives no STE amplitudes; the stiffness
//! variation alone is the parametric excitation).
//!
//! Lateral–torsional–axial model (the helical-pair model of Kahraman, "Effect
//! of axial vibrations on the dynamics of a helical gear pair", J. Vib. Acoust.
//! 115 (1993) 33–39, reduced to the line-of-action and axial directions):
//! `y_i` along the transverse line of action, `z_i` axial, bearings
//! `k_y, c_y, k_z, c_z` per gear,
//!
//! ```text
//! δ = r_b1 x1 − r_b2 x2 + y1 − y2 + tan β_b (z1 − z2) − e(t)
//! F = k_t δ + c_m δ̇   (transverse line-of-action component), F_a = F tan β_b (axial)
//! m1 ÿ1 + c_y1 ẏ1 + k_y1 y1 = −F        m2 ÿ2 + c_y2 ẏ2 + k_y2 y2 = F
//! m1 z̈1 + c_z1 ż1 + k_z1 z1 = −F_a      m2 z̈2 + c_z2 ż2 + k_z2 z2 = F_a
//! ```
//!
//! which follows from the normal deflection `δ_n = cos β_b (transverse) + sin β_b
//! (axial)` and `F_n = k_n δ_n`, `k_t = k_n cos² β_b`: the transverse component is
//! `F_n cos β_b`, the axial one `F_n sin β_b`. Bearing damping `c = 2 ζ_b √(k m)`
//! with the seed paper's ζ_b = 0.05. Default bearing stiffness 6.56e8 N/m
//! radial and axial, the value of Chen & Shao, Eng. Fail. Anal. 18 (2011)
//! 2149–2164 (gear-physics.md §4.2). The friction force acts across the line
//! of action; its bearing reaction (the off-line-of-action direction) is not
//! modelled, only its moments.
//!
//! Solver: classical RK4 with the step an integer fraction of the mesh period.
//! The stiffness is evaluated at each stage time, clamped to the inside of the
//! step (`t + ε`, `t + h/2`, `t + h − ε`), so a stiffness jump that falls on a
//! step boundary is taken from the step's own side: a stepped stiffness whose
//! jumps are step-aligned keeps fourth order, and a smooth one keeps it too.
//! The output sample rate is the step rate. An adaptive Dormand–Prince 5(4)
//! ([`solver::DormandPrince`]) integrates the same equations with the
//! stiffness at the exact stage time, as a cross-check, and is sampled on the
//! same grid through its dense output.

pub mod solver;

mod drive;
mod excitation;
mod mesh_law;
mod models;
mod profile;

use std::f64::consts::PI;

pub use crate::config::{DynamicModel, SolverKind, SolverName};
pub use drive::{MIN_SETTLE_PERIODS, auto_steps, auto_steps_f64};
pub use excitation::{Excitation, FnExcitation, LoadedMesh, MeshExcitation, Repeating};
pub use mesh_law::{FrictionModel, FrictionName, SLIDING_REGULARISATION_M_S, benedict_kelley};
pub use profile::SpeedProfile;

/// Bearings of the lateral–torsional–axial model, SI.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Bearings {
    /// Masses carried by the pinion and gear bearings.
    pub masses_kg: [f64; 2],
    /// Stiffness along the line of action and axially, the same for both gears.
    pub radial_n_per_m: f64,
    pub axial_n_per_m: f64,
    pub damping_ratio: f64,
}

impl Bearings {
    /// `[c_y1, c_y2, c_z1, c_z2]` from `c = 2 ζ_b √(k m)`.
    pub fn damping_n_s_per_m(&self) -> [f64; 4] {
        let c = |k: f64, m: f64| 2.0 * self.damping_ratio * (k * m).sqrt();
        let [m1, m2] = self.masses_kg;
        [
            c(self.radial_n_per_m, m1),
            c(self.radial_n_per_m, m2),
            c(self.axial_n_per_m, m1),
            c(self.axial_n_per_m, m2),
        ]
    }
}

/// Parameters of the dynamic model, SI.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Drivetrain {
    pub model: DynamicModel,
    pub pinion_inertia_kg_m2: f64,
    pub gear_inertia_kg_m2: f64,
    pub base_radius_m: [f64; 2],
    pub base_helix_angle_rad: f64,
    pub pinion_torque_nm: f64,
    /// Load torque on the gear without friction, `T_p r_b2 / r_b1`; the solver
    /// uses the friction-balanced value it reports in [`Response::gear_torque_nm`].
    pub gear_torque_nm: f64,
    pub pinion_speed_rad_s: f64,
    pub teeth_pinion: u32,
    pub mesh_damping_ratio: f64,
    pub friction_coefficient: f64,
    pub friction_model: FrictionModel,
    /// Mean contact-line length `ε_α b / cos β_b` (load per unit length for Benedict–Kelley).
    pub mean_contact_length_m: f64,
    /// STE mean and first four mesh-harmonic amplitudes.
    pub ste_mean_m: f64,
    pub ste_harmonics_m: [f64; 4],
    /// Eccentricity of pinion and gear (m) and its phase (rad): a static
    /// transmission error `e_i sin(Ω_i t + φ_i)` at each shaft's rate. A
    /// centre off its axis by `e` moves every contact point along the fixed
    /// line of action by the projection of `e`, which turns with the wheel:
    /// amplitude `e` (to first order; the change of centre distance it also
    /// causes is left out; Velex & Maatar, JSV 191 (1996) 629–660, §2, treat
    /// eccentricities the same way).
    pub eccentricity_m: [f64; 2],
    pub eccentricity_phase_rad: [f64; 2],
    /// Backlash along the line of action (back-flank contact beyond it).
    pub backlash_m: f64,
    /// Length of the line of action between the tangency points T1 and T2.
    pub line_of_action_m: f64,
    pub bearings: Bearings,
}

impl Drivetrain {
    /// `inertia` and `mass` of pinion and gear (from the config or the solid bodies).
    pub fn from_case(case: &crate::config::Case, inertia: [f64; 2], mass: [f64; 2]) -> Drivetrain {
        let p = &case.pair;
        let rb = [p.gears[0].base_radius_m, p.gears[1].base_radius_m];
        let d = &case.dynamics;
        Drivetrain {
            model: d.model,
            pinion_inertia_kg_m2: inertia[0],
            gear_inertia_kg_m2: inertia[1],
            base_radius_m: rb,
            base_helix_angle_rad: p.base_helix_angle_rad,
            pinion_torque_nm: case.operating.pinion_torque_nm,
            gear_torque_nm: case.operating.pinion_torque_nm * rb[1] / rb[0],
            pinion_speed_rad_s: case.operating.pinion_speed_rad_s,
            teeth_pinion: p.gears[0].teeth,
            mesh_damping_ratio: d.mesh_damping_ratio,
            friction_coefficient: d.friction_coefficient,
            friction_model: d.friction_model,
            mean_contact_length_m: p.contact_ratio_transverse * p.face_width_m
                / p.base_helix_angle_rad.cos(),
            ste_mean_m: d.ste_mean_m,
            ste_harmonics_m: d.ste_harmonics_m,
            eccentricity_m: case.modifications.eccentricity_m,
            eccentricity_phase_rad: case.modifications.eccentricity_phase_rad,
            backlash_m: d.backlash_m,
            line_of_action_m: p.line_of_action_m,
            bearings: Bearings {
                masses_kg: mass,
                radial_n_per_m: d.bearing_stiffness_n_per_m[0],
                axial_n_per_m: d.bearing_stiffness_n_per_m[1],
                damping_ratio: d.bearing_damping_ratio,
            },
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

    /// Undamped natural frequencies (Hz, ascending, rigid-body mode left out)
    /// of the model linearised at mesh stiffness `k` (each model's own, in
    /// [`models`]).
    pub fn natural_frequencies_hz(&self, k: f64) -> Vec<f64> {
        models::natural_frequencies_hz(self, k)
    }
}

/// Solver settings.
#[derive(Debug, Clone, Copy)]
pub struct SolverOptions {
    /// Steps per mesh period (the output grid); `None`: from the highest natural frequency.
    pub steps_per_mesh: Option<u32>,
    /// Pinion revolutions to record after the transient; `None`: enough for 1 Hz resolution.
    pub record_revolutions: Option<u32>,
    /// Pinion revolutions spent settling at most: 120 by default (it was
    /// 40). With friction seed-spur repeats within [`SETTLE_TOLERANCE`] after
    /// 67 (healthy) and 53 (faulty) revolutions: its revolution-to-revolution
    /// change grows from 7e-4 to 1.7e-3 over the first 40 and then falls by
    /// four decades in the next 30, a slow drift of the mesh phase (the
    /// loaded law reads the actual pinion angle) while the mean friction
    /// moments come into balance, not a decay a shorter window could extrapolate.
    pub max_settle_revolutions: u32,
    pub solver: SolverKind,
    /// The state to start from instead of the static one: a previous run's
    /// [`Response::final_state`] (continuation over speed, `gearscope
    /// response`). That run ended after whole pinion revolutions, so at
    /// pinion angle 0 like this one's start (a fault on the gear is then met
    /// at another phase of its pattern: [`crate::response`]); the state holds
    /// deviations from the nominal rotation, which carry over to another speed.
    pub start: Option<State>,
}

/// Most components of a model's state ([`State`]).
pub const MAX_STATE: usize = 16;

/// A model's state vector, copied out of the solver (the first `len`
/// components of `values`). A state of another length than the model's is
/// not used: the run starts from the static state.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct State {
    pub len: usize,
    pub values: [f64; MAX_STATE],
}

impl State {
    /// The state `y` (components beyond [`MAX_STATE`] are not kept: no model has them).
    pub fn of(y: &[f64]) -> State {
        let mut values = [0.0; MAX_STATE];
        let len = y.len().min(MAX_STATE);
        values[..len].copy_from_slice(&y[..len]);
        State { len, values }
    }

    /// The state as an `N`-vector, if it has `N` components and all are finite.
    pub fn as_array<const N: usize>(&self) -> Option<[f64; N]> {
        (self.len == N && self.values[..N].iter().all(|v| v.is_finite()))
            .then(|| std::array::from_fn(|i| self.values[i]))
    }
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            steps_per_mesh: None,
            record_revolutions: None,
            max_settle_revolutions: 120,
            solver: SolverKind::Rk4,
            start: None,
        }
    }
}

/// Most RK4 steps per mesh period a run may take.
pub const MAX_STEPS_PER_MESH: u32 = 1 << 16;
/// Most recorded samples of one response (about 0.9 GiB of output).
pub const MAX_SAMPLES: u64 = 12_000_000;

/// Settling criterion: the largest revolution-to-revolution change of the
/// DTE, relative to its largest magnitude, below which recording starts.
pub const SETTLE_TOLERANCE: f64 = 1e-6;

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
    /// The highest natural frequency needs more steps than any run can take
    /// (an inertia or bearing mass far too small for the mesh stiffness).
    #[error(
        "the highest natural frequency {fn_hz:.3e} Hz needs {needed:.3e} RK4 steps per mesh period (at most {MAX_STEPS_PER_MESH}); check dynamics.pinion_inertia_kg_mm2, dynamics.gear_inertia_kg_mm2 and the bearing masses and stiffness: they are physically implausible for this mesh stiffness"
    )]
    TooStiff { needed: f64, fn_hz: f64 },
    /// The recorded response would not fit in memory.
    #[error(
        "the response would hold {samples:.3e} samples ({gib:.1} GiB; at most {MAX_SAMPLES} samples): lower dynamics.record_revolutions or dynamics.steps_per_mesh_period"
    )]
    TooManySamples { samples: f64, gib: f64 },
    /// The adaptive solver could not meet its tolerance.
    #[error("dynamics.solver = \"dormand-prince\": {0}; hint: loosen dynamics.solver_tolerance")]
    StepUnderflow(#[from] solver::StepUnderflow),
}

/// Pinion-bearing response of the lateral–torsional–axial model.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct BearingResponse {
    /// Pinion displacement, velocity and acceleration along the line of action.
    pub displacement_m: Vec<f64>,
    pub velocity_m_s: Vec<f64>,
    pub acceleration_m_s2: Vec<f64>,
    /// Pinion axial acceleration.
    pub axial_acceleration_m_s2: Vec<f64>,
}

/// Recorded response.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Response {
    pub model: &'static str,
    pub solver: &'static str,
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
    /// Pinion angle at each sample (actual: nominal plus the deviation), rad.
    pub pinion_angle_rad: Vec<f64>,
    /// Friction power (≤ 0), W.
    pub friction_power_w: Vec<f64>,
    /// Load torque used: balances T_p and the mean friction moments.
    pub gear_torque_nm: f64,
    /// Speed deviations of pinion and gear from the nominal speeds, rad/s.
    pub speed_deviation_rad_s: [Vec<f64>; 2],
    /// Pinion bearing (lateral–torsional–axial model only).
    pub bearing: Option<BearingResponse>,
    /// Time spent settling before recording.
    pub settle_time_s: f64,
    /// Revolution-to-revolution change of the DTE when recording began.
    pub settle_change: f64,
    /// Whether that change fell below [`SETTLE_TOLERANCE`] before the
    /// revolution cap: false means the response is not periodic (or decays
    /// too slowly) and was recorded from the cap on.
    pub settled: bool,
    /// Recorded samples with δ < 0 (tooth separation).
    pub separated_samples: usize,
    /// Recorded samples in back-flank contact.
    pub back_contact_samples: usize,
    /// Static deflection at the start, F0/k(0).
    pub static_dte_m: f64,
    /// Highest undamped natural frequency at the largest mesh stiffness.
    pub natural_frequency_hz: f64,
    /// All undamped natural frequencies at the largest mesh stiffness.
    pub natural_frequencies_hz: Vec<f64>,
    pub mesh_damping_n_s_per_m: f64,
    /// Recorded samples whose deflection exceeded the gap table's limit
    /// (loaded law: slices beyond it were left out, the force is too low there).
    pub beyond_gap_table_samples: usize,
    /// Mesh law: "loaded" (gaps, actual angle) or "nominal-path".
    pub contact: &'static str,
    /// Right-hand-side evaluations and rejected steps of the solver.
    pub rhs_evaluations: u64,
    pub rejected_steps: u64,
    /// The state after the last recorded sample (whole repeat periods after
    /// the start: mesh angle 0), to continue from ([`SolverOptions::start`]).
    #[serde(skip)]
    pub final_state: Option<State>,
    /// Whether the run started from [`SolverOptions::start`] (else the static state).
    pub continued: bool,
}

/// Integrate the model.
pub fn simulate(
    model: &Drivetrain,
    mesh: &impl MeshExcitation,
    opts: &SolverOptions,
) -> Result<Response, DynamicsError> {
    models::simulate(model, mesh, opts, None)
}

/// Integrate the model under a speed that follows `profile` from its first
/// point (a run-up, a coast-down): from the static state at the first
/// speed, without settling (a changing speed has no periodic steady state),
/// recording every step of the profile's duration. The drivetrain's
/// `pinion_speed_rad_s` sets the grid (take the profile's largest speed, so
/// every mesh period has at least the steps the grid asks for).
/// With `profile` `None`, [`simulate`].
pub fn simulate_profile(
    model: &Drivetrain,
    mesh: &impl MeshExcitation,
    opts: &SolverOptions,
    profile: Option<&SpeedProfile>,
) -> Result<Response, DynamicsError> {
    models::simulate(model, mesh, opts, profile)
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
    /// Largest pinion-bearing velocity and acceleration along the line of
    /// action (lateral–torsional–axial model only).
    pub max_bearing_velocity_m_s: Option<f64>,
    pub max_bearing_acceleration_m_s2: Option<f64>,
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
            max_bearing_velocity_m_s: self.bearing.as_ref().map(|b| mx(&b.velocity_m_s)),
            max_bearing_acceleration_m_s2: self.bearing.as_ref().map(|b| mx(&b.acceleration_m_s2)),
        }
    }

    /// Fraction of the recorded samples with the teeth apart (separated or in
    /// back-flank contact).
    pub fn separated_fraction(&self) -> f64 {
        (self.separated_samples + self.back_contact_samples) as f64
            / self.time_s.len().max(1) as f64
    }

    pub fn sample_rate_hz(&self) -> f64 {
        1.0 / self.dt_s
    }

    /// Times of the largest |acceleration| in each pinion revolution, and the
    /// mean spacing between them (the impulse period).
    pub fn impulse_spacing(&self, pinion_speed_rad_s: f64) -> Option<f64> {
        self.impulse_spacing_over(2.0 * PI / pinion_speed_rad_s)
    }

    /// Times of the largest |acceleration| in each interval of `period_s`
    /// from the start of recording (a revolution of the shaft a fault sits
    /// on: the gear's is `z2 / z1` pinion revolutions, a whole number
    /// `z2 × steps` of samples), and the mean spacing between them; `None`
    /// with fewer than two whole intervals recorded.
    pub fn impulse_spacing_over(&self, period_s: f64) -> Option<f64> {
        let per_rev = (period_s / self.dt_s).round();
        if !per_rev.is_finite() || per_rev < 1.0 {
            return None;
        }
        let per_rev = per_rev as usize;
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
