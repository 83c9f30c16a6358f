//! Surface faults and manufacturing errors (issue 24): each against an
//! independent computation — the static loaded contact of a flat-bottomed pit
//! from the healthy slice stiffnesses and the pit's depth alone, the nominal
//! stiffness of a shortened contact line, and the bounds of ISO 1328-1.

mod common;

use common::{preset, with};
use gearscope::config::Case;
use gearscope::stiffness::loaded::{GapModel, Modifications, solve_sorted, sort_by_gap};

/// `seed-spur` (a spur pair: every slice of a pair at the same roll) healthy,
/// with `fault` as its only fault.
fn spur_with(fault: &str) -> Case {
    with("seed-spur", |t| {
        let cut = t.find("[[fault]]").expect("the preset has a fault");
        let end = t[cut..].find("\n[").map_or(t.len(), |e| cut + e + 1);
        t.replace_range(cut..end, &format!("{fault}\n"));
    })
}

/// A pinion tooth-0 spall centred at the pinion radius of mid path.
fn spall(c: &Case, depth_um: f64, width: f64, centre_axial: f64) -> String {
    let p = &c.pair;
    let r = p.contact_radii(p.roll_start_m + 0.5 * p.path_of_contact_m())[0];
    format!(
        "[[fault]]\nname = \"pit\"\nkind = \"spall\"\non = \"pinion\"\ntooth = 0\n\
         spall_centre_radius_mm = {}\nspall_length_mm = 1.0\nspall_depth_um = {depth_um}\n\
         spall_width_fraction = {width}\nspall_centre_axial = {centre_axial}\n",
        r * 1e3
    )
}

/// A 20/30 spur pair (the `seed-spur` preset's other data) healthy with ISO
/// 1328-1 class 7 errors on both wheels (seed 3), at a 0.5° angle step.
fn spur_20_30_class_7() -> Case {
    with("seed-spur", |t| {
        *t = t
            .replace("gear_teeth = 48", "gear_teeth = 30")
            .replace("pinion_teeth = 19", "pinion_teeth = 20")
            .replace("angle_step_deg = 0.1", "angle_step_deg = 0.5");
        let cut = t.find("[[fault]]").expect("fault");
        let end = t[cut..].find("\n[").map_or(t.len(), |e| cut + e + 1);
        t.replace_range(cut..end, "[errors]\niso1328_class = 7\nseed = 3\n");
    })
}

/// Pinion angle at which pair 0's contact lies at mid path (the spur pair's
/// single-pair zone).
fn mid_path_angle(c: &Case) -> f64 {
    0.5 * c.pair.path_of_contact_m() / c.pair.gears[0].base_radius_m
}

#[test]
fn a_pit_deeper_than_the_deflection_is_closed_before_the_pair_carries() {
    // Single-pair zone, the pit under the whole contact line: the pair
    // touches only once the deflection has closed the depth d, so
    // δ = d + F / k with k the healthy pair's stiffness.
    let base = preset("seed-spur");
    let d = 40e-6;
    let c = spur_with(&spall(&base, d * 1e6, 1.0, 0.5));
    let st = gearscope::stiffness::report(&c);
    let gm = GapModel::new(&st.model, Modifications::default(), 1e-3);
    let theta = mid_path_angle(&c);
    let mut pairs = Vec::new();
    let k = st.model.at(theta, false, &mut pairs);
    assert_eq!(pairs.len(), 1, "single-pair zone expected");
    let mut buf = Vec::new();
    gm.slices(theta, true, &mut buf);
    sort_by_gap(&mut buf);
    // The neighbouring pairs' corner contact starts at their smallest gap:
    // below it the pitted pair carries alone, above it they share.
    let others = buf
        .iter()
        .filter(|s| s.pair != 0)
        .map(|s| s.gap_m)
        .fold(f64::INFINITY, f64::min);
    let mut alone = 0;
    for f in [500.0, 2000.0, 5000.0] {
        let sp = solve_sorted(&buf, f).expect("a solution");
        let expected = d + f / k;
        if expected < others {
            alone += 1;
            assert!(
                ((sp.lte_m - expected) / expected).abs() < 1e-9,
                "F {f}: LTE {} vs d + F/k {expected}",
                sp.lte_m
            );
        } else {
            assert!(
                sp.lte_m < expected && sp.lte_m > others,
                "F {f}: the neighbours share: LTE {} between {others} and {expected}",
                sp.lte_m
            );
        }
    }
    assert!(
        alone >= 2,
        "the pitted pair carries alone at the small forces"
    );
    // The healthy condition does not see it.
    gm.slices(theta, false, &mut buf);
    sort_by_gap(&mut buf);
    let sp = solve_sorted(&buf, 5000.0).expect("a solution");
    assert!(((sp.lte_m - 5000.0 / k) / (5000.0 / k)).abs() < 1e-9);
}

#[test]
fn a_pit_over_half_the_width_carries_only_once_its_depth_is_closed() {
    // Half the slices in the pit (gap d), half intact (gap 0), each half of
    // stiffness k/2: below F = (k/2) d only the intact half carries
    // (δ = 2F/k); above, δ = (F + (k/2) d) / k.
    let base = preset("seed-spur");
    let d = 5e-6;
    let c = spur_with(&spall(&base, d * 1e6, 0.5, 0.25));
    let st = gearscope::stiffness::report(&c);
    assert_eq!(
        st.model.slices % 2,
        0,
        "an even slice count splits the width in halves"
    );
    let gm = GapModel::new(&st.model, Modifications::default(), 1e-3);
    let theta = mid_path_angle(&c);
    let k = st.model.at(theta, false, &mut Vec::new());
    let mut buf = Vec::new();
    gm.slices(theta, true, &mut buf);
    sort_by_gap(&mut buf);
    let split = 0.5 * k * d;
    for f in [0.3 * split, 0.9 * split, 1.5 * split, 10.0 * split] {
        let sp = solve_sorted(&buf, f).expect("a solution");
        let expected = if f <= split {
            2.0 * f / k
        } else {
            (f + 0.5 * k * d) / k
        };
        assert!(
            ((sp.lte_m - expected) / expected).abs() < 1e-9,
            "F {f}: LTE {} vs {expected}",
            sp.lte_m
        );
    }
}

#[test]
fn the_nominal_contact_line_is_shortened_by_the_pit() {
    // On the nominal path the slices under the pit carry nothing: over half
    // the width the pair keeps half its stiffness, through the width none;
    // away from the pit it is healthy.
    let base = preset("seed-spur");
    let theta = mid_path_angle(&base);
    for (width, centre, kept) in [(0.5, 0.25, 0.5), (1.0, 0.5, 0.0)] {
        let c = spur_with(&spall(&base, 20.0, width, centre));
        let st = gearscope::stiffness::report(&c);
        let k_h = st.model.at(theta, false, &mut Vec::new());
        let k_f = st.model.at(theta, true, &mut Vec::new());
        assert!(
            (k_f - kept * k_h).abs() <= 1e-9 * k_h,
            "width {width}: {k_f} vs {kept} × {k_h}"
        );
        // A pinion revolution later than the pit's own pass, on another tooth: healthy.
        let other = theta + 2.0 * std::f64::consts::PI / c.pair.gears[0].teeth as f64;
        let a = st.model.at(other, true, &mut Vec::new());
        let b = st.model.at(other, false, &mut Vec::new());
        assert!((a - b).abs() <= 1e-12 * b, "tooth 1 is healthy: {a} vs {b}");
    }
}

#[test]
fn an_elliptical_pit_covers_fewer_slices_than_its_rectangle() {
    let base = preset("seed-spur");
    let theta = mid_path_angle(&base);
    let k = |shape: &str| {
        let f = spall(&base, 20.0, 1.0, 0.5) + &format!("spall_shape = \"{shape}\"\n");
        let c = spur_with(&f);
        let st = gearscope::stiffness::report(&c);
        st.model.at(theta, true, &mut Vec::new()) / st.model.at(theta, false, &mut Vec::new())
    };
    // At the pit's centre along the profile the ellipse spans the whole
    // width, so both remove the whole line there; a quarter of its length
    // off-centre, the ellipse spans √(1 − 0.5²) = 87 % of the width.
    assert_eq!(k("rectangular"), 0.0);
    assert_eq!(k("elliptical"), 0.0);
    let off = |shape: &str| {
        let c =
            spur_with(&(spall(&base, 20.0, 1.0, 0.5) + &format!("spall_shape = \"{shape}\"\n")));
        let st = gearscope::stiffness::report(&c);
        // Move the contact a quarter of the pit's length (0.25 mm of arc)
        // along the profile: roll distance Δρ = r_b ΔS / ρ, pinion angle Δρ / r_b.
        let p = &c.pair;
        let rho = p.roll_start_m + 0.5 * p.path_of_contact_m();
        let th = theta + 0.25e-3 / rho;
        st.model.at(th, true, &mut Vec::new()) / st.model.at(th, false, &mut Vec::new())
    };
    assert_eq!(off("rectangular"), 0.0);
    let e = off("elliptical");
    let expected = 1.0 - (1.0f64 - 0.25).sqrt();
    let slices = gearscope::stiffness::report(&spur_with(&spall(&base, 20.0, 1.0, 0.5)))
        .model
        .slices as f64;
    assert!(
        (e - expected).abs() <= 1.0 / slices,
        "kept {e} vs 1 − √0.75 = {expected} (to one slice of {slices})"
    );
}

#[test]
fn a_spall_off_the_flank_is_refused_naming_the_key_and_the_range() {
    let base = preset("seed-spur");
    let bad =
        spall(&base, 20.0, 1.0, 0.5).replace("spall_length_mm = 1.0", "spall_length_mm = 40.0");
    let t = gearscope::presets::get("seed-spur")
        .expect("preset")
        .to_string();
    let cut = t.find("[[fault]]").expect("fault");
    let end = t[cut..].find("\n[").map_or(t.len(), |e| cut + e + 1);
    let mut text = t.clone();
    text.replace_range(cut..end, &format!("{bad}\n"));
    let e = Case::from_toml(&text).expect_err("a 40 mm spall is longer than the flank");
    let m = e.to_string();
    assert!(
        m.contains("fault[0].spall_length_mm") && m.contains("40"),
        "{m}"
    );
    assert!(!m.contains('\n'), "one line: {m}");
}

#[test]
fn drawn_wheels_lie_within_their_class_and_use_it() {
    use gearscope::gear::accuracy::{MIN_SHARE, draw};
    let pair = preset("seed").pair;
    for class in [1u8, 4, 6, 8, 11] {
        for seed in 0..25u64 {
            for w in draw(&pair, class, seed) {
                let t = w.tolerances;
                let tiny = 1e-12;
                let fpt = w.single_pitch_m.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(
                    fpt <= t.single_pitch_m + tiny,
                    "class {class} seed {seed}: f_pt {fpt}"
                );
                // The drawn wheel is not trivially perfect: it uses its class.
                assert!(
                    fpt >= 0.99 * MIN_SHARE * t.single_pitch_m * 0.5,
                    "f_pt {fpt} unused"
                );
                let lo = w.position_m.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = w
                    .position_m
                    .iter()
                    .copied()
                    .fold(f64::NEG_INFINITY, f64::max);
                let fp = (hi - lo) / w.transverse_cos + 2.0 * w.eccentricity_m;
                assert!(
                    fp <= t.cumulative_pitch_m + tiny,
                    "F_p {fp} > {}",
                    t.cumulative_pitch_m
                );
                assert!(2.0 * w.eccentricity_m <= t.runout_m + tiny);
                for p in &w.profile {
                    assert!(
                        p.fitted_slope_m().abs() <= t.profile_slope_m + 1e-9 * t.profile_slope_m
                    );
                    assert!(p.form_band_m() <= t.profile_form_m * (1.0 + 1e-9));
                    assert!(p.form_band_m() >= 0.99 * MIN_SHARE * t.profile_form_m);
                }
            }
        }
    }
}

#[test]
fn a_profile_slope_deviation_closes_the_gap_by_its_value_along_the_profile() {
    // Every pinion tooth with material added as f_Hα (ξ − ½): in the spur
    // pair's single-pair zone the one pair's gap is −f_Hα (ξ − ½), ξ the
    // contact's share of the pinion's active profile, and the static LTE
    // shifts by exactly that.
    use gearscope::gear::accuracy::ProfileDeviation;
    let c = spur_with("");
    let st = gearscope::stiffness::report(&c);
    let slope = 8e-6;
    let mut mods = Modifications::default();
    mods.profile_errors[0] = vec![
        ProfileDeviation {
            slope_m: slope,
            form: [(0.0, 0.0); 3],
        };
        c.pair.gears[0].teeth as usize
    ];
    let plain = GapModel::new(&st.model, Modifications::default(), 1e-3);
    let sloped = GapModel::new(&st.model, mods, 1e-3);
    let p = &c.pair;
    let rb1 = p.gears[0].base_radius_m;
    let path = p.path_of_contact_m();
    for xi in [0.4, 0.5, 0.6] {
        let theta = xi * path / rb1;
        let mut pairs = Vec::new();
        st.model.at(theta, false, &mut pairs);
        assert_eq!(pairs.len(), 1, "ξ {xi}: single-pair zone expected");
        let mut buf = Vec::new();
        sloped.slices(theta, false, &mut buf);
        let g = buf
            .iter()
            .filter(|s| s.pair == 0)
            .map(|s| s.gap_m)
            .fold(f64::NAN, f64::min);
        let expected = -slope * (xi - 0.5);
        assert!(
            (g - expected).abs() < 1e-12,
            "ξ {xi}: gap {g} vs {expected}"
        );
        // The pair alone (no corner contact of its neighbours at this load).
        buf.retain(|s| s.pair == 0);
        sort_by_gap(&mut buf);
        let with = solve_sorted(&buf, 3000.0).expect("solution").lte_m;
        plain.slices(theta, false, &mut buf);
        buf.retain(|s| s.pair == 0);
        sort_by_gap(&mut buf);
        let without = solve_sorted(&buf, 3000.0).expect("solution").lte_m;
        assert!(
            (with - without - expected).abs() < 1e-12,
            "ξ {xi}: LTE shift {}",
            with - without
        );
    }
}

#[test]
fn errors_on_both_wheels_repeat_over_the_hunting_period_and_eccentricity_keeps_the_table_short() {
    use gearscope::stiffness::loaded::GapTable;
    // 20/30 teeth: the hunting period is lcm(20, 30) = 60 mesh periods, 3
    // pinion revolutions, short enough for the gear's tooth errors to stay.
    let c = spur_20_30_class_7();
    let st = gearscope::stiffness::report(&c);
    let (mods, note) = gearscope::analysis::modifications(&c, &st);
    assert!(note.is_none(), "{note:?}");
    assert!(mods.has_tooth_errors(0) && mods.has_tooth_errors(1));
    assert_eq!(mods.repeat_mesh_periods([20, 30], false), 60);
    let gm = gearscope::analysis::gap_model(&c, &st);
    let t = GapTable::build(&gm, false, 3, c.model.angle_step_rad);
    let pitch = 2.0 * std::f64::consts::PI / 20.0;
    let theta = 0.37 * pitch;
    let f = 3000.0;
    let one_rev = t.static_deflection(theta + 2.0 * std::f64::consts::PI, f);
    let three = t.static_deflection(theta + 6.0 * std::f64::consts::PI, f);
    let here = t.static_deflection(theta, f);
    assert!(
        (three - here).abs() < 1e-12 * here,
        "periodic over the hunting period"
    );
    assert!(
        (one_rev - here).abs() > 1e-9,
        "one revolution later another gear tooth meshes"
    );
    // Eccentricity alone adds no gap: the table stays that of the healthy pair.
    let ecc = with("seed-spur", |t| {
        let cut = t.find("[[fault]]").expect("fault");
        let end = t[cut..].find("\n[").map_or(t.len(), |e| cut + e + 1);
        t.replace_range(
            cut..end,
            "[errors]\npinion_eccentricity_um = 20.0\ngear_eccentricity_um = 10.0\n",
        );
    });
    assert_eq!(ecc.modifications.repeat_mesh_periods([19, 48], false), 19);
    assert_eq!(ecc.modifications.repeat_mesh_periods([19, 48], true), 912);
}

#[test]
fn an_iso_class_outside_one_to_eleven_is_refused_in_one_line() {
    let t = gearscope::presets::get("seed-errors")
        .expect("preset")
        .replace("iso1328_class = 6", "iso1328_class = 12");
    let m = Case::from_toml(&t).expect_err("class 12").to_string();
    assert!(
        m.contains("errors.iso1328_class") && m.contains("12") && !m.contains('\n'),
        "{m}"
    );
}

#[test]
fn a_sweep_row_of_a_gear_fault_carries_both_shafts_indicators() {
    // The break moved to the gear of the spur pair: the row's indicators are
    // the gear shaft's (the faulty one), `other_shaft` the pinion's, each
    // equal to what `run` gives for that shaft on the same response.
    let dir = std::env::temp_dir().join(format!("gearscope-shaft-row-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let base = gearscope::presets::get("seed-spur")
        .expect("preset")
        .replace("on = \"pinion\"", "on = \"gear\"");
    std::fs::write(dir.join("base.toml"), &base).expect("base");
    let sweep = gearscope::sweep::Sweep::from_toml(
        "base = \"base.toml\"\n[[axis]]\nkey = \"operating.torque_nm\"\nvalues = [500.0]\n",
        &dir,
    )
    .expect("sweep");
    let cache = gearscope::analysis::Cache::default();
    let row = gearscope::sweep::run_point(&sweep, &sweep.point(0), &cache);
    assert!(row.error.is_empty(), "{}", row.error);
    assert_eq!(row.shaft, "gear");
    let case = Case::from_toml(&base).expect("case");
    let r = gearscope::analysis::run(&case, &Default::default(), &|_| {}).expect("run");
    let f = r.faulty.expect("faulty");
    let (gear, pinion) = (&f.shafts[0], &f.shafts[1]);
    assert_eq!(gear.shaft.name(), "gear");
    for (a, b) in [
        (row.indicators.kurtosis, gear.indicators.kurtosis),
        (row.indicators.na4, gear.indicators.na4),
        (row.other_shaft.kurtosis, pinion.indicators.kurtosis),
        (row.other_shaft.fm4, pinion.indicators.fm4),
    ] {
        assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} vs {b}");
    }
    assert!(
        (row.other_shaft.kurtosis - row.indicators.kurtosis).abs() > 0.1,
        "two different shafts"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A worn pinion (every tooth alike, `wear_all_teeth`): in the spur pair's
/// single-pair zone the one pair's no-load gap is the wear depth at the
/// contact, from Archard's law `h = D |ζ1| / max |ζ1|` with the specific
/// sliding `ζ1 = 1 − (z1/z2)(T1T2 − ρ1)/ρ1` written out here from the
/// geometry alone; zero at the pitch point, where the flanks roll without
/// sliding; the static LTE shifts by exactly the gap; the healthy condition
/// does not see it; a single worn tooth leaves the next pair unworn.
#[test]
fn a_worn_profile_opens_the_gap_by_archards_depth_and_not_at_the_pitch_point() {
    let base = preset("seed-spur");
    let p = &base.pair;
    let (z1, z2) = (f64::from(p.gears[0].teeth), f64::from(p.gears[1].teeth));
    let (rb1, rb2) = (p.gears[0].base_radius_m, p.gears[1].base_radius_m);
    let l = (p.centre_distance_m.powi(2) - (rb1 + rb2).powi(2)).sqrt();
    let zeta = |rho: f64| (1.0 - (z1 / z2) * (l - rho) / rho).abs();
    let norm = zeta(p.roll_start_m).max(zeta(p.roll_end_m));
    let depth = 15e-6;
    let h = |rho: f64| depth * zeta(rho) / norm;
    let worn = |all: bool| {
        spur_with(&format!(
            "[[fault]]\nname = \"worn\"\nkind = \"wear\"\non = \"pinion\"\ntooth = 0\n\
             wear_depth_um = {}\nwear_all_teeth = {all}\n",
            depth * 1e6
        ))
    };
    let c = worn(true);
    let st = gearscope::stiffness::report(&c);
    let gm = GapModel::new(&st.model, Modifications::default(), 1e-3);
    let path = p.path_of_contact_m();
    let rho_pitch = rb1 * p.working_pressure_angle_rad.tan();
    let xi_pitch = (rho_pitch - p.roll_start_m) / path;
    let gap_of = |theta: f64, faulty: bool, pair: i64| {
        let mut buf = Vec::new();
        gm.slices(theta, faulty, &mut buf);
        buf.retain(|s| s.pair == pair);
        let g = buf.iter().map(|s| s.gap_m).fold(f64::NAN, f64::min);
        sort_by_gap(&mut buf);
        (g, solve_sorted(&buf, 3000.0).expect("solution").lte_m)
    };
    for xi in [0.4, xi_pitch, 0.6] {
        let theta = xi * path / rb1;
        let mut pairs = Vec::new();
        st.model.at(theta, false, &mut pairs);
        assert_eq!(pairs.len(), 1, "ξ {xi}: single-pair zone expected");
        let expected = h(p.roll_start_m + xi * path);
        let (g, with) = gap_of(theta, true, 0);
        let (g0, without) = gap_of(theta, false, 0);
        assert!(
            (g - expected).abs() < 1e-12,
            "ξ {xi}: gap {g} vs {expected}"
        );
        assert_eq!(g0, 0.0, "ξ {xi}: the healthy flank is unworn");
        assert!(
            (with - without - expected).abs() < 1e-12,
            "ξ {xi}: LTE shift {} vs {expected}",
            with - without
        );
    }
    assert!(
        h(rho_pitch) < 1e-12 * depth,
        "no sliding, no wear at the pitch point"
    );
    // The deepest wear is at an end of the active profile: the full depth.
    assert!((h(p.roll_start_m).max(h(p.roll_end_m)) - depth).abs() < 1e-15);
    // Every tooth alike: pair 1 (pinion tooth 1) one base pitch later sees the same gap.
    let theta = 0.45 * path / rb1;
    let pb = p.base_pitch_m / rb1;
    let (g_next, _) = gap_of(theta + pb, true, 1);
    let (g_this, _) = gap_of(theta, true, 0);
    assert!((g_next - g_this).abs() < 1e-12, "{g_next} vs {g_this}");
    // One worn tooth only: pair 1 keeps its unworn gap.
    let one = worn(false);
    let st1 = gearscope::stiffness::report(&one);
    let gm1 = GapModel::new(&st1.model, Modifications::default(), 1e-3);
    let mut buf = Vec::new();
    gm1.slices(theta + pb, true, &mut buf);
    let g1 = buf
        .iter()
        .filter(|s| s.pair == 1)
        .map(|s| s.gap_m)
        .fold(f64::NAN, f64::min);
    assert_eq!(g1, 0.0, "tooth 1 is not worn");
}

/// Drive-flank force `Σ k max(δ − g, 0)`, stiffness `Σ k` over `δ > g`,
/// straight from the gap model's slices at `theta`, every error included.
fn direct_sum(gm: &GapModel, theta: f64, d: f64) -> (f64, f64) {
    let mut buf = Vec::new();
    gm.slices(theta, false, &mut buf);
    buf.iter()
        .filter(|s| s.gap_m < d)
        .fold((0.0, 0.0), |(f, k), s| {
            (
                f + s.stiffness_n_per_m * (d - s.gap_m),
                k + s.stiffness_n_per_m,
            )
        })
}

#[test]
fn the_slice_by_slice_table_equals_the_merged_one_over_the_hunting_period() {
    use gearscope::stiffness::loaded::GapTable;
    // The hunting period is 3 pinion revolutions, short enough for a merged
    // table to be the reference.
    let c = spur_20_30_class_7();
    let st = gearscope::stiffness::report(&c);
    let gm = gearscope::analysis::gap_model(&c, &st);
    assert!(gm.mods.has_tooth_errors(1) && !gm.mods.profile_errors[1].is_empty());
    let dtheta = c.model.angle_step_rad;
    let merged = GapTable::build_both(&gm, false, 3, dtheta);
    let direct = GapTable::build_direct_both(&gm, false, 1, 3, dtheta);
    assert_eq!(direct.rows(), merged.rows());
    assert!((direct.period_rad - merged.period_rad).abs() < 1e-12);
    assert!(direct.direct_slices() > 0 && merged.direct_slices() == 0);
    let f = 3000.0;
    let d0 = merged.static_deflection(0.1, f);
    let (tau, ramp) = (2e-5, 0.1 * d0);
    // The gear's profile deviation is tabulated at 512 intervals: linear
    // interpolation errs by at most max|f''| h² / 8 in the gap, f'' of the
    // form modes a_m sin(m π ξ + φ) at most Σ a_m (m π)² (the slope's is 0).
    let h = 1.0 / gearscope::stiffness::slice_rows::PROFILE_POINTS as f64;
    let gap_bound = gm.mods.profile_errors[1]
        .iter()
        .map(|p| {
            p.form
                .iter()
                .enumerate()
                .map(|(m, a)| a.0.abs() * ((m + 1) as f64 * std::f64::consts::PI).powi(2))
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
        * h
        * h
        / 8.0;
    assert!(gap_bound > 0.0 && gap_bound < 1e-9, "{gap_bound}");
    let mut worst: f64 = 0.0;
    // Angles over all three revolutions and beyond the period, deflections
    // from separation to twice the static one, approach and separation
    // rates: each difference over what the interpolation may give.
    for i in 0..600 {
        let theta = -0.3 + i as f64 * 0.0371;
        for d in [0.3 * d0, d0, 2.0 * d0] {
            for dd in [0.0, 0.02, -0.02, -0.5] {
                let a = merged.force(theta, d, dd, tau, ramp);
                let b = direct.force(theta, d, dd, tau, ramp);
                assert_eq!(a.stiffness_n_per_m > 0.0, b.stiffness_n_per_m > 0.0);
                let allowed = 2.0 * a.stiffness_n_per_m * gap_bound + 1e-9 * f;
                let err = [
                    (a.force_n - b.force_n) / allowed,
                    (a.load_n[1] - b.load_n[1]) / allowed,
                    (a.load_roll_nm[0] - b.load_roll_nm[0]) / (allowed * 0.05),
                    (a.stiffness_n_per_m - b.stiffness_n_per_m) / (1e-9 * a.stiffness_n_per_m),
                ];
                worst = err.iter().fold(worst, |m, e| m.max(e.abs()));
            }
        }
        // The back flanks (no profile deviation there): their own table and phase.
        let (mb, db) = (
            &merged.back.as_ref().unwrap(),
            &direct.back.as_ref().unwrap(),
        );
        let a = mb.0.force(mb.1 - theta, d0, 0.0, tau, ramp).force_n;
        let b = db.0.force(db.1 - theta, d0, 0.0, tau, ramp).force_n;
        worst = worst.max((a - b).abs() / (1e-9 * f));
    }
    assert!(
        worst <= 1.0,
        "largest difference {worst} of what is allowed"
    );
    let k = |t: &GapTable| t.tangent_stiffness_range_at(d0);
    let (km, kd) = (k(&merged), k(&direct));
    assert!(
        (km.0 - kd.0).abs() <= 1e-9 * km.1 && (km.1 - kd.1).abs() <= 1e-9 * km.1,
        "{km:?} {kd:?}"
    );
}

#[test]
fn the_seed_pairs_gear_errors_are_kept_over_its_48_revolution_hunting_period() {
    use gearscope::analysis::{GearErrorStorage, gear_error_storage};
    use std::f64::consts::TAU;
    let c = preset("seed-errors");
    let st = gearscope::stiffness::report(&c);
    assert_eq!(
        gear_error_storage(&c, &st),
        GearErrorStorage::Direct { period_revs: 48 }
    );
    let (mods, note) = gearscope::analysis::modifications(&c, &st);
    assert!(note.is_none() && mods.has_tooth_errors(1), "{note:?}");
    let gm = gearscope::analysis::gap_model(&c, &st);
    let (table, _) = gearscope::analysis::gap_tables(&c, &st);
    assert!((table.period_rad - 48.0 * TAU).abs() < 1e-9);
    assert!(table.direct_slices() > 0);
    let f = c.operating.pinion_torque_nm / c.pair.gears[0].base_radius_m;
    let d = table.static_deflection(0.0, f);
    // At grid angles in revolutions 0, 17 and 47 the table's force is the sum
    // over the gap model's own slices with every error of both wheels.
    let step = table.dtheta_rad;
    let mut worst: f64 = 0.0;
    for rev in [0u32, 17, 47] {
        for i in (0..3600).step_by(97) {
            let theta = f64::from(rev) * TAU + i as f64 * step;
            let (fr, kr) = direct_sum(&gm, theta, d);
            let t = table.force(theta, d, 0.0, 0.0, 1.0);
            worst = worst
                .max((t.force_n - fr).abs() / f)
                .max((t.stiffness_n_per_m - kr).abs() / kr);
        }
    }
    assert!(worst < 1e-6, "largest relative difference {worst:e}");
    // Another gear tooth a revolution later, the same one 48 revolutions later.
    let theta = 0.123;
    let here = table.static_deflection(theta, f);
    let next = table.static_deflection(theta + TAU, f);
    let hunting = table.static_deflection(theta + 48.0 * TAU, f);
    assert!((hunting - here).abs() < 1e-13, "{here} {hunting}");
    assert!((next - here).abs() > 1e-8, "{here} {next}");
    // With the gear's errors left out, one revolution later is the same mesh.
    let mut pinion_only = c.clone();
    pinion_only.modifications.pitch_errors_m[1].clear();
    pinion_only.modifications.profile_errors[1].clear();
    let (t1, _) = gearscope::analysis::gap_tables(&pinion_only, &st);
    let a = t1.static_deflection(theta, f);
    assert!((t1.static_deflection(theta + TAU, f) - a).abs() < 1e-13);
}
