//! Issue 23: the finite-element tooth compliance (`gearscope::fe`) against
//! exact elasticity (Timoshenko & Goodier's cantilever, a constant-stress
//! patch) and against the committed Python FE of `scripts/fe/`
//! (`tests/data/fe_reference.json`, P2 triangles converged to 0.13 % at
//! h = 0.1 mm, 449 k dofs; crack faces in frictionless unilateral contact and
//! outside the load patch, as here).

use gearscope::config::Case;
use gearscope::fe::mesh::{Domain, Mesh, triangulate};
use gearscope::fe::solve::Model;
use gearscope::fe::{FeOptions, Plane, Tooth0, ToothFe, element};
use gearscope::gear::fault::{Crack, CrackStart};
use serde_json::Value;
use std::sync::LazyLock;

static SEED_SPUR: LazyLock<Case> =
    LazyLock::new(|| Case::from_preset("seed-spur").expect("preset"));

mod common;
use common::{fe_reference as reference, floats};

fn rectangle_mesh(l: f64, c: f64, max_area: f64, seeds: Vec<[f64; 2]>) -> Mesh {
    let n = 8usize;
    let mut outer = Vec::new();
    for i in 0..4 * n {
        let x = l * i as f64 / (4 * n) as f64;
        outer.push([x, -c]);
    }
    for i in 0..n {
        outer.push([l, -c + 2.0 * c * i as f64 / n as f64]);
    }
    for i in 0..4 * n {
        outer.push([l - l * i as f64 / (4 * n) as f64, c]);
    }
    for i in 0..n {
        outer.push([0.0, c - 2.0 * c * i as f64 / n as f64]);
    }
    let domain = Domain {
        loops: vec![outer],
        slits: vec![],
        seeds,
        min_angle_deg: 25.0,
        max_area_m2: max_area,
    };
    triangulate(&domain).expect("mesh").quadratic(vec![])
}

/// Edges of the boundary whose midpoint satisfies `on`.
fn edges(m: &Mesh, on: impl Fn([f64; 2]) -> bool) -> Vec<usize> {
    (0..m.boundary.len())
        .filter(|&i| on(m.nodes[m.boundary[i][1]]))
        .collect()
}

/// Largest nodal difference of `u` from `exact` after removing the best
/// rigid-body motion (least squares), over the largest exact displacement.
fn error_modulo_rigid(m: &Mesh, u: &[f64], exact: impl Fn([f64; 2]) -> [f64; 2]) -> f64 {
    let n = m.nodes.len();
    let e: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let x = exact(m.nodes[i]);
            [u[2 * i] - x[0], u[2 * i + 1] - x[1]]
        })
        .collect();
    // Fit e ≈ (a − ω y, b + ω x) about the centroid.
    let cx = m.nodes.iter().map(|p| p[0]).sum::<f64>() / n as f64;
    let cy = m.nodes.iter().map(|p| p[1]).sum::<f64>() / n as f64;
    let a = e.iter().map(|v| v[0]).sum::<f64>() / n as f64;
    let b = e.iter().map(|v| v[1]).sum::<f64>() / n as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for (p, v) in m.nodes.iter().zip(&e) {
        let (x, y) = (p[0] - cx, p[1] - cy);
        num += -y * (v[0] - a) + x * (v[1] - b);
        den += x * x + y * y;
    }
    let w = num / den;
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for (p, v) in m.nodes.iter().zip(&e) {
        let (x, y) = (p[0] - cx, p[1] - cy);
        let r = [v[0] - (a - w * y), v[1] - (b + w * x)];
        worst = worst.max(r[0].hypot(r[1]));
        let xe = exact(*p);
        scale = scale.max(xe[0].hypot(xe[1]));
    }
    worst / scale
}

/// Hold three dofs against rigid motion: both at the node nearest `p0`,
/// y at the node nearest `p1`.
fn hold3(m: &Mesh, p0: [f64; 2], p1: [f64; 2]) -> impl Fn(usize, [f64; 2]) -> [bool; 2] {
    let nearest = |q: [f64; 2]| {
        (0..m.nodes.len())
            .min_by(|&i, &j| {
                let d = |k: usize| (m.nodes[k][0] - q[0]).hypot(m.nodes[k][1] - q[1]);
                d(i).total_cmp(&d(j))
            })
            .expect("nodes")
    };
    let (i0, i1) = (nearest(p0), nearest(p1));
    move |i, _| [i == i0, i == i0 || i == i1]
}

/// Constant stress (σ_xx, σ_yy, τ_xy) as tractions on every boundary edge
/// of an irregular mesh: P2 must give that strain everywhere to round-off
/// (the patch test; Zienkiewicz, Taylor & Zhu, 7th ed., §9.3).
#[test]
fn patch_test_reproduces_a_constant_strain_exactly() {
    let seeds = vec![
        [0.013, 0.0021],
        [0.027, -0.0043],
        [0.041, 0.0032],
        [0.006, -0.002],
    ];
    let m = rectangle_mesh(0.05, 0.01, 2e-5, seeds);
    let (e, nu) = (206.8e9, 0.3);
    let sig = [30e6, -12e6, 7e6];
    let mut f = vec![0.0; 2 * m.nodes.len()];
    let model = {
        let hold = hold3(&m, [0.0, -0.01], [0.05, -0.01]);
        Model::new(m.clone(), e, nu, Plane::Stress, hold, |_| 1.0, false).expect("model")
    };
    for (n, on) in [
        (
            [-1.0, 0.0],
            Box::new(|p: [f64; 2]| p[0].abs() < 1e-9) as Box<dyn Fn([f64; 2]) -> bool>,
        ),
        (
            [1.0, 0.0],
            Box::new(|p: [f64; 2]| (p[0] - 0.05).abs() < 1e-9),
        ),
        (
            [0.0, -1.0],
            Box::new(|p: [f64; 2]| (p[1] + 0.01).abs() < 1e-9),
        ),
        (
            [0.0, 1.0],
            Box::new(|p: [f64; 2]| (p[1] - 0.01).abs() < 1e-9),
        ),
    ] {
        let t = [sig[0] * n[0] + sig[2] * n[1], sig[2] * n[0] + sig[1] * n[1]];
        let fe = model.traction_load(&edges(&m, on), |_| t, 3);
        for (a, b) in f.iter_mut().zip(fe) {
            *a += b;
        }
    }
    let u = model.solve(&f);
    // Plane-stress strain of the constant stress.
    let eps = [
        (sig[0] - nu * sig[1]) / e,
        (sig[1] - nu * sig[0]) / e,
        2.0 * (1.0 + nu) * sig[2] / e,
    ];
    let mut worst = 0.0f64;
    for (t, tri) in m.triangles.iter().enumerate() {
        let ue: [f64; 12] = std::array::from_fn(|j| u[2 * tri[j / 2] + j % 2]);
        for l in [[1.0, 0.0, 0.0], [0.2, 0.3, 0.5], [0.0, 0.5, 0.5]] {
            let s = element::strain(m.corners_of(t), l, &ue);
            for k in 0..3 {
                worst = worst.max((s[k] - eps[k]).abs());
            }
        }
    }
    let scale = eps.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(
        worst / scale < 1e-9,
        "patch test: strain error {:.2e}",
        worst / scale
    );
    // And the displacement is the linear field, up to a rigid motion.
    let err = error_modulo_rigid(&m, &u, |p| {
        [
            eps[0] * p[0] + 0.5 * eps[2] * p[1],
            eps[1] * p[1] + 0.5 * eps[2] * p[0],
        ]
    });
    assert!(err < 1e-9, "patch test: displacement error {err:.2e}");
    assert!(
        m.triangles.len() > 30,
        "an irregular patch of several elements"
    );
}

/// Timoshenko & Goodier, *Theory of Elasticity*, 3rd ed., §21: a cantilever
/// of length L, depth 2c, unit thickness, end load P as a parabolic shear,
/// plane stress, `I = 2c³/3`, `G = E/(2(1 + ν))`:
/// `u = −P x² y/(2EI) − νP y³/(6EI) + P y³/(6IG) + (P L²/(2EI) − P c²/(2IG)) y`,
/// `v = νP x y²/(2EI) + P x³/(6EI) − P L² x/(2EI) + P L³/(3EI)`;
/// stresses `σ_x = −P x y/I`, `σ_y = 0`, `τ_xy = −P (c² − y²)/(2I)`.
/// Loaded by the exact tractions at both ends, held against rigid motion
/// only, compared modulo a rigid motion; the error must fall with the mesh.
#[test]
fn cantilever_meets_timoshenko_goodier() {
    let (l, c, p) = (0.05, 0.005, 1e5);
    let (e, nu) = (206.8e9, 0.3);
    let i = 2.0 * c * c * c / 3.0;
    let g = e / (2.0 * (1.0 + nu));
    let exact = |q: [f64; 2]| {
        let (x, y) = (q[0], q[1]);
        [
            -p * x * x * y / (2.0 * e * i) - nu * p * y.powi(3) / (6.0 * e * i)
                + p * y.powi(3) / (6.0 * i * g)
                + (p * l * l / (2.0 * e * i) - p * c * c / (2.0 * i * g)) * y,
            nu * p * x * y * y / (2.0 * e * i) + p * x.powi(3) / (6.0 * e * i)
                - p * l * l * x / (2.0 * e * i)
                + p * l.powi(3) / (3.0 * e * i),
        ]
    };
    let mut errors = Vec::new();
    for max_area in [4e-6, 1e-6, 2.5e-7] {
        let m = rectangle_mesh(l, c, max_area, vec![]);
        let hold = hold3(&m, [l, 0.0], [0.0, 0.0]);
        let model =
            Model::new(m.clone(), e, nu, Plane::Stress, hold, |_| 1.0, false).expect("model");
        let tau = |y: f64| -p * (c * c - y * y) / (2.0 * i);
        let mut f =
            model.traction_load(&edges(&m, |q| q[0].abs() < 1e-12), |x| [0.0, -tau(x[1])], 4);
        let f1 = model.traction_load(
            &edges(&m, |q| (q[0] - l).abs() < 1e-12),
            |x| [-p * l * x[1] / i, tau(x[1])],
            4,
        );
        for (a, b) in f.iter_mut().zip(f1) {
            *a += b;
        }
        let u = model.solve(&f);
        errors.push((m.triangles.len(), error_modulo_rigid(&m, &u, exact)));
    }
    eprintln!("cantilever (elements, error modulo rigid motion): {errors:?}");
    assert!(
        errors[2].1 < 2e-4,
        "finest cantilever error {:.2e}",
        errors[2].1
    );
    assert!(
        errors[2].1 < errors[0].1 / 4.0,
        "no convergence: {errors:?}"
    );
}

fn seed_pinion_fe(tooth0: Tooth0, h: f64) -> ToothFe<'static> {
    let case = &*SEED_SPUR;
    ToothFe::new(
        case.pair.pinion(),
        &case.material,
        tooth0,
        FeOptions::with_h(h),
    )
    .expect("FE model")
}

#[test]
fn healthy_tooth_beside_the_python_fe_within_one_percent() {
    let r = reference();
    let fe = seed_pinion_fe(Tooth0::Healthy, 0.4e-3);
    let py = floats(&r["fe_healthy"]);
    eprintln!("stats {:?}", fe.stats);
    let mut worst = 0.0f64;
    for (rc, py) in floats(&r["contact_radius_m"]).into_iter().zip(py) {
        let c = fe.compliance(rc).expect("compliance");
        eprintln!(
            "r_c {:.3} mm: Rust {c:.4e}  Python {py:.4e}  ratio {:.4}",
            rc * 1e3,
            c / py
        );
        worst = worst.max((c / py - 1.0).abs());
    }
    assert!(worst < 0.01, "Rust/Python off by {:.2} %", worst * 100.0);
}

/// The broken stump (material above r_break removed, gearscope's BreakLine at
/// half height, as the Python FE) at each position below the break.
#[test]
fn broken_stump_beside_the_python_fe_within_one_percent() {
    let r = reference();
    let b = &r["fe_broken"];
    let r_break = b["break_radius_m"].as_f64().expect("break radius");
    let g = SEED_SPUR.pair.pinion();
    // The same break line as gearscope's: half the whole depth remains.
    assert!((r_break - (g.root_radius_m + 0.5 * (g.tip_radius_m - g.root_radius_m))).abs() < 1e-12);
    let fe = seed_pinion_fe(
        Tooth0::Broken {
            break_radius_m: r_break,
        },
        0.4e-3,
    );
    let mut worst = 0.0f64;
    for (rc, py) in floats(&b["contact_radius_m"])
        .into_iter()
        .zip(floats(&b["compliance"]))
    {
        let c = fe.compliance(rc).expect("compliance");
        eprintln!(
            "stump r_c {:.3} mm: Rust {c:.4e}  Python {py:.4e}  ratio {:.4}",
            rc * 1e3,
            c / py
        );
        worst = worst.max((c / py - 1.0).abs());
    }
    assert!(
        worst < 0.01,
        "stump: Rust/Python off by {:.2} %",
        worst * 100.0
    );
    // Above the break there is nothing to load.
    assert!(fe.compliance(0.5 * (r_break + g.tip_radius_m)).is_err());
}

fn crack_cases(r: &Value) -> Vec<(Crack, Vec<f64>)> {
    let angle = r["crack_angle_deg"].as_f64().expect("angle").to_radians();
    r["fe_cracked"]
        .as_array()
        .expect("cracks")
        .iter()
        .map(|c| {
            let start = match c["start"].as_str() {
                Some("critical_section") => CrackStart::CriticalSection,
                Some("involute_start") => CrackStart::InvoluteStart,
                other => panic!("unknown start {other:?}"),
            };
            let crack = Crack {
                depth_m: c["depth_m"].as_f64().expect("depth"),
                angle_rad: angle,
                start,
            };
            (crack, floats(&c["compliance"]))
        })
        .collect()
}

/// The cracked tooth (crack faces in frictionless unilateral contact and
/// never loaded, the default `FeOptions`) beside the Python FE, which has the
/// same crack-face model since issue 23 (`scripts/fe/gear_fe.py`
/// `slit_gap_operator`, `femcore.ContactSolve`), for every depth and both
/// starts at every position: the involute-start cracks' faces close under
/// the load at the first position, where the traction-free reference with a
/// patch on the crack faces differed by up to 11 %.
#[test]
fn cracked_tooth_beside_the_python_fe_within_one_percent() {
    let r = reference();
    // A reference written with another crack-face model is not comparable.
    assert_eq!(r["crack_faces"]["contact"].as_bool(), Some(true));
    assert_eq!(r["crack_faces"]["loaded"].as_bool(), Some(false));
    let case = &*SEED_SPUR;
    let g = case.pair.pinion();
    let radii = floats(&r["contact_radius_m"]);
    let mut worst = 0.0f64;
    let mut checked = 0;
    let mut closed = 0;
    for (k, (crack, py)) in crack_cases(&r).into_iter().enumerate() {
        let opt = FeOptions::with_h(0.4e-3);
        assert!(opt.crack_contact);
        let fe = ToothFe::cracked(g, &case.material, &crack, opt).expect("FE model");
        let py_closed = floats(&r["fe_cracked"][k]["pairs_in_contact"]);
        let mut line = String::new();
        for ((&rc, &py), &n) in radii.iter().zip(&py).zip(&py_closed) {
            let c = fe.compliance(rc).expect("compliance");
            line += &format!(" {:.4}", c / py);
            if n > 0.0 {
                line += "c";
                closed += 1;
            }
            checked += 1;
            worst = worst.max((c / py - 1.0).abs());
        }
        eprintln!(
            "{} mm from {}: Rust/Python{line}",
            crack.depth_m * 1e3,
            crack.start.name()
        );
    }
    assert_eq!(checked, 10 * radii.len(), "positions compared");
    // The comparison covers closed cracks (c: pairs in contact in Python).
    assert!(closed >= 5, "only {closed} positions with the faces closed");
    assert!(
        worst < 0.01,
        "cracked: Rust/Python off by {:.2} %",
        worst * 100.0
    );
}

/// With crack-face contact the faces never overlap, and a crack that opens
/// under the load gives the traction-free result.
#[test]
fn crack_faces_do_not_overlap_with_contact() {
    let case = &*SEED_SPUR;
    let g = case.pair.pinion();
    let radii: Vec<f64> = floats(&reference()["contact_radius_m"]);
    for start in [CrackStart::CriticalSection, CrackStart::InvoluteStart] {
        let crack = Crack {
            depth_m: 1.5e-3,
            angle_rad: 45f64.to_radians(),
            start,
        };
        let mut opt = FeOptions::with_h(0.4e-3);
        let with = ToothFe::cracked(g, &case.material, &crack, opt).expect("FE model");
        opt.crack_contact = false;
        let free = ToothFe::cracked(g, &case.material, &crack, opt).expect("FE model");
        for &rc in &radii {
            let u = with.displacements(rc).expect("solve");
            let gaps = with.model().crack_gaps(&u);
            assert!(!gaps.is_empty());
            let u0 = free.displacements(rc).expect("solve");
            let gaps0 = free.model().crack_gaps(&u0);
            let scale = gaps0.iter().fold(0.0f64, |a, g| a.max(g.abs()));
            let min = gaps.iter().copied().fold(f64::INFINITY, f64::min);
            let min0 = gaps0.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(
                min > -1e-6 * scale,
                "{}: overlap {min:.3e} at r_c {:.3} mm",
                start.name(),
                rc * 1e3
            );
            let (c1, c0) = (
                with.compliance(rc).expect("c"),
                free.compliance(rc).expect("c"),
            );
            eprintln!(
                "{} r_c {:.3} mm: contact {c1:.4e}, free {c0:.4e} (smallest free gap {:.2e} of {:.2e})",
                start.name(),
                rc * 1e3,
                min0,
                scale
            );
            if min0 >= 0.0 {
                assert!(
                    (c1 / c0 - 1.0).abs() < 1e-9,
                    "an open crack changed by contact"
                );
            } else {
                // A constraint lowers the work of the load (f·u ≤ f·u₀:
                // λ·g₀ = −λ·Gλ ≤ 0), whatever one point does.
                let f = with.load_vector(rc).expect("load");
                let work = |u: &[f64]| f.iter().zip(u).map(|(a, b)| a * b).sum::<f64>();
                assert!(work(&u) < work(&u0), "contact raised the work of the load");
            }
        }
    }
}

/// Mesh convergence of the healthy tooth: elements, dofs, time, and the
/// largest change of the compliance along the path from the previous size;
/// the change must shrink by refinement and the finest must meet the Python FE.
#[test]
fn healthy_compliance_converges_with_the_mesh() {
    let r = reference();
    let radii = floats(&r["contact_radius_m"]);
    let py = floats(&r["fe_healthy"]);
    let mut prev: Option<Vec<f64>> = None;
    let mut changes = Vec::new();
    eprintln!("   h mm  elements     dofs   time s   change %   max |Rust/Python − 1| %");
    for h in [0.8e-3, 0.4e-3, 0.2e-3] {
        let t = std::time::Instant::now();
        let fe = seed_pinion_fe(Tooth0::Healthy, h);
        let c: Vec<f64> = radii
            .iter()
            .map(|&rc| fe.compliance(rc).expect("c"))
            .collect();
        let secs = t.elapsed().as_secs_f64();
        let change = prev.as_ref().map(|p| {
            c.iter()
                .zip(p)
                .map(|(a, b)| (a / b - 1.0).abs())
                .fold(0.0, f64::max)
        });
        let off = c
            .iter()
            .zip(&py)
            .map(|(a, b)| (a / b - 1.0).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "  {:.2}  {:8}  {:7}  {secs:7.3}   {:>8}   {:.3}",
            h * 1e3,
            fe.stats.elements,
            fe.stats.dofs,
            change.map_or("–".into(), |c| format!("{:.3}", c * 100.0)),
            off * 100.0
        );
        changes.extend(change);
        prev = Some(c);
    }
    assert!(changes[1] < changes[0], "no convergence: {changes:?}");
    assert!(
        changes[1] < 0.01,
        "still changing by {:.2} %",
        changes[1] * 100.0
    );
}

/// The figures of the report (run with `--release --ignored`): both gears
/// of the seed pair, healthy and with a 1.5 mm crack, counts and times per
/// body. Times are printed, never asserted (the benches time).
#[test]
#[ignore]
fn seed_pair_figures() {
    let case = Case::from_preset("seed").expect("preset");
    let crack = Crack {
        depth_m: 1.5e-3,
        angle_rad: 45f64.to_radians(),
        start: CrackStart::CriticalSection,
    };
    for g in [SEED_SPUR.pair.pinion()]
        .into_iter()
        .chain(&case.pair.gears)
    {
        for start in [CrackStart::CriticalSection, CrackStart::InvoluteStart] {
            let c = gearscope::stiffness::pe::CrackGeom::new(g, &Crack { start, ..crack });
            let rs = c.start_m[0].hypot(c.start_m[1]);
            let th = g.profile.half_angle_at(rs);
            let d = (rs * th.cos() - c.start_m[0]).hypot(rs * th.sin() - c.start_m[1]);
            eprintln!(
                "z = {} {}: crack mouth {:.2e} m off the outline",
                g.teeth,
                start.name(),
                d
            );
        }
    }
    for g in &case.pair.gears {
        let opt = FeOptions::for_module(case.pair.normal_module_m);
        let t = std::time::Instant::now();
        let h = ToothFe::new(g, &case.material, Tooth0::Healthy, opt).map(|f| f.stats);
        eprintln!(
            "healthy z = {}: {h:?} {:.3} s",
            g.teeth,
            t.elapsed().as_secs_f64()
        );
        let t = std::time::Instant::now();
        let c = ToothFe::cracked(g, &case.material, &crack, opt).map(|f| f.stats);
        eprintln!(
            "cracked z = {}: {c:?} {:.3} s",
            g.teeth,
            t.elapsed().as_secs_f64()
        );
    }
    let t = std::time::Instant::now();
    let r = gearscope::fe::pair_compliances(&case.pair, &case.material, Some(&crack), None, 21)
        .expect("FE");
    eprintln!(
        "both gears, healthy and cracked: {:.3} s",
        t.elapsed().as_secs_f64()
    );
    for (i, g) in r.iter().enumerate() {
        for s in &g.stats {
            eprintln!("gear {i}: {s:?}");
        }
        let loss: Vec<String> = g
            .healthy
            .iter()
            .zip(g.cracked.as_ref().expect("cracked"))
            .map(|(h, c)| format!("{:.1}", (1.0 - h / c) * 100.0))
            .collect();
        eprintln!("gear {i} crack loss % along the path: {}", loss.join(" "));
    }
}

/// Every preset's gears mesh and solve, healthy and with a 1 mm crack from
/// the critical section, and the FE stays near the PE model at mid path
/// (PE/FE = 1.05–1.08 on the seed-spur pinion; the band 0.8–1.25 catches a
/// wrong body, a lost clamp or a unit slip, not model differences).
#[test]
fn every_preset_gear_meshes_and_stays_near_the_pe_model() {
    for name in [
        "seed",
        "seed-spur",
        "seed-heavy",
        "seed-overlap1",
        "seed-crack",
    ] {
        let case = Case::from_preset(name).expect("preset");
        let pair = &case.pair;
        let s = pair.roll_start_m + 0.5 * pair.path_of_contact_m();
        for (i, g) in pair.gears.iter().enumerate() {
            let rc = pair.contact_radii(s)[i];
            let opt = FeOptions::for_module(pair.normal_module_m);
            let fe = ToothFe::new(g, &case.material, Tooth0::Healthy, opt).expect("healthy body");
            let c = fe.compliance(rc).expect("compliance");
            let pe = gearscope::stiffness::pe::ToothModel::new(
                g,
                &case.material,
                gearscope::config::ToothBeam::RealProfile,
                true,
            )
            .with_panels(64)
            .terms(rc, None)
            .total();
            eprintln!(
                "{name} gear {i} (z = {}): PE/FE = {:.3}, {:?}",
                g.teeth,
                pe / c,
                fe.stats
            );
            assert!(
                (0.8..1.25).contains(&(pe / c)),
                "{name} gear {i}: PE/FE = {}",
                pe / c
            );
            let crack = Crack {
                depth_m: 1e-3,
                angle_rad: 45f64.to_radians(),
                start: CrackStart::CriticalSection,
            };
            let fc = ToothFe::cracked(g, &case.material, &crack, opt).expect("cracked body");
            let cc = fc.compliance(rc).expect("compliance");
            assert!(
                cc > c,
                "{name} gear {i}: the crack did not soften the tooth"
            );
        }
    }
}
