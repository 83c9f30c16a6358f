//! Reference problems for the dynamic models (in the style of diffsol's
//! test set: every model with every solver over every problem that applies
//! to it), each with an analytic or independent answer, and the pinned solver
//! statistics of the `seed` case. Runs without Rerun.

mod common;

use common::max_abs_diff;
use gearscope::config::Case;
use gearscope::dynamics::{
    self, Drivetrain, DynamicModel, FnExcitation, MeshExcitation, Response, SolverKind,
    SolverOptions,
};

const MODELS: [DynamicModel; 3] = [
    DynamicModel::SingleDof,
    DynamicModel::Torsional,
    DynamicModel::LateralTorsionalAxial,
];

const SOLVERS: [SolverKind; 2] = [SolverKind::Rk4, SolverKind::DormandPrince { rtol: 1e-10 }];

/// The seed pair's drivetrain (paper inertias) as model `m`, without friction and STE.
fn drivetrain(m: DynamicModel) -> Drivetrain {
    let c = Case::from_preset("seed").expect("seed");
    let mut t = Drivetrain::from_case(&c, [184e-6, 7500e-6], [0.38, 2.4]);
    t.friction_coefficient = 0.0;
    t.ste_harmonics_m = [0.0; 4];
    t.model = m;
    t.bearings.radial_n_per_m = 4e8;
    t.bearings.axial_n_per_m = 2e8;
    t
}

/// Constant stiffness `k`, with `k(0) = 2k` when `kick` (the static start
/// then sits at half the equilibrium deflection: a free vibration about F/k).
fn constant(k: f64, kick: bool) -> FnExcitation<impl Fn(f64) -> [f64; 5]> {
    FnExcitation {
        f: move |th: f64| {
            [
                if kick && th == 0.0 { 2.0 * k } else { k },
                0.0,
                0.0,
                0.0,
                0.0,
            ]
        },
        mean: k,
        max: k,
    }
}

/// A square-wave stiffness (±20 % about `k`, mesh-periodic): the jumps fall on step boundaries.
fn stepped(k: f64) -> FnExcitation<impl Fn(f64) -> [f64; 5]> {
    FnExcitation {
        f: move |th: f64| {
            let ph = (19.0 * th / std::f64::consts::TAU).rem_euclid(1.0);
            [if ph < 0.5 { 1.2 * k } else { 0.8 * k }, 0.0, 0.0, 0.0, 0.0]
        },
        mean: k,
        max: 1.2 * k,
    }
}

fn solve(
    t: &Drivetrain,
    ex: &impl MeshExcitation,
    solver: SolverKind,
    steps: u32,
    revs: u32,
    settle: u32,
) -> Response {
    dynamics::simulate(
        t,
        ex,
        &SolverOptions {
            record_revolutions: Some(revs),
            max_settle_revolutions: settle,
            steps_per_mesh: Some(steps),
            solver,
            start: None,
        },
    )
    .expect("simulates")
}

const K: f64 = 3e8;

/// What a problem checks and the figure it measured (or why it does not apply).
type Outcome = Result<String, String>;

/// Static deflection: with a constant stiffness the mesh deflection stays F/k.
fn static_deflection(m: DynamicModel, s: SolverKind) -> Option<Outcome> {
    let t = drivetrain(m);
    let r = solve(&t, &constant(K, false), s, 128, 2, 2);
    let expect = t.pinion_torque_nm / t.base_radius_m[0] / K;
    let worst = r
        .dte_m
        .iter()
        .map(|d| (d / expect - 1.0).abs())
        .fold(0.0, f64::max);
    Some(if worst < 1e-6 {
        Ok(format!("|δ/(F/k) − 1| ≤ {worst:.1e}"))
    } else {
        Err(format!("δ off F/k by {worst:.2e}"))
    })
}

/// Free vibration: released from half the equilibrium deflection, the
/// undamped mesh oscillates at √(k/m_e)/2π (single-dof, torsional; the
/// lateral–torsional–axial model has several modes in the signal and is
/// checked through its eigenvalues elsewhere).
fn free_vibration(m: DynamicModel, s: SolverKind) -> Option<Outcome> {
    if m == DynamicModel::LateralTorsionalAxial {
        return None;
    }
    let mut t = drivetrain(m);
    t.mesh_damping_ratio = 0.0;
    let r = solve(&t, &constant(K, true), s, 256, 4, 2);
    let mean = t.pinion_torque_nm / t.base_radius_m[0] / K;
    let ups: Vec<f64> = r
        .dte_m
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < mean && w[1] >= mean)
        .map(|(i, w)| r.time_s[i] + r.dt_s * (mean - w[0]) / (w[1] - w[0]))
        .collect();
    let n = ups.len();
    if n < 3 {
        return Some(Err(format!("{n} crossings")));
    }
    let f = (n - 1) as f64 / (ups[n - 1] - ups[0]);
    // The paper's M_e = 0.188 kg follows from its inertias and the helical base radii.
    if (t.equivalent_mass_kg() - 0.188).abs() > 0.001 {
        return Some(Err(format!(
            "m_e = {} kg, the paper's 0.188",
            t.equivalent_mass_kg()
        )));
    }
    let expect = (K / t.equivalent_mass_kg()).sqrt() / std::f64::consts::TAU;
    let e = (f / expect - 1.0).abs();
    Some(if e < 1e-4 {
        Ok(format!("f = {f:.1} Hz, √(k/m_e)/2π = {expect:.1} Hz"))
    } else {
        Err(format!("f = {f} Hz vs {expect} Hz"))
    })
}

/// Series compliance (bearing model): at rest the pinion bearing carries the
/// mesh force, `y1 = −F/k_y`, beside `δ = F/k`.
fn series_compliance(m: DynamicModel, s: SolverKind) -> Option<Outcome> {
    if m != DynamicModel::LateralTorsionalAxial {
        return None;
    }
    let t = drivetrain(m);
    let r = solve(&t, &constant(K, true), s, 128, 1, 40);
    let f = t.pinion_torque_nm / t.base_radius_m[0];
    let y1 = *r.bearing.as_ref()?.displacement_m.last()?;
    let e = (y1 / (-f / t.bearings.radial_n_per_m) - 1.0).abs();
    Some(if e < 1e-6 {
        Ok(format!("y1 = {y1:.4e} m = −F/k_y to {e:.1e}"))
    } else {
        Err(format!(
            "y1 = {y1:e}, −F/k_y = {:e}",
            -f / t.bearings.radial_n_per_m
        ))
    })
}

/// Energy balance (rotations only): input work = damping + friction loss +
/// change of kinetic and mesh energy, over one revolution with friction on.
fn energy_balance(m: DynamicModel, s: SolverKind) -> Option<Outcome> {
    if m != DynamicModel::Torsional {
        // Single-dof has no rotations; the bearing model's gear-bearing state
        // is not in the response.
        return None;
    }
    let mut t = drivetrain(m);
    t.friction_coefficient = 0.05;
    let ex = FnExcitation {
        f: move |th: f64| [if th == 0.0 { 2.0 * K } else { K }, 0.5, 0.012, 0.5, 0.016],
        mean: K,
        max: K,
    };
    let r = solve(&t, &ex, s, 512, 1, 0);
    let [v1, v2] = &r.speed_deviation_rad_s;
    let n = r.dte_m.len();
    let (o1, o2) = (
        t.pinion_speed_rad_s,
        t.pinion_speed_rad_s * t.base_radius_m[0] / t.base_radius_m[1],
    );
    let trap = |f: &dyn Fn(usize) -> f64| {
        (1..n)
            .map(|i| 0.5 * (f(i - 1) + f(i)) * r.dt_s)
            .sum::<f64>()
    };
    let w_in = trap(&|i| t.pinion_torque_nm * (o1 + v1[i]) - r.gear_torque_nm * (o2 + v2[i]));
    let c = r.mesh_damping_n_s_per_m;
    let damped = trap(&|i| c * r.velocity_m_s[i].powi(2));
    let friction = -trap(&|i| r.friction_power_w[i]);
    let e = |i: usize| {
        0.5 * t.pinion_inertia_kg_m2 * (o1 + v1[i]).powi(2)
            + 0.5 * t.gear_inertia_kg_m2 * (o2 + v2[i]).powi(2)
            + 0.5 * K * r.dte_m[i].powi(2)
    };
    let stored = e(n - 1) - e(0);
    let scale = w_in.abs().max(damped).max(friction).max(stored.abs());
    let gap = (w_in - damped - friction - stored).abs() / scale;
    Some(if gap < 1e-3 && friction > 0.0 {
        Ok(format!("balance closes to {gap:.1e}"))
    } else {
        Err(format!(
            "in {w_in}, damped {damped}, friction {friction}, stored {stored}"
        ))
    })
}

/// Fourth order on a stepped stiffness (RK4: the error falls 16× per halved
/// step); the adaptive solver converges as its tolerance tightens.
fn convergence(m: DynamicModel, s: SolverKind) -> Option<Outcome> {
    let t = drivetrain(m);
    let ex = stepped(2.5e8);
    let last = |s: SolverKind, steps: u32| {
        *solve(&t, &ex, s, steps, 1, 2)
            .dte_m
            .last()
            .unwrap_or(&f64::NAN)
    };
    match s {
        SolverKind::Rk4 => {
            let reference = last(s, 1024);
            let e1 = (last(s, 64) - reference).abs();
            let e2 = (last(s, 128) - reference).abs();
            let order = (e1 / e2).log2();
            Some(if (3.6..4.6).contains(&order) {
                Ok(format!("order {order:.2}"))
            } else {
                Err(format!("order {order}"))
            })
        }
        SolverKind::DormandPrince { .. } => {
            let reference = last(SolverKind::DormandPrince { rtol: 1e-12 }, 128);
            let loose = (last(SolverKind::DormandPrince { rtol: 1e-6 }, 128) - reference).abs();
            let tight = (last(SolverKind::DormandPrince { rtol: 1e-9 }, 128) - reference).abs();
            Some(if tight < loose && tight < 1e-6 * reference.abs() {
                Ok(format!(
                    "error {loose:.1e} → {tight:.1e} as rtol 1e-6 → 1e-9"
                ))
            } else {
                Err(format!("error {loose:e} → {tight:e}"))
            })
        }
    }
}

/// Single-dof equals torsional at μ = 0 (the rigid-body mode decouples).
fn single_dof_equals_torsional(m: DynamicModel, s: SolverKind) -> Option<Outcome> {
    if m != DynamicModel::SingleDof {
        return None;
    }
    let ex = stepped(2.5e8);
    let one = solve(&drivetrain(DynamicModel::SingleDof), &ex, s, 128, 1, 3);
    let two = solve(&drivetrain(DynamicModel::Torsional), &ex, s, 128, 1, 3);
    let scale = two.peaks().max_dte_m;
    let worst = max_abs_diff(&one.dte_m, &two.dte_m);
    Some(if worst < 1e-7 * scale {
        Ok(format!("max |Δδ| = {worst:.1e} m of {scale:.1e}"))
    } else {
        Err(format!("max |Δδ| = {worst:e} of {scale:e}"))
    })
}

type Problem = (
    &'static str,
    fn(DynamicModel, SolverKind) -> Option<Outcome>,
);

const PROBLEMS: [Problem; 6] = [
    ("static deflection", static_deflection),
    ("free vibration", free_vibration),
    ("series compliance", series_compliance),
    ("energy balance", energy_balance),
    ("convergence", convergence),
    ("single-dof = torsional", single_dof_equals_torsional),
];

/// Every model with every solver over every problem that applies; the table
/// is printed (`--nocapture`), every failure listed.
#[test]
fn every_model_and_solver_passes_the_reference_problems() {
    let mut failures = Vec::new();
    let mut ran = 0;
    for (name, problem) in PROBLEMS {
        for m in MODELS {
            for s in SOLVERS {
                let solver = match s {
                    SolverKind::Rk4 => "rk4",
                    SolverKind::DormandPrince { .. } => "dopri5",
                };
                match problem(m, s) {
                    None => {}
                    Some(Ok(fig)) => {
                        ran += 1;
                        eprintln!("{name:<24} {:<24} {solver:<7} ok   {fig}", m.name());
                    }
                    Some(Err(why)) => {
                        ran += 1;
                        failures.push(format!("{name} / {} / {solver}: {why}", m.name()));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    // Problems × models × solvers that apply: 3·2 static, 2·2 free, 1·2 series,
    // 1·2 energy, 3·2 convergence, 1·2 equality.
    assert_eq!(ran, 22);
}

/// Pinned solver statistics of the `seed` case (faulty, loaded law), so that
/// a change of the step choice or of the work per step shows: the automatic
/// step (20 steps per period of the highest natural frequency, rounded up to
/// a power of two), the right-hand-side evaluations of RK4 (four per step,
/// less the first stages taken from a recorded sample, plus one per recorded
/// sample), and the adaptive solver's evaluations and rejections.
#[test]
fn the_seed_case_pins_its_solver_statistics() {
    let case = Case::from_preset("seed").expect("seed");
    let p = gearscope::analysis::prepare(&case, &Default::default(), &|_| {});
    let r = p.simulate(true).expect("simulates");
    // A pin, not a derivation: 128 steps per mesh period in this version
    // (the highest natural frequency of the loaded law's stiffest active set).
    assert_eq!(r.steps_per_mesh, 128, "automatic step of the seed case");
    let steps_per_rev = 128 * 19;
    let recorded = r.dte_m.len() as u64;
    assert_eq!(recorded, 64 * steps_per_rev, "64 recorded revolutions");
    let settle_revs = (r.settle_time_s * 3785.0 / 60.0).round() as u64;
    let settle = settle_revs * steps_per_rev;
    assert_eq!(
        r.rhs_evaluations,
        4 * settle + 4 + 3 * (recorded - 1) + recorded,
        "{settle_revs} settling revolutions"
    );
    assert!(
        (2..=6).contains(&settle_revs),
        "settled in {settle_revs} revolutions"
    );
    assert_eq!(r.rejected_steps, 0);
    // The adaptive solver on three revolutions of the same case.
    let mut case = case;
    case.dynamics.record_revolutions = Some(1);
    case.dynamics.solver = SolverKind::DormandPrince { rtol: 1e-9 };
    // The pin below was measured on the beam's tooth compliance (the finite
    // elements' stiffer mesh takes 375 k evaluations): it watches the solver.
    case.model.tooth_compliance = gearscope::config::ToothCompliance::Pe;
    let p = gearscope::analysis::prepare(&case, &Default::default(), &|_| {});
    let dp = p.simulate(true).expect("simulates");
    let per_step = dp.rhs_evaluations as f64 / (dp.time_s.len() as f64);
    eprintln!(
        "dopri5: {} evaluations, {} rejected, {per_step:.2} per output sample",
        dp.rhs_evaluations, dp.rejected_steps
    );
    // A pin of the measured statistics (±5 %): 318 163 evaluations, 27 298
    // rejected steps, about half of the attempted ones. The loaded law's force
    // has a kink wherever a slice enters contact, which the embedded error
    // estimate sees as a local error: the adaptive solver is a cross-check,
    // RK4 on the mesh-synchronous grid the production solver. (256 381 and
    // 21 984 with the Coulomb sign of the friction; its regularised sign,
    // issue 24, is smooth but steep within ±0.01 m/s of sliding at the
    // pitch point, where the adaptive step now shortens.)
    let near = |x: u64, pin: f64| (x as f64 / pin - 1.0).abs() < 0.05;
    assert!(
        near(dp.rhs_evaluations, 318_163.0),
        "{} evaluations",
        dp.rhs_evaluations
    );
    assert!(
        near(dp.rejected_steps, 27_298.0),
        "{} rejected",
        dp.rejected_steps
    );
}
