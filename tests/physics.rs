//! Physics tests against analytic limits, published values and invariants.
//! Runs without Rerun: `cargo test --no-default-features`.

mod common;

use common::{constant_mesh, preset, with};
use gearscope::config::Case;
use gearscope::dynamics::{
    self, Drivetrain, DynamicModel, FnExcitation, SolverKind, SolverOptions,
};
use gearscope::gear::fault::FaultMap;
use gearscope::gear::{Member, mass, mesh};
use gearscope::signal::{self, Window};
use gearscope::stiffness::{MeshModel, pe};

// ---------- geometry ----------

#[test]
fn seed_geometry_matches_hand_computation() {
    let c = preset("seed");
    let p = &c.pair;
    // Hand computation (ISO 21771): m_t = 3.175/cos(0.2443), α_t = atan(tan 20°/cos β).
    let beta: f64 = 0.2443;
    let mt = 3.175 / beta.cos();
    let at = (20f64.to_radians().tan() / beta.cos()).atan();
    let r1 = 19.0 * mt / 2.0;
    let r2 = 48.0 * mt / 2.0;
    let (rb1, rb2) = (r1 * at.cos(), r2 * at.cos());
    let (ra1, ra2) = (r1 + 3.175, r2 + 3.175);
    let a = r1 + r2;
    let ea = ((ra1 * ra1 - rb1 * rb1).sqrt() + (ra2 * ra2 - rb2 * rb2).sqrt() - a * at.sin())
        / (std::f64::consts::PI * mt * at.cos());
    assert!((p.gears[0].base_radius_m * 1e3 - rb1).abs() < 1e-9);
    assert!((p.gears[0].root_radius_m * 1e3 - (r1 - 1.25 * 3.175)).abs() < 1e-9);
    assert!((p.centre_distance_m * 1e3 - a).abs() < 1e-9);
    assert!((p.contact_ratio_transverse - ea).abs() < 1e-9);
    // The paper's table: r_b = 29.11 mm and r_f = 27.12 mm fit the unshifted helical pair.
    assert!((p.gears[0].base_radius_m * 1e3 - 29.11).abs() < 0.01);
    assert!((p.gears[0].root_radius_m * 1e3 - 27.12).abs() < 0.01);
    // ε_β = b sin β / (π m_n)
    assert!((p.overlap_ratio - 16.0 * beta.sin() / (std::f64::consts::PI * 3.175)).abs() < 1e-12);
}

#[test]
fn alberta_spur_pair_standard_values() {
    // University of Alberta test pair (Tian 2004): a = (19+48)·3.175/2, ε_α = 1.6456 (gear-physics.md §5.2).
    let p = preset("seed-spur").pair;
    assert!((p.centre_distance_m * 1e3 - 106.3625).abs() < 1e-9);
    assert!(
        (p.contact_ratio_transverse - 1.6456).abs() < 1e-4,
        "{}",
        p.contact_ratio_transverse
    );
    assert!((p.gears[1].root_radius_m * 1e3 - (76.2 - 1.25 * 3.175)).abs() < 1e-9);
}

#[test]
fn profile_shift_round_trip() {
    let c = with("seed", |t| {
        *t = t.replace("pinion_profile_shift = 0.0", "pinion_profile_shift = 0.3");
        *t = t.replace("gear_profile_shift = 0.0", "gear_profile_shift = -0.1");
    });
    let p = &c.pair;
    let xs = gearscope::gear::geometry::shift_sum_for_centre_distance(
        p.zero_backlash_centre_distance_m,
        p.reference_centre_distance_m,
        p.transverse_pressure_angle_rad,
        p.normal_pressure_angle_rad,
        67.0,
    );
    assert!((xs - 0.2).abs() < 1e-10, "{xs}");
    assert!(p.zero_backlash_centre_distance_m > p.reference_centre_distance_m);
}

#[test]
fn fillet_meets_involute_at_the_form_circle() {
    for name in ["seed", "seed-spur"] {
        let p = preset(name).pair;
        for g in &p.gears {
            let (_, p1) = g.profile.fillet_range();
            let [x, y] = g.profile.fillet_xy(p1);
            let r = (x * x + y * y).sqrt();
            let th = y.atan2(x);
            assert!(r >= g.base_radius_m, "form circle above the base circle");
            assert!(
                (th - g.involute_half_angle(r)).abs() * r < 1e-8,
                "gap {} m",
                (th - g.involute_half_angle(r)) * r
            );
            let (_, h0) = g.profile.root_point();
            let (x0, _) = g.profile.root_point();
            assert!(
                ((x0 * x0 + h0 * h0).sqrt() - g.root_radius_m).abs() < 1e-9,
                "fillet ends on the root circle"
            );
        }
    }
}

#[test]
fn meshes_are_closed_and_read_back_watertight() {
    let c = preset("seed");
    let f = FaultMap::new(&c.faults);
    let dir = tempfile::tempdir().unwrap();
    for m in [Member::Pinion, Member::Gear] {
        let res = mesh::MeshResolution::auto(&c.pair, 12);
        let gm = mesh::build(&c.pair, m, &f, res);
        assert!(gm.volume_m3() > 0.0, "outward winding");
        let path = dir.path().join(format!("{}.stl", m.name()));
        gm.write_stl(&path).unwrap();
        let mut file = std::fs::File::open(&path).unwrap();
        let back = stl_io::read_stl(&mut file).unwrap();
        back.validate()
            .expect("watertight, consistently wound, no zero-area face");
        assert_eq!(back.faces.len(), gm.triangles.len());
    }
}

/// Area of a closed polygon given in polar points `(radius, angle)` (shoelace).
fn polar_polygon_area(points: &[[f64; 2]]) -> f64 {
    let xy: Vec<[f64; 2]> = points
        .iter()
        .map(|&[r, a]| [r * a.cos(), r * a.sin()])
        .collect();
    0.5 * (0..xy.len())
        .map(|i| {
            let (p, q) = (xy[i], xy[(i + 1) % xy.len()]);
            p[0] * q[1] - q[0] * p[1]
        })
        .sum::<f64>()
}

/// The seed break (remaining height 0 over the whole face) removes the tooth
/// down to the root circle: every transverse section loses the area between
/// the tooth's outline and that outline clamped to the root radius (the
/// mesh clamps it so), and a helical tooth is that section swept, and turned,
/// along the face width, so the removed volume is that area times `b`, up to
/// the mesh's side faces: between two axial layers they are triangles whose
/// diagonals all run one way, not the twisted surface, which changes the
/// volume by a term of first order in the twist per layer Δθ (seed: 19 layers
/// of 0.39°, 1.9e-4 of the tooth). The test bounds it by 0.04 Δθ (f32
/// vertices add about 1e-6) and checks that four times the layers take it
/// at least three times closer to the swept area.
#[test]
fn broken_tooth_removes_its_section_above_the_root_along_the_face() {
    let c = preset("seed");
    let g = &c.pair.gears[0];
    let twist_rad = c.pair.face_width_m * c.pair.helix_angle_rad.tan() / g.pitch_radius_m;
    let error = |layers_factor: usize| {
        let mut res = mesh::MeshResolution::auto(&c.pair, 12);
        res.axial_layers *= layers_factor;
        let healthy = mesh::build(&c.pair, Member::Pinion, &FaultMap::default(), res);
        let broken = mesh::build(&c.pair, Member::Pinion, &FaultMap::new(&c.faults), res);
        let removed = healthy.volume_m3() - broken.volume_m3();
        let outline = g
            .profile
            .outline(res.flank_points, res.tip_points, res.root_points);
        let clamped: Vec<[f64; 2]> = (outline.iter())
            .map(|&[r, a]| [r.min(g.root_radius_m), a])
            .collect();
        let swept =
            (polar_polygon_area(&outline) - polar_polygon_area(&clamped)) * c.pair.face_width_m;
        let per_layer_rad = twist_rad / res.axial_layers as f64;
        let e = (removed / swept - 1.0).abs();
        assert!(
            e < 0.04 * per_layer_rad,
            "removed {removed:e} m³, swept section {swept:e} m³ ({} layers)",
            res.axial_layers
        );
        e
    };
    let (coarse, fine) = (error(1), error(4));
    assert!(fine < coarse / 3.0, "{coarse:e} → {fine:e}");
}

#[test]
fn ring_mass_properties_match_the_formula() {
    // A gear mesh with a huge bore is nearly a thin ring of teeth; instead check a
    // plain cylinder built from the same sweep machinery: polar inertia m (ro² + ri²)/2.
    let (ro, ri, b, rho) = (0.05f64, 0.02f64, 0.01f64, 7850.0);
    let n = 256;
    let mut m = gearscope::gear::mesh::GearMesh::default();
    for r in [ro, ri] {
        for l in 0..2 {
            for i in 0..n {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                m.positions.push([
                    (r * a.cos()) as f32,
                    (r * a.sin()) as f32,
                    (l as f64 * b) as f32,
                ]);
            }
        }
    }
    let idx = |ring: u32, layer: u32, i: u32| ring * 2 * n as u32 + layer * n as u32 + i % n as u32;
    for i in 0..n as u32 {
        // Each face a quad [a, b, c, d] (corners by ring, layer and step
        // from i), cut along a–c into [a, b, c] and [a, c, d].
        let v = |ring: u32, layer: u32, step: u32| idx(ring, layer, i + step);
        for [a, b, c, d] in [
            [v(0, 0, 0), v(0, 0, 1), v(0, 1, 1), v(0, 1, 0)], // outer side
            [v(1, 0, 0), v(1, 1, 0), v(1, 1, 1), v(1, 0, 1)], // inner side
            [v(0, 0, 0), v(1, 0, 0), v(1, 0, 1), v(0, 0, 1)], // bottom
            [v(0, 1, 0), v(0, 1, 1), v(1, 1, 1), v(1, 1, 0)], // top
        ] {
            m.triangles.extend([[a, b, c], [a, c, d]]);
        }
    }
    let props = mass::body_props(&m, rho);
    let exact = mass::disc_inertia_kg_m2(ro, ri, b, rho);
    // The 256-gon loses (1 − sin(2π/n)/(2π/n)) of the area: ~1e-4.
    assert!(
        (props.polar_inertia_kg_m2 / exact - 1.0).abs() < 1e-3,
        "{} vs {exact}",
        props.polar_inertia_kg_m2
    );
}

#[test]
fn seed_meshes_do_not_interfere_and_the_check_sees_overlap() {
    let c = preset("seed");
    let i = mass::interference(&c.pair, &FaultMap::default(), 20e-6);
    assert_eq!(i.max_penetration_m, 0.0);
    // Moving the gear 20 µm closer must penetrate by about 20 µm · sin α_wt.
    let expect = 20e-6 * c.pair.working_pressure_angle_rad.sin();
    assert!(
        (i.max_penetration_when_closer_m / expect - 1.0).abs() < 0.3,
        "{}",
        i.max_penetration_when_closer_m
    );
}

// ---------- stiffness ----------

fn curve(c: &Case, slices: usize, faulty: bool) -> Vec<f64> {
    let f = FaultMap::new(&c.faults);
    MeshModel::new(&c.pair, &c.material, &c.model, &f, slices)
        .curve(faulty, 1)
        .total_n_per_m
}

#[test]
fn spur_limit_is_independent_of_slice_count() {
    let c = preset("seed-spur");
    let a = curve(&c, 1, false);
    for n in [3, 16, 37] {
        let b = curve(&c, n, false);
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1.0),
                "N = {n}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn helical_code_at_zero_helix_equals_spur_code() {
    // The seed pair with β = 0 given in degrees must equal seed-spur (β = 0 in rad), same E.
    let a = with("seed", |t| {
        *t = t.replace("helix_angle_rad = 0.2443", "helix_angle_deg = 0.0")
    });
    let b = with("seed-spur", |t| {
        *t = t.replace("youngs_modulus_gpa = 206.8", "youngs_modulus_gpa = 206.0")
    });
    let (ka, kb) = (curve(&a, 32, false), curve(&b, 1, false));
    for (x, y) in ka.iter().zip(&kb) {
        assert!((x - y).abs() < 1e-9 * x, "{x} vs {y}");
    }
}

/// Plane elasticity has no length scale: the stiffness per unit width of a
/// pair scaled as a whole (module, bores) is the same. The beam (without its
/// foundation) holds it to 1e-6; the finite elements to 0.3 % (their load
/// patch, 0.25 mm, is not scaled with the module).
#[test]
fn stiffness_without_foundation_is_independent_of_module() {
    for (method, tol) in [("pe", 1e-6), ("fe", 3e-3)] {
        let base = |m: f64| {
            with("seed-spur", |t| {
                *t = t.replace(
                    "normal_module_mm = 3.175",
                    &format!("normal_module_mm = {m}"),
                );
                *t = t.replace(
                    "fillet_foundation = true",
                    &format!("fillet_foundation = false\ntooth_compliance = \"{method}\""),
                );
                *t = t.replace(
                    "pinion_bore_radius_mm = 10.0",
                    &format!("pinion_bore_radius_mm = {}", 10.0 * m / 3.175),
                );
                *t = t.replace(
                    "gear_bore_radius_mm = 20.0",
                    &format!("gear_bore_radius_mm = {}", 20.0 * m / 3.175),
                );
            })
        };
        let (a, b) = (curve(&base(3.175), 1, false), curve(&base(6.0), 1, false));
        for (x, y) in a.iter().zip(&b) {
            assert!((x / y - 1.0).abs() < tol, "{method}: {x} vs {y}");
        }
    }
}

#[test]
fn stiffness_is_linear_in_face_width() {
    let a = preset("seed-spur");
    let b = with("seed-spur", |t| {
        *t = t.replace("face_width_mm = 16.0", "face_width_mm = 32.0")
    });
    for (x, y) in curve(&a, 1, false).iter().zip(&curve(&b, 1, false)) {
        assert!((y / x - 2.0).abs() < 1e-9);
    }
}

#[test]
fn spur_double_contact_fraction_is_contact_ratio_minus_one() {
    let c = preset("seed-spur");
    let m = MeshModel::new(&c.pair, &c.material, &c.model, &FaultMap::default(), 1);
    let n = 20000;
    let period = std::f64::consts::TAU / 19.0;
    let mut pairs = Vec::new();
    let double = (0..n)
        .filter(|i| {
            m.at(period * (*i as f64 + 0.5) / n as f64, false, &mut pairs);
            pairs.len() == 2
        })
        .count();
    let frac = double as f64 / n as f64;
    assert!(
        (frac - (c.pair.contact_ratio_transverse - 1.0)).abs() < 2e-4,
        "{frac}"
    );
}

#[test]
fn missing_tooth_leaves_the_single_pair_level() {
    // Full-depth, full-width break: where the broken tooth should share the load,
    // the faulty stiffness equals the other pair alone (the single-pair level).
    for name in ["seed-spur", "seed"] {
        let c = preset(name);
        let f = FaultMap::new(&c.faults);
        let m = MeshModel::new(&c.pair, &c.material, &c.model, &f, 32);
        let (mut ph, mut pf) = (Vec::new(), Vec::new());
        let mut checked = 0;
        for i in 0..3600 {
            let th = i as f64 * std::f64::consts::TAU / 3600.0;
            let kh = m.at(th, false, &mut ph);
            let kf = m.at(th, true, &mut pf);
            let broken: f64 = ph
                .iter()
                .filter(|p| p.pair.rem_euclid(19) == 0)
                .map(|p| p.stiffness_n_per_m)
                .sum();
            assert!(
                (kf - (kh - broken)).abs() < 1e-6 * kh,
                "{name} θ={th}: {kf} vs {}",
                kh - broken
            );
            if broken > 0.0 && ph.len() == 2 {
                checked += 1;
            }
        }
        assert!(checked > 10);
        // Mean loss of one tooth in z1 = 19: exactly 1/19 of the healthy mean.
        let (h, fl) = (curve(&c, 32, false), curve(&c, 32, true));
        let (mh, mf) = (h.iter().sum::<f64>(), fl.iter().sum::<f64>());
        assert!(
            ((mh - mf) / mh - 1.0 / 19.0).abs() < 2e-3,
            "{}",
            (mh - mf) / mh
        );
    }
}

#[test]
fn crack_stiffness_falls_monotonically_with_depth() {
    let mut last = f64::INFINITY;
    for q in [0.2, 0.6, 1.0, 1.5, 2.0] {
        let c = with("seed-crack", |t| {
            *t = t.replace("crack_depth_mm = 1.5", &format!("crack_depth_mm = {q}"))
        });
        let k: f64 = curve(&c, 16, true).iter().sum();
        assert!(k < last, "q = {q}: {k} ≥ {last}");
        last = k;
    }
}

#[test]
fn cartesian_base_circle_beam_matches_tian_closed_form() {
    // Gear tooth with root above base circle is not Tian's case; take the pinion
    // with the base-circle beam and subtract the straight root segment, which is
    // analytic (gear-physics.md §1.4), then compare the involute part with Tian.
    let c = preset("seed-spur");
    let g = &c.pair.gears[0];
    let model = pe::ToothModel::new(
        g,
        &c.material,
        gearscope::config::ToothBeam::InvoluteFromBaseCircle,
        false,
    )
    .with_panels(64);
    let rc = 0.5 * (g.base_radius_m + g.tip_radius_m) + 1e-3;
    let (a1, xc, yc) = model.contact(rc);
    let t = model.terms(rc, None);
    let e = c.material.youngs_modulus_pa;
    let nu = c.material.poisson_ratio;
    let a2 = g.half_angle_base_rad;
    let rb = g.base_radius_m;
    let hb = rb * a2.sin();
    let x1 = rb * a2.cos();
    let x0 = (g.root_radius_m.powi(2) - hb * hb).sqrt();
    // Root segment integrals, closed form.
    let m = |x: f64| a1.cos() * (xc - x) - a1.sin() * yc;
    let i = (2.0 * hb).powi(3) / 12.0;
    let bend_root = (m(x0).powi(3) - m(x1).powi(3)) / (3.0 * a1.cos() * e * i);
    let g_mod = e / (2.0 * (1.0 + nu));
    let shear_root = 1.2 * a1.cos().powi(2) * (x1 - x0) / (g_mod * 2.0 * hb);
    let [b, s, _a] = pe::tian_closed_form(a1, a2, e, nu, 64);
    assert!(
        ((t.bending - bend_root) / b - 1.0).abs() < 1e-6,
        "{} vs {b}",
        t.bending - bend_root
    );
    assert!(
        ((t.shear - shear_root) / s - 1.0).abs() < 1e-6,
        "{} vs {s}",
        t.shear - shear_root
    );
}

#[test]
fn pe_mean_is_near_iso_6336() {
    // ISO 6336-1 c_γα·b is an empirical mean mesh stiffness; the PE model with the
    // fillet foundation should lie within ±25 % of it (published comparisons,
    // e.g. Sainsot et al. 2004, report the same order of agreement).
    for name in ["seed", "seed-spur"] {
        let c = preset(name);
        let r = gearscope::stiffness::report(&c);
        let ratio = r.healthy.mean() / r.iso.mesh_n_per_m;
        assert!((0.75..1.25).contains(&ratio), "{name}: {ratio}");
    }
}

/// The spur pair of Chen & Shao, "Analytical mesh stiffness calculation and
/// dynamic simulation of spur gear pair with tooth root crack propagating along
/// tooth width and crack depth", Eng. Fail. Anal. 18 (2011) 2149–2164, Table 3:
/// m = 2 mm, z = 30/25, W = 20 mm, E = 200 GPa, ν = 0.3, bores 7.6/6.5 mm,
/// potential energy with the Sainsot foundation; the healthy single-pair
/// stiffness over its whole path of contact has its minimum at 1.52e8 N/m
/// (gear-physics.md §4.2).
fn chen_shao_pair(edit: &str) -> Case {
    with("seed-spur", |s| {
        let mut out = String::new();
        for line in s.lines() {
            let key = line.split('=').next().unwrap_or("").trim();
            let v = match key {
                // Their 30-tooth "pinion" drives; ours must be the smaller gear.
                "pinion_teeth" => Some("25"),
                "gear_teeth" => Some("30"),
                "normal_module_mm" => Some("2.0"),
                "face_width_mm" => Some("20.0"),
                "pinion_bore_radius_mm" => Some("6.5"),
                "gear_bore_radius_mm" => Some("7.6"),
                "youngs_modulus_gpa" => Some("200.0"),
                "poisson_ratio" => Some("0.3"),
                _ => None,
            };
            match v {
                Some(v) => out += &format!("{key} = {v}\n"),
                None if line.starts_with("[[fault]]") || line.starts_with("[stated]") => break,
                None => out += &format!("{line}\n"),
            }
        }
        // Their model is the beam: compare the beam.
        *s = out.replace(
            "tooth_beam = \"real_profile\"",
            &format!("{edit}\ntooth_compliance = \"pe\""),
        );
    })
}

#[test]
fn chen_shao_2011_single_pair_minimum() {
    // Their beam is the involute clamped at the base circle with the straight
    // segment down to the root (Tian's form, our `involute_from_base_circle`);
    // our default is the generated profile. Both within 10 % of the published value.
    for beam in ["involute_from_base_circle", "real_profile"] {
        let c = chen_shao_pair(&format!("tooth_beam = \"{beam}\""));
        let m = MeshModel::new(&c.pair, &c.material, &c.model, &FaultMap::default(), 1);
        let path = c.pair.path_of_contact_m();
        let b = c.pair.face_width_m;
        let kmin = (0..=400)
            .map(|i| m.pair_stiffness_per_width(path * i as f64 / 400.0) * b)
            .fold(f64::INFINITY, f64::min);
        eprintln!("{beam}: single-pair minimum {kmin:.4e} N/m (Chen & Shao 1.52e8)");
        assert!((kmin / 1.52e8 - 1.0).abs() < 0.10, "{beam}: {kmin:e}");
    }
}

#[test]
fn contact_lines_have_the_base_helix_slope_and_the_curve_length() {
    let c = preset("seed");
    let f = FaultMap::new(&c.faults);
    let m = MeshModel::new(&c.pair, &c.material, &c.model, &f, 64);
    let curve = m.curve(false, 1);
    let tb = c.pair.base_helix_angle_rad.tan();
    let db_line = c.pair.face_width_m / 64.0 / c.pair.base_helix_angle_rad.cos();
    let (lo, hi) = (c.pair.roll_start_m, c.pair.roll_end_m);
    for i in (0..curve.angle_rad.len()).step_by(37) {
        let th = curve.angle_rad[i];
        let lines = m.contact_lines(th, false);
        let mut total = 0.0;
        for l in &lines {
            assert!(l.loaded);
            let dz = l.z_m[1] - l.z_m[0];
            assert!(dz > 0.0 && l.z_m[0] >= -1e-12 && l.z_m[1] <= c.pair.face_width_m + 1e-12);
            // Interior lines run at the base helix angle on the plane of action.
            let dr = l.roll_m[1] - l.roll_m[0];
            if dr.abs() > 1e-9 {
                assert!(
                    (dr.abs() / dz - tb).abs() < 1e-9,
                    "slope {} vs {tb}",
                    dr.abs() / dz
                );
            }
            for r in l.roll_m {
                assert!(r >= lo - 1e-12 && r <= hi + 1e-12);
            }
            // Flank radii follow from the roll distance.
            let rb1 = c.pair.gears[0].base_radius_m;
            assert!((l.pinion_radius_m[0].powi(2) - rb1 * rb1 - l.roll_m[0].powi(2)).abs() < 1e-12);
            total += l.length_m;
        }
        // The slice sum counts whole slices: at most one slice per line end apart.
        let slack = 2.0 * db_line * lines.len() as f64;
        assert!(
            (total - curve.contact_length_m[i]).abs() <= slack,
            "θ {th}: {total} vs {}",
            curve.contact_length_m[i]
        );
    }
    // The broken tooth: its lines are reported, not loaded.
    let broken = (0..360)
        .flat_map(|d| m.contact_lines((d as f64).to_radians(), true))
        .filter(|l| !l.loaded)
        .count();
    assert!(broken > 0);
}

#[test]
fn gear_tooth_fault_repeats_over_the_hunting_period() {
    // A broken gear tooth meets the pinion once per gear revolution: the
    // faulty curve spans z2/gcd(z1, z2) = 48 pinion revolutions for 19/48 and
    // its dips come every 48/19 pinion revolutions, 19 of them.
    let c = with("seed", |s| {
        *s = s.replace("on = \"pinion\"", "on = \"gear\"")
    });
    let r = gearscope::stiffness::report(&c);
    let f = r.faulty.as_ref().unwrap();
    assert_eq!(f.revolutions, 48);
    let n = f.total_n_per_m.len();
    let h = &r.healthy;
    let per_rev = h.total_n_per_m.len();
    let low: Vec<bool> = (0..n)
        .map(|i| f.total_n_per_m[i] < h.total_n_per_m[i % per_rev] - 1.0)
        .collect();
    let starts: Vec<usize> = (0..n)
        .filter(|&i| low[i] && !low[(i + n - 1) % n])
        .collect();
    assert_eq!(starts.len(), 19, "{} dips", starts.len());
    let spacing = 2.0 * std::f64::consts::PI * 48.0 / 19.0;
    let dth = 2.0 * std::f64::consts::PI * 48.0 / n as f64;
    for w in starts.windows(2) {
        let d = (w[1] - w[0]) as f64 * dth;
        assert!((d - spacing).abs() < 2.0 * dth, "{d} vs {spacing}");
    }
}

#[test]
fn hertz_term_is_constant_yang_lin() {
    let c = preset("seed");
    let m = MeshModel::new(&c.pair, &c.material, &c.model, &FaultMap::default(), 8);
    let (h0, _, _) = m.pair_terms(0.0);
    let (h1, _, _) = m.pair_terms(c.pair.path_of_contact_m() * 0.7);
    assert_eq!(h0, h1);
    let e = 206e9;
    // Per unit contact length 4(1 − ν²)/(π E); a slice's contact line is
    // Δb / cos β_b long, so per unit face width the compliance is × cos β_b.
    let per_length = 4.0 * (1.0 - 0.09) / (std::f64::consts::PI * e);
    let cb = c.pair.base_helix_angle_rad.cos();
    assert!((h0 - per_length * cb).abs() < 1e-25);
    let spur = preset("seed-spur");
    let m = MeshModel::new(
        &spur.pair,
        &spur.material,
        &spur.model,
        &FaultMap::default(),
        8,
    );
    let mat = &spur.material;
    let spur_per_length =
        4.0 * (1.0 - mat.poisson_ratio.powi(2)) / (std::f64::consts::PI * mat.youngs_modulus_pa);
    assert_eq!(spur.pair.base_helix_angle_rad, 0.0);
    assert!((m.pair_terms(0.0).0 - spur_per_length).abs() < 1e-25);
}

// ---------- dynamics ----------

/// The seed pair's torsional model (paper inertias) without friction and STE.
fn tors() -> Drivetrain {
    let c = preset("seed");
    let mut t = Drivetrain::from_case(&c, [184e-6, 7500e-6], [0.38, 2.4]);
    t.friction_coefficient = 0.0;
    t.ste_harmonics_m = [0.0; 4];
    t
}

#[test]
fn settling_is_reported_honestly() {
    // The seed case with its damping settles to a periodic response in a few
    // revolutions; with almost no damping and a two-revolution cap it cannot,
    // and the response must say so rather than claim a steady state.
    let c = preset("seed");
    let st = gearscope::stiffness::report(&c);
    let mut t = Drivetrain::from_case(&c, [184e-6, 7500e-6], [0.38, 2.4]);
    let opts = SolverOptions {
        record_revolutions: Some(1),
        ..Default::default()
    };
    let r = dynamics::simulate(&t, &st.healthy, &opts).unwrap();
    assert!(r.settled && r.settle_change < dynamics::SETTLE_TOLERANCE);
    t.mesh_damping_ratio = 1e-4;
    let capped = SolverOptions {
        max_settle_revolutions: 2,
        ..opts
    };
    let r = dynamics::simulate(&t, &st.healthy, &capped).unwrap();
    assert!(!r.settled && r.settle_change >= dynamics::SETTLE_TOLERANCE);
}

fn final_dte(t: &Drivetrain, ex: &impl dynamics::MeshExcitation, steps: u32) -> f64 {
    let r = dynamics::simulate(
        t,
        ex,
        &SolverOptions {
            record_revolutions: Some(1),
            max_settle_revolutions: 2,
            steps_per_mesh: Some(steps),
            ..Default::default()
        },
    )
    .unwrap();
    *r.dte_m.last().unwrap()
}

#[test]
fn rk4_converges_at_fourth_order_smooth_and_stepped() {
    let k = 2.5e8;
    let t = tors();
    let smooth = FnExcitation {
        f: move |th: f64| [k * (1.0 + 0.2 * (19.0 * th).sin()), 0.0, 0.0, 0.0, 0.0],
        mean: k,
        max: 1.2 * k,
    };
    // Square-wave stiffness with its jumps on step boundaries (per-step rule).
    let stepped = FnExcitation {
        f: move |th: f64| {
            let ph = (19.0 * th / std::f64::consts::TAU).fract();
            [if ph < 0.5 { 1.2 * k } else { 0.8 * k }, 0.0, 0.0, 0.0, 0.0]
        },
        mean: k,
        max: 1.2 * k,
    };
    for (name, order) in [
        ("smooth", order_of(&t, &smooth)),
        ("stepped", order_of(&t, &stepped)),
    ] {
        assert!((3.6..4.6).contains(&order), "{name}: order {order}");
    }
}

fn order_of(t: &Drivetrain, ex: &impl dynamics::MeshExcitation) -> f64 {
    let reference = final_dte(t, ex, 1024);
    let e1 = (final_dte(t, ex, 64) - reference).abs();
    let e2 = (final_dte(t, ex, 128) - reference).abs();
    (e1 / e2).log2()
}

#[test]
fn seed_fault_gives_impulses_once_per_revolution_and_dissipative_friction() {
    for (name, rev) in [("seed", 60.0 / 3785.0), ("seed-fast", 60.0 / 5785.0)] {
        let c = preset(name);
        let r = gearscope::analysis::run(&c, &Default::default(), &|_| {}).unwrap();
        let f = r.faulty.as_ref().unwrap();
        let s = f.impulse_spacing_s.unwrap();
        assert!((s / rev - 1.0).abs() < 1e-3, "{name}: {s} vs {rev}");
        assert!(f.response.friction_power_w.iter().all(|p| *p <= 1e-9));
        assert!((f.sidebands.measured_spacing_hz / r.rotation_frequency_hz - 1.0).abs() < 0.01);
        // At 500 N·m the missing tooth dominates the difference signal; at the
        // formal 50 kN·m of seed-fast the healthy mesh is already far into
        // extended contact and the ratio is smaller (1.9), but still > 1.
        let ratio = if name == "seed" { 4.0 } else { 1.5 };
        assert!(
            f.indicators.fm4 > ratio * r.healthy.indicators.fm4,
            "{name}: FM4 {} vs {}",
            f.indicators.fm4,
            r.healthy.indicators.fm4
        );
    }
}

#[test]
fn coarse_step_is_rejected() {
    let k = 3e8;
    let t = tors();
    let ex = constant_mesh(k);
    let e = dynamics::simulate(
        &t,
        &ex,
        &SolverOptions {
            steps_per_mesh: Some(8),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, dynamics::DynamicsError::StepTooCoarse { .. }));
}

// ---------- signal ----------

#[test]
fn window_amplitude_correction_reads_the_sine_amplitude() {
    let fs = 1000.0;
    let n = 4000;
    let x: Vec<f64> = (0..n)
        .map(|i| 2.5 * (std::f64::consts::TAU * 50.0 * i as f64 / fs).sin())
        .collect();
    for w in [Window::Rectangular, Window::Hann, Window::FlatTop] {
        let s = signal::amplitude_spectrum(&x, fs, w);
        let (f, a) = s.peak_near(50.0, 1.0);
        assert!((f - 50.0).abs() < 1e-9);
        assert!((a - 2.5).abs() < 1e-3 * 2.5, "{w:?}: {a}");
    }
    // Half a bin off: flat-top keeps the amplitude within 0.2 % (0.017 dB), Hann loses ~15 % (1.42 dB).
    let x: Vec<f64> = (0..n)
        .map(|i| 2.5 * (std::f64::consts::TAU * 50.125 * i as f64 / fs).sin())
        .collect();
    let (_, a) = signal::amplitude_spectrum(&x, fs, Window::FlatTop).peak_near(50.0, 1.0);
    assert!((a - 2.5).abs() < 5e-3, "{a}");
    let (_, h) = signal::amplitude_spectrum(&x, fs, Window::Hann).peak_near(50.0, 1.0);
    assert!((h / 2.5 - 0.849).abs() < 0.01, "{h}");
}

fn gaussian(n: usize, seed: u64) -> Vec<f64> {
    // xorshift + Box–Muller
    let mut s = seed;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (a, b) = (u().max(1e-300), u());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        })
        .collect()
}

#[test]
fn welch_psd_satisfies_parseval() {
    let x = gaussian(1 << 16, 7);
    let fs = 2000.0;
    let p = signal::welch_psd(&x, fs, 1024);
    let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
    let area: f64 = p.amplitude.iter().sum::<f64>() * p.resolution_hz;
    assert!((area / var - 1.0).abs() < 0.03, "{area} vs {var}");
}

#[test]
fn white_noise_indicators_take_their_gaussian_values() {
    // Four revolutions of 2^16 samples: the TSA of Gaussian noise is Gaussian,
    // so its normalised moments are E[d⁴]/σ⁴ = 3, E[d⁶]/σ⁶ = 15, E[d⁸]/σ⁸ =
    // 105. Over N = 65 536 samples the estimates scatter by
    // √((E[d^2p] − E[d^p]²)/N)/σ^p: 0.038 (kurtosis, FM4), 0.40 (M6A), 5.5
    // (M8A); the bands are three of those. NA4 is per revolution (its last,
    // against the running variance), the same 3σ.
    let x = gaussian(1 << 18, 42);
    let ind = signal::indicators(&x, 1 << 16, 19, 3);
    assert!(
        (ind.kurtosis - 3.0).abs() < 0.12,
        "kurtosis {}",
        ind.kurtosis
    );
    assert!((ind.fm4 - 3.0).abs() < 0.12, "FM4 {}", ind.fm4);
    assert!((ind.na4 - 3.0).abs() < 0.12, "NA4 {}", ind.na4);
    assert!((ind.m6a - 15.0).abs() < 1.2, "M6A {}", ind.m6a);
    assert!((ind.m8a - 105.0).abs() < 17.0, "M8A {}", ind.m8a);
}

#[test]
fn tsa_suppresses_a_non_synchronous_tone() {
    let spr = 1000;
    let revs = 64;
    let x: Vec<f64> = (0..spr * revs)
        .map(|i| (std::f64::consts::TAU * 37.37 * i as f64 / spr as f64).sin())
        .collect();
    let y = signal::tsa(&x, spr);
    let rms = (y.iter().map(|v| v * v).sum::<f64>() / spr as f64).sqrt();
    assert!(
        rms < std::f64::consts::FRAC_1_SQRT_2 * 2.0 / (revs as f64).sqrt(),
        "{rms}"
    );
}

#[test]
fn envelope_recovers_amplitude_modulation() {
    let fs = 10000.0;
    let n = 10000;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            (1.0 + 0.5 * (std::f64::consts::TAU * 20.0 * t).cos())
                * (std::f64::consts::TAU * 1000.0 * t).sin()
        })
        .collect();
    let env = signal::envelope(&x);
    for (i, v) in env.iter().enumerate().take(9 * n / 10).skip(n / 10) {
        let t = i as f64 / fs;
        let e = 1.0 + 0.5 * (std::f64::consts::TAU * 20.0 * t).cos();
        assert!((v - e).abs() < 1e-6, "{v} vs {e}");
    }
}

#[test]
fn sidebands_of_an_am_mesh_tone() {
    let fs = 20000.0;
    let (fm, fr) = (1198.6, 63.08);
    let n = (fs / fr * 64.0) as usize;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            (1.0 + 0.4 * (std::f64::consts::TAU * fr * t).cos())
                * (std::f64::consts::TAU * fm * t).cos()
        })
        .collect();
    let s = signal::amplitude_spectrum(&x, fs, Window::FlatTop);
    let sb = signal::sidebands(&s, fm, fr, 1, 1);
    assert!((sb.measured_spacing_hz - fr).abs() < s.resolution_hz);
    let amp = |j: i32| sb.lines.iter().find(|l| l.order == j).unwrap().amplitude;
    assert!((amp(0) - 1.0).abs() < 0.01);
    assert!((amp(1) - 0.2).abs() < 0.01 && (amp(-1) - 0.2).abs() < 0.01);
}

/// A square-wave stiffness of mean `k` (±20 %), jumps at mesh half-periods.
fn short() -> SolverOptions {
    SolverOptions {
        record_revolutions: Some(1),
        max_settle_revolutions: 3,
        steps_per_mesh: Some(128),
        ..Default::default()
    }
}

fn lta() -> Drivetrain {
    let mut t = tors();
    t.model = DynamicModel::LateralTorsionalAxial;
    t
}

#[test]
fn lta_settles_to_the_series_compliance_of_mesh_and_bearings() {
    // Start off equilibrium (k(0) = 2k halves the initial mesh deflection), let
    // the damped motion die out, then: δ = F/k, pinion bearing y1 = −F/k_y and
    // the rotational TE r_b1 x1 − r_b2 x2 = F (1/k + 2/k_y + 2 tan²β_b / k_z).
    let k = 3e8;
    let mut t = lta();
    t.bearings.radial_n_per_m = 4e8;
    t.bearings.axial_n_per_m = 2e8;
    let ex = FnExcitation {
        f: move |th: f64| [if th == 0.0 { 2.0 * k } else { k }, 0.0, 0.0, 0.0, 0.0],
        mean: k,
        max: k,
    };
    let r = dynamics::simulate(
        &t,
        &ex,
        &SolverOptions {
            record_revolutions: Some(1),
            steps_per_mesh: Some(128),
            ..Default::default()
        },
    )
    .unwrap();
    let f = t.pinion_torque_nm / t.base_radius_m[0];
    let d = *r.dte_m.last().unwrap();
    assert!((d / (f / k) - 1.0).abs() < 1e-6, "δ {d} vs {}", f / k);
    let b = r.bearing.as_ref().unwrap();
    let y1 = *b.displacement_m.last().unwrap();
    assert!((y1 / (-f / 4e8) - 1.0).abs() < 1e-6, "y1 {y1}");
    assert!(r.settle_change < dynamics::SETTLE_TOLERANCE);
    assert!(r.settle_time_s > 0.0);
}

#[test]
fn lta_natural_frequencies_reach_their_limits() {
    let t0 = tors();
    let k = 3e8;
    let torsional = (k / t0.equivalent_mass_kg()).sqrt() / std::f64::consts::TAU;
    // Rigid bearings: the torsional mode is one of the modes.
    let mut t = lta();
    t.bearings.radial_n_per_m = 1e16;
    t.bearings.axial_n_per_m = 1e16;
    let f = t.natural_frequencies_hz(k);
    assert_eq!(f.len(), 5);
    assert!(
        (f[0] / torsional - 1.0).abs() < 1e-3,
        "{f:?} vs {torsional}"
    );
    // A vanishing mesh: each gear on its own bearings, √(k_b/m)/2π, above the
    // soft mesh mode.
    let t = lta();
    let f = &t.natural_frequencies_hz(1e-3)[1..];
    let [m1, m2] = t.bearings.masses_kg;
    let kb = t.bearings.radial_n_per_m;
    let mut expect = [m2, m2, m1, m1].map(|m| (kb / m).sqrt() / std::f64::consts::TAU);
    expect.sort_by(f64::total_cmp);
    for (a, b) in f.iter().zip(&expect) {
        assert!((a / b - 1.0).abs() < 1e-6, "{f:?} vs {expect:?}");
    }
}

#[test]
fn dormand_prince_agrees_with_rk4_on_the_seed_fault() {
    // The adaptive solver takes the stiffness at the exact stage times; RK4 on
    // the 128-step grid takes it per step. Both sampled on the 128-step grid;
    // RK4 refined 8× must come closer to the adaptive solution.
    let c = preset("seed");
    let st = gearscope::stiffness::report(&c);
    // The loaded mesh law (the default): gaps at the actual pinion angle.
    let (_, gaps) = gearscope::analysis::gap_tables(&c, &st);
    let gaps = gaps.unwrap();
    let faulty = &dynamics::LoadedMesh {
        nominal: st.faulty.as_ref().unwrap(),
        gaps: &gaps,
    };
    for model in [DynamicModel::Torsional, DynamicModel::LateralTorsionalAxial] {
        let mut t = Drivetrain::from_case(&c, [184e-6, 7500e-6], [0.38, 2.4]);
        t.model = model;
        let mut opts = short();
        opts.solver = SolverKind::DormandPrince { rtol: 1e-9 };
        let dp = dynamics::simulate(&t, faulty, &opts).unwrap();
        assert!(dp.rhs_evaluations > 0 && dp.solver == "dormand-prince");
        let scale = dp.peaks().max_dte_m;
        let gap = |n: u32| {
            let mut o = short();
            o.steps_per_mesh = Some(n);
            let rk = dynamics::simulate(&t, faulty, &o).unwrap();
            let every = (n / 128) as usize;
            dp.dte_m
                .iter()
                .enumerate()
                .map(|(i, d)| (d - rk.dte_m[(i + 1) * every - 1]).abs())
                .fold(0.0, f64::max)
                / scale
        };
        let (coarse, fine) = (gap(128), gap(1024));
        eprintln!("{model:?}: RK4-128 {coarse:.2e}, RK4-1024 {fine:.2e} of max DTE");
        assert!(coarse < 1e-2, "{model:?}: {coarse:e}");
        // Refining RK4 must approach the adaptive solution, until both agree
        // to the adaptive solver's own accuracy (a few 1e-6 of the DTE).
        assert!(
            fine < 1e-3 && (fine < coarse / 4.0 || fine < 5e-6),
            "{model:?}: {fine:e} vs {coarse:e}"
        );
    }
}

#[test]
fn benedict_kelley_gives_the_reference_value_and_friction_stays_dissipative() {
    // gear-physics.md §7: W' = 1e5 N/m, 30 cP, V_s = 1 m/s, V_e = 10 m/s -> μ ≈ 0.038.
    let mu = dynamics::benedict_kelley(1e5, 1.0, 10.0, 30.0, 1.0);
    assert!((mu - 0.038).abs() < 0.001, "{mu}");
    // Larger load -> larger μ (log), and it never goes negative.
    assert!(dynamics::benedict_kelley(1e6, 1.0, 10.0, 30.0, 1.0) > mu);
    assert_eq!(dynamics::benedict_kelley(1.0, 10.0, 100.0, 30.0, 1.0), 0.0);
    let c = with("seed", |s| {
        *s = s.replace(
            "friction_coefficient = 0.05",
            "friction_coefficient = 0.05\nfriction_model = \"benedict-kelley\"",
        )
    });
    let r = gearscope::analysis::run(&c, &Default::default(), &|_| {}).unwrap();
    for cond in [&r.healthy, r.faulty.as_ref().unwrap()] {
        assert!(cond.response.friction_power_w.iter().all(|p| *p <= 1e-9));
        assert!(cond.response.friction_power_w.iter().any(|p| *p < 0.0));
    }
}

#[test]
fn na4_running_baseline_keeps_a_growing_fault_visible() {
    // Nine records of unit white noise, then one with twice the amplitude: with
    // the running baseline NA4 = 3·16 / ((9 + 4)/10)² ≈ 28.4, while a record
    // normalised by its own variance would read 3.
    let mut base = signal::Na4Baseline::default();
    let mut last = 0.0;
    for r in 0..10u64 {
        let scale = if r == 9 { 2.0 } else { 1.0 };
        let x: Vec<f64> = gaussian(1 << 14, r + 1).iter().map(|v| v * scale).collect();
        let m = signal::residual_moments(&x, 1 << 14, 19, 3)[0];
        last = base.push(m);
        if r < 9 {
            assert!((last - 3.0).abs() < 0.3, "record {r}: {last}");
        }
    }
    let expect = 3.0 * 16.0 / (13.0f64 / 10.0).powi(2);
    assert!((last / expect - 1.0).abs() < 0.1, "{last} vs {expect}");
    // NA4* against the healthy records only does not absorb the new record.
    let mut healthy = signal::Na4Baseline::default();
    for r in 0..9u64 {
        healthy.push(signal::residual_moments(&gaussian(1 << 14, r + 1), 1 << 14, 19, 3)[0]);
    }
    let big: Vec<f64> = gaussian(1 << 14, 10).iter().map(|v| v * 2.0).collect();
    let star = healthy.na4_star(signal::residual_moments(&big, 1 << 14, 19, 3)[0]);
    assert!((star / 48.0 - 1.0).abs() < 0.1, "{star}");
}

// ---------- shipped sweep files ----------

#[test]
fn shipped_sweep_files_expand_to_valid_cases() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/sweeps");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).expect("assets/sweeps") {
        let path = entry.expect("entry").path();
        let text = std::fs::read_to_string(&path).expect("readable");
        let s = gearscope::sweep::Sweep::from_toml(&text, &dir)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // The product of the axis lengths, and every corner of the grid validates.
        let n: usize = s.axes.iter().map(|a| a.values.len()).product();
        assert_eq!(s.len(), n);
        for index in [0, n / 2, n - 1] {
            let p = s.point(index);
            s.case(&p)
                .unwrap_or_else(|e| panic!("{} point {index}: {e}", path.display()));
        }
        // Shards partition the points.
        let total: usize = (1..=7).map(|i| s.shard(i, 7).len()).sum();
        assert_eq!(total, n);
        seen += 1;
    }
    assert!(seen >= 2, "expected the shipped sweeps, found {seen}");
}

// ---------- one pipeline ----------

/// A sweep point and `run` go through the same pipeline: for `seed-bearings`
/// (inertias and bearing masses from the solids) the point's row carries the
/// run's figures exactly. Before the shared pipeline the sweep used rings at
/// the pitch radius and gave 1.05622e-3 m of max DTE against run's 1.05620e-3 m
/// (nominal-path law). The cache reuses the geometry for a second point.
#[test]
fn a_sweep_point_gives_the_figures_of_run() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = "base = \"seed-bearings\"\n[[axis]]\nkey = \"operating.speed_rpm\"\nvalues = [3785.0, 3785.0]\n";
    let s = gearscope::sweep::Sweep::from_toml(text, dir).unwrap();
    let cache = gearscope::analysis::Cache::with_capacity(2);
    let rows: Vec<_> = (0..2)
        .map(|i| gearscope::sweep::run_point(&s, &s.point(i), &cache))
        .collect();
    assert_eq!(
        cache.counts(),
        (2, 2),
        "geometry and contact once, reused once"
    );
    let case = Case::from_preset("seed-bearings").unwrap();
    assert!(
        case.dynamics.pinion_mass_kg.is_none() && case.dynamics.gear_mass_kg.is_none(),
        "the preset takes its bearing masses from the solids"
    );
    let r = gearscope::analysis::run(&case, &Default::default(), &|_| {}).unwrap();
    assert_eq!(r.drivetrain.bearings.masses_kg[0], r.bodies[0].mass_kg);
    let f = r.faulty.as_ref().unwrap();
    for row in &rows {
        assert!(row.error.is_empty(), "{}", row.error);
        assert_eq!(row.max_dte_m, f.peaks.max_dte_m);
        assert_eq!(row.max_acceleration_m_s2, f.peaks.max_acceleration_m_s2);
        for d in &gearscope::signal::INDICATORS {
            let (a, b) = ((d.get)(&row.indicators), (d.get)(&f.indicators));
            assert!(a == b || (a.is_nan() && b.is_nan()), "{}: {a} vs {b}", d.id);
        }
        assert_eq!(row.sideband_spacing_hz, f.sidebands.measured_spacing_hz);
        assert_eq!(
            row.max_static_lte_m,
            r.loaded
                .as_ref()
                .unwrap()
                .faulty
                .as_ref()
                .unwrap()
                .max_lte()
        );
    }
}

// ---------- the indicator registry ----------

/// Every field of `Indicators` has exactly one registry entry (a new field
/// without its line fails here), and a sweep row's JSON round-trips through
/// the registry; a table written before an indicator existed reads it as NaN.
#[test]
fn the_indicator_registry_covers_every_field_and_round_trips() {
    use gearscope::signal::{INDICATORS, Indicators};
    let json = serde_json::to_value(Indicators::default()).unwrap();
    let mut keys: Vec<&str> = json
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    let mut ids: Vec<&str> = INDICATORS.iter().map(|d| d.id).collect();
    keys.sort();
    ids.sort();
    assert_eq!(keys, ids);
    let mut i = Indicators::nan();
    for (k, d) in INDICATORS.iter().enumerate() {
        (d.set)(&mut i, k as f64 + 0.5);
    }
    let back: Indicators = serde_json::from_value(serde_json::to_value(i).unwrap()).unwrap();
    for (k, d) in INDICATORS.iter().enumerate() {
        assert_eq!((d.get)(&back), k as f64 + 0.5, "{}", d.id);
    }
    let mut old = serde_json::to_value(i).unwrap();
    old.as_object_mut().unwrap().remove("peak");
    let back: Indicators = serde_json::from_value(old).unwrap();
    assert!(back.peak.is_nan() && back.fm4 == 5.5);
    // The sweep table's columns: every indicator once, by its id.
    let fields = gearscope::sweep::Row::fields();
    for d in &INDICATORS {
        assert_eq!(fields.iter().filter(|f| **f == d.id).count(), 1, "{}", d.id);
    }
}

// ---------- the guide in words ----------

/// The recording's guide names the fault in words (not Rust `Debug` text)
/// and the sideband orders of this pinion, not the seed's 19.
#[test]
fn the_guide_writes_the_fault_in_words_and_this_pinions_orders() {
    let text = gearscope::presets::get("seed")
        .unwrap()
        .replace("pinion_teeth = 19", "pinion_teeth = 23")
        .replace(
            "remaining_height_at_end = 0.0",
            "remaining_height_at_end = 0.5",
        );
    let mut case = Case::from_toml(&text).unwrap();
    case.dynamics.record_revolutions = Some(4);
    let r = gearscope::analysis::run(&case, &Default::default(), &|_| {}).unwrap();
    let g = gearscope::analysis::markdown_summary(&case, &r).guide;
    assert!(!g.contains("BreakLine") && !g.contains("Breakage("), "{g}");
    assert!(
        g.contains("tooth broken along a line from 0 % of the tooth depth remaining at 0 % of the face width to 50 % at 100 %"),
        "{g}"
    );
    assert!(g.contains("order 23 ± 1 … 3"), "{g}");
    let fm = 23.0 * 3785.0 / 60.0;
    assert!(g.contains(&format!("f_m = {fm:.1} Hz")), "{g}");
}

/// The summary's natural frequency is the torsional model's analytic one,
/// f = √(k / m_e) / 2π, at the loaded mean tangent stiffness at the static
/// deflection (the gap tables rebuilt here on their own: the stiffness of
/// the slices whose gaps the static deflection closes, averaged over the
/// rows), above the nominal curve's mean (the load closes contact beyond the
/// path) and below the stiffest instant's that sets the step; the guide and
/// the expected resonance speeds (f / z₁ · 60, half that) say it.
#[test]
fn the_summary_gives_the_natural_frequency_at_the_loaded_mean_stiffness() {
    let mut case = Case::from_preset("seed").unwrap();
    case.dynamics.record_revolutions = Some(2);
    let r = gearscope::analysis::run(&case, &Default::default(), &|_| {}).unwrap();
    let (table, _) = gearscope::analysis::gap_tables(&case, &r.stiffness);
    let force = case.operating.pinion_torque_nm / case.pair.gears[0].base_radius_m;
    let d = table.static_deflection(0.0, force);
    let k = table.mean_stiffness_at(d);
    let m_e = r.drivetrain.equivalent_mass_kg();
    let analytic = (k / m_e).sqrt() / std::f64::consts::TAU;
    let l = &r.linear;
    let f = l.natural_frequency_hz;
    assert!((f / analytic - 1.0).abs() < 1e-9, "{f} against {analytic}");
    let nominal = (r.stiffness.healthy.mean() / m_e).sqrt() / std::f64::consts::TAU;
    assert!((l.natural_frequency_nominal_mean_hz / nominal - 1.0).abs() < 1e-9);
    assert!(
        nominal < f && f < r.healthy.response.natural_frequency_hz,
        "{f}"
    );
    let [lo, hi] = l.natural_frequency_range_hz;
    assert!(lo <= f && f <= hi, "{lo} {f} {hi}");
    assert!((l.primary_resonance_rpm - f / 19.0 * 60.0).abs() < 1e-9);
    assert!((l.superharmonic_rpm - l.primary_resonance_rpm / 2.0).abs() < 1e-9);
    let g = gearscope::analysis::markdown_summary(&case, &r).guide;
    assert!(
        g.contains(&format!(
            "at the loaded mean mesh stiffness it is {f:.0} Hz"
        )),
        "{g}"
    );
    assert!(
        g.contains(&format!("expected near {:.0} rpm", l.primary_resonance_rpm)),
        "{g}"
    );
}

// ---------- work estimates ----------

/// The work estimate counts what the run produces: the recorded samples of a
/// given grid exactly, the automatic step within a factor of two of the
/// solver's choice, and the seed run far inside the default budget.
#[test]
fn the_work_estimate_counts_what_the_run_produces() {
    let mut case = Case::from_preset("seed").unwrap();
    case.dynamics.record_revolutions = Some(3);
    let auto = gearscope::budget::steps_per_mesh(&case);
    let p = gearscope::analysis::prepare(&case, &Default::default(), &|_| {});
    let r = p.simulate(true).unwrap();
    let ratio = auto / r.steps_per_mesh as f64;
    assert!(
        (0.5..=2.0).contains(&ratio),
        "estimate {auto} vs {}",
        r.steps_per_mesh
    );
    case.dynamics.steps_per_mesh_period = Some(r.steps_per_mesh);
    let e = gearscope::budget::condition(&case);
    let samples = e
        .parts
        .iter()
        .find(|p| p.what.starts_with("spectra"))
        .unwrap()
        .count;
    assert_eq!(samples, r.dte_m.len() as f64);
    let run = gearscope::budget::run(&Case::from_preset("seed").unwrap());
    // The seed run fits the default budget, and exactly its estimate: half
    // of either refuses it, naming the command.
    let fits = gearscope::budget::Budget {
        memory_bytes: run.bytes(),
        seconds: run.seconds(),
    };
    assert_eq!(run.check("run", &Default::default()), Ok(()));
    assert_eq!(run.check("run", &fits), Ok(()));
    for tight in [
        gearscope::budget::Budget {
            memory_bytes: run.bytes() / 2.0,
            ..fits
        },
        gearscope::budget::Budget {
            seconds: run.seconds() / 2.0,
            ..fits
        },
    ] {
        let refused = run.check("run", &tight).unwrap_err().to_string();
        assert!(refused.starts_with("run would "), "{refused}");
    }
    assert!(run.bytes() < 1e9 && run.seconds() < 10.0, "{}", run.table());
    // The gap tables' estimate is on the upper side of what the table holds
    // (136 bytes per breakpoint), within a factor of ten.
    let g = gearscope::budget::gap_tables(&case);
    let (_, faulty) = gearscope::analysis::gap_tables(&case, &p.geometry.stiffness);
    let stored = faulty.unwrap().breakpoints() as f64 * 136.0 * 2.0;
    let est = g.bytes();
    assert!(
        est >= stored && est < 10.0 * stored,
        "estimate {est:e} vs {stored:e}"
    );
}

/// The sweep table's CSV quotes an error message that holds a comma or a
/// quote (RFC 4180, through the `csv` crate): a reader gets the message back
/// whole, in the `error` column.
#[test]
fn a_sweep_error_with_commas_and_quotes_survives_the_csv() {
    let text = "base = \"seed\"\n[[axis]]\nkey = \"operating.speed_rpm\"\nvalues = [3785.0]\n";
    let s = gearscope::sweep::Sweep::from_toml(text, std::path::Path::new(".")).unwrap();
    let mut row = gearscope::sweep::run_point(&s, &s.point(0), &Default::default());
    row.error = "a, \"quoted\" reason".into();
    let mut buf = Vec::new();
    gearscope::sweep::write_csv(&mut buf, &["operating.speed_rpm".into()], &[row]).unwrap();
    let mut r = csv::Reader::from_reader(buf.as_slice());
    let head = r.headers().unwrap().clone();
    let rec = r.records().next().unwrap().unwrap();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    assert_eq!(&rec[col("error")], "a, \"quoted\" reason");
    assert_eq!(rec.len(), head.len());
    assert!(rec[col("FM4")].parse::<f64>().unwrap() > 1.0);
}

// ---------- what the recording shows ----------

/// A recording's run carries its animation frames and short-time spectra
/// (the viewer code only converts them): six revolutions at 16 frames per
/// mesh cycle, the slices in contact of the static solution, some of them
/// outside the path (extended contact, as the static analysis reports), and
/// no load on the broken tooth's pair where it has no material, the static
/// force shared by the slices of every frame; the spectrogram's windows.
#[test]
fn a_recording_run_carries_its_frames_and_spectrogram() {
    let case = Case::from_preset("seed").unwrap();
    let opts = gearscope::analysis::RunOptions {
        cache: None,
        recording: true,
    };
    let r = gearscope::analysis::run(&case, &opts, &|_| {}).unwrap();
    let v = r.views.as_ref().expect("views for a recording");
    let f = &v.frames;
    assert_eq!(f.time_s.len(), 6 * 19 * 16);
    assert_eq!(f.contacts.len(), f.time_s.len());
    assert!(
        f.contacts.iter().all(|c| !c.is_empty()),
        "a frame without contact"
    );
    let extended = f.contacts.iter().flatten().filter(|c| c.extended).count();
    let l = r.loaded.as_ref().unwrap().faulty.as_ref().unwrap();
    assert_eq!(extended > 0, l.extended_m.iter().any(|e| *e > 0.0));
    assert!(
        f.contacts
            .iter()
            .flatten()
            .all(|c| c.stiffness_n_per_m >= 0.0)
    );
    // The fault's pair (pinion tooth 0, pairs J ≡ 0 mod 19) carries nothing on the path.
    assert!(
        f.contacts
            .iter()
            .flatten()
            .filter(|c| c.pair.rem_euclid(19) == 0 && !c.extended)
            .all(|c| c.stiffness_n_per_m == 0.0)
    );
    // Each frame's slices carry the static mesh force F = T / r_b1 between
    // them (the static LTCA's equilibrium; the frame's deflection is
    // interpolated between solved angles, hence the 2 %).
    let force = case.operating.pinion_torque_nm / case.pair.gears[0].base_radius_m;
    // w = F_bt,s / Δb (views::FrameContact::load_n_per_m).
    for c in &f.contacts {
        let total: f64 = c.iter().map(|s| s.load_n_per_m * f.slice_width_m).sum();
        assert!((total / force - 1.0).abs() < 0.02, "{total} N of {force} N");
    }
    // Where the broken tooth should carry, its slices are marked as missing material.
    assert!(f.contacts.iter().flatten().any(|c| c.missing && c.on_fault));
    // The spectrogram: windows a quarter revolution long every 1/16
    // revolution over the six shown revolutions.
    let sg = &v.spectrogram;
    let rev = 1.0 / r.rotation_frequency_hz;
    assert!(
        (sg.window_s / (rev / 4.0) - 1.0).abs() < 0.01,
        "{}",
        sg.window_s
    );
    assert!(
        (sg.time_s.len() as f64 - 6.0 * 16.0).abs() <= 4.0,
        "{}",
        sg.time_s.len()
    );
    assert!(sg.amplitude.iter().all(|c| c.len() == sg.freq_hz.len()));
    let plain = gearscope::analysis::run(&case, &Default::default(), &|_| {}).unwrap();
    assert!(plain.views.is_none() && plain.meshes.is_none());
}

// ---------- issue 24: either wheel; a table that repeats per mesh period ----------

/// A fault on gear tooth 5 of the seed pair (19/48), analysed against the
/// gear shaft: it meets the pinion once per gear revolution,
/// `T_g = z2 / (z1 f_r1)`, so the gear-referenced impulse interval is `T_g`
/// and the sidebands around the mesh harmonics are spaced `f_r2 = z1 f_r1 / z2`.
/// The record is a whole number `z2 × steps` of samples per gear revolution
/// and the spectrum of whole gear revolutions has its lines on bins, so both
/// are exact to rounding. Against the pinion shaft the same signal's TSA
/// averages the gear's impulse away (19 pinion revolutions hold 48/19 of
/// them at different phases): its kurtosis stays near the healthy one.
/// The faulty run settles over gear revolutions (it was compared pinion
/// revolution by pinion revolution).
#[test]
fn issue_24_a_gear_fault_is_analysed_against_the_gear_shaft() {
    let c = with("seed", |t| {
        *t = t
            .replace("on = \"pinion\"\ntooth = 0", "on = \"gear\"\ntooth = 5")
            .replace("angle_step_deg = 0.1", "angle_step_deg = 0.25")
            .replace("[dynamics]", "[dynamics]\nrecord_revolutions = 20")
    });
    assert_eq!(c.faults[0].on, Member::Gear);
    let r = gearscope::analysis::run(&c, &Default::default(), &|_| {}).unwrap();
    let fr1 = 3785.0 / 60.0;
    let fr2 = fr1 * 19.0 / 48.0;
    assert_eq!(r.shafts, [Member::Gear, Member::Pinion]);
    assert!((r.fault_rotation_frequency_hz / fr2 - 1.0).abs() < 1e-12);
    let f = r.faulty.as_ref().unwrap();
    assert!(f.response.settled, "change {}", f.response.settle_change);
    let g = f.shaft(Member::Gear).unwrap();
    let p = f.shaft(Member::Pinion).unwrap();
    assert_eq!(f.shafts[0].shaft, Member::Gear);
    let s = g.impulse_spacing_s.unwrap();
    assert!(
        (s * fr2 - 1.0).abs() < 1e-9,
        "impulse {s} s vs {} s",
        1.0 / fr2
    );
    let sb = g.sidebands.measured_spacing_hz;
    assert!(
        (sb / fr2 - 1.0).abs() < 1e-9,
        "sidebands {sb} Hz vs {fr2} Hz"
    );
    // The condition's own figures are the gear shaft's.
    assert_eq!(f.impulse_spacing_s, g.impulse_spacing_s);
    assert_eq!(f.indicators.kurtosis, g.indicators.kurtosis);
    let h = r.healthy.shaft(Member::Gear).unwrap();
    assert!(
        g.indicators.kurtosis > 3.0 * h.indicators.kurtosis,
        "gear-referenced kurtosis {} vs healthy {}",
        g.indicators.kurtosis,
        h.indicators.kurtosis
    );
    assert!(
        g.indicators.kurtosis > 3.0 * p.indicators.kurtosis,
        "gear-referenced kurtosis {} vs pinion-referenced {}",
        g.indicators.kurtosis,
        p.indicators.kurtosis
    );
    let guide = gearscope::analysis::markdown_summary(&c, &r).guide;
    assert!(
        guide.contains("an impulse every gear revolution"),
        "{guide}"
    );
}

/// A spur 17/38 pinion (17 is prime: 360°/17 = 21.18° is no multiple of the
/// 0.1° default step) with the nominal-path law: the healthy stiffness table
/// must repeat once per tooth angle, so the healthy spectrum has no shaft-rate
/// sidebands: each of `k f_m ± j f_r` (k, j = 1..3) below 0.1 % of its mesh
/// line (issue 24: 1.8–2.1 % at ±f_r at this load before the step was rounded
/// to 212 steps a tooth).
#[test]
fn issue_24_a_healthy_prime_tooth_pinion_has_no_sampling_sidebands() {
    let text = r#"
title = "17/38 spur, healthy"
[pair]
pinion_teeth = 17
gear_teeth = 38
normal_module_mm = 3.0
normal_pressure_angle_deg = 20.0
helix_angle_rad = 0.0
face_width_mm = 15.0
pinion_bore_radius_mm = 8.0
gear_bore_radius_mm = 15.0
[material]
youngs_modulus_gpa = 206.0
poisson_ratio = 0.3
density_kg_m3 = 7850.0
[operating]
speed_rpm = 2400.0
torque_nm = 100.0
[dynamics]
friction_coefficient = 0.0
record_revolutions = 10
[model]
contact = "nominal-path"
angle_step_deg = 0.1
slices = 8
"#;
    let c = Case::from_toml(text).unwrap();
    let st = gearscope::stiffness::report(&c);
    let h = &st.healthy;
    let n = h.total_n_per_m.len();
    assert_eq!(n % 17, 0, "{n} samples a revolution");
    let per_tooth = n / 17;
    assert_eq!(per_tooth, (360.0f64 / 17.0 / 0.1).round() as usize);
    for i in 0..n - per_tooth {
        let (a, b) = (h.total_n_per_m[i], h.total_n_per_m[i + per_tooth]);
        assert!(
            (a - b).abs() <= 1e-9 * a.abs().max(1.0),
            "sample {i}: {a} vs {b}"
        );
    }
    let r = gearscope::analysis::run(&c, &Default::default(), &|_| {}).unwrap();
    assert!(r.faulty.is_none());
    let sb = &r.healthy.sidebands;
    assert!((sb.rotation_frequency_hz - 40.0).abs() < 1e-12);
    for k in 1..=3 {
        let carrier = sb
            .lines
            .iter()
            .find(|l| l.harmonic == k && l.order == 0)
            .unwrap()
            .amplitude;
        for l in sb.lines.iter().filter(|l| l.harmonic == k && l.order != 0) {
            assert!(
                l.amplitude < 1e-3 * carrier,
                "k = {k}, j = {}: {} of the mesh line",
                l.order,
                l.amplitude / carrier
            );
        }
    }
}

/// Issue 24: Coulomb friction (μ = 0.05) kept seed-spur at 3785 rpm and the
/// faulty seed at 1000 rpm from settling (the sign of the sliding speed
/// chattering at the pitch point: a revolution-to-revolution change of
/// 5.7e-4 that never fell). With the regularised sign
/// (`dynamics::SLIDING_REGULARISATION_M_S`) both repeat within the
/// tolerance, and the friction still only dissipates.
#[test]
fn issue_24_friction_lets_the_run_settle() {
    let slow = with("seed", |t| {
        *t = t
            .replace("speed_rpm = 3785.0", "speed_rpm = 1000.0")
            .replace("[dynamics]", "[dynamics]\nrecord_revolutions = 2")
    });
    let spur = with("seed-spur", |t| {
        *t = t.replace("[dynamics]", "[dynamics]\nrecord_revolutions = 2")
    });
    for (name, c) in [("seed at 1000 rpm", slow), ("seed-spur", spur)] {
        assert_eq!(c.dynamics.friction_coefficient, 0.05, "{name}");
        let r = gearscope::analysis::run(&c, &Default::default(), &|_| {}).unwrap();
        for cond in std::iter::once(&r.healthy).chain(r.faulty.as_ref()) {
            let resp = &cond.response;
            assert!(
                resp.settled && resp.settle_change < dynamics::SETTLE_TOLERANCE,
                "{name}, {}: change {:.2e} after {:.1} s",
                cond.label,
                resp.settle_change,
                resp.settle_time_s
            );
            assert!(resp.friction_power_w.iter().all(|p| *p <= 0.0), "{name}");
            assert!(resp.friction_power_w.iter().any(|p| *p < 0.0), "{name}");
        }
    }
}
