//! The frequency response of the nonlinear mesh by continuation
//! (`gearscope response`, issue 28): for each speed of a sweep the settled
//! periodic response, started from the previous speed's final state, swept
//! up and down, so that contact loss, the softening jump and the hysteresis
//! between the two directions show.
//!
//! **Method** (Kahraman & Singh, JSV 142 (1990) 49–75, the frequency
//! response of a spur pair with backlash by harmonic balance and digital
//! simulation; Blankenship & Kahraman, JSV 185 (1995) and Kahraman &
//! Blankenship, J. Appl. Mech. 64 (1997), the jumps measured on a spur-gear
//! rig): numerical continuation by sequential simulation, the simplest of the
//! continuation methods (Nayfeh & Balachandran, *Applied Nonlinear Dynamics*,
//! Wiley 1995, ch. 6: each point's transient starts from the last point's attractor,
//! so a branch is followed until it ceases to exist and then jumps). Each point
//! settles by the run's own criterion ([`crate::dynamics::SETTLE_TOLERANCE`]
//! over the repeat period) and records [`RECORD_REVOLUTIONS`] pinion
//! revolutions (or one repeat period if longer). A run ends after whole repeat periods
//! and whole pinion revolutions, so the next one starts at the same mesh
//! phase: exactly for the healthy pair and a fault on the pinion (both
//! repeat once per pinion revolution); a fault on the gear repeats every
//! `z2 / gcd(z1, z2)` mesh periods, which the recorded revolutions do not
//! end on, so there the continued state meets the fault at another phase
//! and the settling takes longer (the attractor is the same). The up and down branches
//! are independent (the down branch starts from the static state at the top
//! speed), so they run in parallel, as do the torques.
//!
//! **Figures per point**: the mean, RMS (of the alternating part) and peak
//! of the DTE, the dynamic factor `max F / F̄` with `F̄ = |T_p| / r_b1` (the
//! mesh-force definition of the dynamic factor, ISO 6336-1's K_v: the
//! ratio of the largest dynamic to the static tooth load), the fraction of
//! recorded samples in contact loss (δ < 0, drive flanks apart, or back-flank
//! contact), whether the point settled.
//!
//! **The linear natural frequency** beside it: [`crate::analysis::linear`]
//! (at the loaded mean tangent stiffness at the static deflection; the
//! primary resonance where `f_m = f_n`, the superharmonic where `2 f_m = f_n`).

use rayon::prelude::*;

use crate::analysis::{Cache, Linear, Prepared, RunOptions, linearise, prepare};
use crate::config::Case;
use crate::dynamics::{DynamicsError, Response};

/// Pinion revolutions recorded per point (at least one repeat period).
pub const RECORD_REVOLUTIONS: u32 = 4;

/// Points of a sweep at most.
pub const MAX_POINTS: usize = 2000;

/// Which way the speed is swept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Up,
    Down,
    Both,
}

impl Direction {
    /// The branches the direction sweeps.
    pub fn branches(self) -> &'static [Branch] {
        match self {
            Direction::Up => &[Branch::Up],
            Direction::Down => &[Branch::Down],
            Direction::Both => &[Branch::Up, Branch::Down],
        }
    }
}

/// One branch of the response: swept up or down.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Branch {
    Up,
    Down,
}

impl Branch {
    pub fn name(self) -> &'static str {
        match self {
            Branch::Up => "up",
            Branch::Down => "down",
        }
    }
}

/// The settled response at one speed of one branch.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Point {
    pub rpm: f64,
    pub mesh_frequency_hz: f64,
    pub branch: Branch,
    pub dte_mean_m: f64,
    /// RMS of the DTE less its mean.
    pub dte_rms_m: f64,
    pub dte_peak_m: f64,
    pub dte_min_m: f64,
    /// Largest mesh force over the static `|T_p| / r_b1`.
    pub dynamic_factor: f64,
    /// Recorded samples in contact loss (drive flanks apart or back-flank contact).
    pub contact_loss_fraction: f64,
    pub settled: bool,
    /// Pinion revolutions spent settling.
    pub settle_revolutions: f64,
    /// Whether the point started from the previous point's final state.
    pub continued: bool,
    pub steps_per_mesh: u32,
    /// Wall time of the point, s.
    pub seconds: f64,
}

/// A jump: the largest change of the peak DTE between neighbouring points of
/// a branch, if it exceeds [`JUMP_RATIO`].
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Jump {
    pub branch: Branch,
    /// The two speeds it lies between, in the branch's order, rpm.
    pub between_rpm: [f64; 2],
    /// Peak DTE before and after, m.
    pub dte_peak_m: [f64; 2],
}

impl Jump {
    /// "sweeping up: between 17000 and 18000 rpm the peak DTE goes 12.34 → 56.78 µm"
    /// (the words the table and the recording's guide share).
    pub fn words(&self) -> String {
        format!(
            "sweeping {}: between {:.0} and {:.0} rpm the peak DTE goes {:.2} → {:.2} µm",
            self.branch.name(),
            self.between_rpm[0],
            self.between_rpm[1],
            self.dte_peak_m[0] * 1e6,
            self.dte_peak_m[1] * 1e6
        )
    }
}

impl Curve {
    /// The speeds where up and down differ, "10000, 11000" (rpm).
    pub fn hysteresis_words(&self) -> String {
        let list: Vec<String> = self
            .hysteresis_rpm
            .iter()
            .map(|r| format!("{r:.0}"))
            .collect();
        list.join(", ")
    }
}

/// Neighbouring points whose peak DTE changes by more than this factor jump.
pub const JUMP_RATIO: f64 = 1.3;
/// Up and down differ (hysteresis) where their peak DTE differs by more than this share.
pub const HYSTERESIS_SHARE: f64 = 0.05;

/// The response of one torque.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Curve {
    pub torque_nm: f64,
    /// The condition swept: "healthy" or "faulty".
    pub condition: &'static str,
    pub linear: Linear,
    /// The up branch in increasing speed, then the down branch in decreasing.
    pub points: Vec<Point>,
    pub jumps: Vec<Jump>,
    /// Speeds at which up and down differ by more than [`HYSTERESIS_SHARE`], rpm.
    pub hysteresis_rpm: Vec<f64>,
}

/// Why a response could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum ResponseError {
    #[error("--rpm {0}: {1}")]
    Speeds(String, String),
    #[error("at {rpm:.0} rpm, {torque_nm} N·m ({branch}): {source}")]
    Dynamics {
        rpm: f64,
        torque_nm: f64,
        branch: &'static str,
        source: DynamicsError,
    },
}

/// The speeds of `A:B[:N]` (rpm; N points, evenly spaced, 25 if not given).
pub fn parse_speeds(text: &str) -> Result<Vec<f64>, ResponseError> {
    let bad = |why: &str| ResponseError::Speeds(text.to_string(), why.to_string());
    let parts: Vec<&str> = text.split(':').collect();
    if !(2..=3).contains(&parts.len()) {
        return Err(bad("expected A:B or A:B:N (rpm from A to B in N points)"));
    }
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let (a, b) = match (num(parts[0]), num(parts[1])) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(bad("A and B must be numbers (rpm)")),
    };
    if !(a > 0.0 && b > a && b <= 1e6) {
        return Err(bad("allowed is 0 < A < B ≤ 1000000 rpm"));
    }
    let n = match parts.get(2) {
        Some(s) => match s.trim().parse::<usize>() {
            Ok(n) if (2..=MAX_POINTS).contains(&n) => n,
            _ => {
                return Err(bad(&format!(
                    "N must be a whole number in [2, {MAX_POINTS}]"
                )));
            }
        },
        None => 25,
    };
    Ok((0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect())
}

/// `case` at torque `torque_nm` and speed `rpm`, recording a response point's span.
pub fn point_case(case: &Case, torque_nm: f64, rpm: f64) -> Case {
    let mut c = case.clone();
    c.operating.pinion_torque_nm = torque_nm;
    c.operating.pinion_speed_rad_s = crate::config::rad_s_from_rpm(rpm);
    c.dynamics.record_revolutions = Some(RECORD_REVOLUTIONS);
    c
}

/// The figures of one settled response.
fn point(r: &Response, rpm: f64, fm: f64, branch: Branch, force: f64, seconds: f64) -> Point {
    let d = &r.dte_m;
    let n = d.len().max(1) as f64;
    let mean = d.iter().sum::<f64>() / n;
    let rms = (d.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Point {
        rpm,
        mesh_frequency_hz: fm,
        branch,
        dte_mean_m: mean,
        dte_rms_m: rms,
        dte_peak_m: max(d),
        dte_min_m: d.iter().copied().fold(f64::INFINITY, f64::min),
        dynamic_factor: max(&r.force_n) / force,
        contact_loss_fraction: r.separated_fraction(),
        settled: r.settled,
        settle_revolutions: r.settle_time_s * crate::config::rad_s_from_rpm(rpm)
            / (2.0 * std::f64::consts::PI),
        continued: r.continued,
        steps_per_mesh: r.steps_per_mesh,
        seconds,
    }
}

/// One branch of one torque: the speeds in the branch's order, each started
/// from the last one's final state.
fn branch(
    p: &Prepared,
    case: &Case,
    speeds: &[f64],
    branch: Branch,
    faulty: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Point>, ResponseError> {
    let torque = case.operating.pinion_torque_nm;
    let force = torque.abs() / case.pair.gears[0].base_radius_m;
    let order: Vec<f64> = match branch {
        Branch::Up => speeds.to_vec(),
        Branch::Down => speeds.iter().rev().copied().collect(),
    };
    let mut drivetrain = p.drivetrain;
    let mut solver = p.solver;
    solver.record_revolutions = Some(RECORD_REVOLUTIONS.max(period_revolutions(p, faulty)));
    let mut out = Vec::with_capacity(order.len());
    for rpm in order {
        let t0 = std::time::Instant::now();
        drivetrain.pinion_speed_rad_s = crate::config::rad_s_from_rpm(rpm);
        let r = p
            .simulate_with(&drivetrain, &solver, faulty)
            .map_err(|source| ResponseError::Dynamics {
                rpm,
                torque_nm: torque,
                branch: branch.name(),
                source,
            })?;
        solver.start = r.final_state;
        let fm = drivetrain.mesh_frequency_hz();
        out.push(point(
            &r,
            rpm,
            fm,
            branch,
            force,
            t0.elapsed().as_secs_f64(),
        ));
        progress();
    }
    Ok(out)
}

/// Pinion revolutions of the swept condition's repeat period.
fn period_revolutions(p: &Prepared, faulty: bool) -> u32 {
    let z1 = u64::from(p.geometry.stiffness.model.pair.gears[0].teeth);
    let periods = if faulty && p.geometry.stiffness.faulty.is_some() {
        p.repeat_mesh_periods
    } else {
        p.healthy_repeat_mesh_periods
    };
    u32::try_from(periods.div_ceil(z1.max(1))).unwrap_or(u32::MAX)
}

/// The jumps of a branch (in its own order).
fn jumps(points: &[Point]) -> Vec<Jump> {
    points
        .windows(2)
        .filter(|w| {
            let (a, b) = (w[0].dte_peak_m.abs(), w[1].dte_peak_m.abs());
            a.max(b) > JUMP_RATIO * a.min(b).max(1e-300)
        })
        .map(|w| Jump {
            branch: w[0].branch,
            between_rpm: [w[0].rpm, w[1].rpm],
            dte_peak_m: [w[0].dte_peak_m, w[1].dte_peak_m],
        })
        .collect()
}

/// The frequency response of `case` at each of `torques` over `speeds`
/// (rpm, increasing), swept as `direction` says, of the healthy or the
/// faulty condition; `progress` is told after every point.
pub fn frequency_response(
    case: &Case,
    torques: &[f64],
    speeds: &[f64],
    direction: Direction,
    faulty: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Curve>, ResponseError> {
    let cache = Cache::default();
    let prepared: Vec<(Case, Prepared)> = torques
        .iter()
        .map(|&t| {
            let c = point_case(case, t, speeds.first().copied().unwrap_or(1000.0));
            let p = prepare(
                &c,
                &RunOptions {
                    cache: Some(&cache),
                    recording: false,
                },
                &|_| {},
            );
            (c, p)
        })
        .collect();
    let faulty = faulty && !case.faults.is_empty();
    let jobs: Vec<(usize, Branch)> = (0..torques.len())
        .flat_map(|i| direction.branches().iter().map(move |&b| (i, b)))
        .collect();
    let done = jobs
        .par_iter()
        .map(|&(i, b)| branch(&prepared[i].1, &prepared[i].0, speeds, b, faulty, progress))
        .collect::<Result<Vec<_>, _>>()?;
    let mut curves: Vec<Curve> = prepared
        .iter()
        .map(|(c, p)| Curve {
            torque_nm: c.operating.pinion_torque_nm,
            condition: if faulty { "faulty" } else { "healthy" },
            linear: linearise(p, c),
            points: Vec::new(),
            jumps: Vec::new(),
            hysteresis_rpm: Vec::new(),
        })
        .collect();
    for (&(i, _), pts) in jobs.iter().zip(done) {
        curves[i].jumps.extend(jumps(&pts));
        curves[i].points.extend(pts);
    }
    for c in &mut curves {
        let up: Vec<&Point> = c.points.iter().filter(|p| p.branch == Branch::Up).collect();
        let down: Vec<&Point> = c
            .points
            .iter()
            .filter(|p| p.branch == Branch::Down)
            .collect();
        c.hysteresis_rpm = up
            .iter()
            .filter_map(|u| {
                let d = down.iter().find(|d| d.rpm == u.rpm)?;
                let scale = u.dte_peak_m.abs().max(d.dte_peak_m.abs()).max(1e-300);
                ((u.dte_peak_m - d.dte_peak_m).abs() > HYSTERESIS_SHARE * scale).then_some(u.rpm)
            })
            .collect();
    }
    Ok(curves)
}

/// The response as a markdown table per torque.
pub fn markdown(curves: &[Curve]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    for c in curves {
        let l = &c.linear;
        let _ = writeln!(
            s,
            "\n{} N·m, {}: linear natural frequency {:.0} Hz at the loaded mean stiffness (over the mesh cycle {:.0}–{:.0} Hz; {:.0} Hz at the nominal curve's mean), primary resonance expected near {:.0} rpm, superharmonic near {:.0} rpm\n",
            c.torque_nm,
            c.condition,
            l.natural_frequency_hz,
            l.natural_frequency_range_hz[0],
            l.natural_frequency_range_hz[1],
            l.natural_frequency_nominal_mean_hz,
            l.primary_resonance_rpm,
            l.superharmonic_rpm
        );
        let _ = writeln!(
            s,
            "| branch | speed (rpm) | mesh frequency (Hz) | DTE mean / RMS / peak (µm) | dynamic factor | contact loss | settled |\n|---|---|---|---|---|---|---|"
        );
        for p in &c.points {
            let _ = writeln!(
                s,
                "| {} | {:.0} | {:.1} | {:.2} / {:.3} / {:.2} | {:.3} | {:.1} % | {} |",
                p.branch.name(),
                p.rpm,
                p.mesh_frequency_hz,
                p.dte_mean_m * 1e6,
                p.dte_rms_m * 1e6,
                p.dte_peak_m * 1e6,
                p.dynamic_factor,
                100.0 * p.contact_loss_fraction,
                if p.settled { "yes" } else { "no" }
            );
        }
        for j in &c.jumps {
            let _ = writeln!(s, "\njump {}", j.words());
        }
        if !c.hysteresis_rpm.is_empty() {
            let _ = writeln!(
                s,
                "\nup and down differ by more than {:.0} % at {} rpm (hysteresis)",
                HYSTERESIS_SHARE * 100.0,
                c.hysteresis_words()
            );
        }
    }
    s
}
