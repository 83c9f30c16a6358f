//! The driver every model shares: the time grid, the mesh law's load
//! balance, the static start, settling and recording (module docs of
//! [`crate::dynamics`] for the solver). A model only gives its equations
//! ([`Dofs`]).

use std::f64::consts::PI;

use super::excitation::Excitation;
use super::mesh_law::{MeshLaw, Rhs};
use super::models::Dofs;
use super::{
    BearingResponse, Drivetrain, DynamicsError, MAX_SAMPLES, MAX_STEPS_PER_MESH, MeshExcitation,
    Response, SETTLE_TOLERANCE, SolverKind, SolverOptions, solver,
};
use crate::stiffness::loaded::GapTable;

/// Steps per mesh period so that the highest natural period has ≥ 20 steps,
/// rounded up to a power of two, at least 32. The solver calls it once
/// [`MAX_STEPS_PER_MESH`] is checked; the work estimate calls
/// [`auto_steps_f64`] for any inertia.
pub fn auto_steps(model: &Drivetrain, k_max: f64) -> u32 {
    auto_steps_f64(model, k_max) as u32
}

/// [`auto_steps`] in floating point: no integer overflow for an absurd
/// inertia (infinite when the natural frequency is not finite).
pub fn auto_steps_f64(model: &Drivetrain, k_max: f64) -> f64 {
    let need = (20.0 * highest(model, k_max) / model.mesh_frequency_hz())
        .ceil()
        .max(1.0);
    if !need.is_finite() {
        return f64::INFINITY;
    }
    need.log2().ceil().exp2().max(32.0)
}

fn highest(model: &Drivetrain, k: f64) -> f64 {
    model
        .natural_frequencies_hz(k)
        .last()
        .copied()
        .unwrap_or(0.0)
}

/// Refuse, before anything is allocated, a natural frequency that needs more
/// than [`MAX_STEPS_PER_MESH`] steps (a tiny inertia makes the step count, and
/// with it the memory, grow without bound). Out of line: the solver loop
/// beside it stays small.
#[inline(never)]
fn check_stiffness(fnat: f64, fm: f64) -> Result<(), DynamicsError> {
    let needed = 20.0 * fnat / fm;
    if needed.is_nan() || needed > MAX_STEPS_PER_MESH as f64 {
        return Err(DynamicsError::TooStiff {
            needed,
            fn_hz: fnat,
        });
    }
    Ok(())
}

/// Refuse a response of more than [`MAX_SAMPLES`] samples before settling starts.
#[inline(never)]
fn check_samples(samples: u64) -> Result<(), DynamicsError> {
    if samples > MAX_SAMPLES {
        return Err(DynamicsError::TooManySamples {
            samples: samples as f64,
            gib: samples as f64 * 80.0 / (1u64 << 30) as f64,
        });
    }
    Ok(())
}

/// The time grid of a run, from the highest natural frequency.
struct Grid {
    /// Undamped natural frequencies at the largest mesh stiffness, and the highest.
    freqs: Vec<f64>,
    fnat: f64,
    /// Mesh frequency.
    fm: f64,
    steps: u32,
    steps_per_rev: u64,
    /// Recorded samples.
    samples: u64,
    dt: f64,
}

/// The grid of `model` on `mesh`, refused (before anything is allocated) when
/// it is too fine, too coarse for RK4 or too long.
fn grid(
    model: &Drivetrain,
    mesh: &impl MeshExcitation,
    opts: &SolverOptions,
) -> Result<Grid, DynamicsError> {
    let k_mean = mesh.mean_stiffness();
    // The loaded law stiffens as more slices close their gaps: take the step
    // from the stiffest active set within three times the mean static deflection.
    let k_max = match mesh.gaps() {
        Some(g) => mesh.max_stiffness().max(g.max_stiffness_at(
            3.0 * model.pinion_torque_nm.abs() / model.base_radius_m[0] / k_mean,
        )),
        None => mesh.max_stiffness(),
    };
    let freqs = model.natural_frequencies_hz(k_max);
    let fnat = freqs.last().copied().unwrap_or(0.0);
    let fm = model.mesh_frequency_hz();
    check_stiffness(fnat, fm)?;
    let min_steps = (6.0 * fnat / fm).ceil() as u32;
    let steps = match opts.steps_per_mesh {
        Some(n) if n < min_steps && opts.solver == SolverKind::Rk4 => {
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
    let rec_revs = opts
        .record_revolutions
        .unwrap_or_else(|| (model.pinion_speed_rad_s / (2.0 * PI)).ceil() as u32)
        .max(1);
    let samples = steps_per_rev * rec_revs as u64;
    check_samples(samples)?;
    Ok(Grid {
        freqs,
        fnat,
        fm,
        steps,
        steps_per_rev,
        samples,
        dt: 1.0 / (fm * steps as f64),
    })
}

/// Fewest repeat periods the settling compares, however long the period.
pub const MIN_SETTLE_PERIODS: u32 = 5;

/// The mesh excitation at the three stage times of every step of one
/// excitation period, tabulated once: the step is an integer fraction of the
/// mesh period, so step i and step i + period see the same mesh angles.
fn excitation_table(mesh: &impl MeshExcitation, omega: f64, dt: f64) -> Vec<[Excitation; 3]> {
    let period_steps = ((mesh.period_rad() / omega / dt).round() as u64).max(1);
    (0..period_steps)
        .map(|i| stage_times(i as f64 * dt, dt).map(|s| mesh.at(omega * s)))
        .collect()
}

/// The times the excitation of the step from `t` is read at for RK4's
/// stages: just after its start, its middle, just before its end (a
/// stiffness jump at a grid point is seen from inside the step).
#[inline(always)]
fn stage_times(t: f64, dt: f64) -> [f64; 3] {
    let eps = 1e-9 * dt;
    [t + eps, t + 0.5 * dt, t + dt - eps]
}

/// Static start: δ0 = F̄/k(0) (the loaded law: the static LTCA at θ = 0).
fn static_deflection(
    model: &Drivetrain,
    mesh: &impl MeshExcitation,
    gaps: Option<&GapTable>,
    f_mean: f64,
) -> f64 {
    match gaps {
        Some(g) if f_mean >= 0.0 => g.static_deflection(0.0, f_mean),
        // A reversed torque loads the back flanks, beyond the backlash.
        Some(g) => {
            let (table, angle) = match &g.back {
                Some(b) => (&b.0, b.1),
                None => (g, 0.0),
            };
            -model.backlash_m - table.static_deflection(angle, -f_mean)
        }
        None => f_mean / mesh.at(0.0)[0].max(mesh.mean_stiffness() * 1e-3),
    }
}

/// How the state moves from one grid point to the next.
enum Stepper<const N: usize> {
    Rk4,
    Adaptive(Box<solver::DormandPrince<N>>),
}

/// The stepper of `solver` starting from `y`; the adaptive one takes its
/// absolute tolerances from the model's component scales at deflection `scale`.
#[allow(clippy::too_many_arguments)]
fn stepper<const N: usize, S: Dofs<N>>(
    solver: SolverKind,
    sys: &S,
    law: &MeshLaw,
    mesh: &impl MeshExcitation,
    y: &[f64; N],
    g: &Grid,
    scale: f64,
) -> Stepper<N> {
    let (dt, fnat, fm) = (g.dt, g.fnat, g.fm);
    match solver {
        SolverKind::Rk4 => Stepper::Rk4,
        SolverKind::DormandPrince { rtol } => {
            let wn = 2.0 * PI * fnat;
            let sc = sys.scale(law, scale, wn);
            let f = |t: f64, y: &[f64; N]| sys.rhs(law, t, y, &mesh.at(law.angle(t)));
            Stepper::Adaptive(Box::new(solver::DormandPrince::new(
                0.0,
                *y,
                dt,
                rtol,
                std::array::from_fn(|i| rtol * sc[i]),
                0.25 / fnat.max(fm),
                &f,
            )))
        }
    }
}

/// A model's state moving along the grid.
struct Integrator<'a, const N: usize, S, M> {
    sys: &'a S,
    law: &'a MeshLaw<'a>,
    mesh: &'a M,
    table: &'a [[Excitation; 3]],
    stepper: Stepper<N>,
    dt: f64,
    /// Position in the excitation table, kept as a wrapping counter (no
    /// integer division per step).
    phase_step: u64,
    /// Divergence threshold scale: the static deflection.
    scale: f64,
}

impl<const N: usize, S: Dofs<N>, M: MeshExcitation> Integrator<'_, N, S, M> {
    /// Move the state from grid point `step` to `step + 1`; `k1`: the
    /// right-hand side at (t, y) when the caller already has it.
    #[inline(always)]
    fn advance(
        &mut self,
        y: &mut [f64; N],
        step: u64,
        k1: Option<&[f64; N]>,
    ) -> Result<(), DynamicsError> {
        let (sys, law, mesh, dt) = (self.sys, self.law, self.mesh, self.dt);
        let t = step as f64 * dt;
        let period_steps = self.table.len() as u64;
        if self.phase_step >= period_steps || step == 0 {
            self.phase_step = step % period_steps;
        }
        let idx = self.phase_step as usize;
        self.phase_step += 1;
        match &mut self.stepper {
            Stepper::Rk4 => {
                // Under a speed profile the stages' mesh angles do not repeat:
                // the excitation at each, as the table holds it at constant speed.
                let profiled;
                let ex = match law.profile {
                    None => &self.table[idx],
                    Some(_) => {
                        profiled = stage_times(t, dt).map(|s| mesh.at(law.angle(s)));
                        &profiled
                    }
                };
                let f = |t, y: &[f64; N], ex: &Excitation| sys.rhs(law, t, y, ex);
                solver::rk4_step(y, t, dt, ex, k1, f);
            }
            Stepper::Adaptive(dp) => {
                let adaptive_rhs =
                    |t: f64, y: &[f64; N]| sys.rhs(law, t, y, &mesh.at(law.angle(t)));
                *y = dp.state_at(t + dt, &adaptive_rhs)?
            }
        }
        Ok(())
    }

    /// A deflection that is not finite or far beyond the static one.
    fn check(&self, d: f64, t: f64) -> Result<(), DynamicsError> {
        if !d.is_finite() || d.abs() > 1e4 * self.scale + 1.0 {
            Err(DynamicsError::Diverged {
                time_s: t,
                dte_m: d,
            })
        } else {
            Ok(())
        }
    }

    /// Settle: compare one period of DTE (`steps_per_rev` steps: a pinion
    /// revolution, or the excitation's [`MeshExcitation::settle_period_rad`])
    /// with the previous one, until the change is below [`SETTLE_TOLERANCE`]
    /// or `max_periods` (at least two) have run. Returns the last change;
    /// `step` is the grid point reached.
    fn settle(
        &mut self,
        y: &mut [f64; N],
        step: &mut u64,
        steps_per_rev: u64,
        max_periods: u32,
    ) -> Result<f64, DynamicsError> {
        let mut prev_rev: Vec<f64> = Vec::new();
        let mut settle_change = f64::INFINITY;
        let mut revs = 0;
        while revs < max_periods.max(2) {
            let mut this_rev = Vec::with_capacity(steps_per_rev as usize);
            for _ in 0..steps_per_rev {
                self.advance(y, *step, None)?;
                *step += 1;
                let t = *step as f64 * self.dt;
                let d = self.sys.mesh(self.law, t, y).0;
                self.check(d, t)?;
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
                if settle_change < SETTLE_TOLERANCE {
                    break;
                }
            }
            prev_rev = this_rev;
        }
        Ok(settle_change)
    }

    /// Record `n` samples from grid point `step` into `r`. Returns the
    /// right-hand-side evaluations saved by reusing a recorded one.
    fn record(
        &mut self,
        y: &mut [f64; N],
        step: &mut u64,
        n: usize,
        r: &mut Response,
    ) -> Result<u64, DynamicsError> {
        let (sys, law, dt) = (self.sys, self.law, self.dt);
        let gaps = law.gaps;
        let period_steps = self.table.len() as u64;
        reserve(r, n);
        let mut bearing = BearingResponse::default();
        let t_rec0 = *step as f64 * dt;
        // The loaded law does not use the stage excitation, so the right-hand side
        // evaluated below to record a sample is the next RK4 step's first stage
        // exactly; the nominal-path law samples a stiffness jump from the side of
        // the step (end of this one, start of the next), so it evaluates again.
        let reuse_k1 = gaps.is_some();
        let mut k1: Option<[f64; N]> = None;
        let mut reused: u64 = 0;
        for _ in 0..n {
            let ex = match law.profile {
                None => self.table[(*step % period_steps) as usize][2],
                Some(_) => self
                    .mesh
                    .at(law.angle(stage_times(*step as f64 * dt, dt)[2])),
            };
            reused += u64::from(k1.is_some());
            self.advance(y, *step, k1.as_ref())?;
            *step += 1;
            let t = *step as f64 * dt;
            // One evaluation gives the sample (deflection, force, friction
            // power) and the next step's first stage.
            let Rhs {
                dy,
                deflection: (d, dd),
                mesh: (f, k, _),
                friction_power_w: pf,
            } = sys.rhs_full(law, t, y, &ex);
            self.check(d, t)?;
            if reuse_k1 {
                k1 = Some(dy);
            }
            if gaps.is_some_and(|g| d > g.gap_limit_m) {
                r.beyond_gap_table_samples += 1;
            }
            if d < -law.bl {
                r.back_contact_samples += 1;
            } else if d < 0.0 {
                r.separated_samples += 1;
            }
            let w = sys.speeds(law, t, y);
            let w_nominal = law.nominal_speeds(t);
            r.time_s.push(t - t_rec0);
            r.dte_m.push(d);
            r.velocity_m_s.push(dd);
            r.acceleration_m_s2.push(sys.mesh_acc(law, t, &dy));
            r.force_n.push(f);
            r.stiffness_n_per_m.push(k);
            r.pinion_angle_rad
                .push(law.angle(t) + sys.pinion_deviation(law, y));
            r.friction_power_w.push(pf);
            r.speed_deviation_rad_s[0].push(w[0] - w_nominal[0]);
            r.speed_deviation_rad_s[1].push(w[1] - w_nominal[1]);
            if let Some([yb, vb, ab, az]) = sys.bearing(y, &dy) {
                bearing.displacement_m.push(yb);
                bearing.velocity_m_s.push(vb);
                bearing.acceleration_m_s2.push(ab);
                bearing.axial_acceleration_m_s2.push(az);
            }
        }
        if !bearing.velocity_m_s.is_empty() {
            r.bearing = Some(bearing);
        }
        Ok(reused)
    }
}

/// Room for `n` samples in every recorded series.
fn reserve(r: &mut Response, n: usize) {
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
}

/// Integrate `sys`, the equations of `model`, over its grid: settle, then record.
pub(super) fn drive<const N: usize, S: Dofs<N>>(
    sys: &S,
    model: &Drivetrain,
    mesh: &impl MeshExcitation,
    opts: &SolverOptions,
    profile: Option<&super::SpeedProfile>,
) -> Result<Response, DynamicsError> {
    let mut g = grid(model, mesh, opts)?;
    if let Some(p) = profile {
        // Every step of the profile is recorded; nothing settles.
        g.samples = (p.duration_s() / g.dt).ceil().max(1.0) as u64;
        check_samples(g.samples)?;
    }
    let (dt, fnat) = (g.dt, g.fnat);
    let omega = model.pinion_speed_rad_s;
    let gaps = mesh.gaps();
    let mut law = MeshLaw::new(model, gaps, mesh.mean_stiffness(), g.fm);
    if !sys.has_friction() {
        law.mu = 0.0;
        law.friction = super::FrictionModel::Constant;
    }
    let table = excitation_table(mesh, omega, dt);
    law.regularise_for_step(dt);
    law.balance_load(&table, model.pinion_torque_nm);
    law.profile = profile;
    let law = law;
    let static_dte = static_deflection(model, mesh, gaps, law.f_mean);
    // The bearings deflected by F̄, or the state a previous run ended in.
    let given = opts.start.and_then(|s| s.as_array::<N>());
    let mut y = given.unwrap_or_else(|| sys.start(&law, static_dte, law.f_mean));
    let scale = static_dte.abs().max(1e-9);
    let stepper = stepper(opts.solver, sys, &law, mesh, &y, &g, scale);
    let mut run = Integrator {
        sys,
        law: &law,
        mesh,
        table: &table,
        stepper,
        dt,
        phase_step: 0,
        scale,
    };
    let mut step: u64 = 0;
    // The settling span: the response's repeat period on the step grid (one
    // pinion revolution is `z1 × steps`, a gear revolution `z2 × steps`), and
    // as many of them as fit in `max_settle_revolutions` pinion revolutions,
    // and at least [`MIN_SETTLE_PERIODS`]: the start's rigid-body transient,
    // which only the friction damps, lasts tens of revolutions (a response
    // that repeats over the 48-revolution hunting period of the seed pair
    // was still 3 % off after the third).
    let revs_per_period = mesh.settle_period_rad() / (2.0 * PI);
    let steps_per_period = (revs_per_period * g.steps_per_rev as f64).round().max(1.0) as u64;
    let max_periods = (f64::from(opts.max_settle_revolutions) / revs_per_period)
        .ceil()
        .clamp(f64::from(MIN_SETTLE_PERIODS), f64::from(u32::MAX)) as u32;
    let settle_change = match profile {
        None => run.settle(&mut y, &mut step, steps_per_period, max_periods)?,
        Some(_) => f64::NAN,
    };
    let n = g.samples as usize;
    let mut r = Response {
        model: model.model.name(),
        solver: match opts.solver {
            SolverKind::Rk4 => "rk4",
            SolverKind::DormandPrince { .. } => "dormand-prince",
        },
        dt_s: dt,
        steps_per_mesh: g.steps,
        settle_time_s: step as f64 * dt,
        settle_change,
        settled: settle_change < SETTLE_TOLERANCE,
        static_dte_m: static_dte,
        natural_frequency_hz: fnat,
        natural_frequencies_hz: g.freqs,
        mesh_damping_n_s_per_m: law.cm,
        gear_torque_nm: law.tg,
        contact: if gaps.is_some() {
            "loaded"
        } else {
            "nominal-path"
        },
        ..Default::default()
    };
    let reused = run.record(&mut y, &mut step, n, &mut r)?;
    r.final_state = Some(super::State::of(&y));
    r.continued = given.is_some();
    match &run.stepper {
        // Four stages per step, less the first stages taken from a recorded
        // sample, plus one evaluation per recorded sample.
        Stepper::Rk4 => r.rhs_evaluations = 4 * step - reused + n as u64,
        Stepper::Adaptive(dp) => {
            r.rhs_evaluations = dp.evaluations;
            r.rejected_steps = dp.rejected;
        }
    }
    Ok(r)
}
