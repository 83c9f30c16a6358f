//! The micro-geometry and manufacturing errors of a case as data
//! (`[modifications]`, and the ISO 1328-1 draw of `accuracy_class`): what
//! they do to the no-load gaps is [`crate::stiffness::modifications`]'s
//! (`impl Modifications` there, re-exported at its old paths
//! `stiffness::modifications` and `stiffness::loaded`).

use super::ReliefShape;
use crate::gear::accuracy::Accuracy;

/// Tip relief of one gear: amount and roll length along the line of action.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TipRelief {
    pub amount_m: f64,
    pub length_m: f64,
}

/// Micro-geometry and errors that add to the gaps.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Modifications {
    /// Tip relief of pinion and gear.
    pub tip_relief: [Option<TipRelief>; 2],
    pub relief_shape: ReliefShape,
    /// Lead crowning amount at each face, m.
    pub lead_crowning_m: f64,
    /// Position error of each tooth (index = tooth number), pinion and gear, m.
    pub pitch_errors_m: [Vec<f64>; 2],
    /// Profile deviation of each tooth's drive flank (material added > 0),
    /// pinion and gear ([`crate::gear::accuracy::ProfileDeviation`]).
    pub profile_errors: [Vec<crate::gear::accuracy::ProfileDeviation>; 2],
    /// Eccentricity of pinion and gear (m) and its phase (rad): a rigid shift
    /// of every contact along the line of action, `e sin(Ω t + φ)`, which the
    /// dynamic models take as a static transmission error
    /// ([`crate::dynamics::Drivetrain`]), not as a gap.
    pub eccentricity_m: [f64; 2],
    pub eccentricity_phase_rad: [f64; 2],
    /// The ISO 1328-1 draw these came from, if any (class, seed, both wheels).
    pub accuracy: Option<Accuracy>,
}

impl Default for Modifications {
    fn default() -> Self {
        Modifications {
            tip_relief: [None, None],
            relief_shape: ReliefShape::Linear,
            lead_crowning_m: 0.0,
            pitch_errors_m: [Vec::new(), Vec::new()],
            profile_errors: [Vec::new(), Vec::new()],
            eccentricity_m: [0.0; 2],
            eccentricity_phase_rad: [0.0; 2],
            accuracy: None,
        }
    }
}
