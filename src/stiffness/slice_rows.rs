//! The loaded mesh law slice by slice, for a mesh that repeats only over a
//! long span: the gear's tooth-to-tooth errors with the pinion's (the
//! hunting period, lcm(z1, z2) mesh periods: 48 pinion revolutions and a
//! merged table of about 24 GB for the seed pair).
//!
//! The force is the same sum as the merged table's (gear-physics.md §9.4),
//! `F = Σ_ij k_ij max(p + τ δ̇ min(1, p/ramp), 0)` over the slices with
//! `p = δ − g_ij > 0`, evaluated directly: every slice within reach of a
//! grid of pinion angles over the span the rest of the mesh repeats in (one
//! revolution without faults) is stored with its gap *without* the gear's
//! tooth errors, its stiffness and friction arm, the gear tooth of its pair
//! and where on that tooth's active profile it lies. The gear's terms of
//! the gap (its position error with the flank's sign, minus its profile
//! deviation on the drive flank's path: [`GapModel::slices`]) are added at
//! the time of the evaluation, for the gear tooth the pair has in the
//! current revolution of that span. The gaps of a slice are additive in the
//! errors (ISO 21771 §7: a deviation moves the flank along its normal), so
//! the sum is the full model's exactly, up to the tabulated profile
//! deviation's linear interpolation (1 in [`PROFILE_POINTS`]², under
//! 10⁻⁴ of a form deviation's amplitude). Rows are interpolated linearly,
//! as in the merged table: the force between two grid angles is the
//! weighted mean of the two rows' forces.
//!
//! The cost is the slices within reach per evaluation (two rows of about
//! 150 for `seed-errors`: 1.30 µs, about 33 times the merged table's
//! search, divan `loaded_force_1000_evaluations`): the price of a mesh that
//! never repeats within memory.

use super::gap_table::ContactForce;
use super::loaded::{GapModel, SliceGap};

/// Intervals of each gear tooth's tabulated profile deviation over its
/// active profile.
pub const PROFILE_POINTS: usize = 512;

/// One slice of one row (32 bytes): its gap without the gear's tooth
/// errors, its stiffness and friction arm (roll from T1, at the path end in
/// corner contact), where its gear tooth's profile deviation is read (the
/// interval `pj` of the tabulated deviation and the weight `pw` in it;
/// `pj = NO_PROFILE`: not at all), the gear tooth at the span's first
/// revolution with its friction group in the top bit (set: recess).
#[derive(Debug, Clone, Copy)]
#[repr(C)]
struct Slice {
    gap: f64,
    k: f64,
    arm: f64,
    pw: f32,
    pj: u16,
    tooth_group: u16,
}

/// `Slice::pj` of a slice whose gap takes no profile deviation.
const NO_PROFILE: u16 = u16::MAX;
/// The recess bit of `Slice::tooth_group`.
const RECESS: u16 = 1 << 15;

/// The slices of every row, and the gear's tooth errors they take.
#[derive(Debug, Clone)]
pub struct SliceRows {
    /// Rows per span (the period of everything but the gear's tooth errors).
    rows: usize,
    inv_dtheta: f64,
    /// Spans in the whole period, and how far the gear's tooth numbers
    /// advance from one span to the next.
    spans: i64,
    shift: i64,
    teeth: i64,
    start: Vec<u32>,
    slices: Vec<Slice>,
    /// The gear's position error of each tooth with the flank's sign, m.
    pitch: Vec<f64>,
    /// Each gear tooth's profile deviation at `PROFILE_POINTS + 1` points
    /// over its active profile (empty: none), m.
    profile: Vec<f64>,
    /// Largest |gear error| any slice can take, m: a row's slices are sorted
    /// by gap, so the walk stops at the first whose gap less this is above
    /// the deflection.
    error_bound: f64,
}

impl SliceRows {
    /// The rows of `full` (its gaps with every error) over `span_revs`
    /// pinion revolutions at about `dtheta`, repeating with the gear's
    /// tooth errors over `period_revs` (a multiple of `span_revs`). Returns
    /// the rows and the grid step.
    pub fn build(
        full: &GapModel,
        faulty: bool,
        span_revs: u32,
        period_revs: u32,
        dtheta: f64,
    ) -> (SliceRows, f64) {
        use rayon::prelude::*;
        use std::f64::consts::PI;
        let (base, _) = full.without_gear_tooth_errors();
        let p = &full.model.pair;
        let z1 = p.gears[0].teeth as usize;
        let z2 = p.gears[1].teeth;
        let per_pitch = ((2.0 * PI / z1 as f64 / dtheta).round() as usize).max(1);
        let span_revs = span_revs.max(1);
        let n = per_pitch * z1 * span_revs as usize;
        let dtheta = 2.0 * PI * f64::from(span_revs) / n as f64;
        let pitch_roll = p.roll_pitch_m;
        let has_profile = !full.mods.profile_errors[1].is_empty();
        let rows: Vec<Vec<Slice>> = (0..n)
            .into_par_iter()
            .map_init(Vec::new, |buf: &mut Vec<SliceGap>, i| {
                base.slices(i as f64 * dtheta, faulty, buf);
                super::loaded::sort_by_gap(buf);
                buf.iter()
                    .map(|s| {
                        let (tooth, _, xi) = full.gear_site(s);
                        let arm = s.roll_m - s.outside_m;
                        // The interval and weight of ξ in the tabulated deviation.
                        let (pj, pw) = match xi {
                            Some(x) if has_profile => {
                                let x = x.clamp(0.0, 1.0) * PROFILE_POINTS as f64;
                                let j = (x as usize).min(PROFILE_POINTS - 1);
                                (j as u16, (x - j as f64) as f32)
                            }
                            _ => (NO_PROFILE, 0.0),
                        };
                        Slice {
                            gap: s.gap_m,
                            k: s.stiffness_n_per_m,
                            arm,
                            pw,
                            pj,
                            tooth_group: tooth as u16 | if arm >= pitch_roll { RECESS } else { 0 },
                        }
                    })
                    .collect()
            })
            .collect();
        // The flank's sign (the same for every slice of a model).
        let sign = full.flank_sign();
        let mut start = Vec::with_capacity(n + 1);
        start.push(0u32);
        let mut slices = Vec::with_capacity(rows.iter().map(Vec::len).sum());
        for r in rows {
            slices.extend(r);
            start.push(slices.len() as u32);
        }
        let m = &full.mods;
        let pitch: Vec<f64> = (0..z2).map(|t| sign * m.pitch(1, t)).collect();
        let profile: Vec<f64> = if m.profile_errors[1].is_empty() {
            Vec::new()
        } else {
            (0..z2)
                .flat_map(|t| {
                    (0..=PROFILE_POINTS)
                        .map(move |j| m.profile(1, t, j as f64 / PROFILE_POINTS as f64))
                })
                .collect()
        };
        let error_bound = (0..z2 as usize)
            .map(|t| {
                let prof = profile
                    .get(t * (PROFILE_POINTS + 1)..(t + 1) * (PROFILE_POINTS + 1))
                    .map_or(0.0, |r: &[f64]| {
                        r.iter().fold(0.0f64, |m, v| m.max(v.abs()))
                    });
                let p: &Vec<f64> = &pitch;
                p[t].abs() + prof
            })
            .fold(0.0, f64::max);
        // One span later every pair number is `span_revs z1` higher; on the
        // back flanks (mirrored, pair −J) the gear tooth number falls.
        let advance = i64::from(span_revs) * z1 as i64;
        let rows = SliceRows {
            rows: n,
            inv_dtheta: 1.0 / dtheta,
            spans: i64::from((period_revs / span_revs).max(1)),
            shift: if sign < 0.0 { -advance } else { advance },
            teeth: i64::from(z2),
            start,
            slices,
            pitch,
            profile,
            error_bound,
        };
        (rows, dtheta)
    }

    /// Rows over the whole period.
    pub fn total_rows(&self) -> usize {
        self.rows * self.spans as usize
    }

    /// Slices stored (32 bytes each).
    pub fn stored_slices(&self) -> usize {
        self.slices.len()
    }

    /// Row `i` of the span and the span's number, for row `idx` of the period.
    #[inline(always)]
    fn split(&self, idx: i64) -> (usize, i64) {
        let idx = idx.rem_euclid(self.rows as i64 * self.spans);
        ((idx % self.rows as i64) as usize, idx / self.rows as i64)
    }

    /// Gear tooth `tooth`'s error terms at slice `s` (the position error
    /// with its sign, less the profile deviation where the slice takes it), m.
    #[inline(always)]
    fn gear_error(&self, tooth: usize, s: &Slice) -> f64 {
        let mut e = self.pitch[tooth];
        if s.pj != NO_PROFILE {
            let at = tooth * (PROFILE_POINTS + 1) + usize::from(s.pj);
            if let Some(&[a, b]) = self.profile.get(at..at + 2).and_then(|r| r.first_chunk()) {
                e -= a + f64::from(s.pw) * (b - a);
            }
        }
        e
    }

    /// One row's slices with the gear tooth numbers of span `span` that may
    /// have gaps below `d`, each with its full gap.
    #[inline(always)]
    fn each(&self, i: usize, span: i64, d: f64, mut f: impl FnMut(&Slice, f64)) {
        let shift = (span * self.shift).rem_euclid(self.teeth);
        let (a, b) = (self.start[i] as usize, self.start[i + 1] as usize);
        let reach = d + self.error_bound;
        for s in &self.slices[a..b] {
            if s.gap >= reach {
                break;
            }
            let mut t = i64::from(s.tooth_group & !RECESS) + shift;
            if t >= self.teeth {
                t -= self.teeth;
            }
            f(s, s.gap + self.gear_error(t as usize, s));
        }
    }

    /// One row's force at deflection `d`, damping velocity `v = τ δ̇`.
    #[inline(always)]
    fn row_force(&self, i: usize, span: i64, d: f64, v: f64, inv_ramp: f64) -> ContactForce {
        // Sums in registers, the friction group as a 0/1 weight (an indexed
        // accumulator would chain every slice through a store and a load).
        let (mut k, mut f_all, mut f_rec, mut m_all, mut m_rec) = (0.0, 0.0, 0.0, 0.0, 0.0);
        self.each(i, span, d, |s, g| {
            let p = d - g;
            if p <= 0.0 {
                return;
            }
            k += s.k;
            let f = s.k * (p + v * (p * inv_ramp).min(1.0)).max(0.0);
            let r = f64::from(u8::from(s.tooth_group & RECESS != 0));
            f_all += f;
            f_rec += r * f;
            m_all += f * s.arm;
            m_rec += r * f * s.arm;
        });
        ContactForce {
            force_n: f_all,
            stiffness_n_per_m: k,
            load_n: [f_all - f_rec, f_rec],
            load_roll_nm: [m_all - m_rec, m_rec],
        }
    }

    /// The loaded mesh law at pinion angle `theta`, as
    /// [`super::loaded::GapTable::force_hinted`]: rows interpolated linearly.
    pub fn force(&self, theta: f64, d: f64, dd: f64, tau: f64, ramp: f64) -> ContactForce {
        let x = theta * self.inv_dtheta;
        let xf = x.floor();
        let w = x - xf;
        let (i, span) = self.split(xf as i64);
        let (j, next) = self.split(xf as i64 + 1);
        let (v, inv_ramp) = (tau * dd, 1.0 / ramp);
        let a = self.row_force(i, span, d, v, inv_ramp);
        let b = self.row_force(j, next, d, v, inv_ramp);
        let l = |x: f64, y: f64| x + w * (y - x);
        let mut out = ContactForce {
            force_n: 0.0,
            stiffness_n_per_m: l(a.stiffness_n_per_m, b.stiffness_n_per_m),
            load_n: [l(a.load_n[0], b.load_n[0]), l(a.load_n[1], b.load_n[1])],
            load_roll_nm: [
                l(a.load_roll_nm[0], b.load_roll_nm[0]),
                l(a.load_roll_nm[1], b.load_roll_nm[1]),
            ],
        };
        out.force_n = out.load_n[0] + out.load_n[1];
        out
    }

    /// Tangent stiffness of row `idx` of the period at deflection `d`.
    pub fn row_stiffness(&self, idx: usize, d: f64) -> f64 {
        let (i, span) = self.split(idx as i64);
        let mut k = 0.0;
        self.each(i, span, d, |s, g| {
            if g < d {
                k += s.k;
            }
        });
        k
    }
}
