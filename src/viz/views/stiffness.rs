//! Mesh stiffness over time (healthy, faulty, the spur single- and
//! double-contact levels) and, in a tab beside it, the static load share of
//! each tooth pair at the run torque (loaded law).

use anyhow::Result;
use rerun::blueprint::{ContainerLike, TimeSeriesView};

use super::{
    Slot, legible_range, send_series, series_props, series_style, shown_samples, static_times,
    value_axis_px, zoom_window,
};
use crate::viz::Ctx;
use crate::viz::board::Board;
use crate::viz::paths;
use crate::viz::plot::CATEGORICAL;

pub fn view(ctx: &Ctx, b: &mut Board) -> ContainerLike {
    let z = Some(zoom_window(ctx));
    let n1 = "Mesh stiffness [N/µm]";
    let st = &ctx.main().result.stiffness;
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
    b.tabs(children)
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
    if ctx.main().result.loaded.is_some() {
        g += " The tab *Load share* shows which share of the load each tooth pair carries (static, at the run torque): where the broken tooth's pair would take over, its neighbours carry longer.";
    }
    g
}
