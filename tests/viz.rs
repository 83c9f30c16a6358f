//! The recording, inspected through Rerun's in-memory sink: entity paths,
//! archetypes, timelines, row counts and the view properties stored in the
//! blueprint (no golden `.rrd`: ids change each run).
#![cfg(feature = "viz")]

use std::collections::{BTreeMap, BTreeSet};

use gearscope::config::Case;
use gearscope::viz::{self, paths};

#[derive(Default, Debug)]
struct Entity {
    archetypes: BTreeSet<String>,
    components: BTreeSet<String>,
    timelines: BTreeSet<String>,
    temporal_rows: usize,
}

/// Every entity of every store in `msgs`: (is blueprint, path) → what it holds.
fn entities(msgs: Vec<rerun::log::LogMsg>) -> BTreeMap<(bool, String), Entity> {
    let mut ents: BTreeMap<(bool, String), Entity> = BTreeMap::new();
    for msg in msgs {
        if let rerun::log::LogMsg::ArrowMsg(id, m) = msg {
            let blueprint = id.kind() == rerun::StoreKind::Blueprint;
            let c = rerun::log::Chunk::from_arrow_msg(&m).unwrap();
            let e = ents
                .entry((blueprint, c.entity_path().to_string()))
                .or_default();
            for d in c.component_descriptors() {
                if let Some(a) = d.archetype {
                    e.archetypes.insert(a.short_name().to_string());
                }
                e.components.insert(d.component.to_string());
            }
            for t in c.timelines().keys() {
                e.timelines.insert(t.to_string());
            }
            if !c.is_static() {
                e.temporal_rows += c.num_rows();
            }
        }
    }
    ents
}

fn seed() -> (Case, viz::Prepared) {
    let mut case = Case::from_preset("seed").unwrap();
    case.model.mesh_flank_points = 8;
    let p = viz::prepare(&case, &|_| {}).unwrap();
    (case, p)
}

#[test]
fn recording_holds_the_dashboard() {
    let (case, p) = seed();
    let ctx = viz::single(&case, &p, viz::Look::new(viz::Layout::Teach));
    let (rec, storage) = rerun::RecordingStreamBuilder::new("gearscope-test")
        .memory()
        .unwrap();
    viz::log_all(&rec, &ctx).unwrap();
    rec.flush_blocking().unwrap();
    let ents = entities(storage.take());
    let has = |path: &str, arch: &str| {
        let e = ents
            .get(&(false, format!("/{}", path.trim_start_matches('/'))))
            .unwrap_or_else(|| panic!("{path} missing; have {:?}", ents.keys()));
        assert!(
            e.archetypes.contains(arch),
            "{path}: {:?} lacks {arch}",
            e.archetypes
        );
        e
    };
    for (path, arch) in paths::required() {
        has(&path, arch);
    }
    // 3D: meshes static, rotations on `time`, one frame per 1/16 mesh cycle over 6 revolutions.
    let frames = 6 * 19 * 16;
    for path in [paths::PINION, paths::GEAR] {
        let e = has(path, "Transform3D");
        assert!(e.timelines.contains("time"));
        assert_eq!(e.temporal_rows, frames, "{path}");
    }
    assert_eq!(has(paths::CONTACT_3D, "LineStrips3D").temporal_rows, frames);
    assert_eq!(
        has(paths::PLANE_CONTACT, "LineStrips2D").temporal_rows,
        frames
    );
    // Series: six revolutions at the solver rate.
    let samples = 6 * 19 * p.result.healthy.response.steps_per_mesh as usize;
    for group in [
        paths::STIFFNESS,
        paths::DTE,
        paths::VELOCITY,
        paths::ACCELERATION,
    ] {
        for label in ["healthy", "faulty"] {
            let path = paths::join(group, label);
            assert_eq!(has(&path, "Scalars").temporal_rows, samples, "{path}");
            has(&path, "SeriesLines");
        }
    }
    // The whole record, decimated: every recorded revolution, at most two
    // points per bin.
    let whole = has(&format!("{}/dte/faulty", paths::WHOLE), "Scalars");
    assert!(
        whole.temporal_rows <= 6000 && whole.temporal_rows > 1000,
        "{}",
        whole.temporal_rows
    );
    // Its style stores min–max aggregation, so the viewer keeps every
    // impulse's peak where a pixel covers several points (not a viewer default
    // that may average them away).
    let style = has(&format!("{}/dte/faulty", paths::WHOLE), "SeriesLines");
    assert!(
        style
            .components
            .iter()
            .any(|c| c.contains("aggregation_policy")),
        "{:?}",
        style.components
    );
    // The difference is on the healthy run's grid over the shown revolutions.
    let diff = format!("{}/dte/faulty_minus_healthy", paths::DIFFERENCE);
    assert_eq!(has(&diff, "Scalars").temporal_rows, samples);
    // The spectrogram's cursor moves on `time`, one position per window.
    let sg = &p.result.views.as_ref().unwrap().spectrogram;
    let cursor = has(&paths::join(paths::SPECTROGRAM, "cursor"), "LineStrips2D");
    assert_eq!(cursor.temporal_rows, sg.time_s.len());
    assert!(cursor.timelines.contains("time"));
}

/// The view properties reach the blueprint store, each at
/// `view/<uuid>/<archetype>` of a view of the stored layout: the 3D cameras,
/// the time views' zoom window, the value ranges shared by side-by-side
/// views, the 2D plots' bounds.
#[test]
fn view_properties_are_stored_in_the_blueprint() {
    let (case, p) = seed();
    let ctx = viz::single(&case, &p, viz::Look::new(viz::Layout::Diagnose));
    let (rec, storage) = rerun::RecordingStreamBuilder::new(viz::board::APP)
        .memory()
        .unwrap();
    let names = viz::send_blueprint(&rec, &ctx).unwrap();
    rec.flush_blocking().unwrap();
    let msgs = storage.take();
    assert!(
        msgs.iter().any(
            |m| matches!(m, rerun::log::LogMsg::BlueprintActivationCommand(c) if c.make_active)
        ),
        "no activation command"
    );
    let ents = entities(msgs);
    let views: BTreeSet<String> = ents
        .keys()
        .filter(|(bp, p)| *bp && p.matches('/').count() == 2 && p.starts_with("/view/"))
        .map(|(_, p)| p.clone())
        .collect();
    let with = |arch: &str| -> Vec<String> {
        ents.iter()
            .filter(|((bp, p), e)| {
                *bp && p.ends_with(&format!("/{arch}")) && !e.components.is_empty()
            })
            .map(|((_, p), _)| p.rsplit_once('/').unwrap().0.to_string())
            .collect()
    };
    // Two 3D views (the pair and the mesh zone), each with a camera of its own.
    let eyes = with("EyeControls3D");
    assert_eq!(eyes.len(), 2, "{eyes:?}");
    for v in &eyes {
        assert!(views.contains(v), "camera of an unknown view {v}");
        let e = &ents[&(true, format!("{v}/EyeControls3D"))];
        for c in ["position", "look_target", "eye_up"] {
            assert!(
                e.components.iter().any(|x| x.ends_with(c)),
                "{v}: {:?} lacks {c}",
                e.components
            );
        }
    }
    for arch in ["Background", "LineGrid3D"] {
        assert_eq!(with(arch).len(), 2, "{arch}");
    }
    // Every time view opens on the zoom window or carries a value range;
    // the side-by-side views carry both.
    let time_axes = with("TimeAxis");
    let scalar_axes = with("ScalarAxis");
    assert!(time_axes.len() >= 10, "{time_axes:?}");
    assert!(scalar_axes.len() >= 6, "{scalar_axes:?}");
    assert!(with("PlotLegend").len() >= time_axes.len());
    // Every 2D plot (plane of action, spectra, spectrogram) has its bounds.
    let bounds = with("VisualBounds2D");
    assert!(bounds.len() >= 12, "{bounds:?}");
    for v in bounds.iter().chain(&time_axes).chain(&scalar_axes) {
        assert!(views.contains(v), "property of an unknown view {v}");
    }
    for want in [
        "Gears",
        "Mesh zone",
        "Plane of action",
        "Spectrogram",
        "Acceleration spectrum",
        "Order spectrum",
        "Envelope spectrum",
        "Cepstrum",
        "whole record",
        "difference faulty − healthy",
    ] {
        assert!(
            names.iter().any(|n| n.contains(want)),
            "no view named like {want}: {names:?}"
        );
    }
}

/// The shared list of required entities (`scripts/required-entities.txt`,
/// read by the CI's recording check) is exactly `viz::paths::required()`.
#[test]
fn the_scripts_required_entities_match_the_code() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/required-entities.txt"
    ))
    .unwrap();
    let file: Vec<(String, String)> = text
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (p, a) = l.split_once(' ').unwrap();
            (p.to_string(), a.trim().to_string())
        })
        .collect();
    let code: Vec<(String, String)> = paths::required()
        .into_iter()
        .map(|(p, a)| (format!("/{p}"), a.to_string()))
        .collect();
    assert_eq!(
        file, code,
        "regenerate scripts/required-entities.txt from viz::paths::required()"
    );
}

/// A run without a fault records and lays out too: no faulty traces, no
/// difference view, the zoom named after the largest acceleration.
#[test]
fn a_run_without_a_fault_records_its_healthy_dashboard() {
    let mut case = Case::from_preset("seed").unwrap();
    case.model.mesh_flank_points = 8;
    case.faults.clear();
    let p = viz::prepare(&case, &|_| {}).unwrap();
    assert!(p.result.faulty.is_none());
    let ctx = viz::single(&case, &p, viz::Look::new(viz::Layout::Teach));
    let (rec, storage) = rerun::RecordingStreamBuilder::new(viz::board::APP)
        .memory()
        .unwrap();
    let names = viz::send_blueprint(&rec, &ctx).unwrap();
    viz::log_all(&rec, &ctx).unwrap();
    rec.flush_blocking().unwrap();
    let ents = entities(storage.take());
    assert!(ents.contains_key(&(false, format!("/{}", paths::join(paths::DTE, "healthy")))));
    assert!(
        !ents
            .keys()
            .any(|(bp, p)| !bp && (p.contains("faulty") || p.starts_with("/difference")))
    );
    assert!(
        !names
            .iter()
            .any(|n| n.contains("difference") || n.contains("fault impulse")),
        "{names:?}"
    );
}

/// B − A is sent only where both records have samples: a B recorded for
/// fewer revolutions than A shows gives a shorter difference, not a tail of
/// NaN (and the same length gives the full one).
#[test]
fn a_shorter_b_gives_its_difference_only_where_both_records_have_samples() {
    let (case, pa) = seed();
    let mut short = case.clone();
    short.dynamics.record_revolutions = Some(3);
    let pb = viz::prepare(&short, &|_| {}).unwrap();
    let rows = |b: &viz::Prepared, b_case: &Case| {
        fn run<'a>(
            case: &'a Case,
            p: &'a viz::Prepared,
            key: &'static str,
            name: &str,
        ) -> viz::Run<'a> {
            viz::Run {
                case,
                result: &p.result,
                key,
                name: name.to_string(),
                report: p.report.clone(),
            }
        }
        let runs = vec![run(&case, &pa, "a", "A"), run(b_case, b, "b", "B")];
        let look = viz::Look::new(viz::Layout::Teach);
        let ctx = viz::Ctx::new(runs, look, [&pa.pinion, &pa.gear]);
        let (rec, storage) = rerun::RecordingStreamBuilder::new(viz::board::APP)
            .memory()
            .unwrap();
        viz::log_all(&rec, &ctx).unwrap();
        rec.flush_blocking().unwrap();
        let ents = entities(storage.take());
        let n = |p: &str| ents.get(&(false, p.to_string())).map(|e| e.temporal_rows);
        (n("/difference/dte/b/faulty"), n("/response/dte/a/faulty"))
    };
    let (same, a) = rows(&pa, &case);
    assert_eq!(same, a, "the same record: B − A at every shown sample of A");
    let (shorter, a) = rows(&pb, &short);
    let (shorter, a) = (shorter.unwrap(), a.unwrap());
    assert!(shorter > 0 && shorter < a, "{shorter} of {a}");
}

/// The zoom window opens a fifth of a revolution before the fault impulse,
/// so the impulse of each revolution in it lies left of the legend in the
/// top-right quarter (opened half a revolution before, the legend hid the
/// second impulse's top: 165 µm drawn as 119 µm).
#[test]
fn the_zoom_window_keeps_both_impulses_left_of_the_legend_corner() {
    let (case, p) = seed();
    let ctx = viz::single(&case, &p, viz::Look::new(viz::Layout::Teach));
    let (a, b) = viz::zoom_window(&ctx);
    let r = &p.result.faulty.as_ref().unwrap().response;
    let mid = 0.5 * (a + b);
    for (lo, hi) in [(a, mid), (mid, b)] {
        let (t_peak, _) = r
            .time_s
            .iter()
            .zip(&r.dte_m)
            .filter(|(t, _)| (lo..hi).contains(*t))
            .fold((f64::NAN, f64::NEG_INFINITY), |m, (t, d)| {
                if *d > m.1 { (*t, *d) } else { m }
            });
        let at = (t_peak - a) / (b - a);
        assert!(at > 0.02 && at < 0.7, "impulse at {at:.3} of the window");
    }
}

/// What the 2D views of a recording draw as text, read back from the logged
/// geometry: each view's stored bounds, and every shown label (static,
/// `show_labels` on) under its origin.
struct Drawn {
    /// (view name, origin, bounds `[x0, y0, x1, y1]`).
    views: Vec<(String, String, [f64; 4])>,
    /// (entity path, anchor, text).
    labels: Vec<(String, [f32; 2], String)>,
    /// View names of the time-series views that store a value range.
    ranged: BTreeSet<String>,
    /// Names of every time-series view.
    series: BTreeSet<String>,
}

fn drawn(ctx: &viz::Ctx) -> Drawn {
    drawn_by(|rec| {
        viz::send_blueprint(rec, ctx).unwrap();
        viz::log_all(rec, ctx).unwrap();
    })
}

/// [`Drawn`] of what `fill` sends (blueprint and entities).
fn drawn_by(fill: impl FnOnce(&rerun::RecordingStream)) -> Drawn {
    use rerun::external::re_sdk_types::blueprint::components::{ViewOrigin, VisualBounds2D};
    let (rec, storage) = rerun::RecordingStreamBuilder::new(viz::board::APP)
        .memory()
        .unwrap();
    fill(&rec);
    rec.flush_blocking().unwrap();
    let mut origin: BTreeMap<String, String> = BTreeMap::new();
    let mut name: BTreeMap<String, String> = BTreeMap::new();
    let mut class: BTreeMap<String, String> = BTreeMap::new();
    let mut bounds: BTreeMap<String, [f64; 4]> = BTreeMap::new();
    let mut ranged_uuid: BTreeSet<String> = BTreeSet::new();
    let mut labels = Vec::new();
    for msg in storage.take() {
        let rerun::log::LogMsg::ArrowMsg(id, m) = msg else {
            continue;
        };
        let c = rerun::log::Chunk::from_arrow_msg(&m).unwrap();
        let path = c.entity_path().to_string();
        let find = |suffix: &str| {
            c.component_descriptors()
                .find(|d| d.component.as_str().ends_with(suffix))
                .map(|d| d.component)
        };
        if id.kind() == rerun::StoreKind::Blueprint {
            let parts: Vec<&str> = path.trim_start_matches('/').split('/').collect();
            if parts.first() != Some(&"view") {
                continue;
            }
            let uuid = parts.get(1).copied().unwrap_or("").to_string();
            if parts.len() == 2 {
                if let Some(k) = find("space_origin") {
                    let o = c.component_batch::<ViewOrigin>(k, 0).unwrap().unwrap();
                    origin.insert(uuid.clone(), o[0].0.to_string());
                }
                if let Some(k) = find("display_name") {
                    let n = c
                        .component_batch::<rerun::components::Name>(k, 0)
                        .unwrap()
                        .unwrap();
                    name.insert(uuid.clone(), n[0].as_str().to_string());
                }
                if let Some(k) = find("class_identifier") {
                    let n = c
                        .component_batch::<rerun::blueprint::components::ViewClass>(k, 0)
                        .unwrap()
                        .unwrap();
                    class.insert(uuid.clone(), n[0].as_str().to_string());
                }
            } else if parts.get(2) == Some(&"VisualBounds2D") {
                if let Some(k) = find("range") {
                    let b = c.component_batch::<VisualBounds2D>(k, 0).unwrap().unwrap();
                    let r = &b[0].0;
                    bounds.insert(
                        uuid,
                        [
                            r.x_range.0[0],
                            r.y_range.0[0],
                            r.x_range.0[1],
                            r.y_range.0[1],
                        ],
                    );
                }
            } else if parts.get(2) == Some(&"ScalarAxis") && find("range").is_some() {
                ranged_uuid.insert(uuid);
            }
            continue;
        }
        if !c.is_static() {
            continue;
        }
        let (Some(pk), Some(lk)) = (find("Points2D:positions"), find("Points2D:labels")) else {
            continue;
        };
        let shown = find("Points2D:show_labels").is_some_and(|k| {
            c.component_batch::<rerun::components::ShowLabels>(k, 0)
                .and_then(|r| r.ok())
                .is_some_and(|v| v.first().is_some_and(|s| s.0.0))
        });
        if !shown {
            continue;
        }
        let pos = c
            .component_batch::<rerun::components::Position2D>(pk, 0)
            .unwrap()
            .unwrap();
        let text = c
            .component_batch::<rerun::components::Text>(lk, 0)
            .unwrap()
            .unwrap();
        for (p, t) in pos.iter().zip(&text) {
            labels.push((path.clone(), [p.x(), p.y()], t.as_str().to_string()));
        }
    }
    let views = bounds
        .iter()
        .filter_map(|(u, b)| {
            Some((
                name.get(u).cloned().unwrap_or_default(),
                origin.get(u)?.clone(),
                *b,
            ))
        })
        .collect();
    let series = class
        .iter()
        .filter(|(_, c)| c.contains("TimeSeries"))
        .filter_map(|(u, _)| name.get(u).cloned())
        .collect();
    let ranged = ranged_uuid
        .iter()
        .filter_map(|u| name.get(u).cloned())
        .collect();
    Drawn {
        views,
        labels,
        ranged,
        series,
    }
}

/// Every label of every 2D view (spectra, sideband close-ups, spectrogram
/// and its colour scale, plane of action and its legend), from the logged
/// geometry, in each layout and in a comparison: inside its view's stored
/// bounds (so at the layout's size no axis title or tick label is cut off)
/// and clear of every other label of the view. Every time-series view
/// stores its value range (chosen for three labelled ticks; the choice is
/// tested in `viz::views`).
#[test]
fn every_label_lies_inside_its_view_and_clear_of_the_others() {
    let (case, p) = seed();
    let mut crack = Case::from_preset("seed-crack").unwrap();
    crack.model.mesh_flank_points = 8;
    let pc = viz::prepare(&crack, &|_| {}).unwrap();
    fn run<'a>(case: &'a Case, p: &'a viz::Prepared, key: &'static str) -> viz::Run<'a> {
        viz::Run {
            case,
            result: &p.result,
            key,
            name: key.to_string(),
            report: p.report.clone(),
        }
    }
    let contexts = [
        viz::single(&case, &p, viz::Look::new(viz::Layout::Teach)),
        viz::single(&case, &p, viz::Look::new(viz::Layout::Diagnose)),
        viz::Ctx::new(
            vec![run(&case, &p, "a"), run(&crack, &pc, "b")],
            viz::Look::new(viz::Layout::Diagnose),
            [&p.pinion, &p.gear],
        ),
        viz::Ctx::new(
            vec![run(&case, &p, "a"), run(&crack, &pc, "b")],
            viz::Look::new(viz::Layout::Compare),
            [&p.pinion, &p.gear],
        ),
        // Three runs: the family's legends and tables.
        viz::Ctx::new(
            vec![
                run(&case, &p, "a"),
                run(&crack, &pc, "b"),
                run(&case, &p, "c"),
            ],
            viz::Look::new(viz::Layout::Compare),
            [&p.pinion, &p.gear],
        ),
    ];
    for ctx in &contexts {
        let d = drawn(ctx);
        if ctx.look.layout == viz::Layout::Compare {
            // Every spectrum one view with every condition overlaid (the
            // acceleration and order spectra, envelope, cepstrum, DTE
            // spectrum, the two sideband close-ups), the level difference,
            // the plane of action and the spectrogram.
            let overlays = d
                .views
                .iter()
                .filter(|(v, _, _)| v.contains("every condition"))
                .count();
            assert_eq!(
                overlays,
                7,
                "{:?}",
                d.views.iter().map(|v| &v.0).collect::<Vec<_>>()
            );
            assert!(d.views.len() >= 10, "{} 2D views", d.views.len());
        } else {
            assert!(d.views.len() >= 12, "{} 2D views", d.views.len());
        }
        labels_inside_and_apart(&d);
        assert!(d.series.len() >= 10, "{:?}", d.series);
        for s in &d.series {
            assert!(
                d.ranged.contains(s),
                "time-series view {s:?} stores no value range"
            );
        }
    }
}

/// The measured-signal dashboard (a measurement, its baseline and a third
/// trace side by side): the same check on its spectra, envelope spectra and
/// cepstra.
#[test]
fn the_measured_dashboard_keeps_its_labels_inside_and_apart() {
    use gearscope::measured::{self, SpeedMode};
    use std::f64::consts::PI;
    let (fs, fr, z) = (20_000.0, 3785.0 / 60.0, 19usize);
    let x: Vec<f64> = (0..(60.0 / fr * fs) as usize)
        .map(|i| {
            let th = 2.0 * PI * fr * i as f64 / fs;
            (1.0 + 0.2 * th.cos()) * (z as f64 * th).cos() + 0.3 * (2.0 * z as f64 * th).cos()
        })
        .collect();
    let opts = measured::Options {
        teeth: z,
        rpm: 3785.0,
        stages: vec!["19:47".parse().unwrap()],
        window: gearscope::signal::Window::Hann,
        speed: SpeedMode::Nominal,
    };
    let m = measured::analyze(&x, fs, &opts).unwrap();
    let traces: Vec<viz::MeasuredTrace> = ["baseline", "measured", "model"]
        .iter()
        .map(|k| viz::MeasuredTrace {
            key: k.to_string(),
            label: format!("{k}.csv (accel)"),
            unit: "signal units".into(),
            raw: &x,
            raw_rate_hz: fs,
            m: &m,
        })
        .collect();
    // Every layout lays its plots out for its own panels.
    for layout in [
        viz::MeasuredLayout::Dashboard,
        viz::MeasuredLayout::Spectra,
        viz::MeasuredLayout::Trend,
    ] {
        let d = drawn_by(|rec| viz::send_measured(rec, &traces, z, None, layout).unwrap());
        assert!(
            d.views.len() >= 12,
            "{layout:?}: {} 2D views",
            d.views.len()
        );
        labels_inside_and_apart(&d);
    }
    // Asking for a view that is not there is refused.
    let (rec, _s) = rerun::RecordingStreamBuilder::new(viz::board::APP)
        .memory()
        .unwrap();
    assert!(
        viz::send_measured(&rec, &traces, z, Some("no such view"), Default::default()).is_err()
    );
}

/// Every shown label of each 2D view of `d` inside the view's bounds and
/// clear of the view's other labels.
fn labels_inside_and_apart(d: &Drawn) {
    {
        for (view, origin, b) in &d.views {
            let mine: Vec<&(String, [f32; 2], String)> = d
                .labels
                .iter()
                .filter(|(path, _, _)| path == origin || path.starts_with(&format!("{origin}/")))
                .collect();
            assert!(mine.len() >= 6, "{view}: {} labels", mine.len());
            let boxes: Vec<[f64; 4]> = mine
                .iter()
                .map(|(_, at, t)| viz::plot::label_box(*at, t))
                .collect();
            for (i, bx) in boxes.iter().enumerate() {
                let (path, _, text) = mine[i];
                assert!(
                    bx[0] >= b[0] - 0.5
                        && bx[1] >= b[1] - 0.5
                        && bx[2] <= b[2] + 0.5
                        && bx[3] <= b[3] + 0.5,
                    "{view}: {text:?} ({path}) at {bx:?} is outside the bounds {b:?}"
                );
                for (j, other) in boxes.iter().enumerate().skip(i + 1) {
                    assert!(
                        !viz::plot::overlap(bx, other),
                        "{view}: {text:?} ({path}) covers {:?} ({})",
                        mine[j].2,
                        mine[j].0
                    );
                }
            }
        }
    }
}
