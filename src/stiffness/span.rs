//! The roll positions a tooth-compliance table covers: the path of contact
//! and, outside it, the corner contact of the loaded law
//! ([`super::loaded`], gear-physics.md §9.4).
//!
//! Outside the path a tooth pair touches at a corner: before the start of
//! active profile the driven gear's tip corner meets the pinion's flank
//! below the pinion's SAP radius, after its end the pinion's tip corner meets
//! the gear's flank below the gear's. The force then acts along the normal of
//! the contacted (smooth) flank at its contact point, and each tooth's
//! compliance is its own at that load point (gear-physics.md §9.2: "a better
//! one evaluates the PE terms at the real corner-contact radius"; Zheng et
//! al., MMT 175 (2022) 104958, extended tooth contact). The Hertz term stays
//! Yang & Lin's, which does not depend on the curvature: no separate
//! edge-contact term is added. So the table extends on
//! each side, with the same step, until the contacted flank's contact radius
//! reaches its form circle (the end of its involute; a contact further out,
//! on the fillet, reads the form circle's value), at most one base pitch;
//! there the contacted flank is loaded at its own radius and the corner tooth
//! at its tip. The points on the path are exactly those of the path-only grid.
//!
//! Beside it, the grids over the pinion angle that the tables are read on
//! ([`steps_per_pitch`], [`periodic_index`]).

use crate::gear::GearPair;

/// Roll positions `s_k = (k − before) · step_m`, `k = 0 … points − 1`, from
/// the start of active profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollSpan {
    pub step_m: f64,
    /// Points before the path's start (the approach corner contact).
    pub before: usize,
    /// Steps over the path.
    pub intervals: usize,
    pub points: usize,
}

impl RollSpan {
    /// `intervals` equal steps over `pair`'s path of contact, extended
    /// outside it as the module doc says.
    pub fn new(pair: &GearPair, intervals: usize) -> RollSpan {
        let intervals = intervals.max(1);
        let path = pair.path_of_contact_m();
        let step_m = path / intervals as f64;
        let [g1, g2] = &pair.gears;
        let roll = |g: &crate::gear::GearGeom| {
            let r = g.form_radius_m.max(g.base_radius_m);
            (r * r - g.base_radius_m * g.base_radius_m).max(0.0).sqrt()
        };
        // Pinion flank at its form circle (approach), gear's at its (recess).
        let ext_approach = (pair.roll_start_m - roll(g1)).clamp(0.0, pair.base_pitch_m);
        let ext_recess =
            (pair.line_of_action_m - roll(g2) - pair.roll_end_m).clamp(0.0, pair.base_pitch_m);
        let steps = |e: f64| {
            if step_m > 0.0 {
                (e / step_m).floor() as usize
            } else {
                0
            }
        };
        let before = steps(ext_approach);
        RollSpan {
            step_m,
            before,
            intervals,
            points: before + intervals + 1 + steps(ext_recess),
        }
    }

    /// Roll position of point `k`.
    pub fn at(&self, k: usize) -> f64 {
        (k as f64 - self.before as f64) * self.step_m
    }

    /// Every point's roll position.
    pub fn grid(&self) -> Vec<f64> {
        (0..self.points).map(|k| self.at(k)).collect()
    }

    /// Fractional index of roll position `s`, clamped to the span.
    pub fn index(&self, s: f64) -> f64 {
        if self.step_m <= 0.0 {
            return 0.0;
        }
        (s / self.step_m + self.before as f64).clamp(0.0, (self.points - 1) as f64)
    }

    /// The points (first, last) of the piece holding interval `[k, k + 1]`:
    /// the approach, the path or the recess. A tooth's compliance has a kink
    /// at each end of the path (the corner tooth stops at its tip), so a
    /// smooth interpolation stays within one piece.
    pub fn piece(&self, k: usize) -> (usize, usize) {
        let end = self.before + self.intervals;
        if k < self.before {
            (0, self.before)
        } else if k < end {
            (self.before, end)
        } else {
            (end, self.points - 1)
        }
    }

    /// The first and last roll positions of the span.
    pub fn range(&self) -> (f64, f64) {
        (self.at(0), self.at(self.points - 1))
    }

    /// Contact radius on gear `i` (0 pinion, 1 gear) at roll position `s`:
    /// the involute's on the path, the contacted flank's outside it, the
    /// corner tooth's tip there.
    pub fn radius(pair: &GearPair, i: usize, s: f64) -> f64 {
        pair.contact_radii(pair.roll_start_m + s)[i].min(pair.gears[i].tip_radius_m)
    }
}

/// Angle steps per tooth angle `2π / z1` closest to the step `dtheta` (at
/// least one): a healthy pinion's stiffness repeats every tooth angle, so a
/// table whose step divides it repeats exactly once per mesh period. A step
/// that does not (0.1° and z1 = 17: 211.76 steps a tooth) samples each
/// tooth's stiffness jumps at another phase, and the table, read by linear
/// interpolation, repeats only once per revolution: a healthy run then
/// shows spurious shaft-rate sidebands (26 % of the mesh line for the
/// nominal-path law in issue 24).
pub fn steps_per_pitch(z1: usize, dtheta: f64) -> usize {
    let pitch = 2.0 * std::f64::consts::PI / z1.max(1) as f64;
    let n = (pitch / dtheta).round();
    if n.is_finite() && n >= 1.0 {
        n as usize
    } else {
        1
    }
}

/// For `n` samples at equal steps over `period` (from 0), the two samples
/// around angle `theta` and the weight of the second: linear interpolation,
/// periodic.
pub fn periodic_index(theta: f64, period: f64, n: usize) -> (usize, usize, f64) {
    let x = theta.rem_euclid(period) / period * n as f64;
    let i = (x.floor() as usize) % n;
    (i, (i + 1) % n, x - x.floor())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_span_holds_the_path_grid_and_reaches_each_form_circle() {
        let case = crate::config::Case::from_preset("seed").expect("seed");
        let p = &case.pair;
        let s = RollSpan::new(p, 400);
        let path = p.path_of_contact_m();
        // The path's own points, exactly.
        for k in 0..=400 {
            let a = s.at(s.before + k);
            assert!((a - path * k as f64 / 400.0).abs() < 1e-15 * path, "{k}");
        }
        let (lo, hi) = s.range();
        let [g1, g2] = &p.gears;
        // Within a step of each contacted flank's form circle (or a base pitch).
        let r1 = RollSpan::radius(p, 0, lo);
        let r2 = RollSpan::radius(p, 1, hi);
        assert!(r1 >= g1.form_radius_m - 1e-12 && r2 >= g2.form_radius_m - 1e-12);
        let r1_next = RollSpan::radius(p, 0, lo - s.step_m);
        assert!(r1_next < g1.form_radius_m || -lo + s.step_m > p.base_pitch_m);
        // The corner tooth sits at its tip outside the path.
        assert_eq!(RollSpan::radius(p, 1, lo), g2.tip_radius_m);
        assert_eq!(RollSpan::radius(p, 0, hi), g1.tip_radius_m);
        assert!(s.before > 0 && s.points > 401 + s.before);
        assert_eq!(s.index(-1.0), 0.0);
        assert_eq!(s.index(1.0), (s.points - 1) as f64);
    }
}
