//! Issue 26: the model's validity limits checked at run time
//! (`gearscope::validity`): the default cases hold every limit, the paper's
//! 50 000 N·m case exceeds the ones it must, and the outputs say so.

use gearscope::analysis::{RunResult, run};
use gearscope::config::Case;
use gearscope::validity::{self, MAX_DTE_PITCHES, MAX_OUTSIDE_PITCHES};

fn run_preset(name: &str) -> (Case, RunResult) {
    let case = Case::from_preset(name).expect("preset");
    let r = run(&case, &Default::default(), &|_| {}).expect("runs");
    (case, r)
}

/// `seed` (500 N·m): every limit holds in both conditions, and the corner
/// contact the broken tooth causes reaches out, but well inside half a base pitch.
#[test]
fn the_seed_case_is_inside_every_limit() {
    let (case, r) = run_preset("seed");
    for c in [&r.healthy, r.faulty.as_ref().expect("faulty")] {
        assert!(c.validity.is_empty(), "{}: {:?}", c.label, c.validity);
    }
    let st = &r.stiffness;
    let gm = gearscope::analysis::gap_model(&case, st);
    let f = r.faulty.as_ref().expect("faulty");
    let e = validity::corner_contact_extent_m(&gm, &f.response, true) / case.pair.base_pitch_m;
    eprintln!(
        "seed faulty: corner contact {e:.3} base pitches, max DTE {:.4} base pitches",
        f.peaks.max_dte_m / case.pair.base_pitch_m
    );
    // The broken tooth's neighbours carry in corner contact (README: about 2–2.6 mm).
    assert!(e > 0.1 && e < MAX_OUTSIDE_PITCHES, "{e}");
    assert!(gearscope::analysis::headline_table(&case, &r).contains("| valid |"));
}

/// `seed-heavy` (the paper's 50 000 N·m): the faulty condition's contact
/// reaches nearly a base pitch out, its DTE is more than 5 % of one, the
/// contact stress beyond the flanks' static strength; every output that
/// shows its figures says so.
#[test]
fn the_paper_heavy_case_is_outside_and_says_so() {
    let (case, r) = run_preset("seed-heavy");
    let f = r.faulty.as_ref().expect("faulty");
    let whats: Vec<&str> = f.validity.iter().map(|l| l.what).collect();
    eprintln!("{:?}", f.validity);
    for w in [
        "corner contact outside the path",
        "max DTE",
        "ISO 6336-2 nominal contact stress",
    ] {
        assert!(whats.contains(&w), "{w} missing from {whats:?}");
    }
    let dte = f
        .validity
        .iter()
        .find(|l| l.what == "max DTE")
        .expect("dte");
    assert!(dte.value > MAX_DTE_PITCHES && dte.bound == MAX_DTE_PITCHES);
    assert!((dte.value - f.peaks.max_dte_m / case.pair.base_pitch_m).abs() < 1e-12);
    let table = gearscope::analysis::headline_table(&case, &r);
    assert!(
        table.contains("OUTSIDE THE MODEL: corner contact"),
        "{table}"
    );
    let md = gearscope::analysis::markdown_summary(&case, &r);
    assert!(
        md.guide.contains("Outside the model's validity (faulty)"),
        "{}",
        md.guide
    );
}
