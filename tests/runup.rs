//! A speed that changes during the record (issue 28): the accelerating
//! frame's inertial load against its closed form in every model, and a
//! simulated run-up whose order tracking keeps the mesh orders' energy.

mod common;

use common::{constant_mesh, preset};
use gearscope::dynamics::{self, Drivetrain, DynamicModel, SolverOptions, SpeedProfile};

/// The seed drivetrain without friction and STE, at 20 N·m and ζ = 0.2.
fn bare_drivetrain() -> Drivetrain {
    let c = preset("seed");
    let mut t = Drivetrain::from_case(&c, [184e-6, 7500e-6], [0.38, 2.4]);
    t.friction_coefficient = 0.0;
    t.ste_harmonics_m = [0.0; 4];
    t.mesh_damping_ratio = 0.2;
    t.pinion_torque_nm = 20.0;
    t
}

/// The mean DTE of `r` over `[from, to)` s.
fn mean_over(r: &dynamics::Response, from: f64, to: f64) -> f64 {
    let v: Vec<f64> = r
        .time_s
        .iter()
        .zip(&r.dte_m)
        .filter(|(t, _)| **t >= from && **t < to)
        .map(|(_, d)| *d)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

const MODELS: [DynamicModel; 3] = [
    DynamicModel::SingleDof,
    DynamicModel::Torsional,
    DynamicModel::LateralTorsionalAxial,
];

#[test]
fn an_accelerating_gear_loads_the_mesh_by_its_inertia_in_every_model() {
    // The speed-controlled drive keeps the rigid-body rotation on the
    // profile; the mesh then carries F̄ + I_g α2 / r_b2 while the speed
    // rises at α1 (α2 = α1 r_b1 / r_b2), and F̄ before: with a constant
    // stiffness k the mean deflection steps by I_g α2 / (r_b2 k).
    let k = 4e8;
    let mut t = bare_drivetrain();
    let w0 = 3000.0 * std::f64::consts::PI / 30.0;
    // 3000 → 6000 rpm in 0.1 s after 0.1 s at 3000 rpm: α1 = 3142 rad/s².
    let profile = SpeedProfile::ramp(w0, 2.0 * w0, 0.1, 0.1).expect("profile");
    let a1 = w0 / 0.1;
    let [rb1, rb2] = t.base_radius_m;
    let a2 = a1 * rb1 / rb2;
    let f_mean = t.pinion_torque_nm / rb1;
    let step = t.gear_inertia_kg_m2 * a2 / rb2 / k;
    assert!(step > 0.1 * f_mean / k, "a step worth measuring: {step:e}");
    t.pinion_speed_rad_s = 2.0 * w0;
    for model in MODELS {
        t.model = model;
        let opts = SolverOptions {
            steps_per_mesh: Some(64),
            ..Default::default()
        };
        let r = dynamics::simulate_profile(&t, &constant_mesh(k), &opts, Some(&profile))
            .expect("run-up");
        assert!(
            !r.settled,
            "{model:?}: a run-up does not claim a steady state"
        );
        let mean_over = |from: f64, to: f64| mean_over(&r, from, to);
        // Away from the ramp's ends (the mesh mode rings down within ms).
        let before = mean_over(0.06, 0.1);
        let during = mean_over(0.13, 0.19);
        let expected = f_mean / k;
        assert!(
            (before / expected - 1.0).abs() < 2e-3,
            "{model:?}: held {before:e} vs {expected:e}"
        );
        assert!(
            ((during - before) / step - 1.0).abs() < 0.02,
            "{model:?}: step {:e} vs {step:e}",
            during - before
        );
        // The recorded pinion angle follows the integral of the speed.
        let i = r.time_s.len() - 1;
        let th = profile.angle(r.time_s[i]);
        assert!(
            (r.pinion_angle_rad[i] - th).abs() < 1e-3,
            "{model:?}: angle {} vs {th}",
            r.pinion_angle_rad[i]
        );
    }
}

#[test]
fn a_torque_table_moves_the_mean_mesh_force_with_it_in_every_model() {
    // At constant speed the load torque going from 20 to 50 N·m (a factor
    // 2.5): the mean deflection on a constant stiffness follows F̄ f(t) / k.
    let k = 4e8;
    let mut t = bare_drivetrain();
    let w = 3000.0 * std::f64::consts::PI / 30.0;
    t.pinion_speed_rad_s = w;
    let profile = SpeedProfile::new(vec![(0.0, w), (0.3, w)])
        .and_then(|p| p.with_torque(vec![(0.0, 1.0), (0.1, 1.0), (0.2, 2.5), (0.3, 2.5)]))
        .expect("profile");
    let f0 = t.pinion_torque_nm / t.base_radius_m[0] / k;
    for model in MODELS {
        t.model = model;
        let opts = SolverOptions {
            steps_per_mesh: Some(128),
            ..Default::default()
        };
        let r = dynamics::simulate_profile(&t, &constant_mesh(k), &opts, Some(&profile))
            .expect("torque table");
        let mean_over = |from: f64, to: f64| mean_over(&r, from, to);
        let (before, after) = (mean_over(0.06, 0.1), mean_over(0.24, 0.3));
        assert!(
            (before / f0 - 1.0).abs() < 2e-3,
            "{model:?}: {before:e} vs {f0:e}"
        );
        assert!(
            (after / (2.5 * f0) - 1.0).abs() < 2e-3,
            "{model:?}: {after:e}"
        );
    }
}

#[test]
fn an_order_tracked_run_up_keeps_the_mesh_orders_energy() {
    // The healthy seed pair from 3400 to 4200 rpm (±10 % about 3800) in a
    // second: its averaged response is locked to the mesh, so with the
    // simulated tachometer the mesh orders hold all of the TSA's energy,
    // as at constant speed; resampled at the mean speed they are smeared.
    let c = preset("seed");
    let pts = gearscope::runup::ramp_points("3400:4200", 1.0, 0.05).expect("ramp");
    let r = gearscope::runup::run_up(&c, &pts, None, false, 1).expect("run-up");
    assert!(
        r.mesh_order_share_tracked > 0.99,
        "tracked {}",
        r.mesh_order_share_tracked
    );
    assert!(
        r.mesh_order_share_untracked < 0.2,
        "untracked {}",
        r.mesh_order_share_untracked
    );
    // One rising zero of the tachometer per revolution of the profile.
    let rising = r
        .tach
        .windows(2)
        .filter(|w| w[0] < 0.0 && w[1] >= 0.0)
        .count();
    let profile = gearscope::runup::profile_of(&pts, "--rpm").expect("profile");
    let revs = profile.angle(*r.time_s.last().unwrap()) / (2.0 * std::f64::consts::PI);
    assert!(
        (rising as f64 - revs).abs() <= 1.0,
        "{rising} pulses, {revs} revolutions"
    );
    // The tracked mean speed lies within the ramp, near its middle.
    assert!(
        r.tracked_mean_rpm > 3700.0 && r.tracked_mean_rpm < 3900.0,
        "{}",
        r.tracked_mean_rpm
    );
    // At constant speed the untracked average keeps them too.
    let flat = gearscope::runup::ramp_points("3800:3800.001", 0.5, 0.0).expect("flat");
    let f = gearscope::runup::run_up(&c, &flat, None, false, 1).expect("constant");
    assert!(
        f.mesh_order_share_untracked > 0.99,
        "{}",
        f.mesh_order_share_untracked
    );
}

#[test]
fn a_bad_ramp_is_refused_naming_the_flag() {
    for (rpm, secs, hold, key) in [
        ("0:100", 1.0, 0.0, "--rpm"),
        ("100", 1.0, 0.0, "--rpm"),
        ("100:x", 1.0, 0.0, "--rpm"),
        ("100:200", -1.0, 0.0, "--seconds"),
        ("100:200", 1.0, f64::NAN, "--hold-s"),
    ] {
        let e = gearscope::runup::ramp_points(rpm, secs, hold).expect_err(rpm);
        let m = e.to_string();
        assert!(m.starts_with(key) && !m.contains('\n'), "{m}");
    }
    for table in [
        "0:100",
        "0:100,0:200",
        "0.1:100,1:200",
        "0:100,1:-5",
        "0:100;1:200",
        "",
    ] {
        let e = gearscope::runup::table_points(table).expect_err(table);
        assert!(e.to_string().starts_with("--profile"), "{e}");
    }
    let ok = gearscope::runup::table_points("0:1000, 0.5:3000,2:3000").expect("table");
    assert_eq!(ok, [(0.0, 1000.0), (0.5, 3000.0), (2.0, 3000.0)]);
}

#[test]
fn the_campbell_diagram_puts_an_order_on_its_line_through_the_origin() {
    // A tone locked at order 19 of a shaft ramping 1000 → 3000 rpm in 2 s:
    // in every column its strongest row lies at 19 n / 60 Hz within a bin.
    let fs = 20_000.0;
    let w = |rpm: f64| rpm * std::f64::consts::PI / 30.0;
    let profile = SpeedProfile::ramp(w(1000.0), w(3000.0), 0.0, 2.0).expect("ramp");
    let x: Vec<f64> = (0..(2.0 * fs) as usize)
        .map(|i| (19.0 * profile.angle(i as f64 / fs)).sin())
        .collect();
    let c = gearscope::runup::campbell(&x, fs, &profile, 2000.0);
    assert_eq!(c.rpm.len(), gearscope::runup::CAMPBELL_COLUMNS);
    let df = c.freq_hz[1] - c.freq_hz[0];
    // The window's speed spread (its length times the ramp rate) smears the
    // line by at most 19 × that / 60 Hz; with ~40 Hz bins, one bin.
    for (col, &rpm) in c.amplitude.iter().zip(&c.rpm) {
        let peak = (0..col.len())
            .max_by(|&a, &b| col[a].total_cmp(&col[b]))
            .unwrap();
        let f = 19.0 * rpm / 60.0;
        assert!(
            (c.freq_hz[peak] - f).abs() <= 1.5 * df,
            "{rpm} rpm: peak at {} Hz, order line at {f} Hz",
            c.freq_hz[peak]
        );
    }
    assert!(c.rpm[0] > 1000.0 && *c.rpm.last().unwrap() < 3000.0);
}
