//! Issue 23: the slice model on the finite-element tooth compliance
//! (`model.tooth_compliance = "fe"`, [`gearscope::stiffness::fe_tables`]):
//! its tables against the committed Python FE (`tests/data/fe_reference.json`)
//! and against the Rust FE solved directly, and the potential-energy beam as
//! a reduction where the beam is valid.

use gearscope::config::Case;
use gearscope::fe::{FeOptions, Tooth0, ToothFe};
use gearscope::gear::Member;
use gearscope::gear::fault::{Crack, CrackStart, FaultMap};
use gearscope::stiffness::MeshModel;
use gearscope::stiffness::fe_tables::{FE_INTERVALS, FeTables};

mod common;
use common::{fe_reference as reference, floats};

/// The seed-spur pair with `fault` (TOML of one `[[fault]]`) in place of its own.
fn seed_spur_with(fault: &str, model: &str) -> Case {
    let text = std::fs::read_to_string("assets/presets/seed-spur.toml").expect("preset");
    let i = text.find("[[fault]]").expect("a fault");
    let j = text[i..].find("\n[stated]").map_or(text.len(), |k| i + k);
    let text = format!("{}{fault}\n{}", &text[..i], &text[j..])
        .replace("[model]", &format!("[model]\n{model}"));
    Case::from_toml(&text).expect("case")
}

fn crack_fault(depth_mm: f64, front: &str) -> String {
    format!(
        "[[fault]]\nname = \"crack\"\nkind = \"crack\"\non = \"pinion\"\ntooth = 0\n\
         crack_depth_mm = {depth_mm}\ncrack_angle_deg = 45.0\ncrack_width_fraction = 1.0\n\
         crack_front = \"{front}\"\ncrack_start = \"critical_section\"\n"
    )
}

/// Roll position from the start of active profile of a pinion contact at radius `rc`.
fn roll_of(case: &Case, rc: f64) -> f64 {
    let rb = case.pair.pinion().base_radius_m;
    (rc * rc - rb * rb).sqrt() - case.pair.roll_start_m
}

/// The slice model's pinion tables (healthy tooth 1, cracked tooth 0 with a
/// uniform 1.5 mm crack from the critical section) at the Python FE's
/// positions: within 1 % of the independent model, healthy and cracked.
/// The beam's cracked tooth, in the same place, is 3–12 % off.
#[test]
fn the_slice_model_meets_the_python_fe_along_the_path() {
    let r = reference();
    let case = seed_spur_with(&crack_fault(1.5, "uniform"), "");
    let pe_case = seed_spur_with(&crack_fault(1.5, "uniform"), "tooth_compliance = \"pe\"");
    let f = FaultMap::new(&case.faults);
    let m = MeshModel::new(&case.pair, &case.material, &case.model, &f, 4);
    let pe = MeshModel::new(&pe_case.pair, &pe_case.material, &pe_case.model, &f, 4);
    assert_eq!(
        m.compliance_method(),
        gearscope::config::ToothCompliance::Fe
    );
    assert_eq!(
        pe.compliance_method(),
        gearscope::config::ToothCompliance::Pe
    );
    let py_cracked = r["fe_cracked"]
        .as_array()
        .expect("cracks")
        .iter()
        .find(|c| c["depth_m"].as_f64() == Some(1.5e-3) && c["start"] == "critical_section")
        .map(|c| floats(&c["compliance"]))
        .expect("1.5 mm from the critical section");
    let (mut worst, mut pe_worst) = (0.0f64, 0.0f64);
    for ((rc, py_h), py_c) in floats(&r["contact_radius_m"])
        .into_iter()
        .zip(floats(&r["fe_healthy"]))
        .zip(py_cracked)
    {
        let s = roll_of(&case, rc);
        let h = m.tooth_compliance(Member::Pinion, 1, 0, s);
        let c = m.tooth_compliance(Member::Pinion, 0, 0, s);
        let p = pe.tooth_compliance(Member::Pinion, 0, 0, s);
        eprintln!(
            "r_c {:.3} mm: healthy {:.4}, cracked {:.4} of the Python FE; beam cracked {:.4}",
            rc * 1e3,
            h / py_h,
            c / py_c,
            p / py_c
        );
        worst = worst
            .max((h / py_h - 1.0).abs())
            .max((c / py_c - 1.0).abs());
        pe_worst = pe_worst.max((p / py_c - 1.0).abs());
    }
    assert!(worst < 0.01, "off the Python FE by {:.2} %", worst * 100.0);
    // The beam is the model the finite elements replace: it must stay visibly off.
    assert!(pe_worst > 0.05, "the beam within {:.2} %", pe_worst * 100.0);
}

/// `model.fe_plane = "strain"`: the slice model's healthy pinion in plane
/// strain over plane stress, at the Python FE's positions, is the Python's
/// own ratio (0.925–0.950) within 0.5 %.
#[test]
fn plane_strain_is_the_python_fes_plane_strain() {
    let r = reference();
    let stress = Case::from_preset("seed-spur").expect("preset");
    let strain = seed_spur_with(&crack_fault(1.0, "uniform"), "fe_plane = \"strain\"");
    let model =
        |c: &Case| MeshModel::new(&c.pair, &c.material, &c.model, &FaultMap::new(&c.faults), 4);
    let (a, b) = (model(&stress), model(&strain));
    for ((rc, py_stress), py_strain) in floats(&r["contact_radius_m"])
        .into_iter()
        .zip(floats(&r["fe_healthy"]))
        .zip(floats(&r["fe_healthy_plane_strain"]))
    {
        let s = roll_of(&stress, rc);
        let ours = b.tooth_compliance(Member::Pinion, 1, 0, s)
            / a.tooth_compliance(Member::Pinion, 1, 0, s);
        let theirs = py_strain / py_stress;
        eprintln!(
            "r_c {:.3} mm: strain/stress {ours:.4}, Python {theirs:.4}",
            rc * 1e3
        );
        assert!((ours / theirs - 1.0).abs() < 5e-3, "{ours} vs {theirs}");
    }
}

/// Between the solved positions the table's cubic reads the body as a direct
/// solve does, within 0.05 %.
#[test]
fn the_table_reads_the_body_between_its_positions() {
    let case = Case::from_preset("seed-spur").expect("preset");
    let t = FeTables::new(
        &case.pair,
        &case.material,
        &FaultMap::new(&[]),
        Default::default(),
    )
    .expect("tables");
    let g = case.pair.pinion();
    let fe = ToothFe::new(
        g,
        &case.material,
        Tooth0::Healthy,
        FeOptions::for_module(case.pair.normal_module_m),
    )
    .expect("body");
    let path = case.pair.path_of_contact_m();
    let mut worst = 0.0f64;
    for k in 0..FE_INTERVALS {
        let s = path * (k as f64 + 0.5) / FE_INTERVALS as f64;
        let direct = fe
            .compliance(case.pair.contact_radii(case.pair.roll_start_m + s)[0])
            .expect("compliance");
        let e = t.at(&t.healthy[0], s) / direct - 1.0;
        worst = worst.max(e.abs());
    }
    eprintln!("worst interpolation error {:.4} %", worst * 100.0);
    assert!(worst < 5e-4, "{:.3} %", worst * 100.0);
}

/// Outside the path (the loaded law's corner contact) the tables read each
/// tooth at its own load point: the contacted flank (the pinion before the
/// path, the gear after it) as the body solved directly at that radius,
/// within 0.05 %, down to its form circle; the corner tooth at its tip.
#[test]
fn outside_the_path_each_tooth_is_read_at_its_own_load_point() {
    let case = Case::from_preset("seed-spur").expect("preset");
    let p = &case.pair;
    let t =
        FeTables::new(p, &case.material, &FaultMap::new(&[]), Default::default()).expect("tables");
    let opt = FeOptions::for_module(p.normal_module_m);
    let (lo, hi) = t.span.range();
    let path = p.path_of_contact_m();
    eprintln!(
        "span {:.3} … {:.3} mm around a {:.3} mm path, {} positions",
        lo * 1e3,
        hi * 1e3,
        path * 1e3,
        t.span.points
    );
    assert!(lo < -0.5e-3 && hi > path + 0.5e-3, "{lo} {hi}");
    for (i, side) in [(0usize, [lo, 0.0]), (1, [path, hi])] {
        let g = &p.gears[i];
        let fe = ToothFe::new(g, &case.material, Tooth0::Healthy, opt).expect("body");
        let mut worst = 0.0f64;
        for k in 0..12 {
            let s = side[0] + (side[1] - side[0]) * (k as f64 + 0.5) / 12.0;
            let r = p.contact_radii(p.roll_start_m + s)[i];
            let direct = fe.compliance(r).expect("compliance");
            worst = worst.max((t.at(&t.healthy[i], s) / direct - 1.0).abs());
        }
        eprintln!("gear {i}: worst {:.4} % outside the path", worst * 100.0);
        assert!(worst < 5e-4, "gear {i}: {:.3} %", worst * 100.0);
        // The corner tooth (the other one) stays at its tip.
        let o = 1 - i;
        let tip = t.at(&t.healthy[o], if i == 0 { 0.0 } else { path });
        let far = t.at(&t.healthy[o], if i == 0 { lo } else { hi });
        assert!(
            (far / tip - 1.0).abs() < 1e-12,
            "corner tooth {o}: {far} vs {tip}"
        );
    }
    let (sap, form) = (t.at(&t.healthy[0], 0.0), t.at(&t.healthy[0], lo));
    eprintln!(
        "pinion at its form circle: {:.4} of its SAP compliance",
        form / sap
    );
}

/// A tapered front is solved at four depths; a slice between two of them
/// reads within 0.5 % of the body solved at its own depth (and the crack's
/// added compliance within 10 %).
#[test]
fn a_tapered_front_reads_the_depth_between_its_levels() {
    let case = seed_spur_with(&crack_fault(2.0, "linear"), "");
    let f = FaultMap::new(&case.faults);
    let t = FeTables::new(&case.pair, &case.material, &f, Default::default()).expect("tables");
    assert_eq!(t.cracks.len(), 1);
    assert_eq!(t.cracks[0].depth_m.len(), 4);
    let g = case.pair.pinion();
    let s = 0.5 * case.pair.path_of_contact_m();
    let rc = case.pair.contact_radii(case.pair.roll_start_m + s)[0];
    let opt = FeOptions::for_module(case.pair.normal_module_m);
    let healthy = t.at(&t.healthy[0], s);
    for q in [0.3e-3, 0.75e-3, 1.3e-3, 1.8e-3] {
        let crack = Crack {
            depth_m: q,
            angle_rad: 45f64.to_radians(),
            start: CrackStart::CriticalSection,
        };
        let direct = ToothFe::cracked(g, &case.material, &crack, opt)
            .and_then(|fe| fe.compliance(rc))
            .expect("direct");
        let read = t.at(&t.cracked(Member::Pinion, 0, q), s);
        let added = (read - healthy) / (direct - healthy);
        eprintln!(
            "q {:.2} mm: read/direct {:.5}, added {added:.4}",
            q * 1e3,
            read / direct
        );
        assert!(
            (read / direct - 1.0).abs() < 5e-3,
            "q {q}: {}",
            read / direct
        );
        assert!((added - 1.0).abs() < 0.1, "q {q}: added {added}");
    }
    // No crack on another tooth: the healthy table.
    assert_eq!(t.cracked(Member::Pinion, 3, 1e-3), t.healthy[0]);
}

/// A broken tooth's stump keeps the healthy table below the break: the body
/// with the material above the break removed is within 1 % of the healthy
/// body wherever the contact is 0.3 mm or more below the break.
#[test]
fn a_stump_is_the_healthy_tooth_below_the_break() {
    let case = Case::from_preset("seed-spur").expect("preset");
    let g = case.pair.pinion();
    let r_break = g.root_radius_m + 0.5 * (g.tip_radius_m - g.root_radius_m);
    let opt = FeOptions::for_module(case.pair.normal_module_m);
    let healthy = ToothFe::new(g, &case.material, Tooth0::Healthy, opt).expect("healthy");
    let stump = ToothFe::new(
        g,
        &case.material,
        Tooth0::Broken {
            break_radius_m: r_break,
        },
        opt,
    )
    .expect("stump");
    let lo = case.pair.contact_radii(case.pair.roll_start_m)[0];
    let mut worst = 0.0f64;
    let mut n = 0;
    let mut rc = lo;
    while rc < r_break - 0.3e-3 {
        let ratio = stump.compliance(rc).expect("stump") / healthy.compliance(rc).expect("healthy");
        worst = worst.max((ratio - 1.0).abs());
        n += 1;
        rc += 0.1e-3;
    }
    eprintln!("{n} positions, stump/healthy within {:.3} %", worst * 100.0);
    assert!(n >= 5, "only {n} positions below the break");
    assert!(worst < 0.01, "{:.2} %", worst * 100.0);
}

/// The beam is a reduction of the finite elements where its assumptions hold:
/// a slender tooth on a stiff rim (80 teeth, θ_f = 0.038 rad, inside the
/// 0.01–0.12 rad that Sainsot's foundation was fitted to) agrees within 2 %
/// along the path; the seed pinion (19 teeth, θ_f = 0.159 rad) does not
/// (5–9 %), which is why the finite elements are the default.
#[test]
fn the_beam_is_the_fe_where_the_beam_is_valid() {
    let ratios = |z1: u32, z2: u32| -> Vec<f64> {
        let text = std::fs::read_to_string("assets/presets/seed-spur.toml").expect("preset");
        let text = text
            .replace("pinion_teeth = 19", &format!("pinion_teeth = {z1}"))
            .replace("gear_teeth = 48", &format!("gear_teeth = {z2}"));
        let case = Case::from_toml(&text).expect("case");
        let g = case.pair.pinion();
        let opt = FeOptions::for_module(case.pair.normal_module_m);
        let fe = ToothFe::new(g, &case.material, Tooth0::Healthy, opt).expect("body");
        let pe = gearscope::stiffness::pe::ToothModel::new(
            g,
            &case.material,
            gearscope::config::ToothBeam::RealProfile,
            true,
        )
        .with_panels(64);
        [0.1, 0.3, 0.5, 0.7, 0.9]
            .iter()
            .map(|f| {
                let s = case.pair.roll_start_m + f * case.pair.path_of_contact_m();
                let rc = case.pair.contact_radii(s)[0];
                pe.terms(rc, None).total() / fe.compliance(rc).expect("compliance")
            })
            .collect()
    };
    let slender = ratios(80, 160);
    let seed = ratios(19, 48);
    eprintln!("PE/FE slender {slender:.3?}, seed {seed:.3?}");
    assert!(
        slender.iter().all(|r| (r - 1.0).abs() < 0.02),
        "{slender:?}"
    );
    assert!(seed.iter().all(|r| *r > 1.04), "{seed:?}");
}

/// The seed-spur pinion's body healthy and with a 1.5 mm crack at 45° from
/// the critical section, and the contact radius at mid path.
fn pinion_bodies() -> (&'static Case, ToothFe<'static>, ToothFe<'static>, f64) {
    static CASE: std::sync::LazyLock<Case> =
        std::sync::LazyLock::new(|| Case::from_preset("seed-spur").expect("preset"));
    let case = &*CASE;
    let g = case.pair.pinion();
    let opt = FeOptions::for_module(case.pair.normal_module_m);
    let crack = Crack {
        depth_m: 1.5e-3,
        angle_rad: 45f64.to_radians(),
        start: CrackStart::CriticalSection,
    };
    let rc = case
        .pair
        .contact_radii(case.pair.roll_start_m + 0.5 * case.pair.path_of_contact_m())[0];
    (
        case,
        ToothFe::new(g, &case.material, Tooth0::Healthy, opt).expect("healthy"),
        ToothFe::cracked(g, &case.material, &crack, opt).expect("cracked"),
        rc,
    )
}

/// The energy the picture colours by is the body's: summed over the
/// elements (centroid × area), it is Clapeyron's `½ fᵀu` of the same load
/// within 3 % (the one-point rule on quadratic elements), healthy and cracked.
#[test]
fn the_pictures_energy_density_sums_to_the_work_of_the_load() {
    use gearscope::fe::element::{Plane, elasticity, signed_area};
    let (case, healthy, cracked, rc) = pinion_bodies();
    let d = elasticity(
        case.material.youngs_modulus_pa,
        case.material.poisson_ratio,
        Plane::Stress,
    );
    for fe in [healthy, cracked] {
        let f = fe.load_vector(rc).expect("load");
        let u = fe.displacements(rc).expect("solve");
        let work = 0.5 * f.iter().zip(&u).map(|(a, b)| a * b).sum::<f64>();
        let m = &fe.model().mesh;
        let energy: f64 = gearscope::fe::picture::energy_densities(&fe, &d, &u)
            .iter()
            .zip(&m.triangles)
            .map(|(w, t)| w * signed_area(m.nodes[t[0]], m.nodes[t[1]], m.nodes[t[2]]))
            .sum();
        eprintln!("energy / work = {:.4}", energy / work);
        assert!((energy / work - 1.0).abs() < 0.03, "{}", energy / work);
    }
}

/// The picture: two panels side by side, drawn (opaque pixels in each),
/// a magnification of 1, 2 or 5 × 10ⁿ.
#[test]
fn the_teeth_picture_draws_both_panels() {
    use gearscope::fe::picture::{Panel, teeth_picture};
    let (case, healthy, cracked, rc) = pinion_bodies();
    let one = |fe: &ToothFe| {
        teeth_picture(
            &[Panel {
                fe,
                name: "one".into(),
            }],
            &case.material,
            rc,
            1e6,
            200,
        )
        .expect("picture")
    };
    let (h, c) = (one(&healthy), one(&cracked));
    eprintln!(
        "largest energy density: healthy {:.3e}, cracked {:.3e} J/m³",
        h.max_energy_density_j_m3, c.max_energy_density_j_m3
    );
    let p = teeth_picture(
        &[
            Panel {
                fe: &healthy,
                name: "healthy".into(),
            },
            Panel {
                fe: &cracked,
                name: "cracked".into(),
            },
        ],
        &case.material,
        rc,
        1e6,
        300,
    )
    .expect("picture");
    assert_eq!(p.rgba.len(), 4 * p.width_px * p.height_px);
    let opaque = |c0: usize, c1: usize| {
        (0..p.height_px)
            .flat_map(|r| (c0..c1).map(move |c| (r, c)))
            .filter(|&(r, c)| p.rgba[4 * (r * p.width_px + c) + 3] == 255)
            .count()
    };
    let half = p.width_px / 2;
    let (a, b) = (opaque(0, half), opaque(half, p.width_px));
    eprintln!(
        "{} × {} px, ×{}, opaque {a} / {b}",
        p.width_px, p.height_px, p.magnification
    );
    assert!(a > p.width_px * p.height_px / 10 && b > p.width_px * p.height_px / 10);
    let mant = p.magnification / 10f64.powf(p.magnification.log10().floor());
    assert!(
        [1.0, 2.0, 5.0].iter().any(|k| (mant - k).abs() < 1e-9),
        "{}",
        p.magnification
    );
    // For a look: `cargo test ... -- --ignored` writes it.
    if std::env::var_os("GEARSCOPE_PICTURE").is_some() {
        let mut out = format!(
            "P7\nWIDTH {}\nHEIGHT {}\nDEPTH 4\nMAXVAL 255\nTUPLTYPE RGB_ALPHA\nENDHDR\n",
            p.width_px, p.height_px
        )
        .into_bytes();
        out.extend_from_slice(&p.rgba);
        std::fs::write("/tmp/teeth.pam", out).expect("write");
    }
}
