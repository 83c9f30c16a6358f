//! Loaded tooth contact: gaps outside the path, the static LTCA and the
//! loaded dynamic mesh law (gear-physics.md §9). Runs without Rerun.

mod common;

use common::{max_abs_diff, preset, with};
use gearscope::config::Case;
use gearscope::dynamics::{self, Drivetrain, LoadedMesh, SolverOptions};
use gearscope::stiffness::loaded::{
    GapModel, GapTable, Modifications, approach_corner, approach_gap, brute_force_contact,
    brute_force_gap, recess_corner, recess_gap, solve_sorted, sort_by_gap, static_analysis,
};

fn tips(c: &Case) -> [f64; 2] {
    [c.pair.gears[0].tip_radius_m, c.pair.gears[1].tip_radius_m]
}

#[test]
fn gaps_vanish_with_zero_slope_at_the_path_ends_and_grow_quadratically() {
    for name in ["seed", "seed-spur"] {
        let c = preset(name);
        let p = &c.pair;
        let [ra1, ra2] = tips(&c);
        let entry = |u: f64| approach_gap(p, p.roll_start_m - u, ra2, ra1);
        let exit = |u: f64| recess_gap(p, p.roll_end_m + u, ra1, ra2);
        for (side, g) in [("entry", &entry as &dyn Fn(f64) -> f64), ("exit", &exit)] {
            // Zero at the end (to rounding), zero slope: g(h)/h → 0.
            assert!(g(0.0).abs() < 1e-12, "{name} {side}: g(0) = {:e}", g(0.0));
            let h = 1e-5;
            assert!(g(h) / h < 1e-3, "{name} {side}: slope {:e}", g(h) / h);
            // Quadratic for small u: g(2u)/g(u) → 4; the curvature converges.
            let (a, b) = (g(2e-5), g(1e-5));
            assert!((a / b - 4.0).abs() < 0.02, "{name} {side}: ratio {}", a / b);
            let (c1, c2) = (g(1e-5) / 1e-10, g(2e-6) / 4e-12);
            assert!((c1 - c2).abs() < 1e-2 * c2, "{name} {side}: {c1} vs {c2}");
            // Positive and increasing outside.
            let mut prev = 0.0;
            for i in 1..40 {
                let v = g(i as f64 * 5e-5);
                assert!(v > prev, "{name} {side}: g not increasing at {i}");
                prev = v;
            }
            let per_mm2 = c2 * 1e6 * 1e-6;
            eprintln!("{name} {side}: g/u² = {per_mm2:.2} µm/mm²");
            // gear-physics.md §9.2: an independent estimate from the
            // curvatures gives about 40–45 µm/mm² at entry, 20 at exit.
            if name == "seed" {
                let want = if side == "entry" {
                    40.0..45.0
                } else {
                    18.0..22.0
                };
                assert!(want.contains(&per_mm2), "{side}: {per_mm2}");
            }
        }
    }
}

#[test]
fn corner_gaps_match_a_brute_force_minimum_over_both_flanks() {
    let c = preset("seed");
    let p = &c.pair;
    let rc = tips(&c);
    for i in 1..=30 {
        let u = i as f64 * 1e-4;
        for x1 in [p.roll_start_m - u, p.roll_end_m + u] {
            let g = if x1 < p.roll_start_m {
                approach_gap(p, x1, rc[1], rc[0])
            } else {
                recess_gap(p, x1, rc[0], rc[1])
            };
            let bf = brute_force_gap(p, x1, rc, 4000);
            // The corner is the argmin: the brute force can only be larger
            // (it samples) and comes within the sampling error.
            assert!(
                bf >= g - 1e-9,
                "u {u}: brute force {bf:e} below the corner gap {g:e}"
            );
            assert!(
                bf - g < 2e-3 * g + 2e-8,
                "u {u} at x1 {x1}: corner {g:e}, brute force {bf:e}"
            );
        }
    }
    // On the path the flanks touch: the brute-force minimum is zero.
    let mid = 0.5 * (p.roll_start_m + p.roll_end_m);
    assert!(brute_force_gap(p, mid, rc, 4000).abs() < 1e-7);
}

/// Where a corner touches: the corner's contact radius on the other flank is
/// the brute-force minimum's, within its sampling, on both sides of the path.
#[test]
fn the_corner_touches_where_the_brute_force_minimum_lies() {
    let c = preset("seed");
    let p = &c.pair;
    let rc = tips(&c);
    for i in 1..=20 {
        let u = i as f64 * 1e-4;
        for (x1, side) in [(p.roll_start_m - u, 0usize), (p.roll_end_m + u, 1)] {
            let (g, rho) = if side == 0 {
                approach_corner(p, x1, rc[1], rc[0])
            } else {
                recess_corner(p, x1, rc[0], rc[1])
            };
            let (bg, brho, flank) = brute_force_contact(p, x1, rc, 8000);
            assert_eq!(flank, side, "u {u}: the other flank touches first");
            assert!((bg - g).abs() < 2e-3 * g + 2e-8, "u {u}: {g:e} vs {bg:e}");
            // The flank is sampled every (r_a − r_f)/8000 ≈ 0.9 µm.
            assert!((brho - rho).abs() < 2e-6, "u {u}: radius {rho} vs {brho}");
        }
    }
}

/// A slice in corner contact takes each tooth's compliance at its own load
/// point: the contacted flank at the corner's contact radius (found by the
/// brute force), the corner tooth at its tip (gear-physics.md §9.2), not both
/// at the path's end.
#[test]
fn a_corner_contact_takes_each_tooth_at_its_own_load_point() {
    let c = preset("seed-spur");
    let st = model_and_gaps(&c);
    let m = &st.model;
    let p = &c.pair;
    let gm = GapModel::new(m, Modifications::default(), 60e-6);
    let rc = tips(&c);
    let db = p.face_width_m / m.slices as f64;
    let hertz = m.pair_terms(0.0).0;
    let roll = |i: usize, r: f64| {
        let rb = p.gears[i].base_radius_m;
        let x = (r * r - rb * rb).sqrt();
        if i == 0 { x } else { p.line_of_action_m - x }
    };
    let (mut n, mut worst, mut moved) = (0, 0.0f64, 0.0f64);
    let mut out = Vec::new();
    for k in 0..200 {
        let theta = 2.0 * std::f64::consts::PI / p.gears[0].teeth as f64 * k as f64 / 200.0;
        gm.slices(theta, false, &mut out);
        for sg in out.iter().filter(|s| !s.on_path) {
            let (_, rho, flank) = brute_force_contact(p, sg.roll_m, rc, 8000);
            let s_contact = roll(flank, rho) - p.roll_start_m;
            let s_corner = if flank == 0 {
                0.0
            } else {
                p.path_of_contact_m()
            };
            let t = [
                sg.pair.rem_euclid(p.gears[0].teeth as i64) as u32,
                sg.pair.rem_euclid(p.gears[1].teeth as i64) as u32,
            ];
            let s = if flank == 0 {
                [s_contact, s_corner]
            } else {
                [s_corner, s_contact]
            };
            let comp = |s: [f64; 2]| {
                hertz
                    + m.tooth_compliance(gearscope::gear::Member::Pinion, t[0], sg.slice, s[0])
                    + m.tooth_compliance(gearscope::gear::Member::Gear, t[1], sg.slice, s[1])
            };
            let want = db / comp(s);
            let path_end = db / comp([s_corner, s_corner]);
            worst = worst.max((sg.stiffness_n_per_m / want - 1.0).abs());
            moved = moved.max((path_end / want - 1.0).abs());
            n += 1;
        }
    }
    eprintln!(
        "{n} corner slices: within {:.2e} of the load-point compliance; the path-end value differs by up to {:.3} %",
        worst,
        moved * 100.0
    );
    assert!(n > 20, "{n} corner slices");
    assert!(worst < 1e-4, "{worst:e}");
    // The test tells the two apart: the path end's value is visibly off.
    assert!(moved > 1e-3, "path end within {moved:e}");
}

fn model_and_gaps(c: &Case) -> gearscope::stiffness::StiffnessReport {
    gearscope::stiffness::report(c)
}

#[test]
fn single_pair_zone_far_from_the_gaps_gives_lte_f_over_k_exactly() {
    let c = preset("seed-spur");
    let st = model_and_gaps(&c);
    let gm = GapModel::new(&st.model, Modifications::default(), 1e-3);
    let p = &c.pair;
    // Mid single-pair zone of the spur pair: pair 0 at the pitch region while
    // the neighbours are a base pitch away, outside the path by more than
    // (p_bt − g_α/2) − g_α/2 … choose the angle where pair 0 sits at the
    // middle of the path.
    let rb1 = p.gears[0].base_radius_m;
    let theta = 0.5 * p.path_of_contact_m() / rb1;
    let mut buf = Vec::new();
    gm.slices(theta, false, &mut buf);
    sort_by_gap(&mut buf);
    let f = 2000.0;
    let sp = solve_sorted(&buf, f).unwrap();
    let mut pairs = Vec::new();
    let k = st.model.at(theta, false, &mut pairs);
    assert_eq!(pairs.len(), 1, "single-pair zone expected");
    assert!(
        ((sp.lte_m - f / k) / (f / k)).abs() < 1e-12,
        "LTE {} vs F/k {}",
        sp.lte_m,
        f / k
    );
}

#[test]
fn lte_is_linear_where_no_extended_contact_is_reached_and_sub_linear_for_the_broken_tooth() {
    let c = preset("seed-spur");
    let st = model_and_gaps(&c);
    let gm = GapModel::new(&st.model, Modifications::default(), 2e-3);
    let dtheta = 0.05f64.to_radians();
    let (f1, f2) = (500.0, 1000.0);
    let a = static_analysis(&gm, false, 1, dtheta, f1);
    let b = static_analysis(&gm, false, 1, dtheta, f2);
    // Where no slice carries load off the path at the larger load, the LTE
    // doubles exactly; mark those angles by re-solving with the slices.
    let mut checked = 0;
    let mut buf = Vec::new();
    for i in 0..a.lte_m.len() {
        gm.slices(a.angle_rad[i], false, &mut buf);
        let off_active = buf.iter().any(|s| !s.on_path && s.gap_m < b.lte_m[i]);
        if !off_active {
            checked += 1;
            assert!(
                (b.lte_m[i] / a.lte_m[i] - 2.0).abs() < 1e-9,
                "angle {i}: {} vs {}",
                b.lte_m[i],
                a.lte_m[i]
            );
        }
    }
    assert!(
        checked > a.lte_m.len() / 4,
        "only {checked} angles without extended contact"
    );
    // Extended contact stiffens the mesh as the load grows: sub-linear.
    let fa = static_analysis(&gm, true, 1, dtheta, f1);
    let fb = static_analysis(&gm, true, 1, dtheta, f2);
    assert!(
        fb.max_lte() < 2.0 * fa.max_lte() * 0.99,
        "{} vs {}",
        fb.max_lte(),
        fa.max_lte()
    );
    // With the tooth missing the neighbours must carry in corner contact at
    // any load (the extension there is set by the geometry); healthy, the
    // extension grows with the load.
    assert!(fa.extended_m[0] > 0.0 && fb.extended_m[0] >= fa.extended_m[0]);
    assert!(
        b.extended_m[0] > a.extended_m[0] && b.extended_m[1] > a.extended_m[1],
        "{:?} {:?}",
        a.extended_m,
        b.extended_m
    );
}

#[test]
fn the_missing_tooth_no_longer_leaves_a_window_without_contact() {
    let c = preset("seed");
    let st = model_and_gaps(&c);
    assert!(
        st.faulty.as_ref().unwrap().min() == 0.0,
        "nominal path: a window with no contact"
    );
    let f = c.operating.pinion_torque_nm / c.pair.gears[0].base_radius_m;
    let gm = GapModel::new(
        &st.model,
        Modifications::default(),
        10.0 * f / st.healthy.mean(),
    );
    let s = static_analysis(&gm, true, 1, 0.1f64.to_radians(), f);
    // Every angle has a finite LTE, bounded by a few static deflections.
    let healthy = static_analysis(&gm, false, 1, 0.1f64.to_radians(), f);
    assert!(s.lte_m.iter().all(|d| d.is_finite()));
    assert!(
        s.max_lte() < 4.0 * healthy.max_lte(),
        "{} vs {}",
        s.max_lte(),
        healthy.max_lte()
    );
    assert!(s.max_lte() > 1.5 * healthy.max_lte());
}

/// A table with the same row at every angle.
fn constant_table(slices: &[(f64, f64, f64)]) -> GapTable {
    GapTable::from_rows(&vec![slices.to_vec(); 360], 0.01, 1.0)
}

#[test]
fn loaded_law_has_no_force_without_contact_and_is_continuous_at_slice_entry() {
    let t = constant_table(&[(0.0, 1e8, 0.005), (10e-6, 5e7, 0.015), (25e-6, 2e7, 0.012)]);
    let (tau, ramp) = (1e-5, 1e-6);
    // Below every gap: nothing, whatever the approach speed.
    for dd in [-5.0, 0.0, 0.3, 10.0] {
        assert_eq!(t.force(0.3, -1e-7, dd, tau, ramp).force_n, 0.0);
    }
    // At the entry of the second slice, approaching fast: continuous.
    for dd in [0.0, 0.5, 3.0] {
        let eps = 1e-12;
        let a = t.force(0.3, 10e-6 - eps, dd, tau, ramp).force_n;
        let b = t.force(0.3, 10e-6 + eps, dd, tau, ramp).force_n;
        // The change is what the two slices' laws give over 2 ε: no jump.
        let bound = 2.0 * eps * (1.5e8 * (1.0 + tau * dd / ramp)) + 1e-9;
        assert!(
            (a - b).abs() < bound,
            "dd {dd}: jump {} (bound {bound:e})",
            b - a
        );
    }
    // Never pulling, fully released when separating fast.
    assert_eq!(t.force(0.3, 5e-6, -100.0, tau, ramp).force_n, 0.0);
    // Without damping: the piecewise-linear elastic law.
    let f = t.force(0.3, 30e-6, 0.0, 0.0, ramp);
    let want = 1e8 * 30e-6 + 5e7 * 20e-6 + 2e7 * 5e-6;
    assert!((f.force_n - want).abs() < 1e-9 * want);
    assert_eq!(f.stiffness_n_per_m, 1e8 + 5e7 + 2e7);
}

/// The angle step of the seed case made a whole fraction of the angular
/// pitch (190 per pitch), so the stiffness curve and the gap table share one grid.
const PITCH_STEP: &str = "angle_step_deg = 0.09972299168975069";

#[test]
fn loaded_table_with_no_gaps_outside_the_path_is_the_nominal_stiffness() {
    let c = with("seed", |t| {
        *t = t.replace("angle_step_deg = 0.1", PITCH_STEP)
    });
    let st = model_and_gaps(&c);
    let gm = GapModel::new(&st.model, Modifications::default(), 0.0);
    let dtheta = c.model.angle_step_rad;
    for faulty in [false, true] {
        let table = GapTable::build(&gm, faulty, 1, dtheta);
        assert_eq!(table.rows(), 3610);
        let mut pairs = Vec::new();
        for i in (0..3610).step_by(7) {
            let th = i as f64 * dtheta;
            let k = st.model.at(th, faulty, &mut pairs);
            let f = table.force(th, 1e-5, 0.0, 0.0, 1e-7);
            assert!(
                (f.stiffness_n_per_m - k).abs() <= 1e-9 * k.max(1.0),
                "{faulty} {i}: {} vs {k}",
                f.stiffness_n_per_m
            );
            assert!((f.force_n - k * 1e-5).abs() <= 1e-9 * (k * 1e-5).max(1e-9));
        }
    }
}

/// Simulate with the loaded mesh law on `table` (its nominal curve for the step choice).
fn simulate_loaded(
    t: &Drivetrain,
    nominal: &gearscope::stiffness::StiffnessCurve,
    table: &GapTable,
    opts: &SolverOptions,
) -> dynamics::Response {
    dynamics::simulate(
        t,
        &LoadedMesh {
            nominal,
            gaps: table,
        },
        opts,
    )
    .unwrap()
}

/// Options for one recorded revolution after at most `settle` settling
/// ones, `steps` per mesh period.
fn one_revolution(settle: u32, steps: u32) -> SolverOptions {
    SolverOptions {
        record_revolutions: Some(1),
        max_settle_revolutions: settle,
        steps_per_mesh: Some(steps),
        ..Default::default()
    }
}

/// The seed case at 60 rpm, friction-free, with 30 % mesh damping: it runs
/// quasi-statically.
fn slow_seed() -> Case {
    with("seed", |t| {
        *t = t.replace("speed_rpm = 3785.0", "speed_rpm = 60.0");
        *t = t.replace("friction_coefficient = 0.05", "friction_coefficient = 0.0");
        *t = t.replace("mesh_damping_ratio = 0.10", "mesh_damping_ratio = 0.3");
    })
}

fn drivetrain(c: &Case) -> Drivetrain {
    Drivetrain::from_case(c, [184e-6, 7500e-6], [0.38, 2.4])
}

#[test]
fn loaded_law_without_gaps_reduces_to_the_nominal_path_law() {
    // ζ = 0, μ = 0, a light load (the actual angle differs from the nominal
    // one by δ/r_b1 ≈ 2e-7 rad): the two laws give the same response.
    let c = with("seed", |t| {
        *t = t.replace("angle_step_deg = 0.1", PITCH_STEP);
        *t = t.replace("torque_nm = 500.0", "torque_nm = 2.0");
        *t = t.replace("mesh_damping_ratio = 0.10", "mesh_damping_ratio = 0.0");
        *t = t.replace("friction_coefficient = 0.05", "friction_coefficient = 0.0");
    });
    let st = model_and_gaps(&c);
    let gm = GapModel::new(&st.model, Modifications::default(), 0.0);
    let table = GapTable::build(&gm, false, 1, c.model.angle_step_rad);
    let t = drivetrain(&c);
    let opts = one_revolution(2, 128);
    let nominal = dynamics::simulate(&t, &st.healthy, &opts).unwrap();
    let loaded = simulate_loaded(&t, &st.healthy, &table, &opts);
    assert_eq!(loaded.contact, "loaded");
    assert_eq!(nominal.contact, "nominal-path");
    let scale = nominal.peaks().max_dte_m;
    let diff = max_abs_diff(&nominal.dte_m, &loaded.dte_m);
    assert!(diff < 2e-3 * scale, "difference {:e} of {scale:e}", diff);
}

#[test]
fn dynamic_dte_at_a_very_low_speed_equals_the_static_lte() {
    let c = slow_seed();
    let st = model_and_gaps(&c);
    let (_, faulty) = gearscope::analysis::gap_tables(&c, &st);
    let table = faulty.unwrap();
    let t = drivetrain(&c);
    let opts = one_revolution(1, 4096);
    let r = simulate_loaded(&t, st.faulty.as_ref().unwrap(), &table, &opts);
    let f = r.gear_torque_nm / t.base_radius_m[1];
    let gm = gearscope::analysis::gap_model(&c, &st);
    let s = static_analysis(&gm, true, 1, 0.1f64.to_radians(), f);
    let dyn_max = r.peaks().max_dte_m;
    let dyn_mean = r.dte_m.iter().sum::<f64>() / r.dte_m.len() as f64;
    assert!(
        (dyn_max - s.max_lte()).abs() < 0.02 * s.max_lte(),
        "max: dynamic {dyn_max:e}, static {:e}",
        s.max_lte()
    );
    assert!(
        (dyn_mean - s.mean_lte()).abs() < 0.005 * s.mean_lte(),
        "mean: dynamic {dyn_mean:e}, static {:e}",
        s.mean_lte()
    );
}

#[test]
fn energy_balance_closes_with_the_loaded_law() {
    // Constant table of three slices with gaps, damping and friction on:
    // ∫(T_p ω1 − T_g ω2) dt = ∫(F − F_el) δ̇ dt − ∫P_friction dt + Δ(KE + PE),
    // PE = Σ ½ k (δ − g)⁺².
    let slices = [
        (0.0, 1.2e8, 0.012),
        (20e-6, 1.0e8, 0.016),
        (45e-6, 0.8e8, 0.009),
    ];
    let table = constant_table(&slices);
    let c = preset("seed");
    let st = model_and_gaps(&c);
    let mut t = drivetrain(&c);
    t.pinion_torque_nm = 250.0;
    t.friction_coefficient = 0.05;
    let opts = one_revolution(0, 512);
    let r = simulate_loaded(&t, &st.healthy, &table, &opts);
    let n = r.dte_m.len();
    let [v1, v2] = &r.speed_deviation_rad_s;
    let (o1, o2) = (
        t.pinion_speed_rad_s,
        t.pinion_speed_rad_s * t.base_radius_m[0] / t.base_radius_m[1],
    );
    let el = |d: f64| {
        slices
            .iter()
            .map(|&(g, k, _)| k * (d - g).max(0.0))
            .sum::<f64>()
    };
    let pe = |d: f64| {
        slices
            .iter()
            .map(|&(g, k, _)| 0.5 * k * (d - g).max(0.0).powi(2))
            .sum::<f64>()
    };
    let trap = |f: &dyn Fn(usize) -> f64| {
        (1..n)
            .map(|i| 0.5 * (f(i - 1) + f(i)) * r.dt_s)
            .sum::<f64>()
    };
    let w_in = trap(&|i| t.pinion_torque_nm * (o1 + v1[i]) - r.gear_torque_nm * (o2 + v2[i]));
    let damped = trap(&|i| (r.force_n[i] - el(r.dte_m[i])) * r.velocity_m_s[i]);
    let friction = -trap(&|i| r.friction_power_w[i]);
    let e = |i: usize| {
        0.5 * t.pinion_inertia_kg_m2 * (o1 + v1[i]).powi(2)
            + 0.5 * t.gear_inertia_kg_m2 * (o2 + v2[i]).powi(2)
            + pe(r.dte_m[i])
    };
    let stored = e(n - 1) - e(0);
    let scale = w_in.abs().max(damped.abs()).max(friction).max(stored.abs());
    assert!(friction > 0.0 && damped >= 0.0);
    assert!(
        (w_in - damped - friction - stored).abs() < 1e-3 * scale,
        "in {w_in}, damped {damped}, friction {friction}, stored {stored}"
    );
}

#[test]
fn a_uniform_position_error_shifts_the_lte_by_exactly_that_amount() {
    let c = preset("seed");
    let st = model_and_gaps(&c);
    let e = 7e-6;
    let mods = Modifications {
        pitch_errors_m: [vec![e; 19], vec![]],
        ..Default::default()
    };
    let f = 10_000.0;
    let a = static_analysis(
        &GapModel::new(&st.model, Modifications::default(), 5e-4),
        false,
        1,
        0.2f64.to_radians(),
        f,
    );
    let b = static_analysis(
        &GapModel::new(&st.model, mods, 5e-4),
        false,
        1,
        0.2f64.to_radians(),
        f,
    );
    for (x, y) in a.lte_m.iter().zip(&b.lte_m) {
        assert!((y - x - e).abs() < 1e-12, "{x} {y}");
    }
}

#[test]
fn tip_relief_and_crowning_give_an_unloaded_transmission_error() {
    let plain = preset("seed-spur");
    let relieved = with("seed-spur", |t| {
        t.push_str(
            "\n[modifications]\npinion_tip_relief_um = 15.0\npinion_tip_relief_length_mm = 3.0\ngear_tip_relief_um = 15.0\ngear_tip_relief_length_mm = 3.0\ntip_relief_shape = \"parabolic\"\n",
        );
    });
    let st = model_and_gaps(&plain);
    let dtheta = 0.1f64.to_radians();
    let f = 5000.0;
    let a = static_analysis(
        &GapModel::new(&st.model, plain.modifications.clone(), 5e-4),
        false,
        1,
        dtheta,
        f,
    );
    let b = static_analysis(
        &GapModel::new(&st.model, relieved.modifications.clone(), 5e-4),
        false,
        1,
        dtheta,
        f,
    );
    let pp = |v: &[f64]| {
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    // Unmodified: the flanks touch somewhere at every angle (no unloaded TE).
    assert!(pp(&a.unloaded_te_m) < 1e-12);
    // Relieved: in the double-pair zone the smallest gap is 0 (mid-path),
    // so the unloaded TE is 0 there too, but the loaded TE changes: relief
    // takes load off the entering and leaving pairs, so the mean LTE rises.
    assert!(b.mean_lte() > a.mean_lte());
    // Relief longer than g_α − p_bt (5.4 mm for this pair): at the hand-over
    // both pairs are relieved, so the flanks touch nowhere without load, and
    // the unloaded TE (the smallest gap) is positive there, at most C_a.
    let long = with("seed-spur", |t| {
        t.push_str(
            "\n[modifications]\npinion_tip_relief_um = 15.0\npinion_tip_relief_length_mm = 7.0\ngear_tip_relief_um = 15.0\ngear_tip_relief_length_mm = 7.0\n",
        );
    });
    let l = static_analysis(
        &GapModel::new(&st.model, long.modifications.clone(), 5e-4),
        false,
        1,
        dtheta,
        f,
    );
    let ute_max = l.unloaded_te_m.iter().copied().fold(0.0, f64::max);
    assert!(
        ute_max > 1e-7 && ute_max <= 15e-6 + 1e-12,
        "unloaded TE {ute_max:e}"
    );
    assert!(pp(&l.unloaded_te_m) > 1e-7);
    // Crowning: the smallest gap is at the middle slice; with 10 µm the
    // edges are 10 µm away and carry less load.
    let crowned = with("seed-spur", |t| {
        t.push_str("\n[modifications]\nlead_crowning_um = 10.0\n");
    });
    let mut buf = Vec::new();
    let gm = GapModel::new(&st.model, crowned.modifications.clone(), 5e-4);
    gm.slices(
        0.5 * plain.pair.path_of_contact_m() / plain.pair.gears[0].base_radius_m,
        false,
        &mut buf,
    );
    let on = buf.iter().filter(|s| s.on_path && s.pair == 0);
    let edge = on.clone().map(|s| s.gap_m).fold(0.0, f64::max);
    let centre = on.map(|s| s.gap_m).fold(f64::INFINITY, f64::min);
    let n = st.model.slices as f64;
    let want_edge = 10e-6 * (1.0 - 1.0 / n).powi(2);
    assert!(
        (edge - want_edge).abs() < 1e-12 && centre < 10e-6 / n,
        "{edge} {centre}"
    );
}

#[test]
fn symmetric_angle_puts_tooth_0_on_the_line_of_centres_as_the_3d_poses_do() {
    for name in ["seed", "seed-spur"] {
        let c = preset(name);
        let th = gearscope::stiffness::loaded::symmetric_angle(&c.pair);
        // The 3D mesh poses (gear::mesh) turn tooth 0's centreline to this angle.
        let (p, _) = gearscope::gear::mesh::mesh_poses(&c.pair, th);
        let a = (p + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        assert!(a.abs() < 1e-12, "{name}: tooth 0 at {a} rad");
    }
}

#[test]
fn a_position_error_opens_the_drive_flank_and_closes_the_back_flank() {
    let c = preset("seed-spur");
    let st = model_and_gaps(&c);
    let e = 5e-6;
    let mut errs = vec![0.0; 19];
    errs[3] = e;
    let mods = Modifications {
        pitch_errors_m: [errs, vec![]],
        ..Default::default()
    };
    let plain = GapModel::new(&st.model, Modifications::default(), 5e-4);
    let shifted = GapModel::new(&st.model, mods, 5e-4);
    let th = 3.3 * std::f64::consts::TAU / 19.0;
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for (flank, sign) in [(false, 1.0), (true, -1.0)] {
        let (pm, sm) = if flank {
            (plain.back_flank(), shifted.back_flank())
        } else {
            (plain.clone(), shifted.clone())
        };
        // The mirrored model's pair J holds tooth −J: look near pair −3 there.
        let at = if flank {
            -2.5 * std::f64::consts::TAU / 19.0
        } else {
            th
        };
        pm.slices(at, false, &mut a);
        sm.slices(at, false, &mut b);
        let mut seen = 0;
        for (x, y) in a.iter().zip(&b) {
            assert_eq!((x.pair, x.slice), (y.pair, y.slice));
            // Drive flank: pair J holds pinion tooth J; back flank: tooth −J.
            let tooth = if flank {
                (-x.pair).rem_euclid(19)
            } else {
                x.pair.rem_euclid(19)
            };
            let want = if tooth == 3 { sign * e } else { 0.0 };
            assert!(
                (y.gap_m - x.gap_m - want).abs() < 1e-15,
                "back {flank}, pair {}",
                x.pair
            );
            seen += usize::from(tooth == 3);
        }
        assert!(seen > 0, "back {flank}: tooth 3 not near the mesh");
    }
}

#[test]
fn a_reversed_torque_runs_on_the_back_flanks_with_their_own_gaps() {
    // Slow, friction-free: the DTE settles on −(backlash + static back-flank LTE).
    let c = slow_seed();
    let st = model_and_gaps(&c);
    let (healthy, _) = gearscope::analysis::gap_tables(&c, &st);
    let mut t = drivetrain(&c);
    t.pinion_torque_nm = -500.0;
    t.backlash_m = 100e-6;
    let opts = one_revolution(1, 4096);
    let r = simulate_loaded(&t, &st.healthy, &healthy, &opts);
    let back = healthy.back.as_ref().unwrap();
    let f = 500.0 / t.base_radius_m[0];
    let n = r.dte_m.len();
    let mut worst: f64 = 0.0;
    for i in (0..n).step_by(97) {
        let want = -t.backlash_m - back.0.static_deflection(back.1 - r.pinion_angle_rad[i], f);
        worst = worst.max((r.dte_m[i] - want).abs());
    }
    assert!(
        r.back_contact_samples == n,
        "{} of {n} on the back flank",
        r.back_contact_samples
    );
    assert!(worst < 1e-6, "worst {worst:e} m");
}

#[test]
fn coupled_slices_reduce_to_independent_ones_and_balance_the_load() {
    use gearscope::stiffness::loaded::solve_coupled;
    let c = preset("seed");
    let st = model_and_gaps(&c);
    let gm = GapModel::new(&st.model, Modifications::default(), 5e-4);
    let dz = c.pair.face_width_m / st.model.slices as f64;
    let f = 17_000.0;
    let mut buf = Vec::new();
    for i in 0..40 {
        let th = i as f64 * 0.47f64.to_radians();
        for faulty in [false, true] {
            gm.slices(th, faulty, &mut buf);
            sort_by_gap(&mut buf);
            let ind = solve_sorted(&buf, f).unwrap();
            // λ = 0: the independent solution.
            let (zero, _) = solve_coupled(&buf, f, dz, 0.0).unwrap();
            assert!((zero.lte_m - ind.lte_m).abs() < 1e-15, "{i} {faulty}");
            // λ > 0: the loads balance F, none pulls, no free slice penetrates.
            let (p, loads) = solve_coupled(&buf, f, dz, 3.175e-3).unwrap();
            let total: f64 = loads.iter().sum();
            assert!((total - f).abs() < 1e-6 * f, "{i}: Σ = {total}");
            assert!(loads.iter().all(|&l| l >= -1e-9 * f));
            // Coupling can only stiffen the mesh: the slices help each other.
            assert!(
                p.lte_m <= ind.lte_m * (1.0 + 1e-12),
                "{i}: {} vs {}",
                p.lte_m,
                ind.lte_m
            );
        }
    }
}

#[test]
fn coupling_has_no_effect_on_a_uniformly_loaded_line() {
    use gearscope::stiffness::loaded::{SliceGap, solve_coupled};
    // One spur-like pair: 16 equal slices, equal gaps: uniform deflection, no shear.
    let slices: Vec<SliceGap> = (0..16)
        .map(|j| SliceGap {
            pair: 0,
            slice: j,
            roll_m: 0.01,
            gap_m: 0.0,
            stiffness_n_per_m: 2e7,
            on_path: true,
            outside_m: 0.0,
        })
        .collect();
    let (p, loads) = solve_coupled(&slices, 1e4, 1e-3, 5e-3).unwrap();
    assert!((p.lte_m - 1e4 / 3.2e8).abs() < 1e-15);
    assert!(loads.iter().all(|l| (l - 625.0).abs() < 1e-6));
}

#[test]
fn coupling_narrows_the_broken_tooth_window() {
    let c = preset("seed");
    let st = model_and_gaps(&c);
    let f = 500.0 / c.pair.gears[0].base_radius_m;
    let run = |lambda: f64| {
        let gm = GapModel::new(&st.model, Modifications::default(), 5e-4).with_coupling(lambda);
        static_analysis(&gm, true, 1, 0.2f64.to_radians(), f).max_lte()
    };
    let (a, b, d) = (run(0.0), run(3.175e-3), run(6.35e-3));
    eprintln!("faulty max LTE: independent {a:e}, λ = m_n {b:e}, λ = 2 m_n {d:e}");
    assert!(d < b && b < a);
}
