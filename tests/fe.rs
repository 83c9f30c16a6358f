//! Issue 23: the finite-element tooth compliance (`gearscope::fe`) against
//! exact elasticity (Timoshenko & Goodier's cantilever, a constant-stress
//! patch) and against the committed Python FE of `scripts/fe/`
//! (`tests/data/fe_reference.json`, P2 triangles converged to 0.15 % at
//! h = 0.1 mm, 449 k dofs).

use gearscope::config::Case;
use gearscope::fe::mesh::{Domain, Mesh, triangulate};
use gearscope::fe::solve::Model;
use gearscope::fe::{FeOptions, Plane, Tooth0, ToothFe, element};
use gearscope::gear::fault::{Crack, CrackStart};
use serde_json::Value;
use std::sync::LazyLock;

static SEED_SPUR: LazyLock<Case> =
    LazyLock::new(|| Case::from_preset("seed-spur").expect("preset"));

fn reference() -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/fe_reference.json"
    ))
    .expect("tests/data/fe_reference.json");
    serde_json::from_str(&text).expect("valid JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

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
