//! Issue 16: gearscope's potential-energy tooth compliances beside a 2-D
//! finite-element model of the whole pinion body (`tests/data/fe_reference.json`,
//! written by `scripts/fe/fe_check.py`; the mesh sizes, element counts and the
//! command are in the file). The FE values were computed once and committed;
//! the PE values are computed here, so a change of the PE model shows.
//!
//! Why these bands (README, "PE against FE"):
//! * FE discretisation: the finest mesh changes the compliances by < 0.5 %
//!   from the one before (convergence in the file), and the same FE code
//!   meets Timoshenko & Goodier's exact cantilever to 0.002 %
//!   (`scripts/fe/check_cantilever.py`).
//! * Model differences that are not errors: the PE beam is a Timoshenko beam
//!   with shear coefficient 1.2 (0.5 % from 2-D elasticity on the cantilever
//!   check), clamped at the root circle; the Sainsot et al. (2004) foundation
//!   is a fit used here outside its θ_f range (0.149 rad > 0.12) and is 45–73 %
//!   of the total. Each can move the total by several per cent, hence
//!   `HEALTHY_BAND` = 12 %: tight enough that a lost term (shear is 23–29 % of
//!   the total, bending 4–28 %, the foundation 45–73 %) or a wrong modulus
//!   fails. Measured: PE/FE = 1.048–1.084; the foundation alone 1.05–1.08.
//! * A crack: the PE model cuts beam sections (Tian's reduced section) and
//!   keeps the foundation healthy (Chen & Shao 2011). It has no local
//!   crack-mouth rotation (the cracked-section flexibility of fracture
//!   mechanics) and no cracked foundation, so it must lose *less* stiffness
//!   than the FE. The test pins that: the PE loss is at least
//!   `CRACK_MIN_SHARE` and at most `CRACK_MAX_SHARE` of the FE loss where the
//!   FE loss exceeds 2 %. Measured shares: 0.18–0.86 (lowest for a shallow
//!   fillet crack loaded near the root; 0.18–0.96 with the reference before
//!   issue 23, whose traction-free, loaded crack faces made an involute-start
//!   crack's tooth stiffer than the healthy one at the first position; the
//!   faces are now in contact and unloaded), so the lower bound was set after the
//!   measurement: it is a guard against losing the crack again, not a claim
//!   of agreement. The crack start before issue 16 (the bottom of the tooth
//!   space) fails it: PE loss 0.0 % against the FE's 4.4–4.9 % for 0.5 mm
//!   from the critical section.

use gearscope::config::{Case, ToothBeam};
use gearscope::gear::fault::{Crack, CrackStart};
use gearscope::stiffness::pe::ToothModel;
use serde_json::Value;
use std::sync::LazyLock;

const HEALTHY_BAND: f64 = 0.12;
const FOUNDATION_BAND: f64 = 0.12;
const BROKEN_BAND: f64 = 0.12;
const CRACK_MIN_SHARE: f64 = 0.15;
const CRACK_MAX_SHARE: f64 = 1.05;

mod common;
use common::{fe_reference as reference, floats};

/// The seed-spur case, parsed once: the tooth models borrow it.
static SEED_SPUR: LazyLock<Case> =
    LazyLock::new(|| Case::from_preset("seed-spur").expect("preset"));

fn seed_spur() -> &'static Case {
    &SEED_SPUR
}

/// The FE reference and the PE tooth model of the pinion it is for.
fn reference_and_model() -> (Value, ToothModel<'static>) {
    let case = seed_spur();
    let model = ToothModel::new(
        case.pair.pinion(),
        &case.material,
        ToothBeam::RealProfile,
        true,
    )
    .with_panels(64);
    (reference(), model)
}

/// `ratio` (`what` at contact radius `rc`) within `band` of 1; `at` names
/// the radius in the message.
fn assert_beside(ratio: f64, band: f64, at: &str, rc: f64, what: &str) {
    assert!(
        (ratio - 1.0).abs() < band,
        "{at} = {:.3} mm: {what} = {ratio:.3}",
        rc * 1e3
    );
}

#[test]
fn fe_reference_is_for_the_seed_spur_pinion() {
    let r = reference();
    let c = seed_spur();
    assert_eq!(
        r["youngs_modulus_pa"].as_f64(),
        Some(c.material.youngs_modulus_pa)
    );
    assert_eq!(r["poisson_ratio"].as_f64(), Some(c.material.poisson_ratio));
    // Positions on the pinion's path of contact.
    let g = c.pair.pinion();
    for rc in floats(&r["contact_radius_m"]) {
        assert!(rc > g.base_radius_m && rc < g.tip_radius_m);
    }
}

#[test]
fn healthy_tooth_and_foundation_beside_fe_along_the_path() {
    let (r, m) = reference_and_model();
    let fe = floats(&r["fe_healthy"]);
    let fe_found = floats(&r["fe_foundation_rigid_tooth"]);
    for (i, rc) in floats(&r["contact_radius_m"]).into_iter().enumerate() {
        let t = m.terms(rc, None);
        assert_beside(t.total() / fe[i], HEALTHY_BAND, "r_c", rc, "PE/FE");
        let what = "Sainsot foundation / FE rigid-tooth";
        assert_beside(t.fillet / fe_found[i], FOUNDATION_BAND, "r_c", rc, what);
    }
}

#[test]
fn broken_stump_beside_fe() {
    let (r, m) = reference_and_model();
    let b = &r["fe_broken"];
    let r_break = b["break_radius_m"].as_f64().expect("break radius");
    let g = seed_spur().pair.pinion();
    // Half the tooth height remains (the break line of the FE case).
    let expect = g.root_radius_m + 0.5 * (g.tip_radius_m - g.root_radius_m);
    assert!((r_break - expect).abs() < 1e-12);
    let fe = floats(&b["compliance"]);
    let radii = floats(&b["contact_radius_m"]);
    assert!(radii.len() >= 3, "positions on the stump");
    for (rc, fe) in radii.into_iter().zip(fe) {
        assert!(rc < r_break);
        // The PE beam ends at the contact point: the stump's terms are the healthy ones.
        let ratio = m.terms(rc, None).total() / fe;
        assert_beside(ratio, BROKEN_BAND, "stump r_c", rc, "PE/FE");
    }
}

#[test]
fn crack_loss_beside_fe_for_both_starts() {
    let (r, m) = reference_and_model();
    let fe_h = floats(&r["fe_healthy"]);
    let radii = floats(&r["contact_radius_m"]);
    let angle = r["crack_angle_deg"].as_f64().expect("angle").to_radians();
    let mut checked = 0;
    for case in r["fe_cracked"].as_array().expect("cracks") {
        let start = match case["start"].as_str() {
            Some("critical_section") => CrackStart::CriticalSection,
            Some("involute_start") => CrackStart::InvoluteStart,
            other => panic!("unknown start {other:?}"),
        };
        let crack = Crack {
            depth_m: case["depth_m"].as_f64().expect("depth"),
            angle_rad: angle,
            start,
        };
        let fe_c = floats(&case["compliance"]);
        for (i, &rc) in radii.iter().enumerate() {
            let fe_loss = 1.0 - fe_h[i] / fe_c[i];
            let pe_loss = 1.0 - m.terms(rc, None).total() / m.terms(rc, Some(&crack)).total();
            assert!(pe_loss >= 0.0);
            if fe_loss < 0.02 {
                continue;
            }
            checked += 1;
            let share = pe_loss / fe_loss;
            assert!(
                (CRACK_MIN_SHARE..=CRACK_MAX_SHARE).contains(&share),
                "{} mm from {}, r_c = {:.3} mm: PE loss {:.1} % vs FE {:.1} %",
                crack.depth_m * 1e3,
                start.name(),
                rc * 1e3,
                pe_loss * 100.0,
                fe_loss * 100.0
            );
        }
    }
    assert!(checked > 40, "only {checked} crack cases checked");
}

/// The critical section is the fillet point whose tangent makes 30° with the
/// tooth centreline (ISO 6336-3): checked on the dense flank table, which is
/// built independently of the bisection.
#[test]
fn critical_section_is_the_30_degree_tangent_point() {
    let c = seed_spur();
    let prof = &c.pair.pinion().profile;
    let [xs, hs] = prof.crack_start_point(CrackStart::CriticalSection);
    let rs = xs.hypot(hs);
    let f = prof.flank();
    let i = f.partition_point(|p| p[0] < rs);
    let xy = |p: [f64; 2]| [p[0] * p[1].cos(), p[0] * p[1].sin()];
    let (a, b) = (xy(f[i - 1]), xy(f[i + 1]));
    let angle = ((b[1] - a[1]).abs())
        .atan2((b[0] - a[0]).abs())
        .to_degrees();
    assert!((angle - 30.0).abs() < 0.5, "tangent at {angle}°");
    // It lies in the fillet, between the root circle and the form circle.
    assert!(rs > prof.root_radius() && rs < prof.form_radius());
}
