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
        (n("/difference/dte/faulty"), n("/response/dte/a/faulty"))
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
