//! Micro-geometry and manufacturing errors that add to the no-load gaps of
//! the loaded contact ([`super::loaded`]): tip relief, lead crowning, tooth
//! position and profile errors, and the eccentricities the dynamic models
//! take as a transmission error. The formulas are in `loaded`'s module text.

pub use crate::config::{Modifications, ReliefShape, TipRelief};
pub use crate::gear::accuracy::Accuracy;

impl Modifications {
    /// Largest amount any modification adds (for the reach of the gap table).
    pub fn max_amount_m(&self) -> f64 {
        let relief = self
            .tip_relief
            .iter()
            .flatten()
            .map(|t| t.amount_m)
            .fold(0.0, f64::max);
        let pitch = self
            .pitch_errors_m
            .iter()
            .flatten()
            .map(|e| e.abs())
            .fold(0.0, f64::max);
        let profile = self
            .profile_errors
            .iter()
            .flatten()
            .map(|p| p.slope_m.abs() + p.form.iter().map(|f| f.0.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        relief + self.lead_crowning_m.abs() + 2.0 * (pitch + profile)
    }

    /// Whether `member`'s teeth differ from each other (position or profile
    /// errors): the mesh then repeats only once per revolution of that wheel.
    pub fn has_tooth_errors(&self, member: usize) -> bool {
        self.pitch_errors_m[member].iter().any(|&e| e != 0.0)
            || !self.profile_errors[member].is_empty()
    }

    /// Mesh periods after which the errors repeat, for `teeth` = [z1, z2]:
    /// z1 with features on the pinion only (or none), z2 on the gear only,
    /// the hunting period lcm(z1, z2) with both. The gaps repeat with the
    /// tooth errors alone; the response also with the eccentricities
    /// (`with_eccentricity`), which enter as a transmission error.
    pub fn repeat_mesh_periods(&self, teeth: [u32; 2], with_eccentricity: bool) -> u64 {
        let on = |i: usize| {
            self.has_tooth_errors(i) || (with_eccentricity && self.eccentricity_m[i] != 0.0)
        };
        let [z1, z2] = teeth.map(u64::from);
        match (on(0), on(1)) {
            (_, false) => z1,
            (false, true) => z2,
            (true, true) => crate::gear::fault::lcm(z1, z2),
        }
    }

    /// Profile deviation of `member`'s tooth `tooth` at `xi` along its active
    /// profile (0 at its start of active profile, 1 at the tip's path end).
    pub(crate) fn profile(&self, member: usize, tooth: u32, xi: f64) -> f64 {
        self.profile_errors[member]
            .get(tooth as usize)
            .map_or(0.0, |p| p.at(xi))
    }

    pub(crate) fn relief(&self, member: usize, d: f64) -> f64 {
        match self.tip_relief[member] {
            Some(t) if t.length_m > 0.0 && d < t.length_m => {
                let w = ((t.length_m - d) / t.length_m).clamp(0.0, 1.0);
                t.amount_m
                    * match self.relief_shape {
                        ReliefShape::Linear => w,
                        ReliefShape::Parabolic => w * w,
                    }
            }
            _ => 0.0,
        }
    }

    pub(crate) fn pitch(&self, member: usize, tooth: u32) -> f64 {
        self.pitch_errors_m[member]
            .get(tooth as usize)
            .copied()
            .unwrap_or(0.0)
    }
}
