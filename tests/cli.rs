//! Command-line behaviour: bad input gives one line and exit code 2, failed
//! runs leave no file, the consistency report finds the paper's inconsistencies.

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use std::process::Output;

fn gearscope() -> Command {
    Command::cargo_bin("gearscope").expect("binary built")
}

/// The output of `gearscope` run with these arguments, each anything
/// `Command::arg` takes (`&str`, a path, a `String`).
/// After a `;`, a list of further arguments (`Command::args`).
macro_rules! gs {
    ($($arg:expr),* $(,)?) => {
        gs!($($arg),*; std::iter::empty::<&str>())
    };
    ($($arg:expr),*; $rest:expr) => {{
        let mut cmd = gearscope();
        $(cmd.arg($arg);)*
        cmd.args($rest);
        cmd.output().expect("gearscope runs")
    }};
}

/// `gs!` that also asserts the command succeeded.
macro_rules! gs_ok {
    ($($args:tt)*) => {{
        let o = gs!($($args)*);
        assert_success(&o);
        o
    }};
}

/// `dir/name`, written with `contents`.
fn written(dir: &Path, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

/// The command ended with exit code `code`; its stderr otherwise.
fn assert_exit(o: &Output, code: i32) {
    assert_eq!(
        o.status.code(),
        Some(code),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The command succeeded (exit code 0); its stderr otherwise.
fn assert_success(o: &Output) {
    assert_exit(o, 0);
}

/// The command was refused (exit code 2); its stderr otherwise.
fn assert_refused(o: &Output) {
    assert_exit(o, 2);
}

/// Exit code 2 and one line on stderr that contains `expect`.
fn assert_one_line_refusal(o: &Output, expect: &str) {
    assert_one_line_refusal_of("", o, expect);
}

/// As `assert_one_line_refusal`, each failure message led by `case` (which
/// input was refused).
fn assert_one_line_refusal_of(case: &str, o: &Output, expect: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{case}{err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{case}not one line: {err}"
    );
    assert!(err.contains(expect), "{case}`{expect}` not in `{err}`");
}

fn seed_with(edit: impl Fn(String) -> String) -> String {
    edit(gearscope::presets::get("seed").expect("seed").to_string())
}

/// (what, config text, expected fragment of the one-line error)
fn bad_inputs() -> Vec<(&'static str, String, &'static str)> {
    vec![
        ("malformed TOML", "[pair\nfoo".into(), "config:"),
        (
            "unknown key",
            seed_with(|t| t.replace("[pair]", "[pair]\ncolour = 3")),
            "unknown field `colour`",
        ),
        (
            "wrong type",
            seed_with(|t| t.replace("pinion_teeth = 19", "pinion_teeth = \"19\"")),
            "config:",
        ),
        (
            "missing key",
            seed_with(|t| t.replace("face_width_mm = 16.0", "")),
            "face_width_mm",
        ),
        (
            "NaN",
            seed_with(|t| t.replace("face_width_mm = 16.0", "face_width_mm = nan")),
            "pair.face_width_mm",
        ),
        (
            "infinite",
            seed_with(|t| t.replace("speed_rpm = 3785.0", "speed_rpm = inf")),
            "operating.speed_rpm",
        ),
        (
            "negative size",
            seed_with(|t| t.replace("normal_module_mm = 3.175", "normal_module_mm = -3.175")),
            "pair.normal_module_mm",
        ),
        (
            "zero face width",
            seed_with(|t| t.replace("face_width_mm = 16.0", "face_width_mm = 0.0")),
            "must be > 0",
        ),
        (
            "too few teeth",
            seed_with(|t| t.replace("pinion_teeth = 19", "pinion_teeth = 4")),
            "pair.pinion_teeth",
        ),
        (
            "helix out of range",
            seed_with(|t| t.replace("helix_angle_rad = 0.2443", "helix_angle_rad = 1.2")),
            "pair.helix_angle_rad",
        ),
        (
            "contact ratio below 1",
            seed_with(|t| {
                t.replace("addendum_coefficient = 1.0", "addendum_coefficient = 0.5")
                    .replace(
                        "normal_pressure_angle_deg = 20.0",
                        "normal_pressure_angle_deg = 30.0",
                    )
            }),
            "contact ratio",
        ),
        (
            "pointed tip (named at the shift that causes it: gear::GeometryError mapped to its key)",
            seed_with(|t| {
                t.replace("pinion_profile_shift = 0.0", "pinion_profile_shift = 1.5")
                    .replace("addendum_coefficient = 1.0", "addendum_coefficient = 1.5")
            }),
            "`pair.pinion_profile_shift` = 1.5: gives a pointed pinion tooth",
        ),
        (
            "fault on a missing tooth",
            seed_with(|t| t.replace("tooth = 0", "tooth = 19")),
            "fault[0].tooth",
        ),
        (
            "break larger than the tooth",
            seed_with(|t| {
                t.replace(
                    "remaining_height_at_start = 0.0",
                    "remaining_height_at_start = -0.5",
                )
            }),
            "remaining_height_at_start",
        ),
        (
            "crack through the tooth",
            gearscope::presets::get("seed-crack")
                .unwrap()
                .replace("crack_depth_mm = 1.5", "crack_depth_mm = 9.0"),
            "reaches the tooth centreline",
        ),
        (
            "step too coarse",
            seed_with(|t| {
                t.replace(
                    "ste_harmonics_um = []   # STE amplitudes of mesh harmonics 1, 2, ... (µm)",
                    "ste_harmonics_um = []   # STE amplitudes of mesh harmonics 1, 2, ... (µm)\nsteps_per_mesh_period = 4",
                )
            }),
            "dynamics.steps_per_mesh_period",
        ),
        (
            "bore larger than root",
            seed_with(|t| {
                t.replace(
                    "pinion_bore_radius_mm = 10.0",
                    "pinion_bore_radius_mm = 40.0",
                )
            }),
            "pair.pinion_bore_radius_mm",
        ),
        (
            "bad hand",
            seed_with(|t| t.replace("pinion_hand = \"right\"", "pinion_hand = \"up\"")),
            "pair.pinion_hand",
        ),
        (
            "control character in a value",
            seed_with(|t| t.replace("pinion_hand = \"right\"", "pinion_hand = \"ri\\nght\"")),
            "pair.pinion_hand",
        ),
        (
            "unknown dynamic model",
            seed_with(|t| t.replace("[dynamics]", "[dynamics]\nmodel = \"quantum\"")),
            "dynamics.model",
        ),
        (
            "solver tolerance out of range",
            seed_with(|t| {
                t.replace(
                    "[dynamics]",
                    "[dynamics]\nsolver = \"dormand-prince\"\nsolver_tolerance = 0.5",
                )
            }),
            "dynamics.solver_tolerance",
        ),
        (
            "friction in the single-dof model",
            seed_with(|t| t.replace("[dynamics]", "[dynamics]\nmodel = \"single-dof\"")),
            "dynamics.friction_coefficient",
        ),
        (
            "zero bearing stiffness",
            seed_with(|t| {
                t.replace(
                    "[dynamics]",
                    "[dynamics]\nmodel = \"lateral-torsional-axial\"\nbearing_stiffness_n_per_m = 0.0",
                )
            }),
            "dynamics.bearing_stiffness_n_per_m",
        ),
        (
            "negative oil viscosity",
            seed_with(|t| {
                t.replace(
                    "[dynamics]",
                    "[dynamics]\nfriction_model = \"benedict-kelley\"\noil_viscosity_cp = -1.0",
                )
            }),
            "dynamics.oil_viscosity_cp",
        ),
        (
            "unknown contact law",
            seed_with(|t| t.replace("[model]", "[model]\ncontact = \"sticky\"")),
            "model.contact",
        ),
        (
            "negative tip relief",
            seed_with(|t| {
                format!(
                    "{t}\n[modifications]\npinion_tip_relief_um = -5.0\npinion_tip_relief_length_mm = 2.0\n"
                )
            }),
            "modifications.pinion_tip_relief_um",
        ),
        (
            "tip relief longer than the path",
            seed_with(|t| {
                format!(
                    "{t}\n[modifications]\ngear_tip_relief_um = 10.0\ngear_tip_relief_length_mm = 40.0\n"
                )
            }),
            "modifications.gear_tip_relief_length_mm",
        ),
        (
            "tip relief without a length",
            seed_with(|t| format!("{t}\n[modifications]\ngear_tip_relief_um = 10.0\n")),
            "modifications.gear_tip_relief_length_mm",
        ),
        (
            "unknown relief shape",
            seed_with(|t| format!("{t}\n[modifications]\ntip_relief_shape = \"wavy\"\n")),
            "modifications.tip_relief_shape",
        ),
        (
            "more pitch errors than teeth",
            seed_with(|t| {
                format!(
                    "{t}\n[errors]\npinion_pitch_errors_um = {:?}\n",
                    vec![1.0; 20]
                )
            }),
            "errors.pinion_pitch_errors_um",
        ),
        (
            "pitch error out of range",
            seed_with(|t| format!("{t}\n[errors]\ngear_pitch_errors_um = [0.0, 500.0]\n")),
            "errors.gear_pitch_errors_um[1]",
        ),
        (
            "face width hundreds of modules",
            seed_with(|t| t.replace("face_width_mm = 16.0", "face_width_mm = 1e6")),
            "at most 100 normal modules",
        ),
        (
            "slice coupling longer than the face width",
            seed_with(|t| t.replace("[model]", "[model]\nslice_coupling_length_mm = 40.0")),
            "model.slice_coupling_length_mm",
        ),
        (
            "unknown fault kind (the tagged fault enum keeps the key in the message)",
            seed_with(|t| t.replace("kind = \"breakage\"", "kind = \"dent\"")),
            "`fault[0].kind` = \"dent\": must be \"breakage\", \"crack\", \"spall\" or \"wear\"",
        ),
        (
            "a crack key on a broken tooth (each fault kind has only its own keys)",
            seed_with(|t| {
                t.replace(
                    "kind = \"breakage\"",
                    "kind = \"breakage\"\ncrack_depth_mm = 1.0",
                )
            }),
            "unknown field `crack_depth_mm`",
        ),
        (
            "unknown dynamic model lists every model",
            seed_with(|t| t.replace("[dynamics]", "[dynamics]\nmodel = \"quantum\"")),
            "`dynamics.model` = \"quantum\": allowed: \"torsional\", \"lateral-torsional-axial\", \"single-dof\"",
        ),
        (
            "negative backlash",
            seed_with(|t| t.replace("[dynamics]", "[dynamics]\nbacklash_um = -1.0")),
            "dynamics.backlash_um",
        ),
    ]
}

#[test]
fn an_implausibly_small_inertia_is_refused_before_anything_is_allocated() {
    // Formally valid (> 0), but the natural frequency needs ~1e9 steps per mesh period.
    let dir = tempfile::tempdir().unwrap();
    let text = seed_with(|t| {
        t.replace(
            "pinion_inertia_kg_mm2 = 184.0",
            "pinion_inertia_kg_mm2 = 1e-12",
        )
    });
    let cfg = written(dir.path(), "tiny.toml", text);
    let o = gs!("run", "--no-recording", "--quiet", &cfg);
    assert_one_line_refusal(&o, "dynamics.pinion_inertia_kg_mm2");
}

#[test]
fn contact_command_reports_every_load_and_refuses_a_bad_torque() {
    let o = gs_ok!(
        "contact",
        "--preset",
        "seed",
        "--torque-nm",
        "125,500",
        "--json"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let loads = v["loads"].as_array().unwrap();
    assert_eq!(loads.len(), 2);
    let lte = |i: usize, c: &str| loads[i][c]["max_lte_m"].as_f64().unwrap();
    // Heavier load, larger LTE; the broken tooth deflects more than the healthy mesh.
    assert!(lte(1, "healthy") > lte(0, "healthy"));
    assert!(lte(1, "faulty") > 1.5 * lte(1, "healthy"));
    let o = gs!("contact", "--preset", "seed", "--torque-nm", "-3");
    assert_one_line_refusal(&o, "--torque-nm");
}

/// `gearscope response`: the points in the JSON and the CSV agree, the
/// branch runs in increasing speed; a malformed or out-of-range `--rpm` and a
/// bad torque are refused in one line naming the flag.
#[test]
fn response_command_writes_its_points_and_refuses_bad_speeds() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("response.csv");
    let o = gs_ok!(
        "response",
        "--preset",
        "seed",
        "--rpm",
        "20000:21000:3",
        "--direction",
        "up",
        "--json",
        "--csv",
        &csv
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let points = v[0]["points"].as_array().unwrap();
    let rpm: Vec<f64> = points.iter().map(|p| p["rpm"].as_f64().unwrap()).collect();
    assert_eq!(rpm, vec![20000.0, 20500.0, 21000.0]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    for (row, p) in rows.iter().zip(points) {
        let peak: f64 = row[col("dte_peak_um")].parse().unwrap();
        assert!((peak - p["dte_peak_m"].as_f64().unwrap() * 1e6).abs() < 1e-4);
        assert_eq!(row[col("branch")], "up");
    }
    for bad in [
        "20000",
        "a:b",
        "5000:1000",
        "1000:2000:1",
        "1000:2000:99999",
        "0:100",
        "1:inf",
    ] {
        let o = gs!("response", "--preset", "seed", "--rpm", bad);
        assert_one_line_refusal_of(&format!("--rpm {bad}: "), &o, "--rpm");
    }
    let o = gs!(
        "response",
        "--preset",
        "seed",
        "--rpm",
        "1000:2000",
        "--torque-nm",
        "-3"
    );
    assert_one_line_refusal(&o, "--torque-nm");
}

#[test]
fn catalogue_of_bad_inputs_gives_one_line_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    for (what, text, expect) in bad_inputs() {
        let cfg = written(dir.path(), "bad.toml", &text);
        let o = gs!("check", &cfg);
        assert_one_line_refusal_of(&format!("{what}: "), &o, expect);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{what}");
    }
}

#[test]
fn folder_arguments_are_created_and_a_file_in_their_place_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("new/csv");
    gs_ok!("run", "--quiet", "--no-recording", "--csv", &csv);
    assert!(csv.join("response_faulty.csv").is_file());
    let file = written(dir.path(), "plain", "x");
    let o = gs!("geometry", "--stl", &file);
    assert_one_line_refusal(&o, "is a file, not a folder");
}

#[test]
fn output_folder_that_does_not_exist_is_exit_code_2_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("missing/sub/g.rrd");
    let o = gs!("run", "--quiet", "--out", &out);
    assert_one_line_refusal(&o, "does not exist");
    assert!(!out.exists());
}

#[test]
fn failed_run_leaves_no_file_and_keeps_a_good_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = written(dir.path(), "g.rrd", b"good");
    let bad = seed_with(|t| t.replace("tooth = 0", "tooth = 99"));
    let cfg = written(dir.path(), "bad.toml", bad);
    let o = gs!("run", &cfg, "--out", &out);
    assert_refused(&o);
    assert_eq!(std::fs::read(&out).unwrap(), b"good");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".part"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn check_explains_the_papers_inconsistencies() {
    let o = gs_ok!("check", "--json");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let text = v["findings"].to_string();
    assert!(
        text.contains("106.3625") && text.contains("109.6174"),
        "{text}"
    );
    assert!(text.contains("spur pair"));
    assert!(
        text.contains("-0.904"),
        "shift sum for the stated centre distance"
    );
    assert!(text.contains("tip clearance coefficient c*"));
    assert_refused(&gs!("check", "--strict"));
}

#[test]
fn geometry_writes_watertight_stl() {
    let dir = tempfile::tempdir().unwrap();
    gs_ok!("geometry", "--stl", dir.path());
    for name in ["pinion.stl", "gear.stl"] {
        let mut f = std::fs::File::open(dir.path().join(name)).unwrap();
        stl_io::read_stl(&mut f).unwrap().validate().unwrap();
    }
}

#[test]
fn presets_and_config_round_trip() {
    let o = gs!("presets");
    let list = String::from_utf8_lossy(&o.stdout).to_string();
    for name in gearscope::presets::names() {
        assert!(list.contains(name));
        let c = gs!("config", "--preset", name);
        let text = String::from_utf8_lossy(&c.stdout);
        // The printed run file is the preset: the same validated case, to the bit
        // (Debug prints every f64 in its shortest round-trip form).
        let printed =
            gearscope::config::Case::from_toml(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let preset = gearscope::config::Case::from_preset(name).unwrap();
        let figures = |c: &gearscope::config::Case| {
            format!(
                "{:?}",
                (
                    &c.pair,
                    &c.dynamics,
                    &c.model,
                    &c.faults,
                    &c.modifications,
                    &c.material
                )
            )
        };
        assert_eq!(figures(&printed), figures(&preset), "{name}");
    }
    assert_refused(&gs!("config", "--preset", "nope"));
}

/// The stiffness CSV, read back by its header, holds the curves the JSON
/// summarises: 3600 angles (0.1° over one revolution), the same min / mean /
/// max, and a total that is the sum of its tooth pairs.
#[test]
fn stiffness_csv_has_the_curves() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("k.csv");
    let o = gs_ok!("stiffness", "--json", "--csv", &p);
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut reader = csv::Reader::from_path(&p).unwrap();
    let header = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    // 0.1° rounded to a whole number of steps per tooth angle 360°/19: 189
    // a tooth, 3591 a revolution (issue 24: the table repeats per mesh period).
    let n = (360.0f64 / 19.0 / 0.1).round() as usize * 19;
    assert_eq!((n, rows.len()), (3591, n));
    let column = |name: &str| -> Vec<f64> {
        let i = header.iter().position(|h| h == name).expect(name);
        rows.iter().map(|r| r[i].parse().unwrap()).collect()
    };
    let angle = column("pinion_angle_deg");
    let last = 360.0 * (n - 1) as f64 / n as f64;
    assert_eq!(angle[0], 0.0);
    assert!(
        (angle[n - 1] - last).abs() < 5e-5,
        "{} vs {last}",
        angle[n - 1]
    );
    for condition in ["healthy", "faulty"] {
        let total = column(&format!("{condition}_n_per_m"));
        let figure = |k: &str| summary[condition][k].as_f64().unwrap();
        // The CSV keeps 7 significant digits ({:.6e}): each value within
        // 5e-7 of the JSON's, and so is the mean of 3591 of them.
        let close = |a: f64, b: f64| (a - b).abs() <= 5e-7 * b.abs().max(1.0);
        let mean = total.iter().sum::<f64>() / total.len() as f64;
        let min = total.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = total.iter().cloned().fold(0.0, f64::max);
        assert!(
            close(mean, figure("mean_n_per_m")),
            "{condition} mean {mean}"
        );
        assert!(close(min, figure("min_n_per_m")), "{condition} min {min}");
        assert!(close(max, figure("max_n_per_m")), "{condition} max {max}");
        let pairs: Vec<Vec<f64>> = (header.iter())
            .filter(|h| h.starts_with(&format!("{condition}_pair")))
            .map(&column)
            .collect();
        assert!(
            pairs.len() >= 2,
            "{condition}: {} pair columns",
            pairs.len()
        );
        for (i, &k) in total.iter().enumerate() {
            let sum: f64 = pairs.iter().map(|c| c[i]).sum();
            assert!(
                (sum - k).abs() <= 1e-6 * k.max(1.0),
                "{condition} at {i}: {sum} vs {k}"
            );
        }
    }
    // The broken tooth: the faulty mesh loses all stiffness where it alone would carry.
    assert_eq!(summary["faulty"]["min_n_per_m"].as_f64(), Some(0.0));
}

/// (blueprint store?, entity path) of every chunk in an `.rrd` file.
#[cfg(feature = "viz")]
fn rrd_entities(path: &Path) -> std::collections::BTreeSet<(bool, String)> {
    let bytes = std::fs::read(path).unwrap();
    rerun::external::re_log_encoding::DecoderApp::decode_lazy(bytes.as_slice())
        .filter_map(|m| match m.unwrap() {
            rerun::log::LogMsg::ArrowMsg(id, m) => {
                let c = rerun::log::Chunk::from_arrow_msg(&m).unwrap();
                Some((
                    id.kind() == rerun::StoreKind::Blueprint,
                    c.entity_path().to_string(),
                ))
            }
            _ => None,
        })
        .collect()
}

#[cfg(feature = "viz")]
#[test]
fn default_run_writes_a_recording_with_the_dashboard() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g.rrd");
    let sum = dir.path().join("s.json");
    let o = gearscope()
        .current_dir(dir.path())
        .args(["run", "--quiet", "--summary"])
        .arg(&sum)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&o);
    // The file decodes and holds every entity CI requires, with a blueprint;
    // it stays under the 15 MB the recording is allowed.
    let ents = rrd_entities(&out);
    for (path, _) in gearscope::viz::paths::required() {
        assert!(
            ents.contains(&(false, format!("/{path}"))),
            "{path} missing"
        );
    }
    assert!(ents.iter().any(|(bp, p)| *bp && p.starts_with("/view/")));
    assert!(std::fs::metadata(&out).unwrap().len() < 15_000_000);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&sum).unwrap()).unwrap();
    let spacing = v["conditions"][1]["sideband_spacing_hz"].as_f64().unwrap();
    assert!((spacing - 3785.0 / 60.0).abs() < 0.1, "{spacing}");
}

/// An amplitude-modulated mesh tone (z = 19 at 3785 rpm) written as CSV.
fn am_signal_csv(dir: &Path, fs: f64, with_time: bool) -> PathBuf {
    let fr = 3785.0 / 60.0;
    let fm = 19.0 * fr;
    let n = (fs / fr * 40.0) as usize;
    let mut text = String::from(if with_time {
        "time_s,accel\n"
    } else {
        "accel\n"
    });
    for i in 0..n {
        let t = i as f64 / fs;
        let v = (1.0 + 0.4 * (std::f64::consts::TAU * fr * t).cos())
            * (std::f64::consts::TAU * fm * t).cos();
        if with_time {
            text += &format!("{t:.9},{v:.9}\n");
        } else {
            text += &format!("{v:.9}\n");
        }
    }
    written(dir, if with_time { "tv.csv" } else { "v.csv" }, text)
}

#[test]
fn analyze_finds_the_sideband_spacing_of_a_measured_signal() {
    let dir = tempfile::tempdir().unwrap();
    // 20 kHz is not a whole number of samples per revolution: angular resampling is exercised.
    for (file, extra) in [
        (am_signal_csv(dir.path(), 20000.0, true), vec![]),
        (
            am_signal_csv(dir.path(), 20000.0, false),
            vec!["--sample-rate", "20000"],
        ),
    ] {
        let o = gs_ok!("analyze", &file, "--rpm", "3785", "--teeth", "19", "--json"; extra);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let spacing = v["diagnosis"]["sidebands"]["measured_spacing_hz"]
            .as_f64()
            .unwrap();
        assert!((spacing - 3785.0 / 60.0).abs() < 0.5, "{spacing}");
        let lines = v["diagnosis"]["sidebands"]["lines"].as_array().unwrap();
        let amp = |j: i64| {
            lines
                .iter()
                .find(|l| l["harmonic"] == 1 && l["order"] == j)
                .unwrap()["amplitude"]
                .as_f64()
                .unwrap()
        };
        // Hann window: within 2 % after resampling.
        assert!(
            (amp(0) - 1.0).abs() < 0.02 && (amp(1) - 0.2).abs() < 0.01,
            "{} {}",
            amp(0),
            amp(1)
        );
    }
}

#[test]
fn analyze_with_a_baseline_and_welch() {
    let dir = tempfile::tempdir().unwrap();
    let file = am_signal_csv(dir.path(), 20000.0, true);
    let csv = dir.path().join("spectrum.csv");
    let o = gs_ok!(
        "analyze",
        &file,
        "--rpm",
        "3785",
        "--teeth",
        "19",
        "--json",
        "--welch",
        "2048",
        "--baseline",
        &file,
        "--spectrum-csv",
        &csv,
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The same signal as its own baseline: NA4* equals the record's own NA4
    // against that ensemble, and the running trend stays near it.
    let star = v["na4_star"].as_f64().unwrap();
    let na4 = v["diagnosis"]["indicators"]["na4"].as_f64().unwrap();
    assert!((star / na4 - 1.0).abs() < 1e-6, "{star} vs {na4}");
    let trend = v["na4_running_baseline"].as_array().unwrap();
    assert!(!trend.is_empty());
    // Welch PSD integrates to the variance of the signal (carrier 1, sidebands 0.2: 0.5 + 2·0.02).
    let psd = &v["welch_psd"];
    let df = psd["resolution_hz"].as_f64().unwrap();
    let var: f64 = psd["psd_per_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_f64().unwrap())
        .sum::<f64>()
        * df;
    assert!((var / 0.54 - 1.0).abs() < 0.05, "{var}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("freq_hz,amplitude") && text.contains("welch_psd_per_hz"));
}

#[test]
fn analyze_rejects_bad_input_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let one = am_signal_csv(dir.path(), 20000.0, false);
    let none = dir.path().join("none.csv");
    // (signal file, --rpm, further arguments, expected fragment of the one-line error)
    let cases: [(&Path, &str, &[&str], &str); 4] = [
        (&one, "3785", &[], "--sample-rate"),
        (&one, "0", &[], "--rpm"),
        (&one, "3785", &["--sample-rate", "2000"], "below 2.5"),
        (&none, "3785", &[], "none.csv"),
    ];
    for (file, rpm, extra, expect) in cases {
        let mut args = vec![
            file.display().to_string(),
            "--rpm".into(),
            rpm.into(),
            "--teeth".into(),
            "19".into(),
        ];
        args.extend(extra.iter().map(|a| a.to_string()));
        let o = gs!("analyze"; &args);
        assert_one_line_refusal_of(&format!("{args:?}: "), &o, expect);
    }
}

#[cfg(feature = "viz")]
#[test]
fn compare_writes_one_recording_of_two_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.rrd");
    gs_ok!("compare", "seed", "seed-crack", "--quiet", "--out", &out);
    // Both runs side by side (A's and B's conditions, each run's faulty −
    // healthy), their difference B − A, and spectra of all four conditions.
    let ents = rrd_entities(&out);
    for path in [
        "/response/dte/a/healthy",
        "/response/dte/a/faulty",
        "/response/dte/b/healthy",
        "/response/dte/b/faulty",
        "/response/dte/b/faulty_minus_healthy",
        "/difference/dte/b/faulty",
        "/difference/acceleration/b/healthy",
        "/spectrum/acceleration/b/faulty/line",
        "/spectrum/order/a/healthy/line",
    ] {
        assert!(ents.contains(&(false, path.to_string())), "{path} missing");
    }
    assert_refused(&gs!("compare", "seed", "no-such-run"));
    // A family of three: each run and its difference from A; seven are refused.
    let three = dir.path().join("c3.rrd");
    gs_ok!(
        "compare",
        "seed",
        "seed-crack",
        "seed",
        "--quiet",
        "--out",
        &three
    );
    let ents = rrd_entities(&three);
    for path in [
        "/response/dte/c/faulty",
        "/response/dte/c/faulty_minus_healthy",
        "/difference/dte/b/faulty",
        "/difference/dte/c/faulty",
        "/spectrum/acceleration/c/healthy/line",
    ] {
        assert!(ents.contains(&(false, path.to_string())), "{path} missing");
    }
    let seven: Vec<&str> = std::iter::repeat_n("seed", 7).collect();
    assert_refused(&gs!("compare"; &seven));
}

/// A temporary folder holding the sweep file `name` over the `seed` case,
/// with one `[[axis]]` table for each of `axes`.
fn seed_sweep(name: &str, axes: &[&str]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("base = \"seed\"\n");
    for axis in axes {
        text += "[[axis]]\n";
        text += axis;
    }
    let path = written(dir.path(), name, text);
    (dir, path)
}

#[test]
fn sweep_shards_merge_to_the_full_table_and_bad_points_do_not_crash() {
    // The third value breaks the pinion tooth beyond the allowed range: that point must fail alone.
    let (dir, sw) = seed_sweep(
        "sw.toml",
        &[
            "keys = [\"fault[0].remaining_height_at_start\", \"fault[0].remaining_height_at_end\"]\nvalues = [0.0, 1.0, 1.5]\n",
            "key = \"operating.speed_rpm\"\nvalues = [3785.0]\n",
        ],
    );
    let run = |extra: &[&str]| {
        gs_ok!("sweep", &sw, "--out-dir", dir.path(), "--quiet", "--no-recording"; extra);
    };
    run(&[]);
    run(&["--shard", "1/2"]);
    run(&["--shard", "2/2"]);
    let merged = dir.path().join("merged");
    gs_ok!(
        "merge",
        dir.path().join("sweep-shard-1-of-2.jsonl"),
        dir.path().join("sweep-shard-2-of-2.jsonl"),
        "--out",
        &merged,
    );
    let full = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.path().join("merged.csv")).unwrap(),
        full
    );
    let lines: Vec<&str> = full.lines().collect();
    assert_eq!(lines.len(), 4);
    assert!(
        lines[3].contains("remaining_height_at_start"),
        "{}",
        lines[3]
    );
    // FM4 of the tooth broken at the root far above that of the intact tooth (height 1).
    // The column by its header name (the header has no quoted commas).
    let col = lines[0].split(',').position(|c| c == "FM4").unwrap();
    let fm4 = |l: &str| l.split(',').nth(col).unwrap().parse::<f64>().unwrap();
    assert!(fm4(lines[1]) > 2.0 * fm4(lines[2]));
    // A shard out of range is refused.
    assert_refused(&gs!("sweep", &sw, "--shard", "3/2"));
}

/// Files in `dir` (names), sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn full_disk_is_one_line_exit_code_2_and_keeps_the_old_file() {
    // The io layer's testing hook fails every output after 1000 bytes with
    // "No space left on device", as a full disk does.
    let dir = tempfile::tempdir().unwrap();
    let out = written(dir.path(), "stiffness.csv", "good\n");
    let mut cases = vec![vec![
        "stiffness".to_string(),
        "--csv".into(),
        out.display().to_string(),
    ]];
    if cfg!(feature = "viz") {
        let rrd = written(dir.path(), "gearscope.rrd", "good\n");
        cases.push(vec![
            "run".into(),
            "--quiet".into(),
            "--out".into(),
            rrd.display().to_string(),
        ]);
    }
    let before = listing(dir.path());
    for args in cases {
        let o = gearscope()
            .args(&args)
            .env("GEARSCOPE_INJECT_DISK_FULL_AFTER_BYTES", "1000")
            .output()
            .unwrap();
        assert_one_line_refusal_of(&format!("{args:?}: "), &o, "No space left on device");
        assert_eq!(listing(dir.path()), before, "{args:?}");
        for f in &before {
            assert_eq!(
                std::fs::read_to_string(dir.path().join(f)).unwrap(),
                "good\n"
            );
        }
    }
}

#[cfg(unix)]
#[test]
fn ctrl_c_leaves_no_half_file() {
    // Interrupt a sweep (several seconds of work that ends in table writes) at
    // several moments: exit code 130 and no temporary file, and the old
    // tables untouched, or (if it finished first) the complete new ones.
    let (dir, sweep) = seed_sweep(
        "s.toml",
        &["key = \"operating.speed_rpm\"\nrange = { start = 2000.0, stop = 6000.0, count = 24 }\n"],
    );
    let bin = assert_cmd::cargo::cargo_bin("gearscope");
    for delay_ms in [50u64, 300, 1000] {
        let out = dir.path().join(format!("out{delay_ms}"));
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("sweep.csv"), "old\n").unwrap();
        let mut child = std::process::Command::new(&bin)
            .arg("sweep")
            .arg(&sweep)
            .args(["--quiet", "--no-recording", "--out-dir"])
            .arg(&out)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        // SAFETY: sending a signal to our own child process.
        unsafe {
            libc::kill(child.id() as i32, libc::SIGINT);
        }
        let status = child.wait().unwrap();
        let files = listing(&out);
        assert!(
            files.iter().all(|f| !f.ends_with(".part")),
            "{delay_ms} ms: {files:?}"
        );
        let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
        if status.code() == Some(130) {
            assert_eq!(csv, "old\n", "{delay_ms} ms");
        } else {
            assert!(status.success(), "{delay_ms} ms: {status:?}");
            assert_eq!(csv.lines().count(), 25, "{delay_ms} ms");
        }
    }
}

/// Inputs inside their ranges whose work is beyond the budget are refused
/// before anything is allocated, in one line naming the keys, with exit code
/// 2; a raised budget lets the same command past the check; a bad budget
/// flag is refused too.
#[test]
fn work_beyond_the_budget_is_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let refused = |edit: &dyn Fn(&str) -> String, args: &[&str], expect: &str| {
        let cfg = written(dir.path(), "big.toml", seed_with(|t| edit(&t)));
        let o = gearscope().args(args).arg(&cfg).output().unwrap();
        assert_one_line_refusal(&o, expect);
    };
    // A million recorded revolutions: hundreds of GB of samples.
    refused(
        &|t| {
            t.replace(
                "ste_harmonics_um = []",
                "ste_harmonics_um = []\nrecord_revolutions = 1000000",
            )
        },
        &["run", "--no-recording", "--quiet"],
        "dynamics.record_revolutions = 1000000",
    );
    // The finest angle step with the most slices: gap tables and stiffness beyond memory.
    let fine = |t: &str| {
        t.replace("angle_step_deg = 0.1", "angle_step_deg = 0.001")
            .replace("slices = 0 ", "slices = 4096 ")
    };
    refused(&fine, &["contact"], "model.angle_step_deg = 0.001");
    // The stiffness alone fits in memory but takes minutes: a time budget of one minute refuses it.
    refused(
        &fine,
        &["--max-minutes", "1", "stiffness"],
        "beyond the budget of 60.0 s",
    );
    // The densest solids.
    refused(
        &|t| {
            t.replace(
                "angle_step_deg = 0.1",
                "angle_step_deg = 0.1\nmesh_flank_points = 200\nmesh_axial_layers = 2000",
            )
        },
        &["geometry"],
        "model.mesh_axial_layers = 2000",
    );
    // A time budget: the default run estimate (about a second) against 0.001 min.
    let o = gs!("--max-minutes", "0.001", "run", "--no-recording", "--quiet");
    assert_one_line_refusal(&o, "beyond the budget of 0.1 s");
    // The same estimate passes a larger budget and is printed with --estimate.
    let o = gs_ok!("--estimate", "stiffness", "--preset", "seed");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("work estimate of stiffness") && err.contains("total"),
        "{err}"
    );
    for bad in ["0", "-1", "nan", "1e9"] {
        let o = gs!("--max-memory-gb", bad, "check");
        assert_one_line_refusal(&o, "--max-memory-gb");
    }
}

/// Issue 16: the profile export for the FE check. The checks are geometric
/// and independent of the code that writes it: the force line is tangent to
/// the base circle, passes through the load point and the centreline point,
/// the load point lies on the exported outline, the bore is inside the root.
#[test]
fn issue_16_profile_json_is_consistent_geometry_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("profile.json");
    gs_ok!("geometry", "--preset", "seed-spur", "--profile-json", &out);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let f = |x: &serde_json::Value| x.as_f64().unwrap();
    let rb = f(&v["base_radius_m"]);
    assert!(f(&v["bore_radius_m"]) < f(&v["root_radius_m"]));
    let outline: Vec<[f64; 2]> = v["tooth_outline_polar"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [f(&p[0]), f(&p[1])])
        .collect();
    let positions = v["positions"].as_array().unwrap();
    assert_eq!(positions.len(), 9);
    for p in positions {
        let [x, y] = [f(&p["load_point_m"][0]), f(&p["load_point_m"][1])];
        let [dx, dy] = [f(&p["load_direction"][0]), f(&p["load_direction"][1])];
        let [cx, cy] = [
            f(&p["centreline_point_m"][0]),
            f(&p["centreline_point_m"][1]),
        ];
        assert!(((dx * dx + dy * dy).sqrt() - 1.0).abs() < 1e-12);
        // Distance of the force line from the gear centre: the base radius.
        assert!(
            ((x * dy - y * dx).abs() - rb).abs() < 1e-9 * rb,
            "not tangent"
        );
        // The centreline point is on the force line and on y = 0.
        assert!(cy == 0.0 && ((cx - x) * dy - (cy - y) * dx).abs() < 1e-12);
        // The load point is on the loaded flank of the outline (within 2 µm).
        let xy = |q: &[f64; 2]| [q[0] * q[1].cos(), q[0] * q[1].sin()];
        let near = outline
            .windows(2)
            .filter(|w| w[0][1] > 0.0)
            .map(|w| {
                let ([ax, ay], [bx, by]) = (xy(&w[0]), xy(&w[1]));
                let (ex, ey) = (bx - ax, by - ay);
                let t = (((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
                (x - ax - t * ex).hypot(y - ay - t * ey)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(near < 2e-6, "load point {near} m off the outline");
        let t = &p["healthy"];
        let sum = f(&t["bending"]) + f(&t["shear"]) + f(&t["axial"]) + f(&t["fillet_foundation"]);
        assert!((sum - f(&t["total"])).abs() < 1e-12 * sum);
        // The seed-spur break is at the root: no contact on the stump.
        assert!(p["broken"].is_null());
    }
    let o = gs!(
        "geometry",
        "--preset",
        "seed-spur",
        "--profile-positions",
        "1",
        "--profile-json",
        &out,
    );
    assert_one_line_refusal(
        &o,
        "--profile-positions: 1 is outside the allowed range [3, 101]",
    );
    let text = gearscope::presets::get("seed-crack").unwrap().replace(
        "crack_start = \"critical_section\"",
        "crack_start = \"tip\"",
    );
    let cfg = written(dir.path(), "bad.toml", text);
    let o = gs!("check", &cfg);
    assert_one_line_refusal(
        &o,
        "`fault[0].crack_start` = \"tip\": must be \"critical_section\" or \"involute_start\"",
    );
}

/// A control character inside an argument the error quotes (found by the
/// `cli_args` fuzz target: `-\r`) is escaped, so the message stays one line;
/// our own messages too (`--shard` with a newline).
#[test]
fn an_argument_with_a_newline_still_gives_one_line() {
    let o = gs!("run", "-\r");
    assert_one_line_refusal(&o, "unexpected argument '-\\r'");
    let o = gs!("sweep", "x.toml", "--shard", "1\n2");
    assert_one_line_refusal(&o, "--shard 1\\n2");
}

/// Issue 24: `stiffness --csv` with a fault on the gear panicked (the healthy
/// curve's angles indexed with the faulty curve's rows) and left its `.part`
/// file behind. A gear fault repeats after the hunting period, z2 / gcd(z1, z2)
/// pinion revolutions (48 for the seed's 19/48 pair): the CSV holds that many
/// revolutions, and the faulty curve departs from the healthy one, in total
/// and pair by pair, only while the broken tooth meshes. Pair J (pinion tooth
/// J mod z1, gear tooth J mod z2) is in contact over the mesh positions
/// `θ z1 / 2π ∈ [J, J + ε_α + ε_β)` (the kinematics of `gearscope::stiffness`:
/// `s = r_b1 θ − J p_bt − lead(z) tan β_b`, `0 ≤ s < g_α`, `p_bt = 2π r_b1 / z1`);
/// a tooth broken at the root carries nothing there. The 0.7° step is
/// rounded to 27 steps a tooth (the healthy curve then repeats once per mesh
/// period); the pinion fault is the case that worked.
#[test]
fn issue_24_stiffness_csv_of_a_gear_fault() {
    let (z1, z2) = (19usize, 48usize);
    let gcd = (1..=z1).rev().find(|d| z1 % d == 0 && z2 % d == 0).unwrap();
    for (on, tooth, step) in [("gear", 7usize, 0.5), ("gear", 7, 0.7), ("pinion", 3, 0.5)] {
        let case = format!("{on} tooth {tooth}, step {step}°: ");
        let dir = tempfile::tempdir().unwrap();
        let text = seed_with(|t| {
            t.replace(
                "on = \"pinion\"\ntooth = 0",
                &format!("on = \"{on}\"\ntooth = {tooth}"),
            )
            .replace("angle_step_deg = 0.1", &format!("angle_step_deg = {step}"))
        });
        assert!(
            text.contains(&format!("on = \"{on}\"\ntooth = {tooth}")),
            "{case}"
        );
        assert!(text.contains(&format!("angle_step_deg = {step}")), "{case}");
        let cfg = written(dir.path(), "case.toml", text);
        let p = dir.path().join("k.csv");
        let o = gs_ok!("stiffness", &cfg, "--json", "--csv", &p);
        let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let eps = summary["contact_ratio_transverse"].as_f64().unwrap()
            + summary["overlap_ratio"].as_f64().unwrap();
        let (revs, z) = if on == "gear" {
            (z2 / gcd, z2)
        } else {
            (1, z1)
        };
        let mut reader = csv::Reader::from_path(&p).unwrap();
        let header = reader.headers().unwrap().clone();
        let rows: Vec<Vec<f64>> = reader
            .records()
            .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
            .collect();
        // The step is rounded to a whole number of steps per tooth angle
        // 360°/z1 (0.5°: 38 a tooth, 0.7°: 27), so the healthy curve repeats
        // row for row once per mesh period.
        let per_tooth = (360.0 / z1 as f64 / step).round() as usize;
        let n = per_tooth * z1 * revs;
        assert_eq!(rows.len(), n, "{case}rows");
        assert!(
            rows.iter().flatten().all(|v| v.is_finite()),
            "{case}not finite"
        );
        let col = |name: &str| header.iter().position(|h| h == name).expect(name);
        let slots = header
            .iter()
            .filter(|h| h.starts_with("faulty_pair"))
            .count();
        assert_eq!(
            header
                .iter()
                .filter(|h| h.starts_with("healthy_pair"))
                .count(),
            slots,
            "{case}"
        );
        assert!(slots as f64 >= eps.ceil(), "{case}{slots} pair columns");
        let angle = col("pinion_angle_deg");
        let (ht, ft) = (col("healthy_n_per_m"), col("faulty_n_per_m"));
        let (hl, fl) = (
            col("healthy_contact_length_mm"),
            col("faulty_contact_length_mm"),
        );
        let hp: Vec<usize> = (0..slots)
            .map(|j| col(&format!("healthy_pair{j}_n_per_m")))
            .collect();
        let fp: Vec<usize> = (0..slots)
            .map(|j| col(&format!("faulty_pair{j}_n_per_m")))
            .collect();
        // Equal to the CSV's 7 significant digits (and 5 decimals of mm).
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-6 * a.abs().max(b.abs()) + 1e-5;
        // Margin around the ends of a contact window, in mesh periods.
        let margin = 0.02;
        let mut meshes = std::collections::BTreeSet::new();
        for (i, r) in rows.iter().enumerate() {
            let deg = 360.0 * revs as f64 * i as f64 / n as f64;
            assert!((r[angle] - deg).abs() < 1e-3, "{case}row {i}: {}", r[angle]);
            let u = r[angle] * z1 as f64 / 360.0;
            // The broken tooth's pair numbers near this mesh position.
            let broken = ((u - eps).floor() as i64 - 1..=u.ceil() as i64 + 1)
                .filter(|j| j.rem_euclid(z as i64) == tooth as i64);
            let mut near = false;
            for j in broken {
                let x = u - j as f64;
                near |= (-margin..eps + margin).contains(&x);
                if (margin..eps - margin).contains(&x) {
                    meshes.insert(j);
                    let s = j.rem_euclid(slots as i64) as usize;
                    let lost = r[hp[s]];
                    assert!(
                        lost > 0.0,
                        "{case}row {i}: healthy pair {j} carries nothing"
                    );
                    assert_eq!(r[fp[s]], 0.0, "{case}row {i}: broken pair {j}");
                    assert!(
                        (r[ht] - r[ft] - lost).abs() <= 1e-5 * r[ht],
                        "{case}row {i}: faulty {} = healthy {} less pair {j} {lost}",
                        r[ft],
                        r[ht]
                    );
                    for k in (0..slots).filter(|&k| k != s) {
                        assert!(same(r[hp[k]], r[fp[k]]), "{case}row {i}: pair column {k}");
                    }
                }
            }
            if !near {
                assert!(
                    same(r[ht], r[ft]),
                    "{case}row {i} ({}°): healthy {} faulty {} away from the broken tooth",
                    r[angle],
                    r[ht],
                    r[ft]
                );
                assert!(same(r[hl], r[fl]), "{case}row {i}: contact length");
                for k in 0..slots {
                    assert!(same(r[hp[k]], r[fp[k]]), "{case}row {i}: pair column {k}");
                }
            }
            let sum: f64 = hp.iter().map(|&k| r[k]).sum();
            assert!(
                same(sum, r[ht]),
                "{case}row {i}: healthy pairs sum to {sum}"
            );
        }
        // The broken tooth meshes revs × z1 / z times in the span, every time seen.
        assert_eq!(meshes.len(), revs * z1 / z, "{case}{meshes:?}");
        assert_eq!(
            listing(dir.path()),
            ["case.toml", "k.csv", "k_terms.csv"],
            "{case}"
        );
        // A write that fails (the io layer's full-disk hook) leaves no file
        // and no `.part` either.
        if step == 0.5 && on == "gear" {
            let o = gearscope()
                .arg("stiffness")
                .arg(&cfg)
                .arg("--csv")
                .arg(dir.path().join("full.csv"))
                .env("GEARSCOPE_INJECT_DISK_FULL_AFTER_BYTES", "100000")
                .output()
                .unwrap();
            assert_one_line_refusal_of(&case, &o, "No space left on device");
            assert_eq!(
                listing(dir.path()),
                ["case.toml", "k.csv", "k_terms.csv"],
                "{case}"
            );
        }
    }
}

/// Issue 24: every command takes a fault on the gear (and one on each wheel)
/// without a panic. `run` analyses it against the gear shaft first: its
/// JSON names the shaft, gives both shafts' figures, and the gear's impulse
/// interval is one gear revolution, `z2 / (z1 f_r1)` = 48 / (19 × 3785 / 60) s.
/// The broken gear tooth is tooth 30: pair J meets gear tooth J mod 48, so it
/// meshes first at J = 30, in the pinion's second revolution, which the
/// contact lines (once only over the first) now reach: some are unloaded.
/// `compare` writes a recording, so a build without `viz` refuses it in one
/// line (exit code 1, no panic: 101).
#[test]
fn issue_24_every_command_takes_a_gear_fault() {
    let gear_rev = 48.0 / (19.0 * 3785.0 / 60.0);
    let gear = seed_with(|t| {
        t.replace("on = \"pinion\"\ntooth = 0", "on = \"gear\"\ntooth = 30")
            .replace("angle_step_deg = 0.1", "angle_step_deg = 0.5")
            .replace("[dynamics]", "[dynamics]\nrecord_revolutions = 8")
    });
    assert!(gear.contains("on = \"gear\"\ntooth = 30"));
    let both = gear.clone()
        + "\n[[fault]]\nname = \"pinion\"\nkind = \"breakage\"\non = \"pinion\"\ntooth = 0\n";
    for (name, text) in [("gear", gear), ("both", both)] {
        let dir = tempfile::tempdir().unwrap();
        let cfg = written(dir.path(), "case.toml", text);
        let summary = dir.path().join("s.json");
        let csv = dir.path().join("csv");
        gs_ok!(
            "run",
            &cfg,
            "--no-recording",
            "--summary",
            &summary,
            "--csv",
            &csv
        );
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
        let faulty = &v["conditions"][1];
        assert_eq!(v["fault_shaft"], "gear", "{name}");
        assert_eq!(faulty["shaft"], "gear", "{name}");
        let shafts = faulty["shafts"].as_array().unwrap();
        assert_eq!(shafts.len(), 2, "{name}");
        assert_eq!(
            (&shafts[0]["shaft"], &shafts[1]["shaft"]),
            (&"gear".into(), &"pinion".into())
        );
        let fr = shafts[0]["rotation_frequency_hz"].as_f64().unwrap();
        assert!((fr * gear_rev - 1.0).abs() < 1e-12, "{name}: f_r {fr}");
        if name == "gear" {
            let s = shafts[0]["impulse_spacing_s"].as_f64().unwrap();
            assert!(
                (s / gear_rev - 1.0).abs() < 1e-9,
                "{name}: impulse {s} vs {gear_rev}"
            );
        }
        let ind = std::fs::read_to_string(csv.join("indicators.csv")).unwrap();
        assert!(ind.starts_with("indicator,shaft,healthy,faulty"), "{ind}");
        assert!(ind.contains(",gear,") && ind.contains(",pinion,"), "{ind}");
        let k = dir.path().join("k.csv");
        let lines = dir.path().join("lines.csv");
        gs_ok!("stiffness", &cfg, "--csv", &k, "--contact-lines", &lines);
        let mut reader = csv::Reader::from_path(&lines).unwrap();
        let loaded = reader
            .headers()
            .unwrap()
            .iter()
            .position(|h| h == "loaded")
            .unwrap();
        let unloaded = reader
            .records()
            .filter(|r| &r.as_ref().unwrap()[loaded] == "0")
            .count();
        assert!(unloaded > 0, "{name}: no line on the broken gear tooth");
        let o = gs_ok!("stiffness", &cfg, "--json");
        let _: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        gs_ok!("contact", &cfg, "--torque-nm", "100,500");
        let o = gs_ok!("contact", &cfg, "--json");
        let _: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let o = gs_ok!(
            "response",
            &cfg,
            "--rpm",
            "3000:3500:2",
            "--direction",
            "up",
            "--faulty",
            "--json"
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v[0]["condition"], "faulty", "{name}");
        let ru = dir.path().join("runup.csv");
        let o = gs_ok!(
            "runup",
            &cfg,
            "--rpm",
            "3000:3300",
            "--seconds",
            "0.2",
            "--faulty",
            "--json",
            "--csv",
            &ru
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["condition"], "faulty", "{name}");
        gs_ok!(
            "analyze",
            &ru,
            "--column",
            "acceleration_m_s2",
            "--tach",
            "tach",
            "--rpm",
            "3150",
            "--teeth",
            "19"
        );
        let o = gs!("compare", &cfg, "seed", "--out", dir.path().join("c.rrd"));
        if cfg!(feature = "viz") {
            assert_success(&o);
        } else {
            assert_one_line_refusal_of(name, &o, "without the `viz` feature");
        }
    }
}

/// Issue 25, causes 15 and 16: `--connect` to a port where no viewer
/// listens is one line and exit code 2 before the work (it waited silently
/// in the flush), and so is a URL that is not a viewer's (it was exit 1).
#[cfg(feature = "viz")]
#[test]
fn issue_25_connect_without_a_viewer_is_one_line_before_the_work() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    for (url, words) in [
        (
            format!("rerun+http://127.0.0.1:{port}/proxy"),
            "no viewer answers",
        ),
        ("not a url".to_string(), "not a viewer URL"),
    ] {
        let out = gearscope()
            .args(["run", "--quiet", "--connect", &url])
            .timeout(std::time::Duration::from_secs(60))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{url}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(words) && err.contains(&url), "{err}");
    }
}

/// `response --out`: the recording holds, for each torque, both figures'
/// axes, the up and down branches, the contact-loss rings and the linear
/// resonance marks, and the guide; the blueprint names the views.
#[cfg(feature = "viz")]
#[test]
fn response_writes_a_recording_with_both_branches_and_the_marks() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("response.rrd");
    gs_ok!(
        "response",
        "--preset",
        "seed",
        "--rpm",
        "19000:22000:4",
        "--torque-nm",
        "20",
        "--quiet",
        "--out",
        &out
    );
    let entities = rrd_entities(&out);
    for want in [
        "/response/guide",
        "/response/0/dte_rms/axes/frame",
        "/response/0/dte_rms/up",
        "/response/0/dte_rms/down",
        "/response/0/dte_rms/up/contact_loss",
        "/response/0/dte_rms/linear",
        "/response/0/dynamic_factor/down/points",
    ] {
        assert!(
            entities.contains(&(false, want.to_string())),
            "{want} missing from {entities:?}"
        );
    }
    assert!(entities.iter().any(|(blueprint, _)| *blueprint));
}

/// Issue 28: `runup`'s bad input is one line naming the flag, exit code 2,
/// before the work (a profile whose record would not fit names the profile).
#[test]
fn issue_28_runup_refuses_bad_profiles_in_one_line() {
    for (args, expect) in [
        (
            vec!["--rpm", "3000:25000", "--seconds", "600"],
            "the profile: 600",
        ),
        (vec!["--rpm", "3000:4000", "--seconds", "0"], "--seconds"),
        (vec!["--rpm", "3000:4000", "--tach-ppr", "0"], "--tach-ppr"),
        (vec!["--rpm", "0:4000"], "--rpm"),
        (vec!["--profile", "0:3000,1:nan"], "--profile"),
        (vec!["--profile", "0:3000;1:4000"], "--profile"),
        (
            vec!["--rpm", "3000:4000", "--torque-profile", "0:100,1:-5"],
            "--torque-profile",
        ),
        (
            vec!["--rpm", "3000:4000", "--csv", "/nonexistent/x.csv"],
            "/nonexistent",
        ),
    ] {
        let o = gs!("runup"; args.clone());
        assert_one_line_refusal_of(&format!("{args:?}: "), &o, expect);
    }
}
