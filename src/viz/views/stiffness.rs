//! Mesh stiffness over time (healthy, faulty, the spur single- and
//! double-contact levels) and, in tabs beside it, the static load share of
//! each tooth pair at the run torque (loaded law) and the finite-element
//! picture of the loaded tooth, healthy and faulty ([`crate::fe::picture`]).

use anyhow::Result;
use rerun::blueprint::{ContainerLike, Spatial2DView, TimeSeriesView};

use super::{
    Slot, legible_range, send_series, series_props, series_style, shown_samples, static_times,
    value_axis_px, zoom_window,
};
use crate::viz::Ctx;
use crate::viz::board::{Board, prop};
use crate::viz::paths;
use crate::viz::plot::CATEGORICAL;

pub fn view(ctx: &Ctx, b: &mut Board) -> ContainerLike {
    let z = Some(zoom_window(ctx));
    let st = &ctx.main().result.stiffness;
    let n1 = title(st);
    let n1 = n1.as_str();
    let mut shown = shown_stiffness(ctx);
    shown.push(vec![
        st.spur_single_level_n_per_m * 1e-6,
        st.spur_double_level_n_per_m * 1e-6,
    ]);
    // The legend: every trace and the two reference levels.
    let legend = shown.len() + 1;
    let range = legible_range(
        shown.iter().map(|v| v.as_slice()),
        value_axis_px(ctx, Slot::Stiffness),
        legend,
    );
    let n2 = "Load share of each tooth pair (static, run torque) [-]";
    let children = vec![
        b.view(
            n1,
            TimeSeriesView::new(n1).with_origin(format!("/{}", paths::STIFFNESS)),
            series_props(z, Some(range)),
        ),
        b.view(
            n2,
            TimeSeriesView::new(n2).with_origin(format!("/{}", paths::LOAD_SHARE)),
            series_props(z, Some((-0.05, 1.05))),
        ),
    ];
    let mut children = children;
    if let Some(p) = teeth(ctx) {
        let n3 = teeth_title(p);
        // The picture and its labels below it, in image pixels.
        let bounds = rerun::external::re_sdk_types::blueprint::archetypes::VisualBounds2D::new(
            rerun::datatypes::Range2D {
                x_range: rerun::datatypes::Range1D([-8.0, p.width_px as f64 + SCALE_PX]),
                y_range: rerun::datatypes::Range1D([
                    -crate::viz::plot::LABEL_H - 8.0,
                    p.height_px as f64 + 56.0,
                ]),
            },
        );
        children.push(b.view(
            &n3,
            Spatial2DView::new(n3.clone()).with_origin(format!("/{}", paths::FE_TEETH)),
            vec![prop(&bounds)],
        ));
    }
    b.tabs(children)
}

/// Room right of the picture for its colour scale and the scale's labels, px.
const SCALE_PX: f64 = 110.0;

fn teeth<'a>(ctx: &'a Ctx) -> Option<&'a crate::fe::picture::TeethPicture> {
    ctx.main().result.views.as_ref()?.teeth.as_ref()
}

/// The picture's title: what is drawn, the magnification, the colour scale.
fn teeth_title(p: &crate::fe::picture::TeethPicture) -> String {
    format!(
        "Tooth under load (FE): displacement ×{}, colour strain energy density, {:.0} decades below {:.3} MJ/m³",
        p.magnification,
        crate::fe::picture::DECADES,
        p.max_energy_density_j_m3 * 1e-6
    )
}

/// The view's title, naming where the tooth compliance comes from.
pub fn title(st: &crate::stiffness::StiffnessReport) -> String {
    let method = match st.model.compliance_method() {
        crate::config::ToothCompliance::Fe => "FE teeth",
        crate::config::ToothCompliance::Pe => "PE beam teeth",
    };
    format!("Mesh stiffness ({method}) [N/µm]")
}

/// The shown stiffness of every trace, N/µm (the unit every view and the guide use).
fn shown_stiffness(ctx: &Ctx) -> Vec<Vec<f64>> {
    ctx.traces
        .iter()
        .map(|tr| {
            let r = &tr.cond.response;
            let n = shown_samples(ctx, tr.run, r);
            r.stiffness_n_per_m[..n].iter().map(|k| k * 1e-6).collect()
        })
        .collect()
}

pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    for (tr, k) in ctx.traces.iter().zip(shown_stiffness(ctx)) {
        let r = &tr.cond.response;
        let path = paths::join(paths::STIFFNESS, &tr.key);
        series_style(rec, &path, &tr.name, tr.color, 1.5)?;
        send_series(rec, &path, &r.time_s[..k.len()], k.into_iter())?;
    }
    let run = ctx.main();
    let result = run.result;
    // The static load share of each tooth pair over the shown revolutions.
    if let Some(l) = &result.loaded {
        let st = l.faulty.as_ref().unwrap_or(&l.healthy);
        let t = static_times(st, run.case.operating.pinion_speed_rad_s);
        let n = st.angle_rad.len();
        for (j, col) in st.pair_load_n.iter().enumerate() {
            let path = paths::join(paths::LOAD_SHARE, &format!("pair{j}"));
            series_style(
                rec,
                &path,
                &format!("pairs J = {j} mod {}", st.pair_load_n.len()),
                CATEGORICAL[j % CATEGORICAL.len()],
                1.5,
            )?;
            send_series(
                rec,
                &path,
                &t,
                (0..t.len()).map(|i| col[i % n] / st.force_n),
            )?;
        }
    }
    if let Some(p) = teeth(ctx) {
        rec.log_static(
            paths::join(paths::FE_TEETH, "image"),
            &rerun::Image::from_rgba32(p.rgba.clone(), [p.width_px as u32, p.height_px as u32]),
        )?;
        let h = p.height_px as f64;
        let y = (h + 8.0 + 0.5 * crate::viz::plot::LABEL_H) as f32;
        let (mut at, mut text): (Vec<[f32; 2]>, Vec<String>) = p
            .panels
            .iter()
            .map(|(name, x)| ([*x as f32, y], name.clone()))
            .unzip();
        // The colour scale: the picture's ramp, one decade per third, top the largest.
        let steps = 64;
        let x0 = p.width_px as f64 + 12.0;
        let bar = 12.0;
        let ramp: Vec<u8> = (0..steps)
            .flat_map(|i| {
                let c = crate::fe::picture::ramp(1.0 - (i as f64 + 0.5) / steps as f64);
                [c[0], c[1], c[2], 255]
            })
            .collect();
        let path = paths::join(paths::FE_TEETH, "scale");
        rec.log_static(
            path.as_str(),
            &rerun::Transform3D::from_translation_scale(
                [x0 as f32, 0.0, 0.0],
                rerun::Scale3D::from([bar as f32, (h / steps as f64) as f32, 1.0]),
            ),
        )?;
        rec.log_static(
            path.as_str(),
            &rerun::Image::from_rgba32(ramp, [1, steps as u32]),
        )?;
        let decades = crate::fe::picture::DECADES as usize;
        for k in 0..=decades {
            let v = p.max_energy_density_j_m3 * 1e-6 * 10f64.powi(-(k as i32));
            // Three significant digits.
            let decimals = (2.0 - v.log10().floor()).clamp(0.0, 6.0) as usize;
            let t = format!("{v:.decimals$}");
            let yk = (h * k as f64 / decades as f64).clamp(
                0.5 * crate::viz::plot::LABEL_H,
                h - 0.5 * crate::viz::plot::LABEL_H,
            );
            at.push([
                (x0 + bar + 4.0 + 0.5 * crate::viz::plot::label_width(&t)) as f32,
                yk as f32,
            ]);
            text.push(t);
        }
        at.push([
            (x0 + 0.5 * bar + 0.5 * crate::viz::plot::label_width("MJ/m³")) as f32,
            (-0.5 * crate::viz::plot::LABEL_H - 2.0) as f32,
        ]);
        text.push("MJ/m³".into());
        crate::viz::plot::labels(
            rec,
            paths::join(paths::FE_TEETH, "labels"),
            at,
            text,
            [220, 220, 220],
        )?;
    }
    // Single- and double-contact levels of the spur pair, as two flat lines.
    let r = &result.healthy.response;
    if let Some(&t_end) = r.time_s.get(shown_samples(ctx, 0, r).saturating_sub(1)) {
        for (name, v) in [
            (
                "single_contact_level",
                result.stiffness.spur_single_level_n_per_m,
            ),
            (
                "double_contact_level",
                result.stiffness.spur_double_level_n_per_m,
            ),
        ] {
            let path = paths::join(paths::STIFFNESS, name);
            series_style(rec, &path, &name.replace('_', " "), [130, 130, 130], 1.0)?;
            send_series(rec, &path, &[0.0, t_end], [v * 1e-6, v * 1e-6].into_iter())?;
        }
    }
    Ok(())
}

/// The guide's paragraph.
pub fn guide(ctx: &Ctx) -> String {
    let st = &ctx.main().result.stiffness;
    let mut g = format!(
        "**Stiffness**: the mesh stiffness follows the number of tooth pairs in contact, once per mesh period (healthy mean {:.0} N/µm). {} The grey lines are the spur pair's single- and double-contact levels for reference.",
        st.healthy.mean() * 1e-6,
        if ctx.main().result.faulty.is_some() {
            "Once per pinion revolution the faulty curve drops where the broken tooth should carry."
        } else {
            "This run has no fault."
        }
    );
    g += &format!(" Tooth compliance: {}.", st.tooth_compliance);
    if let Some(p) = teeth(ctx) {
        g += &format!(
            " The tab *Tooth under load (FE)* shows the finite-element mesh of the tooth under the run's load at mid path ({:.0} N per mm of face width, the displacements drawn {} times their size), coloured by the strain energy density: the tooth stores its deflection in the fillets and under the load; a root crack opens and concentrates it at its tip, which is why it costs stiffness.",
            p.force_per_width_n_per_m * 1e-3,
            p.magnification
        );
    }
    if ctx.main().result.loaded.is_some() {
        g += " The tab *Load share* shows which share of the load each tooth pair carries (static, at the run torque): where the broken tooth's pair would take over, its neighbours carry longer.";
    }
    g
}
