//! A speed that changes during the record: the input shaft's prescribed
//! speed as a table of (time, speed) points, linear between them and held
//! beyond them (a run-up, a coast-down, a test rig's programme).
//!
//! The nominal pinion angle is the integral of the speed,
//! `φ(t) = ∫₀ᵗ Ω dt`, exact for the piecewise-linear table (each piece adds
//! `(Ω_i + Ω(t)) (t − t_i) / 2`), and the nominal acceleration `α = dΩ/dt`
//! is constant on each piece. The gear follows at `z1 / z2` of both. The
//! mesh law reads its angle, the friction its sliding speeds and the
//! static transmission error its phases from these instead of `Ω t`, and
//! the models add the inertial terms of the accelerating frame
//! ([`SpeedProfile::accel`], `dynamics::mesh_law::MeshLaw::inertial`).

/// A prescribed input speed over time.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SpeedProfile {
    /// Times (s, increasing from 0) and pinion speeds (rad/s) of the points.
    pub points: Vec<(f64, f64)>,
    /// The nominal angle at each point, rad.
    angle_at_point: Vec<f64>,
    /// Load torque over time as a multiple of the drivetrain's (time s,
    /// factor), linear between the points and held beyond them; empty:
    /// constant ([`SpeedProfile::with_torque`]).
    torque_factor: Vec<(f64, f64)>,
}

/// Piecewise-linear interpolation in a table of increasing abscissae, held
/// beyond its ends.
fn interpolate(points: &[(f64, f64)], t: f64) -> f64 {
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return f64::NAN;
    };
    if t <= first.0 {
        return first.1;
    }
    if t >= last.0 {
        return last.1;
    }
    // The first point after t: 1 ≤ i < n here.
    let i = points.partition_point(|p| p.0 <= t);
    let ((t0, v0), (t1, v1)) = (points[i - 1], points[i]);
    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
}

impl SpeedProfile {
    /// A profile through `points` (time s, speed rad/s); `None` unless the
    /// times start at 0 and increase and every speed is finite and positive.
    pub fn new(points: Vec<(f64, f64)>) -> Option<SpeedProfile> {
        let ok = points.first().is_some_and(|p| p.0 == 0.0)
            && points.windows(2).all(|w| w[1].0 > w[0].0)
            && points
                .iter()
                .all(|p| p.0.is_finite() && p.1.is_finite() && p.1 > 0.0);
        if !ok {
            return None;
        }
        let mut angle_at_point = vec![0.0];
        for w in points.windows(2) {
            let last = angle_at_point[angle_at_point.len() - 1];
            angle_at_point.push(last + 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0));
        }
        Some(SpeedProfile {
            points,
            angle_at_point,
            torque_factor: Vec::new(),
        })
    }

    /// The same speeds with the load torque following `points` (time s,
    /// torque as a multiple of the drivetrain's): the brake's torque and the
    /// drive's follow it, so the mean mesh force is `F̄ f(t)` (with the
    /// inertial part), the speed still on the profile (a rig whose brake is
    /// torque-controlled and whose motor is speed-controlled). `None` unless
    /// the times start at 0 and increase and every factor is finite.
    pub fn with_torque(mut self, points: Vec<(f64, f64)>) -> Option<SpeedProfile> {
        let ok = points.first().is_some_and(|p| p.0 == 0.0)
            && points.windows(2).all(|w| w[1].0 > w[0].0)
            && points.iter().all(|p| p.0.is_finite() && p.1.is_finite());
        if !ok {
            return None;
        }
        self.torque_factor = points;
        Some(self)
    }

    /// The load torque's factor at `t` (1 without a torque table).
    #[inline]
    pub fn torque_factor(&self, t: f64) -> f64 {
        if self.torque_factor.is_empty() {
            1.0
        } else {
            interpolate(&self.torque_factor, t)
        }
    }

    /// Hold `from` for `hold_s`, then ramp linearly to `to` over `ramp_s`
    /// (speeds rad/s).
    pub fn ramp(from: f64, to: f64, hold_s: f64, ramp_s: f64) -> Option<SpeedProfile> {
        let mut p = vec![(0.0, from)];
        if hold_s > 0.0 {
            p.push((hold_s, from));
        }
        p.push((hold_s.max(0.0) + ramp_s, to));
        SpeedProfile::new(p)
    }

    /// End of the last point, s.
    pub fn duration_s(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.0)
    }

    /// Largest speed, rad/s.
    pub fn max_speed(&self) -> f64 {
        self.points.iter().map(|p| p.1).fold(0.0, f64::max)
    }

    /// The piece holding `t` (the last one beyond the end, the first before 0).
    #[inline(always)]
    fn piece(&self, t: f64) -> usize {
        let n = self.points.len();
        if n < 2 {
            return 0;
        }
        self.points[1..n - 1].partition_point(|p| p.0 <= t)
    }

    /// Speed Ω(t), rad/s.
    #[inline]
    pub fn speed(&self, t: f64) -> f64 {
        interpolate(&self.points, t)
    }

    /// Acceleration dΩ/dt, rad/s² (0 where the speed is held).
    #[inline]
    pub fn accel(&self, t: f64) -> f64 {
        let i = self.piece(t);
        match self.points.get(i + 1) {
            Some(&(t1, w1)) if t >= self.points[i].0 && t <= t1 => {
                (w1 - self.points[i].1) / (t1 - self.points[i].0)
            }
            _ => 0.0,
        }
    }

    /// Nominal angle φ(t) = ∫₀ᵗ Ω dt, rad.
    #[inline]
    pub fn angle(&self, t: f64) -> f64 {
        if t <= 0.0 {
            return self.points[0].1 * t;
        }
        let i = self.piece(t);
        let (t0, w0) = self.points[i];
        let end = self.points.get(i + 1).map_or(f64::INFINITY, |p| p.0);
        let tt = t.min(end);
        let w = self.speed(tt);
        let mut a = self.angle_at_point[i] + 0.5 * (w0 + w) * (tt - t0);
        if t > end {
            a += self.points[self.points.len() - 1].1 * (t - end);
        }
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_angle_is_the_integral_of_the_speed() {
        let p = SpeedProfile::new(vec![(0.0, 100.0), (0.5, 100.0), (1.5, 300.0)]).unwrap();
        // Trapezoid by hand: 50 over the hold, then 200 over the ramp.
        assert!((p.angle(0.5) - 50.0).abs() < 1e-12);
        assert!((p.angle(1.5) - 250.0).abs() < 1e-12);
        assert!((p.angle(2.0) - 400.0).abs() < 1e-12);
        // Mid-ramp: 50 + (100 + 200)/2 × 0.5.
        assert!((p.angle(1.0) - 125.0).abs() < 1e-12);
        assert!((p.speed(1.0) - 200.0).abs() < 1e-12);
        assert!((p.accel(1.0) - 200.0).abs() < 1e-12);
        assert_eq!(p.accel(0.25), 0.0);
        assert_eq!(p.accel(3.0), 0.0);
        // The derivative of the angle is the speed (central difference).
        for t in [0.1, 0.7, 1.2, 1.9] {
            let h = 1e-6;
            let d = (p.angle(t + h) - p.angle(t - h)) / (2.0 * h);
            assert!((d - p.speed(t)).abs() < 1e-6, "t {t}: {d}");
        }
        assert!(SpeedProfile::new(vec![(0.0, 1.0), (0.0, 2.0)]).is_none());
        let q = p.clone().with_torque(vec![(0.0, 1.0), (1.0, 3.0)]).unwrap();
        assert_eq!(p.torque_factor(0.7), 1.0);
        assert!((q.torque_factor(0.25) - 1.5).abs() < 1e-12);
        assert_eq!(q.torque_factor(-1.0), 1.0);
        assert_eq!(q.torque_factor(5.0), 3.0);
        assert!(p.clone().with_torque(vec![(0.5, 1.0)]).is_none());
        assert!(SpeedProfile::new(vec![(0.1, 1.0)]).is_none());
        assert!(SpeedProfile::new(vec![(0.0, -1.0)]).is_none());
    }
}
