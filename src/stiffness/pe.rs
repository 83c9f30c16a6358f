//! Potential-energy compliance of one spur tooth (per unit face width).
//!
//! The tooth is a cantilever loaded at the contact point by the mesh force F
//! along the line of action. With `α1` the angle between F and the
//! perpendicular to the tooth centreline, `F_b = F cos α1` bends and shears
//! the tooth and `F_a = F sin α1` compresses it (Yang & Lin 1987; Tian 2004,
//! MSc thesis, Univ. of Alberta, eqs. 2.x; Wu, Zuo & Parey, JSV 317 (2008)
//! 608–624):
//!
//! * bending  `1/k_b = ∫ [cos α1 (x_c − x) − sin α1 y_c]² / (E I_x) dx`
//! * shear    `1/k_s = ∫ 1.2 cos² α1 / (G A_x) dx`
//! * axial    `1/k_a = ∫ sin² α1 / (E A_x) dx`
//!
//! with `I_x = (2h_x)³ L/12`, `A_x = 2h_x L`, the integral from the clamped
//! section to the contact height `x_c`, and `(x_c, y_c)` the contact point in
//! the tooth frame. Written in Cartesian form this is the same integral as
//! Tian's closed form in the angle α (gear-physics.md §1.3); the tests check
//! the two against each other.
//!
//! Two beams ([`ToothBeam`]):
//! * `RealProfile`: clamped at the root circle and integrated along the
//!   rack-generated profile (trochoidal fillet, then involute), so a root circle
//!   above or below the base circle needs no special case.
//! * `InvoluteFromBaseCircle`: the classic involute cantilever from the base
//!   circle; when the root circle lies below the base circle a straight segment
//!   of constant half thickness `h_b = r_b sin α2` from the root circle is added
//!   (gear-physics.md §1.4); when it lies above, the involute starts at the root
//!   circle (Wan et al., EFA 42 (2014) 157–177 treat both cases).
//!
//! Root crack (Tian 2004; Wu, Zuo & Parey 2008; Chen & Shao, EFA 18
//! (2011) 2149–2164): a straight crack of depth q at angle υ to the tooth
//! centreline runs from its start `S = (x_s, h_s)` on the loaded flank into
//! the tooth towards the root, to its tip `T = (x_s − q cos υ, h_s − q sin υ)`
//! ([`Crack`], [`CrackGeom`]). The cracked side of the section at height x
//! keeps the half thickness `min(h_x, h_c(x))` with
//! * `h_c = h_s − (x_s − x) tan υ` along the crack (`x_T ≤ x < x_s`): the
//!   section is cut where the crack crosses it;
//! * `h_c = h_q = h_s − q sin υ` above the start (`x ≥ x_s`): Tian's
//!   assumption that the material outside the line through the tip parallel
//!   to the centreline carries no bending stress;
//! * no cut below the tip,
//!
//! so `I_x = (h_x + min(h_x, h_c))³ L/12`, `A_x = (h_x + min(h_x, h_c)) L` in
//! the bending, shear and axial integrals; the foundation term (Sainsot) is
//! kept healthy, the usual choice (gear-physics.md §4.2). Tian and Wu clamp
//! the beam at the base circle, so only the second case occurs in their
//! model; with a beam clamped at the root circle the first case matters. The
//! start is `CrackStart::InvoluteStart` (Tian; Wu) or
//! `CrackStart::CriticalSection` (the 30° tangent point of ISO 6336-3, the
//! default). Before issue 16 the crack started at the bottom of the tooth
//! space (the fillet–root-circle junction), wider than any section of the
//! tooth, and the default beam hardly felt it. Against a 2-D FE of the
//! pinion (`scripts/fe/`, `tests/fe_reference.rs`) this model gives 18–96 %
//! of the FE's stiffness loss: it has no crack-mouth rotation and no cracked
//! foundation.
//!
//! Fillet foundation (Sainsot, Velex & Duverger, J. Mech. Des. 126 (2004)
//! 748–752, eq. 4): `δ_f = F cos² α1/(E L) {L*(u_f/S_f)² + M*(u_f/S_f) + P*(1 + Q* tan² α1)}`,
//! `u_f = x_c − y_c tan α1 − r_f`, `S_f = 2 r_f θ_f`, coefficients
//! `X* = A/θ_f² + B h_fi² + C h_fi/θ_f + D/θ_f + E h_fi + F`, `h_fi = r_f / r_bore`.

use crate::config::Material;
use crate::gear::GearGeom;
use crate::gear::fault::Crack;
use crate::gear::profile::roll;

pub use crate::config::{ToothBeam, ToothCompliance};

use crate::stiffness::quad::integrate;

/// Compliance terms of one tooth, per unit face width (m²/N: multiply by 1/L).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct ToothTerms {
    pub bending: f64,
    pub shear: f64,
    pub axial: f64,
    pub fillet: f64,
    /// The whole tooth and body compliance of the finite-element model (0
    /// for the beam, whose four terms are then 0 with the finite elements).
    pub body: f64,
}

/// A crack placed on the tooth: start, tip, angle (tooth frame).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CrackGeom {
    /// Start on the loaded flank, (x, h).
    pub start_m: [f64; 2],
    /// Tip, (x, h).
    pub tip_m: [f64; 2],
    pub angle_rad: f64,
}

impl CrackGeom {
    /// Place `crack` on the profile of `gear`.
    pub fn new(gear: &GearGeom, crack: &Crack) -> CrackGeom {
        let [xs, hs] = gear.profile.crack_start_point(crack.start);
        let (s, c) = crack.angle_rad.sin_cos();
        CrackGeom {
            start_m: [xs, hs],
            tip_m: [xs - crack.depth_m * c, hs - crack.depth_m * s],
            angle_rad: crack.angle_rad,
        }
    }

    /// Limit `h_c(x)` of the effective cracked side at height `x`
    /// (∞ below the tip), see the module doc.
    pub fn limit(&self, x: f64) -> f64 {
        let [xs, hs] = self.start_m;
        let [xt, ht] = self.tip_m;
        if x >= xs {
            ht
        } else if x >= xt {
            hs - (xs - x) * self.angle_rad.tan()
        } else {
            f64::INFINITY
        }
    }
}

impl ToothTerms {
    pub fn total(&self) -> f64 {
        self.bending + self.shear + self.axial + self.fillet + self.body
    }
}

/// Sainsot coefficients (A, B, C, D, E, F) for L*, M*, P*, Q* (Sainsot et al. 2004, Table 1).
const SAINSOT: [[f64; 6]; 4] = [
    [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
    [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
    [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
    [
        -6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904,
    ],
];

/// Range of the Sainsot fit (Sainsot et al. 2004, as kept in petrobras/ross):
/// `1.4 ≤ h_fi ≤ 7`, `0.01 ≤ θ_f ≤ 0.12` rad.
pub const SAINSOT_THETA_F_RANGE: (f64, f64) = (0.01, 0.12);
pub const SAINSOT_HFI_RANGE: (f64, f64) = (1.4, 7.0);

/// The PE tooth model of one gear.
#[derive(Debug, Clone)]
pub struct ToothModel<'a> {
    gear: &'a GearGeom,
    e: f64,
    g: f64,
    beam: ToothBeam,
    fillet_foundation: bool,
    /// Quadrature panels per beam segment.
    panels: usize,
    /// Sainsot coefficients L*, M*, P*, Q* of this gear.
    sainsot: [f64; 4],
}

/// Whether the Sainsot fit is used outside its range for a gear.
pub fn sainsot_extrapolated(gear: &GearGeom) -> Option<String> {
    let th = gear.profile.root_half_angle();
    let hfi = gear.root_radius_m / gear.bore_radius_m;
    let mut out = Vec::new();
    if th < SAINSOT_THETA_F_RANGE.0 || th > SAINSOT_THETA_F_RANGE.1 {
        out.push(format!(
            "θ_f = {th:.4} rad outside [{}, {}]",
            SAINSOT_THETA_F_RANGE.0, SAINSOT_THETA_F_RANGE.1
        ));
    }
    if hfi < SAINSOT_HFI_RANGE.0 || hfi > SAINSOT_HFI_RANGE.1 {
        out.push(format!(
            "h_fi = r_f/r_bore = {hfi:.3} outside [{}, {}]",
            SAINSOT_HFI_RANGE.0, SAINSOT_HFI_RANGE.1
        ));
    }
    (!out.is_empty()).then(|| out.join(", "))
}

impl<'a> ToothModel<'a> {
    pub fn new(
        gear: &'a GearGeom,
        mat: &Material,
        beam: ToothBeam,
        fillet_foundation: bool,
    ) -> Self {
        let th = gear.profile.root_half_angle();
        let hfi = gear.root_radius_m / gear.bore_radius_m;
        let sainsot = SAINSOT.map(|[a, b, c, d, e, f]| {
            a / (th * th) + b * hfi * hfi + c * hfi / th + d / th + e * hfi + f
        });
        ToothModel {
            gear,
            e: mat.youngs_modulus_pa,
            g: mat.shear_modulus_pa(),
            beam,
            fillet_foundation,
            panels: 8,
            sainsot,
        }
    }

    /// Use `panels` quadrature panels per segment.
    pub fn with_panels(mut self, panels: usize) -> Self {
        self.panels = panels.max(1);
        self
    }

    pub fn panels(&self) -> usize {
        self.panels
    }

    /// Load angle α1 and contact point (x_c, y_c) for a contact at radius `rc`.
    pub fn contact(&self, rc: f64) -> (f64, f64, f64) {
        let rb = self.gear.base_radius_m;
        let rc = rc.max(rb);
        let ac = (rb / rc).acos();
        let th = self.gear.involute_half_angle(rc);
        (ac - th, rc * th.cos(), rc * th.sin())
    }

    /// Compliance terms per unit width for a contact at radius `rc`, with an
    /// optional crack.
    pub fn terms(&self, rc: f64, crack: Option<&Crack>) -> ToothTerms {
        let (a1, xc, yc) = self.contact(rc);
        let (ca, sa) = (a1.cos(), a1.sin());
        let e = self.e;
        let g = self.g;
        let prof = &self.gear.profile;
        let rb = self.gear.base_radius_m;
        let rf = self.gear.root_radius_m;
        let cut = crack.map(|c| CrackGeom::new(self.gear, c));
        // Integrand in x for a section of half thickness h; returns [bending, shear, axial] · dx.
        let section = |x: f64, h: f64, dx: f64| -> [f64; 3] {
            if x > xc {
                return [0.0; 3];
            }
            let w = match &cut {
                Some(c) => h + h.min(c.limit(x)).max(0.0),
                None => 2.0 * h,
            };
            let i = w * w * w / 12.0;
            let m = ca * (xc - x) - sa * yc;
            [
                m * m / (e * i) * dx,
                1.2 * ca * ca / (g * w) * dx,
                sa * sa / (e * w) * dx,
            ]
        };
        let t_c = roll(rb, rc.max(rb));
        // The cracked section has kinks at the crack's tip and start heights
        // and where the flank crosses h_q: split the quadrature there.
        let kinks: Vec<f64> = cut
            .map(|c| {
                let mut k = vec![c.tip_m[0], c.start_m[0]];
                let rq = prof
                    .flank()
                    .iter()
                    .find(|p| p[0] * p[1].sin() <= c.tip_m[1])
                    .map(|p| p[0] * p[1].cos());
                k.extend(rq);
                k
            })
            .unwrap_or_default();
        let mut acc = [0.0; 3];
        let mut add = |v: [f64; 3]| {
            for k in 0..3 {
                acc[k] += v[k];
            }
        };
        // The part below the involute (fillet, or the base-circle block),
        // then the involute from its start `t0` to the contact.
        let t0 = match self.beam {
            ToothBeam::RealProfile => {
                let (p0, p1) = prof.fillet_range();
                let step = 1e-7 * (p1 - p0).abs().max(1e-6);
                let fx = |p: f64| prof.fillet_xy(p)[0];
                for w in split_at_x(fx, p0, p1, &kinks).windows(2) {
                    add(integrate(
                        |p| {
                            let [x, y] = prof.fillet_xy(p);
                            let dx = (fx(p + step) - fx(p - step)) / (2.0 * step);
                            section(x, y, dx)
                        },
                        w[0],
                        w[1],
                        self.panels,
                    ));
                }
                prof.involute_range().0
            }
            ToothBeam::InvoluteFromBaseCircle => {
                if rf < rb {
                    let hb = rb * self.gear.half_angle_base_rad.sin();
                    let x0 = (rf * rf - hb * hb).max(0.0).sqrt();
                    let x1 = rb * self.gear.half_angle_base_rad.cos();
                    for w in split_at_x(|x| x, x0, x1, &kinks).windows(2) {
                        add(integrate(|x| section(x, hb, 1.0), w[0], w[1], self.panels));
                    }
                    0.0
                } else {
                    roll(rb, rf)
                }
            }
        };
        let ix = |t: f64| prof.involute_xy(t)[0];
        for w in split_at_x(ix, t0, t_c, &kinks).windows(2) {
            add(integrate(
                |t| involute_section(prof, rb, t, &section),
                w[0],
                w[1],
                self.panels,
            ));
        }
        let fillet = if self.fillet_foundation {
            let th_f = prof.root_half_angle();
            let sf = 2.0 * rf * th_f;
            let uf = xc - yc * a1.tan() - rf;
            let [l, m, p, q] = self.sainsot;
            ca * ca / e * (l * (uf / sf).powi(2) + m * (uf / sf) + p * (1.0 + q * a1.tan().powi(2)))
        } else {
            0.0
        };
        ToothTerms {
            bending: acc[0],
            shear: acc[1],
            axial: acc[2],
            fillet,
            body: 0.0,
        }
    }
}

/// The parameter interval `[p0, p1]` of a profile segment split where its
/// height `x(p)` (monotonic) crosses one of `xs`, found by bisection.
fn split_at_x(x: impl Fn(f64) -> f64, p0: f64, p1: f64, xs: &[f64]) -> Vec<f64> {
    let mut out = vec![p0];
    if p1 <= p0 {
        out.push(p1);
        return out;
    }
    let (x0, x1) = (x(p0), x(p1));
    let mut cuts: Vec<f64> = xs
        .iter()
        .filter(|&&k| (k - x0) * (k - x1) < 0.0)
        .map(|&k| {
            let (mut lo, mut hi) = (p0, p1);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if (x(mid) - k) * (x0 - k) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        })
        .collect();
    cuts.sort_by(f64::total_cmp);
    out.extend(cuts);
    out.push(p1);
    out
}

/// Involute section at roll `t`: `x = R cos θ`, `h = R sin θ`, `R = r_b √(1+t²)`,
/// `θ = α2 − (t − atan t)`, with the exact `dx/dt`.
fn involute_section(
    prof: &crate::gear::ToothProfile,
    rb: f64,
    t: f64,
    section: &impl Fn(f64, f64, f64) -> [f64; 3],
) -> [f64; 3] {
    let [x, y] = prof.involute_xy(t);
    let r = rb * (1.0 + t * t).sqrt();
    let (st, ct) = (y / r, x / r);
    let dr = rb * t / (1.0 + t * t).sqrt();
    let dth = -t * t / (1.0 + t * t);
    let dx = dr * ct - r * st * dth;
    section(x, y, dx)
}

/// Hertz contact compliance per unit width, `4(1 − ν²)/(π E)` (Yang & Lin 1987):
/// independent of the contact position and the load.
pub fn hertz_compliance(mat: &Material) -> f64 {
    4.0 * (1.0 - mat.poisson_ratio.powi(2)) / (std::f64::consts::PI * mat.youngs_modulus_pa)
}

/// Tian's closed-form integrals in the angle α for a cantilever clamped at the
/// base circle (gear-physics.md §1.3), per unit width, E and ν given:
/// returns (1/k_b, 1/k_s, 1/k_a)·L. Used to check [`ToothModel`].
pub fn tian_closed_form(a1: f64, a2: f64, e: f64, nu: f64, panels: usize) -> [f64; 3] {
    let f = |a: f64| {
        let d = a.sin() + (a2 - a) * a.cos();
        let common = (a2 - a) * a.cos();
        let bend = 3.0 * (1.0 + a1.cos() * ((a2 - a) * a.sin() - a.cos())).powi(2) * common
            / (2.0 * e * d.powi(3));
        let shear = 1.2 * (1.0 + nu) * common * a1.cos().powi(2) / (e * d);
        let axial = common * a1.sin().powi(2) / (2.0 * e * d);
        [bend, shear, axial]
    };
    integrate(f, -a1, a2, panels)
}
