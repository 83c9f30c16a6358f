//! Loaded tooth contact: the no-load gap of every tooth pair and slice
//! outside the nominal path of contact, the static loaded tooth contact
//! analysis (LTCA), and the gap table the dynamic mesh law evaluates.
//!
//! **Gap** (gear-physics.md §9.2; Munro, Morrish & Palmer, Proc. IMechE C 213
//! (1999): transmission error outside the normal path; Velex & Maatar, JSV 191
//! (1996): local deflection = structural displacement − initial separation).
//! For pair J (pinion tooth J mod z1, gear tooth J mod z2) and slice j, whose
//! involutes would touch on the transverse line of action at roll `x1` from T1,
//! the gap `g` is the extra rotation, as a displacement along the transverse
//! line of action, that brings the flanks into touch with the gear held:
//! `g = r_b1 Δθ1`. Rotating an involute by Δθ moves it along its normal by
//! `r_b Δθ` everywhere, so on the involute part `g` is the normal distance.
//! * On the path (`x_start ≤ x1 ≤ x_end`) the involutes touch: `g = 0`.
//! * Before it (approach) the **gear's tip corner** (radius `r_c2`: the tip
//!   circle, or a broken gear tooth's break radius) meets the pinion flank:
//!   `g = r_b1 (∠Q2 − c1 − ψ1(|Q2|))`, with `c1` the pinion tooth's centreline
//!   angle, `ψ1` the real profile's half angle (involute, trochoidal fillet)
//!   and `Q2` the corner in the pinion frame.
//! * After it (recess) the **pinion's tip corner** (its tip circle, or the
//!   break radius of a broken stump) meets the gear flank:
//!   `g = r_b2 (∠Q1 − c2 − ψ2(|Q1|))` about the gear centre (the gear turned
//!   back against its motion, which opens δ by `r_b2 Δθ2`).
//! * A corner beyond the other tooth's tip or below its root touches nothing:
//!   `g = ∞`.
//!
//! Coordinates: pinion centre at the origin turning counter-clockwise, gear
//! centre at `(a, 0)`; the involute of base radius `r_b` whose line-of-action
//! point has roll `ξ` from its tangency point has the polar angle
//! `φ0 − inv α(r)` at radius r, `φ0 = ∠T + ξ/r_b` (T the tangency point:
//! `−α_wt` for the pinion, `π − α_wt` about the gear centre for the gear).
//!
//! **Modifications** add to the gap (ISO 21771 §7, profile and helix
//! modifications): tip relief `C_a ((L_a − d)/L_a)^q` where the contact lies
//! within the roll length `L_a` of a tooth's tip (d the roll distance to the
//! tip's path end; q = 1 linear, 2 parabolic), the full `C_a` on that tip's
//! corner; lead crowning `C_β (2z/b − 1)²`; and the position error of each
//! tooth (`e_J > 0`: the tooth lags, the gap opens). The gaps therefore hold
//! the unloaded transmission error of the geometry: a separate STE input
//! (`dynamics.ste_*`) would count the same error twice, which is why it stays
//! zero by default and the loaded law does not need it.
//!
//! **Slice stiffness in corner contact**: the compliance at the nearest end of
//! the slice's window of involute contact (gear-physics.md §9.2, first step).
//!
//! **Static LTCA** (gear-physics.md §9.3): in [`super::ltca`] ([`solve_sorted`],
//! [`solve_coupled`], [`static_analysis`]).
//!
//! **Dynamic law** (gear-physics.md §9.4): [`GapTable`] holds the sorted gaps
//! and prefix sums over a grid of pinion angles, per angle interval so that
//! one search gives the exact linear interpolation between rows, with the
//! back flanks' own table ([`GapModel::back_flank`], [`back_phase`]).

use std::f64::consts::PI;

use super::MeshModel;
pub use super::gap_table::{Breakpoint, ContactForce, GapTable};
pub use super::ltca::{
    StaticAnalysis, StaticPoint, solve_coupled, solve_sorted, sort_by_gap, static_analysis,
};
pub use super::modifications::{Accuracy, Modifications, ReliefShape, TipRelief};
use crate::gear::{GearPair, Member};

pub use crate::config::ContactLaw;

/// Half angle of a flank at radius `r`: the exact involute above the form
/// circle, the generated fillet below it.
fn half_angle(g: &crate::gear::GearGeom, r: f64) -> f64 {
    if r >= g.form_radius_m {
        g.involute_half_angle(r)
    } else {
        g.profile.half_angle_at(r)
    }
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// Pinion and gear tooth centreline angles (fixed frame; the gear's about its
/// own centre) for the pair whose involutes meet at roll `x1` from T1.
fn centrelines(pair: &GearPair, x1: f64) -> [f64; 2] {
    let aw = pair.working_pressure_angle_rad;
    let [g1, g2] = &pair.gears;
    let x2 = pair.line_of_action_m - x1;
    [
        -aw + x1 / g1.base_radius_m - g1.half_angle_base_rad,
        PI - aw + x2 / g2.base_radius_m - g2.half_angle_base_rad,
    ]
}

/// Approach gap: the gear's corner at radius `rc2` against the pinion flank,
/// which ends at radius `lim1` (its tip or break radius); ∞ if they cannot touch.
pub fn approach_gap(pair: &GearPair, x1: f64, rc2: f64, lim1: f64) -> f64 {
    approach_corner(pair, x1, rc2, lim1).0
}

/// [`approach_gap`] and the radius of the corner's contact point on the
/// pinion flank (NaN where they cannot touch).
pub fn approach_corner(pair: &GearPair, x1: f64, rc2: f64, lim1: f64) -> (f64, f64) {
    let [g1, g2] = &pair.gears;
    let [c1, c2] = centrelines(pair, x1);
    let ang = c2 + half_angle(g2, rc2);
    let q = [pair.centre_distance_m + rc2 * ang.cos(), rc2 * ang.sin()];
    let rho = q[0].hypot(q[1]);
    if rho > lim1 || rho < g1.root_radius_m {
        return (f64::INFINITY, f64::NAN);
    }
    (
        g1.base_radius_m * wrap(q[1].atan2(q[0]) - c1 - half_angle(g1, rho)),
        rho,
    )
}

/// Recess gap: the pinion's corner at radius `rc1` against the gear flank,
/// which ends at radius `lim2`; ∞ if they cannot touch.
pub fn recess_gap(pair: &GearPair, x1: f64, rc1: f64, lim2: f64) -> f64 {
    recess_corner(pair, x1, rc1, lim2).0
}

/// [`recess_gap`] and the radius of the corner's contact point on the gear
/// flank (NaN where they cannot touch).
pub fn recess_corner(pair: &GearPair, x1: f64, rc1: f64, lim2: f64) -> (f64, f64) {
    let [g1, g2] = &pair.gears;
    let [c1, c2] = centrelines(pair, x1);
    let ang = c1 + half_angle(g1, rc1);
    let v = [rc1 * ang.cos() - pair.centre_distance_m, rc1 * ang.sin()];
    let rho = v[0].hypot(v[1]);
    if rho > lim2 || rho < g2.root_radius_m {
        return (f64::INFINITY, f64::NAN);
    }
    (
        g2.base_radius_m * wrap(v[1].atan2(v[0]) - c2 - half_angle(g2, rho)),
        rho,
    )
}

/// Brute-force gap for a check: the smallest rotation over points of both
/// whole flanks (root to the corner radius), sampled at `n` radii each.
pub fn brute_force_gap(pair: &GearPair, x1: f64, rc: [f64; 2], n: usize) -> f64 {
    brute_force_contact(pair, x1, rc, n).0
}

/// [`brute_force_gap`] and where the flanks first touch: the radius of the
/// touching point on the flank it is not sampled from (the pinion's for a
/// gear flank point, the gear's for a pinion one), and which: 0 pinion, 1 gear.
pub fn brute_force_contact(pair: &GearPair, x1: f64, rc: [f64; 2], n: usize) -> (f64, f64, usize) {
    let [g1, g2] = &pair.gears;
    let [c1, c2] = centrelines(pair, x1);
    let a = pair.centre_distance_m;
    let mut best = (f64::INFINITY, f64::NAN, 0);
    for i in 0..=n {
        // Gear flank points against the pinion flank (pinion turned forward).
        let r = g2.root_radius_m + (rc[1] - g2.root_radius_m) * i as f64 / n as f64;
        let ang = c2 + half_angle(g2, r);
        let q = [a + r * ang.cos(), r * ang.sin()];
        let rho = q[0].hypot(q[1]);
        if rho <= rc[0] && rho >= g1.root_radius_m {
            let g = g1.base_radius_m * wrap(q[1].atan2(q[0]) - c1 - half_angle(g1, rho));
            if g < best.0 {
                best = (g, rho, 0);
            }
        }
        // Pinion flank points against the gear flank (gear turned back).
        let r = g1.root_radius_m + (rc[0] - g1.root_radius_m) * i as f64 / n as f64;
        let ang = c1 + half_angle(g1, r);
        let v = [r * ang.cos() - a, r * ang.sin()];
        let rho = v[0].hypot(v[1]);
        if rho <= rc[1] && rho >= g2.root_radius_m {
            let g = g2.base_radius_m * wrap(v[1].atan2(v[0]) - c2 - half_angle(g2, rho));
            if g < best.0 {
                best = (g, rho, 1);
            }
        }
    }
    best
}

/// Roll from T1 at which the pinion's contact radius is `r`.
fn pinion_roll(pair: &GearPair, r: f64) -> f64 {
    let rb = pair.gears[0].base_radius_m;
    (r * r - rb * rb).max(0.0).sqrt()
}

/// Roll from T1 at which the gear's contact radius is `r`.
fn gear_roll(pair: &GearPair, r: f64) -> f64 {
    let rb = pair.gears[1].base_radius_m;
    pair.line_of_action_m - (r * r - rb * rb).max(0.0).sqrt()
}

/// The healthy corners' gaps tabulated over the roll distance outside the
/// path, with the radius of the contact point on the contacted flank.
#[derive(Debug, Clone)]
struct GapCurve {
    step: f64,
    values: Vec<f64>,
    radius: Vec<f64>,
}

impl GapCurve {
    /// Index and weight of roll distance `u`; `None` beyond the table.
    fn cell(&self, u: f64) -> Option<(usize, f64)> {
        let x = u / self.step;
        let i = x.floor() as usize;
        (i + 1 < self.values.len()).then_some((i, x - i as f64))
    }
    fn at(&self, u: f64) -> f64 {
        self.cell(u).map_or(f64::INFINITY, |(i, w)| {
            self.values[i] * (1.0 - w) + self.values[i + 1] * w
        })
    }
    /// Radius of the contact point on the contacted flank at roll distance `u`.
    fn radius_at(&self, u: f64) -> f64 {
        self.cell(u).map_or(f64::NAN, |(i, w)| {
            self.radius[i] * (1.0 - w) + self.radius[i + 1] * w
        })
    }
    /// Roll distance at which the gap first exceeds `g`.
    fn reach(&self, g: f64) -> f64 {
        let i = self.values.partition_point(|&v| v <= g);
        i as f64 * self.step
    }
}

/// Step of the tabulated healthy gap over the roll distance outside the path.
const GAP_STEP_M: f64 = 5e-6;

/// One slice of one tooth pair that is in contact or within the gap limit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SliceGap {
    pub pair: i64,
    pub slice: usize,
    /// Roll of the (extended) involute contact from T1.
    pub roll_m: f64,
    /// No-load gap, m (0 on the path without modifications).
    pub gap_m: f64,
    pub stiffness_n_per_m: f64,
    /// On the nominal path of involute contact (false: corner contact).
    pub on_path: bool,
    /// Roll distance outside the slice's window of involute contact: < 0
    /// before it (approach), > 0 after it (recess), 0 on it.
    pub outside_m: f64,
}

/// The healthy corners' gaps over the roll distance outside the path, up to
/// the limit they were tabulated for ([`GapModel::corners`]).
#[derive(Debug)]
pub struct Corners {
    approach: GapCurve,
    recess: GapCurve,
    reach: [f64; 2],
    limit: f64,
}

/// Gaps of a mesh model: the slice model with its faults and modifications.
#[derive(Debug, Clone)]
pub struct GapModel<'a> {
    pub model: &'a MeshModel,
    pub mods: Modifications,
    /// Gaps above this are left out (they cannot close under the loads studied).
    pub gap_limit_m: f64,
    /// The healthy corners' gap curves, tabulated once and shared by every
    /// copy (the back flanks, the run's conditions and frames).
    corners: std::sync::Arc<Corners>,
    /// The back (coast) flanks, as the drive flanks of the pair mirrored
    /// about the line of centres (see [`GapModel::back_flank`]).
    mirror: bool,
    /// Coupling length λ of the slices along the face width in the static
    /// analysis (0: independent slices; see [`solve_coupled`]).
    pub coupling_length_m: f64,
}

/// Pinion angle (in the stiffness model's convention, θ = 0: tooth 0 enters
/// at its lead face) at which pinion tooth 0's centreline lies on the line of
/// centres: the zero-backlash mesh is then symmetric about that line.
pub fn symmetric_angle(pair: &GearPair) -> f64 {
    let g = &pair.gears[0];
    pair.working_pressure_angle_rad + g.half_angle_base_rad - pair.roll_start_m / g.base_radius_m
}

/// Phase of the back flanks: the back-flank state at pinion angle θ is the
/// drive-flank state of the mirrored pair at `back_phase − θ`, with
/// `back_phase = 2 θ_c + b tan β_b / r_b1` (the mirror swaps the helix hand,
/// which moves the lead face to the other end of the face width).
pub fn back_phase(pair: &GearPair) -> f64 {
    2.0 * symmetric_angle(pair)
        + pair.face_width_m * pair.base_helix_angle_rad.tan() / pair.gears[0].base_radius_m
}

impl<'a> GapModel<'a> {
    /// Tabulate the healthy corners' gaps up to `gap_limit_m` (plus the
    /// modifications' largest amount).
    pub fn new(model: &'a MeshModel, mods: Modifications, gap_limit_m: f64) -> GapModel<'a> {
        let p = &model.pair;
        let [g1, g2] = &p.gears;
        let (ra1, ra2) = (g1.tip_radius_m, g2.tip_radius_m);
        let limit = gap_limit_m + mods.max_amount_m();
        let curve = |f: &dyn Fn(f64) -> (f64, f64)| {
            let (mut values, mut radius) = (Vec::new(), Vec::new());
            let mut u = 0.0;
            loop {
                let (g, rho) = f(u);
                let g = g.max(0.0);
                values.push(g);
                radius.push(rho);
                // Up to the limit, or until the corner leaves the other flank.
                if g.is_nan() || g > limit || values.len() > 1_000_000 {
                    break;
                }
                u += GAP_STEP_M;
            }
            GapCurve {
                step: GAP_STEP_M,
                values,
                radius,
            }
        };
        let approach = curve(&|u| approach_corner(p, p.roll_start_m - u, ra2, ra1));
        let recess = curve(&|u| recess_corner(p, p.roll_end_m + u, ra1, ra2));
        let reach = [approach.reach(limit), recess.reach(limit)];
        GapModel::with_corners(
            model,
            mods,
            std::sync::Arc::new(Corners {
                approach,
                recess,
                reach,
                limit,
            }),
        )
    }

    /// The corners' gap curves, to build another model on the same mesh
    /// model, modifications and limit without tabulating them again.
    pub fn corners(&self) -> std::sync::Arc<Corners> {
        self.corners.clone()
    }

    /// A model from corners tabulated before ([`GapModel::corners`]) for
    /// these modifications; its gap limit is theirs.
    pub fn with_corners(
        model: &'a MeshModel,
        mods: Modifications,
        corners: std::sync::Arc<Corners>,
    ) -> GapModel<'a> {
        GapModel {
            model,
            mods,
            gap_limit_m: corners.limit,
            corners,
            mirror: false,
            coupling_length_m: 0.0,
        }
    }

    /// The same gaps with the slices coupled along the face width over the
    /// length `lambda` in the static analysis.
    pub fn with_coupling(mut self, lambda_m: f64) -> GapModel<'a> {
        self.coupling_length_m = lambda_m.max(0.0);
        self
    }

    /// The back flanks. Mirroring the pair about the line of centres maps
    /// each back flank onto a drive flank (the profiles are symmetric), the
    /// helix onto the other hand, pinion tooth k onto tooth −k and the
    /// rotation onto its reverse: the back-flank gaps are this model's
    /// drive-flank gaps of the mirrored pair, evaluated at
    /// [`back_phase`]` − θ`. A tooth's position error opens one flank and
    /// closes the other: it enters with the opposite sign.
    pub fn back_flank(&self) -> GapModel<'a> {
        let mut b = self.clone();
        b.mirror = !self.mirror;
        b
    }

    /// The gear's terms of slice `s`'s gap in [`GapModel::slices`]: the gear
    /// tooth of its pair, the sign its position error enters with (+1 on the
    /// drive flanks, −1 on the back flanks: a lagging tooth opens one and
    /// closes the other) and, where the profile deviation applies (the drive
    /// flank on the path), the coordinate along the gear's active profile it
    /// is read at (0 at its start of active profile, 1 at its tip's path end).
    /// The gap of `s` is `gap_m + sign e_J2 − f_α2(ξ)` beside these terms.
    pub(crate) fn gear_site(&self, s: &SliceGap) -> (u32, f64, Option<f64>) {
        let m = self.model;
        let p = &m.pair;
        let pair_t = if self.mirror { -s.pair } else { s.pair };
        let tooth = pair_t.rem_euclid(i64::from(p.gears[1].teeth)) as u32;
        let xi = (s.on_path && !self.mirror).then(|| 1.0 - (s.roll_m - p.roll_start_m) / m.path);
        (tooth, self.flank_sign(), xi)
    }

    /// The sign a tooth's position error enters this model's gaps with: +1
    /// on the drive flanks, −1 on the back flanks ([`GapModel::back_flank`]).
    pub(crate) fn flank_sign(&self) -> f64 {
        if self.mirror { -1.0 } else { 1.0 }
    }

    /// This model without the gear's tooth-to-tooth errors (pitch, profile),
    /// its gap limit raised by their largest amount so that it keeps every
    /// slice the full model keeps, and that amount (m).
    pub(crate) fn without_gear_tooth_errors(&self) -> (GapModel<'a>, f64) {
        let mods = &self.mods;
        let pitch = mods.pitch_errors_m[1]
            .iter()
            .fold(0.0f64, |a, e| a.max(e.abs()));
        let profile = mods.profile_errors[1]
            .iter()
            .map(|p| p.slope_m.abs() * 0.5 + p.form.iter().map(|f| f.0.abs()).sum::<f64>())
            .fold(0.0f64, f64::max);
        let mut base = self.clone();
        base.mods.pitch_errors_m[1].clear();
        base.mods.profile_errors[1].clear();
        base.gap_limit_m += pitch + profile;
        (base, pitch + profile)
    }

    /// Whether a faulty tooth belongs to a pair within reach at pinion angle `theta`.
    pub fn touches_fault(&self, theta: f64) -> bool {
        let m = self.model;
        if m.faults.is_empty() {
            return false;
        }
        let p = &m.pair;
        let [g1, g2] = &p.gears;
        let (lo, hi) = (
            -self.corners.reach[0] * 1.5,
            m.path + self.corners.reach[1] * 1.5,
        );
        let s_max = g1.base_radius_m * theta;
        let s_min = s_max - p.face_width_m * p.base_helix_angle_rad.tan();
        let j_hi = ((s_max - lo) / p.base_pitch_m).floor() as i64;
        let j_lo = ((s_min - hi) / p.base_pitch_m).floor() as i64 + 1;
        (j_lo..=j_hi).any(|pair| {
            let t = if self.mirror { -pair } else { pair };
            let (t1, t2) = (
                t.rem_euclid(g1.teeth as i64) as u32,
                t.rem_euclid(g2.teeth as i64) as u32,
            );
            m.faults.on_tooth(Member::Pinion, t1).next().is_some()
                || m.faults.on_tooth(Member::Gear, t2).next().is_some()
        })
    }

    /// Largest roll distance outside the path (approach, recess) within the gap limit.
    pub fn reach_m(&self) -> [f64; 2] {
        self.corners.reach
    }

    /// Every slice of every pair at pinion angle `theta` that is in contact
    /// or within the gap limit, into `out` (cleared first).
    pub fn slices(&self, theta: f64, faulty: bool, out: &mut Vec<SliceGap>) {
        out.clear();
        let m = self.model;
        let p = &m.pair;
        let [g1, g2] = &p.gears;
        let rb1 = g1.base_radius_m;
        let pbt = p.base_pitch_m;
        let tb = p.base_helix_angle_rad.tan();
        let n = m.slices;
        let db = p.face_width_m / n as f64;
        let (lo, hi) = (
            -self.corners.reach[0] * 1.5,
            m.path + self.corners.reach[1] * 1.5,
        );
        let check_faults = faulty && !m.faults.is_empty();
        for j in 0..n {
            let z = (j as f64 + 0.5) * db;
            let u = (j as f64 + 0.5) / n as f64;
            let lead = crate::gear::mesh::lead_axial(p, z);
            let lead = if self.mirror {
                p.face_width_m - lead
            } else {
                lead
            };
            let s0 = rb1 * theta - lead * tb;
            let error_sign = self.flank_sign();
            let j_hi = ((s0 - lo) / pbt).floor() as i64;
            let j_lo = ((s0 - hi) / pbt).floor() as i64 + 1;
            let crown = self.mods.lead_crowning_m * (2.0 * z / p.face_width_m - 1.0).powi(2);
            for pair in j_lo..=j_hi {
                let s = s0 - pair as f64 * pbt;
                let x1 = p.roll_start_m + s;
                // The teeth of this pair (mirrored: pinion tooth −J, gear tooth −J).
                let pair_t = if self.mirror { -pair } else { pair };
                let teeth = [
                    pair_t.rem_euclid(g1.teeth as i64) as u32,
                    pair_t.rem_euclid(g2.teeth as i64) as u32,
                ];
                let mut rc = [g1.tip_radius_m, g2.tip_radius_m];
                if check_faults {
                    for (i, member) in [Member::Pinion, Member::Gear].into_iter().enumerate() {
                        rc[i] = rc[i].min(m.faults.break_radius(&p.gears[i], member, teeth[i], u));
                    }
                }
                // A tooth broken below its involute has no flank to touch here.
                if rc[0] <= g1.form_radius_m || rc[1] <= g2.form_radius_m {
                    continue;
                }
                let broken = [rc[0] < g1.tip_radius_m, rc[1] < g2.tip_radius_m];
                let x_start = gear_roll(p, rc[1]);
                let x_end = pinion_roll(p, rc[0]);
                let mut g = f64::INFINITY;
                let mut outside = 0.0;
                // Where each tooth's compliance is read: on the path at the
                // contact; in corner contact the contacted flank at the corner's
                // contact point, the corner tooth just inside its corner.
                let mut s_eval = [s, s];
                let nudge = 1e-9 * m.path;
                let roll_of = |x: f64| x - p.roll_start_m;
                if x1 < x_start {
                    let du = x_start - x1;
                    let (gap, rho) = if broken[1] {
                        approach_corner(p, x1, rc[1], rc[0])
                    } else {
                        (
                            self.corners.approach.at(du) + self.mods.relief(1, 0.0),
                            self.corners.approach.radius_at(du),
                        )
                    };
                    g = gap;
                    outside = -du;
                    s_eval = [roll_of(pinion_roll(p, rho)), roll_of(x_start) + nudge];
                }
                if x1 > x_end {
                    let du = x1 - x_end;
                    let (gr, rho) = if broken[0] {
                        recess_corner(p, x1, rc[0], rc[1])
                    } else {
                        (
                            self.corners.recess.at(du) + self.mods.relief(0, 0.0),
                            self.corners.recess.radius_at(du),
                        )
                    };
                    if gr < g {
                        g = gr;
                        outside = du;
                        s_eval = [roll_of(x_end) - nudge, roll_of(gear_roll(p, rho))];
                    }
                }
                let on_path = x1 >= x_start && x1 <= x_end;
                if on_path {
                    g = self.mods.relief(0, x_end - x1) * f64::from(u8::from(!broken[0]))
                        + self.mods.relief(1, x1 - x_start) * f64::from(u8::from(!broken[1]));
                }
                if !g.is_finite() {
                    continue;
                }
                g += crown
                    + error_sign * (self.mods.pitch(0, teeth[0]) + self.mods.pitch(1, teeth[1]));
                // A spall or wear on the drive flank under the contact point:
                // the flanks meet only once the deflection closes its depth.
                if check_faults && on_path && !self.mirror {
                    g += m.surface_gap_m(pair_t, j, s);
                }
                // Profile deviations of the drive flanks (added material closes the gap).
                if on_path && !self.mirror {
                    let xi1 = (x1 - p.roll_start_m) / m.path;
                    g -= self.mods.profile(0, teeth[0], xi1)
                        + self.mods.profile(1, teeth[1], 1.0 - xi1);
                }
                if g > self.gap_limit_m {
                    continue;
                }
                let k = m.slice_body_stiffness(pair_t, j, s_eval, faulty);
                if k <= 0.0 {
                    continue;
                }
                out.push(SliceGap {
                    pair,
                    slice: j,
                    roll_m: x1,
                    gap_m: g,
                    stiffness_n_per_m: k,
                    on_path,
                    outside_m: outside,
                });
            }
        }
    }
}
