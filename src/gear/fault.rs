//! The fault description, defined once and read by every consumer: the 3D
//! mesh (material removed), the stiffness (slices that lose contact or section),
//! the contact lines and the visuals.

use crate::gear::{GearGeom, Member};

/// A named fault on one tooth.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FaultSpec {
    pub name: String,
    pub on: Member,
    /// 0-based tooth index. Tooth 0 of the pinion enters mesh first (at pinion angle 0).
    pub tooth: u32,
    pub kind: FaultKind,
}

#[derive(Debug, Clone, serde::Serialize)]
pub enum FaultKind {
    /// Missing material above a break line (tooth breakage, Han & Qi 2017 style).
    Breakage(BreakLine),
    /// A straight root crack (Tian 2004) with a front along the face width (Chen & Shao 2011).
    Crack(CrackSpec),
    /// A spall or pit: flank material removed over a region (Chaari et al.,
    /// Eur. J. Mech. A/Solids 27 (2008); Han & Qi, Eng. Fail. Anal. 79 (2017)).
    Spall(Spall),
    /// A worn profile: material removed along the whole active flank in
    /// proportion to the specific sliding (Archard's law; Flodin & Andersson,
    /// Wear 207 (1997) 16–23).
    Wear(Wear),
}

impl FaultKind {
    /// Whether the fault is on every tooth of its wheel (a uniformly worn wheel).
    pub fn all_teeth(&self) -> bool {
        matches!(self, FaultKind::Wear(w) if w.all_teeth)
    }
}

/// A worn profile: flank material removed to a depth that follows Archard's
/// law along the active profile.
///
/// **Shape** (Archard, J. Appl. Phys. 24 (1953) 981–988: wear depth
/// `h = k p s`; Flodin & Andersson, Wear 207 (1997) 16–23, §2, for a gear
/// flank): in one mesh a flank point of wheel i slides the distance
/// `s = 2 a |v_i − v_o| / v_i` under the Hertz band of half width `a`, whose
/// mean pressure times `2a` is the load per unit length `w`; so the depth per
/// mesh is `k w |ζ_i|`, with `ζ_i = 1 − v_o/v_i = 1 − (z_i/z_o) ρ_o/ρ_i` the
/// specific sliding (ρ the roll distances of the contact from each base
/// tangency, `ρ_o = T1T2 − ρ_i`). With `w` taken uniform along the profile
/// (the contact lines of a helical pair spread the load; a spur pair's
/// single-pair zone, which carries twice the load, would wear up to twice as
/// deep there — not modelled), the worn profile is
/// `h(ρ) = depth_m |ζ_i(ρ)| / max |ζ_i|` over the active profile: deepest at
/// the pinion's start of active profile, zero at the pitch point, where the
/// flanks roll without sliding.
///
/// **How it enters the model**: like a profile deviation, as an addition to
/// the loaded contact's no-load gap on the path ([`crate::stiffness::loaded`]);
/// the tooth's section and the nominal-path stiffness are kept (a wear depth
/// of tens of µm removes no contact line; the nominal-path law does not see it).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Wear {
    /// Deepest wear on the active profile, m.
    pub depth_m: f64,
    /// Every tooth of the wheel worn alike (else only the fault's tooth).
    pub all_teeth: bool,
}

impl Wear {
    /// Specific sliding `ζ_i` of wheel `i` (0 pinion, 1 gear) at the flank
    /// point of roll distance `rho` from its base tangency.
    pub fn specific_sliding(pair: &crate::gear::GearPair, i: usize, rho: f64) -> f64 {
        let z = [
            f64::from(pair.gears[0].teeth),
            f64::from(pair.gears[1].teeth),
        ];
        let (zi, zo) = (z[i], z[1 - i]);
        let other = pair.line_of_action_m - rho;
        1.0 - (zi / zo) * other / rho.max(1e-12)
    }

    /// The roll distances from wheel `i`'s base tangency that bound its
    /// active profile (the path of contact, `[ξ_start, ξ_end]` on the pinion,
    /// `[T1T2 − ξ_end, T1T2 − ξ_start]` on the gear), m.
    pub fn active_roll_m(pair: &crate::gear::GearPair, i: usize) -> [f64; 2] {
        let l = pair.line_of_action_m;
        match i {
            0 => [pair.roll_start_m, pair.roll_end_m],
            _ => [l - pair.roll_end_m, l - pair.roll_start_m],
        }
    }

    /// Depth of worn material on wheel `i` at roll distance `rho` (m, from
    /// its base tangency; clamped to the active profile).
    pub fn depth_at(&self, pair: &crate::gear::GearPair, i: usize, rho: f64) -> f64 {
        let [lo, hi] = Self::active_roll_m(pair, i);
        let zeta = |r: f64| Self::specific_sliding(pair, i, r).abs();
        let norm = zeta(lo).max(zeta(hi));
        if norm <= 0.0 {
            return 0.0;
        }
        self.depth_m * zeta(rho.clamp(lo, hi)) / norm
    }
}

/// Outline of a spall on the flank (spelled `"rectangular"`, `"elliptical"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all(deserialize = "lowercase"))]
pub enum SpallShape {
    /// Rectangular in (profile arc length, face width).
    Rectangular,
    /// Elliptical, the two extents its axes.
    Elliptical,
}

/// A flat-bottomed spall or pit on the loaded flank: material removed to
/// `depth_m` below the involute over a region given along the profile (as
/// the involute's arc length, what a profile trace measures, centred at the
/// radius `centre_radius_m`) and across the face width (fractions).
///
/// **How it enters the model** (Chaari, Baccar, Abbes & Haddar, Eur. J. Mech.
/// A/Solids 27 (2008) 691–705: a spall removes the contact width it covers;
/// Han & Qi 2017 for the slices of a helical pair): a slice whose contact
/// point lies in the spall has no flank there, so in the nominal-path
/// stiffness it carries nothing (the contact line is shortened), and in the
/// loaded contact its no-load gap grows by the depth: it touches again only
/// where the deflection closes the pit ([`crate::stiffness::loaded`]). The
/// bending and shear of the tooth are kept healthy: a pit of tens of µm
/// removes under 1 % of the section (Chaari 2008 find the same). Corner
/// contact outside the path does not see it (a pit lies on the active flank).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Spall {
    /// Radius of the spall's centre on its wheel's flank, m.
    pub centre_radius_m: f64,
    /// Extent along the profile (involute arc length), m.
    pub length_m: f64,
    /// Centre across the face width, fraction from the start face.
    pub centre_axial: f64,
    /// Extent across the face width, fraction.
    pub width_fraction: f64,
    pub depth_m: f64,
    pub shape: SpallShape,
}

/// Arc length of the involute of base radius `r_b` from the base circle to
/// roll distance `rho` (the distance from the tangency point along the line
/// of action): `S = ρ² / (2 r_b)` (ISO 21771 §4.3: `dS = ρ dρ / r_b`).
pub fn involute_arc_m(base_radius_m: f64, rho_m: f64) -> f64 {
    rho_m * rho_m / (2.0 * base_radius_m)
}

/// Radius of the involute point of base radius `r_b` at arc length `s` from
/// the base circle: the inverse of [`involute_arc_m`], `ρ = √(2 r_b s)`,
/// `r = √(r_b² + ρ²)` (negative `s` is taken as 0).
pub fn involute_arc_radius_m(base_radius_m: f64, arc_m: f64) -> f64 {
    let rho2 = 2.0 * base_radius_m * arc_m.max(0.0);
    (base_radius_m * base_radius_m + rho2).sqrt()
}

impl Spall {
    /// Arc length of the spall's centre from the base circle, m.
    pub fn centre_arc_m(&self, gear: &GearGeom) -> f64 {
        let rb = gear.base_radius_m;
        let rc = self.centre_radius_m.max(rb);
        involute_arc_m(rb, (rc * rc - rb * rb).sqrt())
    }

    /// Depth of removed material at the flank point of roll distance `rho`
    /// (m, from the base tangency) and axial fraction `u`: `depth_m` inside
    /// the outline, 0 outside.
    pub fn depth_at(&self, gear: &GearGeom, rho: f64, u: f64) -> f64 {
        let s_c = self.centre_arc_m(gear);
        let a = (involute_arc_m(gear.base_radius_m, rho) - s_c) / (0.5 * self.length_m);
        let w = (u - self.centre_axial) / (0.5 * self.width_fraction);
        let inside = match self.shape {
            SpallShape::Rectangular => a.abs() <= 1.0 && w.abs() <= 1.0,
            SpallShape::Elliptical => a * a + w * w <= 1.0,
        };
        if inside { self.depth_m } else { 0.0 }
    }

    /// Radii the spall spans on `gear` (its profile extent), m.
    pub fn radii_m(&self, gear: &GearGeom) -> [f64; 2] {
        let s_c = self.centre_arc_m(gear);
        [-0.5, 0.5].map(|h| involute_arc_radius_m(gear.base_radius_m, s_c + h * self.length_m))
    }
}

/// The break line: remaining tooth height (fraction of the whole depth
/// `r_a − r_f`, measured radially from the root circle) as a function of the
/// axial position `u` (fraction of the face width from the start face).
/// Linear between the two given points, extrapolated outside and clamped to
/// [0, 1]: `(0, 0)–(1, 0)` is a full-depth break, `(0, 0.6)–(1, 0.6)` a tip
/// break, `(0, 0.3)–(0.5, 1)` a corner break.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct BreakLine {
    pub start_axial: f64,
    pub end_axial: f64,
    pub remaining_height_at_start: f64,
    pub remaining_height_at_end: f64,
}

impl BreakLine {
    /// Remaining height fraction at axial fraction `u`.
    pub fn remaining_height(&self, u: f64) -> f64 {
        let w = (u - self.start_axial) / (self.end_axial - self.start_axial);
        let h = self.remaining_height_at_start
            + w * (self.remaining_height_at_end - self.remaining_height_at_start);
        h.clamp(0.0, 1.0)
    }

    /// Radius above which material is missing, at axial fraction `u`.
    pub fn break_radius_m(&self, gear: &GearGeom, u: f64) -> f64 {
        gear.root_radius_m + self.remaining_height(u) * (gear.tip_radius_m - gear.root_radius_m)
    }

    /// Fraction of the tooth flank area (by height × width) that is missing.
    pub fn missing_fraction(&self) -> f64 {
        let n = 200;
        (0..n)
            .map(|i| 1.0 - self.remaining_height((i as f64 + 0.5) / n as f64))
            .sum::<f64>()
            / n as f64
    }
}

/// Shape of the crack front along the face width (spelled `"uniform"`,
/// `"linear"`, `"parabolic"` in a run file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all(deserialize = "lowercase"))]
pub enum CrackFront {
    /// Same depth over the cracked width.
    Uniform,
    /// Depth falls linearly from the start face to zero at the end of the cracked width.
    Linear,
    /// Depth `q(u) = q0 (1 − (u/w)²)`: a parabolic front, deepest at the start face
    /// (the shape class of Chen & Shao 2011; the exact parametrisation is ours).
    Parabolic,
}

/// Where a root crack starts on the loaded flank (both in the tooth frame of
/// [`crate::gear::ToothProfile`], computed by
/// [`crate::gear::ToothProfile::crack_start_point`]). Spelled
/// `"critical_section"`, `"involute_start"` in a run file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all(deserialize = "snake_case"))]
pub enum CrackStart {
    /// The critical section of ISO 6336-3 (method B of the tooth form factor
    /// Y_F, external gears): the fillet point whose tangent makes 30° with
    /// the tooth centreline, where the standard takes the root stress (the
    /// tensile peak of the loaded fillet, where fatigue cracks are expected).
    CriticalSection,
    /// Where the involute begins: Tian (2004, MSc thesis, Univ. of Alberta)
    /// and Wu, Zuo & Parey (JSV 317 (2008) 608–624) start the crack at
    /// the intersection of the base circle and the involute, taking the root
    /// circle at the base circle. On a rack-generated profile that is radius
    /// `max(r_b, r_form)` on the flank.
    InvoluteStart,
}

impl CrackStart {
    /// The config spelling.
    pub fn name(&self) -> &'static str {
        match self {
            CrackStart::CriticalSection => "critical_section",
            CrackStart::InvoluteStart => "involute_start",
        }
    }
}

/// One crack as a tooth section sees it: depth along the crack, angle to the
/// tooth centreline, start point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Crack {
    pub depth_m: f64,
    pub angle_rad: f64,
    pub start: CrackStart,
}

/// A Tian-type straight root crack.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct CrackSpec {
    /// Depth q at the start face, measured along the crack.
    pub depth_m: f64,
    /// Angle υ between the crack and the tooth centreline.
    pub angle_rad: f64,
    /// Fraction of the face width that is cracked, from the start face.
    pub width_fraction: f64,
    pub front: CrackFront,
    /// Where the crack starts on the loaded flank.
    pub start: CrackStart,
}

impl CrackSpec {
    /// Crack depth at axial fraction `u`.
    pub fn depth_at(&self, u: f64) -> f64 {
        if u > self.width_fraction {
            return 0.0;
        }
        let s = u / self.width_fraction;
        match self.front {
            CrackFront::Uniform => self.depth_m,
            CrackFront::Linear => self.depth_m * (1.0 - s),
            CrackFront::Parabolic => self.depth_m * (1.0 - s * s),
        }
    }
}

/// All faults, looked up by member and tooth.
#[derive(Debug, Clone, Default)]
pub struct FaultMap {
    pub faults: Vec<FaultSpec>,
}

impl FaultMap {
    pub fn new(faults: &[FaultSpec]) -> FaultMap {
        FaultMap {
            faults: faults.to_vec(),
        }
    }

    /// Faults on a given tooth.
    pub fn on_tooth(&self, member: Member, tooth: u32) -> impl Iterator<Item = &FaultSpec> {
        #[cfg(test)]
        lookups::add(self.faults.len());
        self.faults
            .iter()
            .filter(move |f| f.on == member && (f.tooth == tooth || f.kind.all_teeth()))
    }

    /// Break radius on a tooth at axial fraction `u` (∞ if intact).
    pub fn break_radius(&self, gear: &GearGeom, member: Member, tooth: u32, u: f64) -> f64 {
        self.on_tooth(member, tooth)
            .filter_map(|f| match &f.kind {
                FaultKind::Breakage(b) => Some(b.break_radius_m(gear, u)),
                FaultKind::Crack(_) | FaultKind::Spall(_) | FaultKind::Wear(_) => None,
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Crack on a tooth at axial fraction `u`, if any.
    pub fn crack(&self, member: Member, tooth: u32, u: f64) -> Option<Crack> {
        self.on_tooth(member, tooth).find_map(|f| match &f.kind {
            FaultKind::Crack(c) => {
                let q = c.depth_at(u);
                (q > 0.0).then_some(Crack {
                    depth_m: q,
                    angle_rad: c.angle_rad,
                    start: c.start,
                })
            }
            FaultKind::Breakage(_) | FaultKind::Spall(_) | FaultKind::Wear(_) => None,
        })
    }

    /// Depth of flank material missing on `member`'s tooth `tooth` at roll
    /// distance `rho` (from its base tangency) and axial fraction `u`: the
    /// deepest of its spalls there (several pits may overlap), 0 if none.
    pub fn spall_depth(
        &self,
        gear: &GearGeom,
        member: Member,
        tooth: u32,
        rho: f64,
        u: f64,
    ) -> f64 {
        self.deepest(member, tooth, |k| match k {
            FaultKind::Spall(s) => Some(s.depth_at(gear, rho, u)),
            _ => None,
        })
    }

    /// Depth of worn material on `member`'s tooth `tooth` at roll distance
    /// `rho` from its base tangency: the deepest of its wear faults, 0 if none.
    pub fn wear_depth(
        &self,
        pair: &crate::gear::GearPair,
        member: Member,
        tooth: u32,
        rho: f64,
    ) -> f64 {
        self.deepest(member, tooth, |k| match k {
            FaultKind::Wear(w) => Some(w.depth_at(pair, member.index(), rho)),
            _ => None,
        })
    }

    /// The largest `depth` of the faults on `member`'s tooth `tooth` it gives
    /// one for (the faults of one kind), 0 if none.
    fn deepest(
        &self,
        member: Member,
        tooth: u32,
        depth: impl Fn(&FaultKind) -> Option<f64>,
    ) -> f64 {
        self.on_tooth(member, tooth)
            .filter_map(|f| depth(&f.kind))
            .fold(0.0, f64::max)
    }

    /// Whether any fault is a worn profile.
    pub fn has_wear(&self) -> bool {
        #[cfg(test)]
        lookups::add(self.faults.len());
        self.faults
            .iter()
            .any(|f| matches!(f.kind, FaultKind::Wear(_)))
    }

    /// Whether any fault is a spall.
    pub fn has_spalls(&self) -> bool {
        #[cfg(test)]
        lookups::add(self.faults.len());
        self.faults
            .iter()
            .any(|f| matches!(f.kind, FaultKind::Spall(_)))
    }

    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    pub fn has_gear_faults(&self) -> bool {
        self.faults.iter().any(|f| f.on == Member::Gear)
    }

    pub fn has_pinion_faults(&self) -> bool {
        self.faults.iter().any(|f| f.on == Member::Pinion)
    }

    /// The shafts in the order a run analyses them: the first fault's shaft
    /// first (the pinion when there is no fault), then the other.
    pub fn shafts(&self) -> [Member; 2] {
        match self.faults.first().map(|f| f.on) {
            Some(Member::Gear) => [Member::Gear, Member::Pinion],
            _ => [Member::Pinion, Member::Gear],
        }
    }

    /// Mesh periods after which the faulty mesh repeats, for a pair of
    /// `teeth` = [z1, z2]: a feature on one pinion tooth meets the same
    /// contact again after one pinion revolution (z1 mesh periods), one on a
    /// gear tooth after one gear revolution (z2); with features on both
    /// wheels the pattern repeats after the hunting period lcm(z1, z2) mesh
    /// periods (the same pinion tooth meets the same gear tooth again; e.g.
    /// Randall, *Vibration-based Condition Monitoring*, Wiley 2011, §2.2.1).
    /// Without faults: one pinion revolution.
    pub fn repeat_mesh_periods(&self, teeth: [u32; 2]) -> u64 {
        let [z1, z2] = teeth.map(u64::from);
        match (self.has_pinion_faults(), self.has_gear_faults()) {
            (_, false) => z1,
            (false, true) => z2,
            (true, true) => lcm(z1, z2),
        }
    }
}

/// A count of the faults the lookups examine, for the tests of the work
/// estimate (`budget::stiffness` counts the fault checks of every slice
/// evaluation): each scan of the fault list adds its length (an upper count
/// of the faults visited: a `find` may stop early), per thread, so a test
/// counting in a one-thread pool sees its own work only.
#[cfg(test)]
pub(crate) mod lookups {
    use std::cell::Cell;
    thread_local! {
        static SCANNED: Cell<u64> = const { Cell::new(0) };
    }
    /// Count `n` faults (or fault tables) examined.
    pub(crate) fn add(n: usize) {
        SCANNED.with(|c| c.set(c.get() + n as u64));
    }
    /// The count since the last call, reset.
    pub(crate) fn take() -> u64 {
        SCANNED.with(|c| c.replace(0))
    }
}

/// Greatest common divisor (Euclid).
pub fn gcd(a: u64, b: u64) -> u64 {
    let (mut a, mut b) = (a, b);
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// Least common multiple (0 if either is 0).
pub fn lcm(a: u64, b: u64) -> u64 {
    match gcd(a, b) {
        0 => 0,
        g => a / g * b,
    }
}

/// The fault in words, from its fields (the guide and the reports).
impl std::fmt::Display for FaultKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let pct = |x: f64| 100.0 * x;
        match self {
            FaultKind::Breakage(b) => {
                let whole_width = b.start_axial <= 0.0 && b.end_axial >= 1.0;
                let (h0, h1) = (b.remaining_height_at_start, b.remaining_height_at_end);
                if whole_width && h0 <= 0.0 && h1 <= 0.0 {
                    write!(f, "tooth broken off at the root over the whole face width")
                } else if whole_width && h0 == h1 {
                    write!(
                        f,
                        "tooth broken across the face width, {:.0} % of the tooth depth remaining",
                        pct(h0)
                    )
                } else {
                    write!(
                        f,
                        "tooth broken along a line from {:.0} % of the tooth depth remaining at {:.0} % of the face width to {:.0} % at {:.0} %",
                        pct(h0),
                        pct(b.start_axial),
                        pct(h1),
                        pct(b.end_axial)
                    )
                }
            }
            FaultKind::Crack(c) => {
                let front = match c.front {
                    CrackFront::Uniform => "uniform",
                    CrackFront::Linear => "linear",
                    CrackFront::Parabolic => "parabolic",
                };
                let start = match c.start {
                    CrackStart::CriticalSection => "from the 30° critical section of the fillet",
                    CrackStart::InvoluteStart => "from where the involute begins",
                };
                write!(
                    f,
                    "root crack {:.2} mm deep {start}, at {:.0}° to the tooth centreline, over {:.0} % of the face width ({front} front)",
                    c.depth_m * 1e3,
                    c.angle_rad.to_degrees(),
                    pct(c.width_fraction)
                )
            }
            FaultKind::Spall(s) => {
                let shape = match s.shape {
                    SpallShape::Rectangular => "rectangular",
                    SpallShape::Elliptical => "elliptical",
                };
                write!(
                    f,
                    "{shape} spall {:.0} µm deep on the loaded flank, {:.2} mm along the profile centred at radius {:.2} mm, over {:.0} % of the face width centred at {:.0} %",
                    s.depth_m * 1e6,
                    s.length_m * 1e3,
                    s.centre_radius_m * 1e3,
                    pct(s.width_fraction),
                    pct(s.centre_axial)
                )
            }
            FaultKind::Wear(w) => write!(
                f,
                "worn profile, {:.0} µm deep at most, following the specific sliding (none at the pitch point){}",
                w.depth_m * 1e6,
                if w.all_teeth {
                    ", every tooth alike"
                } else {
                    ""
                }
            ),
        }
    }
}

#[cfg(test)]
mod repeat_tests {
    use super::*;

    fn spec(on: Member) -> FaultSpec {
        FaultSpec {
            name: "f".into(),
            on,
            tooth: 0,
            kind: FaultKind::Breakage(BreakLine {
                start_axial: 0.0,
                end_axial: 1.0,
                remaining_height_at_start: 0.0,
                remaining_height_at_end: 0.0,
            }),
        }
    }

    #[test]
    fn a_fault_repeats_once_per_revolution_of_its_wheel_and_both_at_the_hunting_period() {
        let z = [17, 38];
        assert_eq!(FaultMap::default().repeat_mesh_periods(z), 17);
        assert_eq!(
            FaultMap::new(&[spec(Member::Pinion)]).repeat_mesh_periods(z),
            17
        );
        assert_eq!(
            FaultMap::new(&[spec(Member::Gear)]).repeat_mesh_periods(z),
            38
        );
        let both = FaultMap::new(&[spec(Member::Gear), spec(Member::Pinion)]);
        assert_eq!(both.repeat_mesh_periods(z), 17 * 38);
        assert_eq!(both.repeat_mesh_periods([19, 38]), 38);
        assert_eq!(both.shafts(), [Member::Gear, Member::Pinion]);
        assert_eq!(FaultMap::default().shafts(), [Member::Pinion, Member::Gear]);
    }
}
