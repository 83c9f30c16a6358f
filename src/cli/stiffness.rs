//! `gearscope stiffness`: the time-varying mesh stiffness, healthy and faulty, beside ISO 6336.

use super::table::{Fixed, Sci, write_rows, write_table};
use super::*;

#[derive(Debug, Args)]
pub(crate) struct StiffnessArgs {
    #[command(flatten)]
    pub report: Report,
    /// Write the curves as CSV (pinion angle in degrees, stiffness in N/m):
    /// one revolution, or for a fault on the gear the z2 / gcd(z1, z2)
    /// pinion revolutions after which the fault pattern repeats.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write the contact lines (faulty when there is a fault) as CSV over the
    /// span the fault repeats after: one pinion revolution, one gear
    /// revolution (z2 / z1 pinion revolutions) for a fault on the gear, the
    /// hunting period for faults on both; their end points on the plane of
    /// action, on both flanks and in the transverse plane, in mm.
    #[arg(long, value_name = "PATH")]
    pub contact_lines: Option<PathBuf>,
}

pub(crate) fn cmd_stiffness(a: StiffnessArgs) -> Result<()> {
    let case = load(&a.report.source)?;
    within_budget("stiffness", &gearscope::budget::stiffness(&case))?;
    for p in a.csv.iter().chain(&a.contact_lines) {
        gearscope::io::check_writable_target(p)?;
    }
    let r = gearscope::stiffness::report(&case);
    if a.report.json {
        let v = serde_json::json!({
            "slices": r.slices,
            "quadrature_panels": r.quad_panels,
            "tooth_compliance": r.tooth_compliance,
            "healthy": summary(&r.healthy),
            "faulty": r.faulty.as_ref().map(summary),
            "iso_6336": r.iso,
            "spur_single_level_n_per_m": r.spur_single_level_n_per_m,
            "spur_double_level_n_per_m": r.spur_double_level_n_per_m,
            "contact_ratio_transverse": case.pair.contact_ratio_transverse,
            "overlap_ratio": case.pair.overlap_ratio,
            "zero": r.zero_note,
            "warnings": r.warnings,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", stiffness_text(&case, &r));
    }
    if let Some(p) = &a.csv {
        write_stiffness_csv(p, &r)?;
        let terms = p.with_file_name(format!(
            "{}_terms.csv",
            p.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "stiffness".into())
        ));
        write_terms_csv(&terms, &case, &r)?;
        if !a.report.json {
            println!("wrote {} and {}", p.display(), terms.display());
        }
    }
    if let Some(p) = &a.contact_lines {
        write_contact_lines_csv(p, &case, &r)?;
        if !a.report.json {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}

pub(crate) fn write_contact_lines_csv(
    path: &Path,
    case: &Case,
    r: &gearscope::stiffness::StiffnessReport,
) -> Result<()> {
    let faulty = r.faulty.is_some();
    // Every faulty tooth meets its mate within the fault's repeat period,
    // `repeat` mesh periods of 2π / z1 each, at the stiffness curve's
    // whole number of steps per mesh period (pair J is gear tooth J mod z2:
    // gear tooth k ≥ z1 is first met in the pinion's second revolution, which
    // the first revolution alone left out).
    let z = [0, 1].map(|i| case.pair.gears[i].teeth);
    let repeat = gearscope::gear::fault::FaultMap::new(&case.faults).repeat_mesh_periods(z);
    let per_mesh = gearscope::stiffness::steps_per_pitch(z[0] as usize, case.model.angle_step_rad);
    let n = per_mesh * repeat as usize;
    let span = std::f64::consts::TAU * repeat as f64 / f64::from(z[0]);
    /// One contact line at one pinion angle, mm.
    #[derive(serde::Serialize)]
    struct Line {
        pinion_angle_deg: Fixed<4>,
        pair: i64,
        loaded: u8,
        z_start_mm: Fixed<5>,
        z_end_mm: Fixed<5>,
        roll_start_mm: Fixed<5>,
        roll_end_mm: Fixed<5>,
        pinion_radius_start_mm: Fixed<5>,
        pinion_radius_end_mm: Fixed<5>,
        gear_radius_start_mm: Fixed<5>,
        gear_radius_end_mm: Fixed<5>,
        x_start_mm: Fixed<5>,
        y_start_mm: Fixed<5>,
        x_end_mm: Fixed<5>,
        y_end_mm: Fixed<5>,
        length_mm: Fixed<5>,
    }
    let mm = |v: f64| Fixed(v * 1e3);
    gearscope::io::write_atomic(path, |w| {
        let rows = (0..n).flat_map(|i| {
            let th = i as f64 * span / n as f64;
            r.model
                .contact_lines(th, faulty)
                .into_iter()
                .map(move |l| Line {
                    pinion_angle_deg: Fixed(th.to_degrees()),
                    pair: l.pair,
                    loaded: u8::from(l.loaded),
                    z_start_mm: mm(l.z_m[0]),
                    z_end_mm: mm(l.z_m[1]),
                    roll_start_mm: mm(l.roll_m[0]),
                    roll_end_mm: mm(l.roll_m[1]),
                    pinion_radius_start_mm: mm(l.pinion_radius_m[0]),
                    pinion_radius_end_mm: mm(l.pinion_radius_m[1]),
                    gear_radius_start_mm: mm(l.gear_radius_m[0]),
                    gear_radius_end_mm: mm(l.gear_radius_m[1]),
                    x_start_mm: mm(l.transverse_m[0][0]),
                    y_start_mm: mm(l.transverse_m[0][1]),
                    x_end_mm: mm(l.transverse_m[1][0]),
                    y_end_mm: mm(l.transverse_m[1][1]),
                    length_mm: mm(l.length_m),
                })
        });
        write_rows(w, rows)
    })?;
    Ok(())
}

pub(crate) fn summary(c: &gearscope::stiffness::StiffnessCurve) -> serde_json::Value {
    serde_json::json!({"min_n_per_m": c.min(), "mean_n_per_m": c.mean(), "max_n_per_m": c.max(), "revolutions": c.revolutions})
}

pub(crate) fn stiffness_text(case: &Case, r: &gearscope::stiffness::StiffnessReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let p = &case.pair;
    let _ = writeln!(s, "{}", case.title);
    let _ = writeln!(
        s,
        "ε_α = {:.4}  ε_β = {:.4}  ε_γ = {:.4}   slices {} (max change N/2→N {:.3} %, mean {:.4} %)   quadrature {} panels × 8 GL points",
        p.contact_ratio_transverse,
        p.overlap_ratio,
        p.contact_ratio_total(),
        r.slices.slices,
        r.slices.max_change * 100.0,
        r.slices.mean_change * 100.0,
        r.quad_panels
    );
    let _ = writeln!(s, "tooth compliance: {}", r.tooth_compliance);
    let _ = writeln!(s, "{}", r.zero_note);
    let _ = writeln!(s, "stiffness along the transverse line of action, N/µm:");
    let _ = writeln!(s, "{:<28} {:>12} {:>12} {:>12}", "", "min", "mean", "max");
    let k = |v: f64| gearscope::report::sig4(v * 1e-6);
    let row = |name: &str, c: &gearscope::stiffness::StiffnessCurve| {
        format!(
            "{name:<28} {:>12} {:>12} {:>12}\n",
            k(c.min()),
            k(c.mean()),
            k(c.max())
        )
    };
    s += &row("healthy", &r.healthy);
    if let Some(f) = &r.faulty {
        s += &row("faulty", f);
        let _ = writeln!(
            s,
            "{:<28} {:>11.2} %",
            "mean loss from the fault",
            (1.0 - f.mean() / r.healthy.mean()) * 100.0
        );
    }
    let _ = writeln!(
        s,
        "spur pair at full width: single-contact min {}, double-contact max {} N/µm",
        k(r.spur_single_level_n_per_m),
        k(r.spur_double_level_n_per_m)
    );
    let i = &r.iso;
    let _ = writeln!(
        s,
        "ISO 6336-1 method B: c'_th = {:.3}, c' = {:.3}, c_γα = {:.3} N/(mm·µm); c'·b = {}, c_γα·b = {} N/µm; mesh mean / ISO c_γα·b = {:.3}{}",
        i.c_th_single,
        i.c_single,
        i.c_gamma_alpha,
        k(i.single_n_per_m),
        k(i.mesh_n_per_m),
        r.healthy.mean() / i.mesh_n_per_m,
        if i.outside_validity {
            " (shifts outside the regression's validity)"
        } else {
            ""
        }
    );
    for w in &r.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

/// Compliance of each energy term of one healthy tooth pair over its path of
/// contact, for the full face width (m/N), against the pinion rotation since the
/// pair entered mesh.
pub(crate) fn write_terms_csv(
    path: &Path,
    case: &Case,
    r: &gearscope::stiffness::StiffnessReport,
) -> Result<()> {
    let p = &case.pair;
    let b = p.face_width_m;
    let n = 400;
    /// The energy terms at one point of the path.
    #[derive(serde::Serialize)]
    struct Terms {
        pinion_angle_from_entry_deg: Fixed<5>,
        roll_from_t1_mm: Fixed<5>,
        pinion_contact_radius_mm: Fixed<5>,
        gear_contact_radius_mm: Fixed<5>,
        hertz_m_per_n: Sci<6>,
        pinion_bending_m_per_n: Sci<6>,
        pinion_shear_m_per_n: Sci<6>,
        pinion_axial_m_per_n: Sci<6>,
        pinion_fillet_m_per_n: Sci<6>,
        gear_bending_m_per_n: Sci<6>,
        gear_shear_m_per_n: Sci<6>,
        gear_axial_m_per_n: Sci<6>,
        gear_fillet_m_per_n: Sci<6>,
        pinion_fe_m_per_n: Sci<6>,
        gear_fe_m_per_n: Sci<6>,
        pair_stiffness_n_per_m: Sci<6>,
    }
    let rows = (0..=n).map(|i| {
        let s = p.path_of_contact_m() * i as f64 / n as f64 * (1.0 - 1e-12);
        let (h, tp, tg) = r.model.pair_terms(s);
        let xi = p.roll_start_m + s;
        let radii = p.contact_radii(xi);
        let k = r.model.pair_stiffness_per_width(s) * b;
        Terms {
            pinion_angle_from_entry_deg: Fixed((s / p.gears[0].base_radius_m).to_degrees()),
            roll_from_t1_mm: Fixed(xi * 1e3),
            pinion_contact_radius_mm: Fixed(radii[0] * 1e3),
            gear_contact_radius_mm: Fixed(radii[1] * 1e3),
            hertz_m_per_n: Sci(h / b),
            pinion_bending_m_per_n: Sci(tp.bending / b),
            pinion_shear_m_per_n: Sci(tp.shear / b),
            pinion_axial_m_per_n: Sci(tp.axial / b),
            pinion_fillet_m_per_n: Sci(tp.fillet / b),
            gear_bending_m_per_n: Sci(tg.bending / b),
            gear_shear_m_per_n: Sci(tg.shear / b),
            gear_axial_m_per_n: Sci(tg.axial / b),
            gear_fillet_m_per_n: Sci(tg.fillet / b),
            pinion_fe_m_per_n: Sci(tp.body / b),
            gear_fe_m_per_n: Sci(tg.body / b),
            pair_stiffness_n_per_m: Sci(k),
        }
    });
    gearscope::io::write_atomic(path, |w| write_rows(w, rows))?;
    Ok(())
}

/// One condition's columns of the stiffness CSV, laid on the rows' angles.
struct CsvColumns<'a> {
    name: &'static str,
    curve: std::borrow::Cow<'a, gearscope::stiffness::StiffnessCurve>,
    /// How far the pair numbers J advance each time `curve` repeats.
    pair_shift: usize,
}

/// `curve` (its own span) read on the angles of `rows` (a whole number of its
/// spans, same step): repeated, with its pair columns turned so that a column
/// names the same pairs J mod (columns) as the rows' own. Over one pinion
/// revolution the roll `r_b1 θ` advances by `2π r_b1 = z1 p_bt`, so pair J
/// becomes pair J + z1 (the kinematics of `gearscope::stiffness`, module doc:
/// `s = r_b1 θ − J p_bt − lead(z) tan β_b`, with `p_bt = 2π r_b1 / z1`).
/// `None` when the angles do not line up (a step that does not divide the
/// span evenly).
fn repeated_onto(
    curve: &gearscope::stiffness::StiffnessCurve,
    rows: &gearscope::stiffness::StiffnessCurve,
    pinion_teeth: u32,
) -> Option<usize> {
    let (n, m) = (curve.angle_rad.len(), rows.angle_rad.len());
    let (rev, rows_rev) = (curve.revolutions as usize, rows.revolutions as usize);
    let lines_up = n > 0 && rev > 0 && rows_rev.is_multiple_of(rev) && m == n * (rows_rev / rev);
    lines_up.then(|| rev * pinion_teeth as usize)
}

/// The curve's columns all as long as its angles, and the rows a whole number
/// of its spans (so the rows below index within them).
fn check_lengths(c: &CsvColumns, rows: usize) -> Result<()> {
    let curve = &c.curve;
    let n = curve.angle_rad.len();
    let ok = n > 0
        && rows.is_multiple_of(n)
        && curve.total_n_per_m.len() == n
        && curve.contact_length_m.len() == n
        && curve.pair_n_per_m.iter().all(|col| col.len() == n);
    if !ok {
        anyhow::bail!(
            "stiffness CSV: the {} curve's columns differ in length (internal error)",
            c.name
        );
    }
    Ok(())
}

/// The stiffness curves as CSV, one row per angle of the faulty curve (or of
/// the healthy one when there is no fault). A fault on the gear repeats only
/// after the hunting period, `z2 / gcd(z1, z2)` pinion revolutions
/// ([`gearscope::stiffness::hunting_revolutions`]), so the rows then cover
/// that many revolutions (pinion angle counted on, past 360°), and the healthy
/// columns are the healthy curve at the same angles and pairs.
pub(crate) fn write_stiffness_csv(
    path: &Path,
    r: &gearscope::stiffness::StiffnessReport,
) -> Result<()> {
    use std::borrow::Cow;
    let h = &r.healthy;
    let f = r.faulty.as_ref();
    let grid = f.unwrap_or(h);
    let z1 = r.model.pair.gears[0].teeth;
    // Each condition's columns: the total, one per tooth pair, the contact length.
    let healthy = match repeated_onto(h, grid, z1) {
        Some(pair_shift) => CsvColumns {
            name: "healthy",
            curve: Cow::Borrowed(h),
            pair_shift,
        },
        // The step does not divide the faulty span into whole healthy spans:
        // the healthy curve on the faulty curve's own angles.
        None => CsvColumns {
            name: "healthy",
            curve: Cow::Owned(r.model.curve(false, grid.revolutions)),
            pair_shift: 0,
        },
    };
    let curves: Vec<CsvColumns> = std::iter::once(healthy)
        .chain(f.map(|f| CsvColumns {
            name: "faulty",
            curve: Cow::Borrowed(f),
            pair_shift: 0,
        }))
        .collect();
    for c in &curves {
        check_lengths(c, grid.angle_rad.len())?;
    }
    let header =
        std::iter::once("pinion_angle_deg".to_string()).chain(curves.iter().flat_map(|c| {
            let name = c.name;
            std::iter::once(format!("{name}_n_per_m"))
                .chain(
                    (0..c.curve.pair_n_per_m.len()).map(move |j| format!("{name}_pair{j}_n_per_m")),
                )
                .chain(std::iter::once(format!("{name}_contact_length_mm")))
        }));
    let rows =
        grid.angle_rad.iter().enumerate().map(|(i, ang)| {
            let mut row = vec![Fixed::<4>(ang.to_degrees()).to_string()];
            for c in &curves {
                let curve = &c.curve;
                // Row i is sample k of the curve's repeat q (q > 0 only for a
                // healthy curve shorter than the faulty one); in repeat q the
                // pairs are numbered q × shift higher, so column j holds there
                // what the curve's column (j − q × shift) mod (columns) holds.
                let n = curve.angle_rad.len();
                let (q, k) = (i / n, i % n);
                let slots = curve.pair_n_per_m.len();
                row.push(Sci::<6>(curve.total_n_per_m[k]).to_string());
                let turn = (q * c.pair_shift) % slots.max(1);
                row.extend((0..slots).map(|j| {
                    Sci::<6>(curve.pair_n_per_m[(j + slots - turn) % slots][k]).to_string()
                }));
                row.push(Fixed::<5>(curve.contact_length_m[k] * 1e3).to_string());
            }
            row
        });
    gearscope::io::write_atomic(path, |w| write_table(w, header, rows))?;
    Ok(())
}
