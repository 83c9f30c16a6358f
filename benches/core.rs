//! Benchmarks of the hot paths (divan): `cargo bench --no-default-features --bench core`.

use gearscope::config::Case;
use gearscope::dynamics::{self, Drivetrain, DynamicModel, SolverKind, SolverOptions};
use gearscope::gear::fault::FaultMap;
use gearscope::signal::{self, Window};
use gearscope::stiffness::MeshModel;

fn main() {
    divan::main();
}

fn seed() -> Case {
    Case::from_preset("seed").expect("seed preset")
}

/// Build the slice model (compliance tables) at the converged slice count (64 for `seed`).
#[divan::bench]
fn stiffness_model_build(bencher: divan::Bencher) {
    let c = seed();
    let f = FaultMap::new(&c.faults);
    bencher.bench(|| MeshModel::new(&c.pair, &c.material, &c.model, &f, 64));
}

/// One full pinion revolution at 0.1° (3600 angles), healthy and faulty, 64 slices.
#[divan::bench]
fn stiffness_revolution_healthy_and_faulty(bencher: divan::Bencher) {
    let c = seed();
    let f = FaultMap::new(&c.faults);
    let m = MeshModel::new(&c.pair, &c.material, &c.model, &f, 64);
    bencher.bench(|| (m.curve(false, 1), m.curve(true, 1)));
}

/// The faulty revolution at 0.1° and 64 slices with the seed's broken tooth
/// listed `n` times: the time 999 more faults add over the fault checks
/// `budget::stiffness` counts for them is the time of one check
/// (`S_PER_FAULT_CHECK`; the count itself is tested against the code's
/// lookups in `budget::tests::the_stiffness_estimate_covers_the_fault_count`).
#[divan::bench(args = [1, 1000], sample_count = 5)]
fn stiffness_1000_faults(bencher: divan::Bencher, n: usize) {
    let c = seed();
    let faults: Vec<_> = std::iter::repeat_n(c.faults[0].clone(), n).collect();
    let f = FaultMap::new(&faults);
    let m = MeshModel::new(&c.pair, &c.material, &c.model, &f, 64);
    bencher.bench(|| m.curve(true, 1));
}

/// The seed drivetrain with `model` (the mesh inertias of the paper's table)
/// and its faulty stiffness curve.
fn seed_faulty(model: DynamicModel) -> (Drivetrain, gearscope::stiffness::StiffnessCurve) {
    let c = seed();
    let r = gearscope::stiffness::report(&c);
    let mut t = Drivetrain::from_case(&c, [184e-6, 7500e-6], [0.38, 2.4]);
    t.model = model;
    if model == DynamicModel::SingleDof {
        t.friction_coefficient = 0.0;
    }
    (t, r.faulty.expect("seed has a fault"))
}

/// 2 settling revolutions, then `record` revolutions.
fn grid(steps_per_mesh: Option<u32>, record: u32, solver: SolverKind) -> SolverOptions {
    SolverOptions {
        steps_per_mesh,
        record_revolutions: Some(record),
        max_settle_revolutions: 2,
        solver,
        start: None,
    }
}

/// RK4 on the seed case (faulty, friction on): 20 pinion revolutions recorded after
/// 2 settling revolutions, 22 × 19 × 128 = 53 504 steps, output stored.
#[divan::bench]
fn rk4_torsional_53504_steps(bencher: divan::Bencher) {
    let (t, faulty) = seed_faulty(DynamicModel::Torsional);
    let opts = grid(Some(128), 20, SolverKind::Rk4);
    bencher.bench(|| dynamics::simulate(&t, &faulty, &opts).map(|r| r.dte_m.len()));
}

/// The single-dof model (the relative coordinate, friction-free), same grid
/// and output as above: the solver's speed without the two-rotation bookkeeping.
#[divan::bench]
fn rk4_single_dof_53504_steps(bencher: divan::Bencher) {
    let (t, faulty) = seed_faulty(DynamicModel::SingleDof);
    let opts = grid(Some(128), 20, SolverKind::Rk4);
    bencher.bench(|| dynamics::simulate(&t, &faulty, &opts).map(|r| r.dte_m.len()));
}

/// The seed case's faulty gap table (loaded mesh law, 0.1° rows, gaps up to
/// 10 static deflections at 500 N·m) and its nominal curve.
fn seed_loaded() -> (
    Drivetrain,
    gearscope::stiffness::StiffnessCurve,
    gearscope::stiffness::loaded::GapTable,
) {
    let c = seed();
    let r = gearscope::stiffness::report(&c);
    let (_, gaps) = gearscope::analysis::gap_tables(&c, &r);
    let t = Drivetrain::from_case(&c, [184e-6, 7500e-6], [0.38, 2.4]);
    (
        t,
        r.faulty.expect("seed has a fault"),
        gaps.expect("faulty table"),
    )
}

/// RK4 with the loaded mesh law (the default): same grid as
/// `rk4_torsional_53504_steps`, the force a binary search in the gap table at
/// the actual pinion angle at every stage.
#[divan::bench]
fn rk4_torsional_loaded_53504_steps(bencher: divan::Bencher) {
    let (t, faulty, gaps) = seed_loaded();
    let mesh = dynamics::LoadedMesh {
        nominal: &faulty,
        gaps: &gaps,
    };
    let opts = grid(Some(128), 20, SolverKind::Rk4);
    bencher.bench(|| dynamics::simulate(&t, &mesh, &opts).map(|r| r.dte_m.len()));
}

/// 1000 evaluations of the loaded mesh law at the static deflection, over
/// angles stepping 0.0137° (past many rows): `merged`, the `seed` pair's
/// healthy table (one search per evaluation); `slice_by_slice`,
/// `seed-errors` with both wheels' tooth errors over the 48-revolution
/// hunting period (every slice in contact of two rows, the gear's errors
/// added at each).
#[divan::bench(args = ["merged", "slice_by_slice"])]
fn loaded_force_1000_evaluations(bencher: divan::Bencher, kind: &str) {
    let c = Case::from_preset(if kind == "merged" {
        "seed"
    } else {
        "seed-errors"
    })
    .expect("preset");
    let r = gearscope::stiffness::report(&c);
    let (table, _) = gearscope::analysis::gap_tables(&c, &r);
    assert_eq!(table.direct_slices() > 0, kind != "merged");
    let f = c.operating.pinion_torque_nm / c.pair.gears[0].base_radius_m;
    let d = table.static_deflection(0.0, f);
    let step = 0.0137f64.to_radians();
    bencher.bench(|| {
        (0..1000)
            .map(|i| {
                let th = 3.0 + i as f64 * step;
                table
                    .force(divan::black_box(th), d, 1e-3, 2e-5, 0.1 * d)
                    .force_n
            })
            .sum::<f64>()
    });
}

/// Static LTCA of one revolution at 0.1° (3600 angles), 64 slices, one load, faulty.
#[divan::bench]
fn static_ltca_revolution_one_load(bencher: divan::Bencher) {
    let c = seed();
    let r = gearscope::stiffness::report(&c);
    let gm = gearscope::analysis::gap_model(&c, &r);
    let f = c.operating.pinion_torque_nm / c.pair.gears[0].base_radius_m;
    bencher.bench(|| {
        gearscope::stiffness::loaded::static_analysis(&gm, true, 1, 0.1f64.to_radians(), f)
            .max_lte()
    });
}

/// Tabulating the healthy corners' gaps and building the faulty gap table (3600 rows).
#[divan::bench]
fn gap_model_and_table_build(bencher: divan::Bencher) {
    let c = seed();
    let r = gearscope::stiffness::report(&c);
    bencher.bench(|| gearscope::analysis::gap_tables(&c, &r).0.breakpoints());
}

/// Lateral–torsional–axial model at its automatic step (256 per mesh period
/// for `seed`): 2 settling revolutions plus 63 recorded = 1.03 s of simulated
/// time, 65 × 19 × 256 = 316 160 steps of a 12-component state.
#[divan::bench]
fn rk4_lta_one_second(bencher: divan::Bencher) {
    let (t, faulty) = seed_faulty(DynamicModel::LateralTorsionalAxial);
    let opts = grid(None, 63, SolverKind::Rk4);
    bencher.bench(|| dynamics::simulate(&t, &faulty, &opts).map(|r| r.dte_m.len()));
}

/// Dormand–Prince 5(4) cross-check, torsional, rtol 1e-9: 2 + 1 revolutions.
#[divan::bench]
fn dormand_prince_torsional_3_revolutions(bencher: divan::Bencher) {
    let (t, faulty) = seed_faulty(DynamicModel::Torsional);
    let opts = grid(Some(128), 1, SolverKind::DormandPrince { rtol: 1e-9 });
    bencher.bench(|| dynamics::simulate(&t, &faulty, &opts).map(|r| r.dte_m.len()));
}

/// Spectrum (Hann) and all indicators of a 2^20-sample signal.
#[divan::bench]
fn spectra_and_indicators_2_20(bencher: divan::Bencher) {
    let n = 1 << 20;
    let spr = 1 << 12;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / spr as f64;
            (std::f64::consts::TAU * 19.0 * t).sin()
                * (1.0 + 0.3 * (std::f64::consts::TAU * t).cos())
                + 0.01 * ((i * 7919 % 1000) as f64 / 1000.0 - 0.5)
        })
        .collect();
    bencher.bench(|| {
        let s = signal::amplitude_spectrum(&x, spr as f64 * 63.0, Window::Hann);
        let i = signal::indicators(&x, spr, 19, 3);
        (s.amplitude.len(), i.fm4)
    });
}

/// A sweep point of `break-speed-1000.toml` (seed, break 0.5, 3500 rpm) split
/// by stage, as `gearscope sweep` runs it: geometry and contact built afresh
/// (what a cache miss costs; a sweep pays it once per break depth).
#[divan::bench]
fn sweep_point_prepare_cold(bencher: divan::Bencher) {
    let case = sweep_case();
    bencher.bench(|| {
        let cache = gearscope::analysis::Cache::with_capacity(1);
        let opts = gearscope::analysis::RunOptions {
            cache: Some(&cache),
            recording: false,
        };
        gearscope::analysis::prepare(&case, &opts, &|_| {})
            .stage_seconds
            .len()
    });
}

/// The same point's faulty dynamics (loaded law, automatic step).
#[divan::bench]
fn sweep_point_dynamics(bencher: divan::Bencher) {
    let case = sweep_case();
    let p = gearscope::analysis::prepare(&case, &Default::default(), &|_| {});
    bencher.bench(|| p.simulate(true).map(|r| r.dte_m.len()));
}

/// The same point's row figures from its response (spectrum, sidebands, indicators).
#[divan::bench]
fn sweep_point_figures(bencher: divan::Bencher) {
    let case = sweep_case();
    let p = gearscope::analysis::prepare(&case, &Default::default(), &|_| {});
    let r = p.simulate(true).expect("simulates");
    let fr = case.operating.pinion_speed_rad_s / (2.0 * std::f64::consts::PI);
    bencher.bench(|| {
        gearscope::analysis::diagnose_with(
            &r.acceleration_m_s2,
            r.sample_rate_hz(),
            fr,
            19,
            Window::Hann,
            gearscope::analysis::Detail::Figures,
        )
        .indicators
        .fm4
    });
}

fn sweep_case() -> Case {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/sweeps");
    let text = std::fs::read_to_string(dir.join("break-speed-1000.toml")).expect("shipped sweep");
    let s = gearscope::sweep::Sweep::from_toml(&text, &dir).expect("valid sweep");
    // Break depth 0.5 (axis 0, value 20 of 40), 3500 rpm (axis 1, value 12 of 25).
    s.case(&s.point(20 * 25 + 12)).expect("valid point")
}

/// Finite-element tooth compliance (issue 23): both gears of the seed pair,
/// each body healthy and with a 1.5 mm crack at 45° from the critical
/// section, meshed, factored and solved at 21 positions along the path
/// (4 bodies, in parallel).
#[divan::bench(sample_count = 5)]
fn fe_seed_pair_healthy_and_cracked(bencher: divan::Bencher) {
    let c = seed();
    let crack = gearscope::gear::fault::Crack {
        depth_m: 1.5e-3,
        angle_rad: 45f64.to_radians(),
        start: gearscope::gear::fault::CrackStart::CriticalSection,
    };
    bencher.bench(|| gearscope::fe::pair_compliances(&c.pair, &c.material, Some(&crack), None, 21));
}

/// One finite-element body: the seed pinion, healthy, meshed and factored.
#[divan::bench(sample_count = 5)]
fn fe_seed_pinion_body(bencher: divan::Bencher) {
    let c = seed();
    let opt = gearscope::fe::FeOptions::for_module(c.pair.normal_module_m);
    bencher.bench(|| {
        gearscope::fe::ToothFe::new(
            c.pair.pinion(),
            &c.material,
            gearscope::fe::Tooth0::Healthy,
            opt,
        )
        .map(|f| f.stats)
    });
}
