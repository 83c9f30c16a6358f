//! Entity paths of the recording, named once. `scripts/required-entities.txt`
//! (read by `scripts/check_rrd.py` in CI) lists [`required`]; `tests/viz.rs`
//! asserts that the file and this list agree and that a recording holds them.

/// 3D: the gears, their guides, contact lines and mesh force.
pub const GEARS: &str = "gears";
pub const PINION: &str = "gears/pinion";
pub const GEAR_AXIS: &str = "gears/gear_axis";
pub const GEAR: &str = "gears/gear_axis/gear";
pub const GUIDES: &str = "gears/guides";
pub const CONTACT_3D: &str = "gears/contact_lines";
pub const MESH_FORCE: &str = "gears/mesh_force";
/// The plane-of-action diagram.
pub const PLANE: &str = "plane_of_action";
pub const PLANE_CONTACT: &str = "plane_of_action/contact_lines";
/// Time series: `{group}/{trace key}`.
pub const STIFFNESS: &str = "stiffness";
pub const LOAD_SHARE: &str = "load_share";
/// The finite-element picture of the loaded tooth (image and labels).
pub const FE_TEETH: &str = "fe_teeth";
pub const DTE: &str = "response/dte";
pub const VELOCITY: &str = "response/velocity";
pub const ACCELERATION: &str = "response/acceleration";
pub const BEARING_VELOCITY: &str = "response/bearing_velocity";
pub const BEARING_ACCELERATION: &str = "response/bearing_acceleration";
/// The whole record, min–max decimated: `whole/{dte,acceleration}/{key}`.
pub const WHOLE: &str = "whole";
/// Differences (faulty − healthy, or B − A): `difference/{dte,acceleration}/...`.
pub const DIFFERENCE: &str = "difference";
/// Line plots against frequency, order, quefrency: `spectrum/{kind}/{key}`.
pub const SPECTRUM: &str = "spectrum";
pub const SPECTROGRAM: &str = "spectrogram";
pub const NOTES: &str = "notes";
/// Sweep recordings.
pub const SWEEP: &str = "sweep";
pub const SWEEP_TABLE: &str = "sweep/table";

/// A child path.
pub fn join(parent: &str, child: &str) -> String {
    format!("{parent}/{child}")
}

/// The entities (path, archetype) a default single-run recording must hold.
pub fn required() -> Vec<(String, &'static str)> {
    let mut v: Vec<(String, &'static str)> = vec![
        (PINION.into(), "Mesh3D"),
        (GEAR.into(), "Mesh3D"),
        (CONTACT_3D.into(), "LineStrips3D"),
        (MESH_FORCE.into(), "Arrows3D"),
        (PLANE_CONTACT.into(), "LineStrips2D"),
        (join(SPECTROGRAM, "image"), "DepthImage"),
        (join(SPECTROGRAM, "cursor"), "LineStrips2D"),
    ];
    for key in ["healthy", "faulty"] {
        for g in [STIFFNESS, DTE, ACCELERATION] {
            v.push((join(g, key), "Scalars"));
        }
        v.push((format!("{WHOLE}/dte/{key}"), "Scalars"));
        for s in ["acceleration", "order", "envelope", "cepstrum"] {
            v.push((format!("{SPECTRUM}/{s}/{key}/line"), "LineStrips2D"));
        }
    }
    v.push((format!("{DIFFERENCE}/dte/faulty_minus_healthy"), "Scalars"));
    v.push((
        format!("{SPECTRUM}/acceleration/faulty/marks/labelled"),
        "Points2D",
    ));
    for n in ["guide", "indicators"] {
        v.push((join(NOTES, n), "TextDocument"));
    }
    v
}
