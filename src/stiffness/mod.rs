//! Time-varying mesh stiffness of the helical pair by the potential-energy
//! method and the slice method, healthy and faulty, with ISO 6336-1 beside it.
//!
//! **Slice method** (gear-physics.md §3.1; Wan et al., MMT 92 (2015)): the face
//! width is cut into N slices of width Δb; slice j at axial position `z_j` is a
//! thin spur pair with the transverse profile whose contact point is moved back
//! along the transverse line of action by `lead(z_j) tan β_b`. Slices act in
//! parallel: `k(θ) = Σ_pairs Σ_j Δb / c'(s_ij)`, with `c'` the pair compliance
//! per unit width at roll position `s` (Hertz + both teeth). The spur
//! compliance is tabulated once over the roll position and interpolated.
//!
//! **Where cos β_b enters**: nowhere in the stiffness. Each slice is computed in
//! the transverse plane, so the result is the stiffness *along the transverse
//! line of action* (force in the transverse plane over deflection along the
//! transverse line of action). The normal stiffness is `k_n = k_t / cos² β_b`
//! (gear-physics.md §3.2); the dynamic model takes `k_t` with the transverse
//! deflection `r_b1 θ1 − r_b2 θ2`, which applies the cos² β_b exactly once. The
//! Hertz term (Yang & Lin 1987, per unit contact length) acts over the slice's
//! contact-line length `Δb / cos β_b` (gear-physics.md §9.4 lists the earlier
//! use of Δb as a defect): its compliance per unit face width is
//! `4(1 − ν²) cos β_b / (π E)`; for a spur pair nothing changes.
//!
//! **Kinematics**: roll distance along the transverse line of action is linear in
//! pinion rotation, `s = r_b1 θ − J p_bt − lead(z) tan β_b` for the J-th pair
//! (pinion tooth `J mod z1`, gear tooth `J mod z2`), in contact for
//! `0 ≤ s < g_α`. θ = 0 is the instant pinion tooth 0 enters mesh at its lead face.

pub mod fe_tables;
pub mod gap_table;
pub mod iso;
pub mod loaded;
pub mod ltca;
pub mod modifications;
pub mod pe;
pub mod profile_export;
pub mod quad;
pub mod report;
pub mod slice_rows;
pub mod span;

pub use span::{periodic_index, steps_per_pitch};

use crate::config::{Material, ModelOptions, ToothCompliance};
use crate::gear::fault::FaultMap;
use crate::gear::mesh::lead_axial;
use crate::gear::{GearPair, Member};
use pe::{ToothModel, ToothTerms, hertz_compliance};
use rayon::prelude::*;

pub use report::{
    SLICE_TOL, SliceConvergence, StiffnessReport, compliance_text, converge_slices,
    hunting_revolutions, report,
};

/// Intervals of the roll-position table of the spur compliance over the
/// path (the table extends outside it with the same step: [`span::RollSpan`]).
const TABLE_INTERVALS: usize = 400;

/// One tooth's compliance over the roll position (per unit width).
#[derive(Debug, Clone)]
struct ToothTable {
    terms: Vec<ToothTerms>,
}

/// The per-slice spur model: compliance tables over roll position.
#[derive(Debug, Clone)]
pub struct MeshModel {
    pub pair: GearPair,
    mat: Material,
    opts: ModelOptions,
    faults: FaultMap,
    pub slices: usize,
    path: f64,
    /// The roll positions of the tables: the path and the corner contact outside it.
    span: span::RollSpan,
    hertz: f64,
    healthy: [ToothTable; 2],
    /// Cracked tables: (member, tooth, slice) → table (the first crack
    /// listed on a tooth; a map, so a slice evaluation finds its table in one
    /// lookup however many cracks there are: a list scanned per evaluation
    /// made 50 cracks cost 6400 comparisons a slice).
    cracked: std::collections::HashMap<(Member, u32, usize), ToothTable>,
    /// Quadrature panels used (per beam segment) and the convergence change.
    pub quad_panels: usize,
    pub quad_change: f64,
    /// The finite-element tables the compliance comes from (`None`: the beam).
    pub fe: Option<fe_tables::Shared>,
}

/// State of one tooth pair at one pinion angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairState {
    /// Pair number J (pinion tooth J mod z1, gear tooth J mod z2).
    pub pair: i64,
    pub stiffness_n_per_m: f64,
    /// Contact-line length carried by this pair (broken parts excluded).
    pub contact_length_m: f64,
}

/// One slice in contact, for contact lines.
#[derive(Debug, Clone, Copy)]
pub struct SliceContact {
    pub pair: i64,
    /// Axial position.
    pub z_m: f64,
    /// Roll distance from T1 along the transverse line of action.
    pub roll_m: f64,
    /// Stiffness of the slice (0 if the contact point lies in missing material).
    pub stiffness_n_per_m: f64,
}

/// One contact line on the plane of action: a straight segment across the
/// face width (the helical contact line of the base plane), split where a
/// break removes the material under it. Roll distances are from T1 along the
/// transverse line of action; the pinion flank point of roll ξ lies at radius
/// `√(r_b1² + ξ²)`, the gear's at `√(r_b2² + (T1T2 − ξ)²)`.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ContactLine {
    /// Pair number J (pinion tooth J mod z1, gear tooth J mod z2).
    pub pair: i64,
    /// Whether this part carries load (false: contact in missing material).
    pub loaded: bool,
    /// Axial positions of the two ends.
    pub z_m: [f64; 2],
    /// Roll distances of the two ends.
    pub roll_m: [f64; 2],
    /// Radii of the two ends on the pinion flank and on the gear flank.
    pub pinion_radius_m: [f64; 2],
    pub gear_radius_m: [f64; 2],
    /// The two ends in the transverse plane, fixed frame (pinion centre at the origin).
    pub transverse_m: [[f64; 2]; 2],
    /// Length on the base plane, `Δz / cos β_b`.
    pub length_m: f64,
}

/// The finite-element tables `opts` asks for: `Ok(None)` for the beam,
/// `Err` with the reason when the finite elements fail (the beam is then used).
pub fn fe_tables_for(
    pair: &GearPair,
    mat: &Material,
    opts: &ModelOptions,
    faults: &FaultMap,
) -> Result<Option<fe_tables::Shared>, crate::fe::FeError> {
    match opts.tooth_compliance {
        ToothCompliance::Pe => Ok(None),
        ToothCompliance::Fe => fe_tables::FeTables::new(pair, mat, faults, opts.fe_plane)
            .map(|t| Some(std::sync::Arc::new(t))),
    }
}

impl MeshModel {
    /// Build the model with `slices` slices (≥ 1), the tooth compliance as
    /// `opts.tooth_compliance` says (the beam if the finite elements fail:
    /// [`fe_tables_for`] tells why).
    pub fn new(
        pair: &GearPair,
        mat: &Material,
        opts: &ModelOptions,
        faults: &FaultMap,
        slices: usize,
    ) -> MeshModel {
        let fe = fe_tables_for(pair, mat, opts, faults).ok().flatten();
        MeshModel::with_tables(pair, mat, opts, faults, slices, fe)
    }

    /// The tooth compliance the model uses.
    pub fn compliance_method(&self) -> ToothCompliance {
        if self.fe.is_some() {
            ToothCompliance::Fe
        } else {
            ToothCompliance::Pe
        }
    }

    /// Build the model with `slices` slices (≥ 1) on the finite-element
    /// tables `fe` (solved once, shared by every slice count), or on the
    /// beam with `None`.
    pub fn with_tables(
        pair: &GearPair,
        mat: &Material,
        opts: &ModelOptions,
        faults: &FaultMap,
        slices: usize,
        fe: Option<fe_tables::Shared>,
    ) -> MeshModel {
        let slices = slices.max(1);
        let path = pair.path_of_contact_m();
        // Converge the quadrature at the most demanding contact (tip of each gear).
        let mut panels = 2;
        let mut change: f64 = 0.0;
        for (i, g) in pair.gears.iter().enumerate() {
            let m = ToothModel::new(g, mat, opts.tooth_beam, opts.fillet_foundation);
            let rc = pair.contact_radii(if i == 0 {
                pair.roll_end_m
            } else {
                pair.roll_start_m
            })[i];
            let f = |p: usize| m.clone().with_panels(p).terms(rc, None);
            let mut p = 2;
            let mut prev = f(p);
            loop {
                let next = f(2 * p);
                let c = ((next.bending - prev.bending) / next.bending)
                    .abs()
                    .max(((next.shear - prev.shear) / next.shear).abs());
                p *= 2;
                if c < 1e-9 || p >= 256 {
                    panels = panels.max(p);
                    change = change.max(c);
                    break;
                }
                prev = next;
            }
        }
        let mut model = MeshModel {
            pair: pair.clone(),
            mat: *mat,
            opts: *opts,
            faults: faults.clone(),
            slices,
            path,
            span: span::RollSpan::new(pair, TABLE_INTERVALS),
            // Per unit face width: the contact line of a slice is Δb / cos β_b long.
            hertz: hertz_compliance(mat) * pair.base_helix_angle_rad.cos(),
            healthy: [ToothTable { terms: vec![] }, ToothTable { terms: vec![] }],
            cracked: std::collections::HashMap::new(),
            quad_panels: panels,
            quad_change: change,
            fe,
        };
        model.healthy = [
            model.table(Member::Pinion, None),
            model.table(Member::Gear, None),
        ];
        for f in &faults.faults {
            if let crate::gear::FaultKind::Crack(c) = &f.kind {
                for j in 0..slices {
                    let u = (j as f64 + 0.5) / slices as f64;
                    let q = c.depth_at(u);
                    // The first crack listed on a tooth is the one it has (as
                    // `FaultMap::crack`): a later one's table is not built.
                    if q > 0.0 && !model.cracked.contains_key(&(f.on, f.tooth, j)) {
                        let crack = crate::gear::fault::Crack {
                            depth_m: q,
                            angle_rad: c.angle_rad,
                            start: c.start,
                        };
                        let t = match &model.fe {
                            Some(fe) => model.fe_table(fe, &fe.cracked(f.on, f.tooth, q)),
                            None => model.table(f.on, Some(&crack)),
                        };
                        model.cracked.insert((f.on, f.tooth, j), t);
                    }
                }
            }
        }
        model
    }

    /// The roll table of finite-element compliances `at` the positions of `fe`.
    fn fe_table(&self, fe: &fe_tables::FeTables, at: &[f64]) -> ToothTable {
        let terms = self
            .span
            .grid()
            .iter()
            .map(|&s| ToothTerms {
                body: fe.at(at, s),
                ..ToothTerms::default()
            })
            .collect();
        ToothTable { terms }
    }

    /// The healthy (`crack` `None`) or cracked roll table of `member`'s tooth.
    fn table(&self, member: Member, crack: Option<&crate::gear::fault::Crack>) -> ToothTable {
        let i = member.index();
        if let (Some(fe), None) = (&self.fe, crack) {
            return self.fe_table(fe, &fe.healthy[i]);
        }
        let m = ToothModel::new(
            &self.pair.gears[i],
            &self.mat,
            self.opts.tooth_beam,
            self.opts.fillet_foundation,
        )
        .with_panels(self.quad_panels);
        // Each roll position is independent: tabulate them in parallel.
        let terms = self
            .span
            .grid()
            .par_iter()
            .map(|&s| {
                let rc = span::RollSpan::radius(&self.pair, i, s);
                m.terms(rc, crack)
            })
            .collect();
        ToothTable { terms }
    }

    fn lookup(table: &ToothTable, span: &span::RollSpan, s: f64) -> ToothTerms {
        let x = span.index(s);
        let i = (x.floor() as usize).min(span.points - 2);
        let w = x - i as f64;
        let (a, b) = (table.terms[i], table.terms[i + 1]);
        let l = |p: f64, q: f64| p + w * (q - p);
        ToothTerms {
            bending: l(a.bending, b.bending),
            shear: l(a.shear, b.shear),
            axial: l(a.axial, b.axial),
            fillet: l(a.fillet, b.fillet),
            body: l(a.body, b.body),
        }
    }

    /// Healthy pair compliance terms per unit width at roll position `s` (from SAP):
    /// (Hertz, pinion, gear).
    pub fn pair_terms(&self, s: f64) -> (f64, ToothTerms, ToothTerms) {
        (
            self.hertz,
            Self::lookup(&self.healthy[0], &self.span, s),
            Self::lookup(&self.healthy[1], &self.span, s),
        )
    }

    /// Healthy pair stiffness per unit width at roll position `s`.
    pub fn pair_stiffness_per_width(&self, s: f64) -> f64 {
        let (h, p, g) = self.pair_terms(s);
        1.0 / (h + p.total() + g.total())
    }

    /// The table of `member`'s tooth `tooth` in slice `j` (cracked or healthy).
    fn tooth_table(&self, member: Member, tooth: u32, j: usize) -> &ToothTable {
        #[cfg(test)]
        crate::gear::fault::lookups::add(1);
        self.cracked
            .get(&(member, tooth, j))
            .unwrap_or(&self.healthy[member.index()])
    }

    /// The compliance per unit width (m²/N, Hertz not included) of
    /// `member`'s tooth `tooth` in slice `j` at roll position `s` from the
    /// start of active profile, with its crack if it has one (a break's
    /// missing material is not in it: [`FaultMap::break_radius`]).
    pub fn tooth_compliance(&self, member: Member, tooth: u32, j: usize, s: f64) -> f64 {
        Self::lookup(self.tooth_table(member, tooth, j), &self.span, s).total()
    }

    /// Stiffness of slice `j` of pair `pair` at roll position `s` on the
    /// nominal path: 0 where a break removed the flank or a spall lies under
    /// the contact point (the contact line is shortened there).
    fn slice_stiffness(&self, pair: i64, j: usize, s: f64, faulty: bool) -> f64 {
        if faulty && self.spalled(pair, j, s) {
            return 0.0;
        }
        self.slice_body_stiffness(pair, j, [s, s], faulty)
    }

    /// Whether a spall lies under slice `j`'s contact point of pair `pair` at
    /// roll position `s` (on either flank).
    fn spalled(&self, pair: i64, j: usize, s: f64) -> bool {
        self.spall_gap_m(pair, j, s) > 0.0
    }

    /// Depth of the spalls under the contact point of slice `j` of pair
    /// `pair` at roll position `s`, both flanks together (what the loaded
    /// contact adds to the slice's no-load gap), m.
    pub fn spall_gap_m(&self, pair: i64, j: usize, s: f64) -> f64 {
        self.flank_gap_m(pair, j, s, false)
    }

    /// Depth of the spalls and the wear under the contact point of slice `j`
    /// of pair `pair` at roll position `s`, both flanks together: what the
    /// loaded contact adds to the slice's no-load gap, m.
    pub fn surface_gap_m(&self, pair: i64, j: usize, s: f64) -> f64 {
        self.flank_gap_m(pair, j, s, true)
    }

    /// [`Self::spall_gap_m`], with the worn material too if `with_wear`.
    fn flank_gap_m(&self, pair: i64, j: usize, s: f64, with_wear: bool) -> f64 {
        let wear = with_wear && self.faults.has_wear();
        if !self.faults.has_spalls() && !wear {
            return 0.0;
        }
        let u = (j as f64 + 0.5) / self.slices as f64;
        let radii = self.pair.contact_radii(self.pair.roll_start_m + s);
        [Member::Pinion, Member::Gear]
            .into_iter()
            .enumerate()
            .map(|(i, member)| {
                let g = &self.pair.gears[i];
                let tooth = pair.rem_euclid(g.teeth as i64) as u32;
                let rho = (radii[i] * radii[i] - g.base_radius_m * g.base_radius_m)
                    .max(0.0)
                    .sqrt();
                let worn = if wear {
                    self.faults.wear_depth(&self.pair, member, tooth, rho)
                } else {
                    0.0
                };
                self.faults.spall_depth(g, member, tooth, rho, u) + worn
            })
            .sum()
    }

    /// Stiffness of a slice's teeth (their breaks and cracks, not their
    /// surface: the loaded contact takes a spall as a gap instead), the
    /// pinion's compliance read at roll position `s[0]` and the gear's at
    /// `s[1]` (the same on the path; in corner contact the contacted flank's
    /// own load point and the corner tooth's tip: [`span`]).
    pub(crate) fn slice_body_stiffness(
        &self,
        pair: i64,
        j: usize,
        s: [f64; 2],
        faulty: bool,
    ) -> f64 {
        let db = self.pair.face_width_m / self.slices as f64;
        let teeth = [
            pair.rem_euclid(self.pair.gears[0].teeth as i64) as u32,
            pair.rem_euclid(self.pair.gears[1].teeth as i64) as u32,
        ];
        let mut comp = self.hertz;
        if faulty && !self.faults.is_empty() {
            let u = (j as f64 + 0.5) / self.slices as f64;
            for (i, member) in [Member::Pinion, Member::Gear].into_iter().enumerate() {
                let g = &self.pair.gears[i];
                let radius = self.pair.contact_radii(self.pair.roll_start_m + s[i])[i];
                if radius > self.faults.break_radius(g, member, teeth[i], u) {
                    return 0.0;
                }
                comp +=
                    Self::lookup(self.tooth_table(member, teeth[i], j), &self.span, s[i]).total();
            }
        } else {
            comp += Self::lookup(&self.healthy[0], &self.span, s[0]).total()
                + Self::lookup(&self.healthy[1], &self.span, s[1]).total();
        }
        db / comp
    }

    /// Visit every slice in contact at pinion angle `theta`.
    fn for_each_slice(&self, theta: f64, mut f: impl FnMut(i64, usize, f64, f64)) {
        let p = &self.pair;
        let rb1 = p.gears[0].base_radius_m;
        let pbt = p.base_pitch_m;
        let tb = p.base_helix_angle_rad.tan();
        let n = self.slices;
        let db = p.face_width_m / n as f64;
        for j in 0..n {
            let z = (j as f64 + 0.5) * db;
            let s0 = rb1 * theta - lead_axial(p, z) * tb;
            // Pairs J with 0 ≤ s0 − J p_bt < path.
            let j_hi = (s0 / pbt).floor() as i64;
            let j_lo = ((s0 - self.path) / pbt).floor() as i64 + 1;
            for pair in j_lo..=j_hi {
                let s = s0 - pair as f64 * pbt;
                if (0.0..self.path).contains(&s) {
                    f(pair, j, z, s);
                }
            }
        }
    }

    /// Total mesh stiffness and the pairs in contact at pinion angle `theta`.
    pub fn at(&self, theta: f64, faulty: bool, pairs: &mut Vec<PairState>) -> f64 {
        self.state(theta, faulty, pairs, &mut [[0.0; 2]; 2])
    }

    /// As [`Self::at`], and accumulates per friction group (approach 0, recess 1)
    /// `friction[g] = [Σ k_j, Σ k_j X1_j]` over the slices in contact.
    fn state(
        &self,
        theta: f64,
        faulty: bool,
        pairs: &mut Vec<PairState>,
        friction: &mut [[f64; 2]; 2],
    ) -> f64 {
        pairs.clear();
        let db = self.pair.face_width_m / self.slices as f64;
        let line = db / self.pair.base_helix_angle_rad.cos();
        let pitch = self.pair.roll_pitch_m;
        let mut total = 0.0;
        self.for_each_slice(theta, |pair, j, _z, s| {
            let k = self.slice_stiffness(pair, j, s, faulty);
            total += k;
            let x1 = self.pair.roll_start_m + s;
            let g = &mut friction[usize::from(x1 >= pitch)];
            g[0] += k;
            g[1] += k * x1;
            let len = if k > 0.0 { line } else { 0.0 };
            match pairs.iter_mut().find(|p| p.pair == pair) {
                Some(p) => {
                    p.stiffness_n_per_m += k;
                    p.contact_length_m += len;
                }
                None => pairs.push(PairState {
                    pair,
                    stiffness_n_per_m: k,
                    contact_length_m: len,
                }),
            }
        });
        pairs.sort_by_key(|p| p.pair);
        total
    }

    /// Every slice in contact at `theta`, for drawing contact lines.
    pub fn slice_contacts(&self, theta: f64, faulty: bool) -> Vec<SliceContact> {
        let mut out = Vec::new();
        self.for_each_slice(theta, |pair, j, z, s| {
            out.push(SliceContact {
                pair,
                z_m: z,
                roll_m: self.pair.roll_start_m + s,
                stiffness_n_per_m: self.slice_stiffness(pair, j, s, faulty),
            });
        });
        out
    }

    /// The contact lines at `theta`: runs of adjacent slices of the same pair
    /// with the same loaded state, their ends placed exactly on the line
    /// `ξ(z) = r_b1 θ − lead(z) tan β_b − J p_bt` and clipped to the active zone.
    pub fn contact_lines(&self, theta: f64, faulty: bool) -> Vec<ContactLine> {
        let p = &self.pair;
        let db = p.face_width_m / self.slices as f64;
        let tb = p.base_helix_angle_rad.tan();
        let rb1 = p.gears[0].base_radius_m;
        // (pair, loaded, first slice, last slice)
        let mut runs: Vec<(i64, bool, usize, usize)> = Vec::new();
        self.for_each_slice(theta, |pair, j, _z, s| {
            let loaded = self.slice_stiffness(pair, j, s, faulty) > 0.0;
            match runs
                .iter_mut()
                .find(|r| r.0 == pair && r.1 == loaded && r.3 + 1 == j)
            {
                Some(r) => r.3 = j,
                None => runs.push((pair, loaded, j, j)),
            }
        });
        let roll =
            |pair: i64, z: f64| rb1 * theta - lead_axial(p, z) * tb - pair as f64 * p.base_pitch_m;
        runs.into_iter()
            .map(|(pair, loaded, j0, j1)| {
                let (mut za, mut zb) = (j0 as f64 * db, (j1 + 1) as f64 * db);
                let (sa, sb) = (roll(pair, za), roll(pair, zb));
                // Clip the straight segment to 0 ≤ ξ − ξ_SAP ≤ path.
                if (sb - sa).abs() > 0.0 {
                    let z_at = |sv: f64| za + (zb - za) * (sv - sa) / (sb - sa);
                    let (lo, hi) = (z_at(0.0), z_at(self.path));
                    let (lo, hi) = (lo.min(hi), lo.max(hi));
                    za = za.max(lo);
                    zb = zb.min(hi);
                }
                let rolls = [roll(pair, za), roll(pair, zb)]
                    .map(|s| p.roll_start_m + s.clamp(0.0, self.path));
                let radii = rolls.map(|x| p.contact_radii(x));
                ContactLine {
                    pair,
                    loaded,
                    z_m: [za, zb],
                    roll_m: rolls,
                    pinion_radius_m: radii.map(|r| r[0]),
                    gear_radius_m: radii.map(|r| r[1]),
                    transverse_m: rolls.map(|x| p.line_of_action_point(x)),
                    length_m: (zb - za) / p.base_helix_angle_rad.cos(),
                }
            })
            .collect()
    }

    /// The stiffness curve over `revolutions` pinion revolutions at about the
    /// model's angle step, adjusted to a whole number of steps per tooth
    /// angle ([`steps_per_pitch`]).
    pub fn curve(&self, faulty: bool, revolutions: u32) -> StiffnessCurve {
        /// One angle: total stiffness, stiffness per pair slot, contact length,
        /// and on each side of the pitch point the summed stiffness and stiffness × roll.
        type AngleRow = (f64, Vec<f64>, f64, [[f64; 2]; 2]);
        let z1 = self.pair.gears[0].teeth as usize;
        let n = steps_per_pitch(z1, self.opts.angle_step_rad) * z1 * revolutions as usize;
        let dtheta = 2.0 * std::f64::consts::PI * revolutions as f64 / n as f64;
        let slots = (self.pair.contact_ratio_total().ceil() as usize + 1).max(2);
        let mut c = StiffnessCurve {
            angle_rad: Vec::with_capacity(n),
            total_n_per_m: Vec::with_capacity(n),
            pair_n_per_m: vec![Vec::with_capacity(n); slots],
            contact_length_m: Vec::with_capacity(n),
            friction_share: [Vec::with_capacity(n), Vec::with_capacity(n)],
            friction_arm_m: [Vec::with_capacity(n), Vec::with_capacity(n)],
            slices: self.slices,
            revolutions,
        };
        let pitch = self.pair.roll_pitch_m;
        // Every angle is independent: evaluate them in parallel (one scratch
        // list of pairs per worker), then lay the columns out in order.
        let rows: Vec<AngleRow> = (0..n)
            .into_par_iter()
            .map_init(Vec::new, |pairs, i| {
                // A whole number of steps per tooth angle puts a sample on
                // every tooth's entry, where the contact window `0 ≤ s` opens:
                // rounding would put it inside for one tooth and outside for
                // the next. The sample is the value just after its angle
                // (the window's right-continuous side, 1e-6 of a step on:
                // far above rounding, far below the table's resolution), the
                // same for every tooth.
                let th = (i as f64 + 1e-6) * dtheta;
                let mut friction = [[0.0; 2]; 2];
                let k = self.state(th, faulty, pairs, &mut friction);
                let mut per_slot = vec![0.0; slots];
                let mut len = 0.0;
                for p in pairs.iter() {
                    per_slot[p.pair.rem_euclid(slots as i64) as usize] += p.stiffness_n_per_m;
                    len += p.contact_length_m;
                }
                (k, per_slot, len, friction)
            })
            .collect();
        for (i, (k, per_slot, len, friction)) in rows.into_iter().enumerate() {
            c.angle_rad.push(i as f64 * dtheta);
            c.total_n_per_m.push(k);
            for (col, v) in c.pair_n_per_m.iter_mut().zip(per_slot) {
                col.push(v);
            }
            c.contact_length_m.push(len);
            for (g, [kg, kx]) in friction.into_iter().enumerate() {
                c.friction_share[g].push(if k > 0.0 { kg / k } else { 0.0 });
                c.friction_arm_m[g].push(if kg > 0.0 { kx / kg } else { pitch });
            }
        }
        c
    }
}

/// A stiffness curve over pinion angle.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StiffnessCurve {
    pub angle_rad: Vec<f64>,
    pub total_n_per_m: Vec<f64>,
    /// Stiffness of each pair, in columns by pair number J mod (number of columns).
    pub pair_n_per_m: Vec<Vec<f64>>,
    pub contact_length_m: Vec<f64>,
    /// Friction data (gear-physics.md §7): for the slices in contact before the
    /// pitch point (approach, index 0) and after it (recess, index 1), their
    /// share of the stiffness `w = Σ k_j / k` and their load-weighted mean
    /// distance from T1, `X̄1 = Σ k_j X1_j / Σ k_j`.
    pub friction_share: [Vec<f64>; 2],
    pub friction_arm_m: [Vec<f64>; 2],
    pub slices: usize,
    pub revolutions: u32,
}

impl StiffnessCurve {
    pub fn min(&self) -> f64 {
        self.total_n_per_m
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }
    pub fn max(&self) -> f64 {
        self.total_n_per_m.iter().copied().fold(0.0, f64::max)
    }
    pub fn mean(&self) -> f64 {
        self.total_n_per_m.iter().sum::<f64>() / self.total_n_per_m.len().max(1) as f64
    }
    /// `[k, w_approach, X̄1_approach, w_recess, X̄1_recess]` at pinion angle
    /// `theta` (periodic, linear interpolation).
    pub fn at(&self, theta: f64) -> [f64; 5] {
        let n = self.total_n_per_m.len();
        let period = 2.0 * std::f64::consts::PI * self.revolutions as f64;
        let (i, j, w) = periodic_index(theta, period, n);
        let l = |v: &[f64]| v[i] * (1.0 - w) + v[j] * w;
        [
            l(&self.total_n_per_m),
            l(&self.friction_share[0]),
            l(&self.friction_arm_m[0]),
            l(&self.friction_share[1]),
            l(&self.friction_arm_m[1]),
        ]
    }
}
