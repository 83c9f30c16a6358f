//! The tooth compliance tables of the slice model from the finite-element
//! body model ([`crate::fe`], `model.tooth_compliance = "fe"`).
//!
//! Each gear body is meshed and factored once healthy ([`crate::fe::ToothFe`])
//! and once per crack depth level, then solved at contact positions spaced
//! evenly, [`FE_INTERVALS`] steps along the path of contact and as many more
//! with the same step outside it as the loaded law's corner contact needs
//! ([`super::span::RollSpan`]: the contacted flank down to its form circle,
//! the corner tooth at its tip); the roll table of [`super::MeshModel`]
//! interpolates them with a cubic (Catmull–Rom) curve, whose error on the
//! seed pinion is below 0.05 % (`tests/fe_switch.rs`).
//!
//! **Crack fronts** (the slices of a helical pair at their own depth): a
//! front with at most [`MAX_LEVELS`] distinct depths (a uniform front: one) is
//! solved at exactly those; any other is solved at `q_max · k / MAX_LEVELS`,
//! `k = 1 … MAX_LEVELS`, and a slice of depth `q` reads the crack's added
//! compliance between the two levels around it ([`FeTables::cracked`]).
//!
//! **A broken tooth's stump** keeps the healthy body's table below the break,
//! as the beam model does: removing the material above the contact changes the
//! FE compliance of the seed pinion by less than 1 % at the contact radii that
//! lie 0.3 mm or more below the break (0.66 % at most; `tests/fe_switch.rs`).

use std::sync::Arc;

use rayon::prelude::*;

use super::span::RollSpan;
use crate::config::Material;
use crate::fe::{FeError, FeOptions, FeStats, Tooth0, ToothFe};
use crate::gear::fault::{Crack, FaultMap};
use crate::gear::{FaultKind, GearPair, Member};

/// Steps between the contact positions solved per body over the path of
/// contact (the positions outside it take the same step).
pub const FE_INTERVALS: usize = 80;

/// Depth levels solved for a crack whose front is not uniform.
pub const MAX_LEVELS: usize = 4;

/// One crack's bodies: the depth levels and their compliance at the FE positions.
#[derive(Debug, Clone)]
pub struct CrackLevels {
    pub on: Member,
    pub tooth: u32,
    pub angle_rad: f64,
    pub start: crate::gear::fault::CrackStart,
    /// Increasing depths, m.
    pub depth_m: Vec<f64>,
    /// Compliance per unit width (m²/N) at the FE positions, per level.
    pub compliance: Vec<Vec<f64>>,
}

/// The finite-element compliance of both gears along the path, healthy and
/// at every crack's depth levels.
#[derive(Debug, Clone)]
pub struct FeTables {
    /// The roll positions solved (from the start of active profile).
    pub span: RollSpan,
    /// Compliance per unit width (m²/N) at the FE positions, pinion and gear.
    pub healthy: [Vec<f64>; 2],
    pub cracks: Vec<CrackLevels>,
    /// Mesh sizes and times of every body, in the order healthy pinion,
    /// healthy gear, then the crack levels.
    pub stats: Vec<FeStats>,
    /// Wall time of all bodies, s.
    pub seconds: f64,
}

/// The depth levels solved for a crack front `depth_at` over the face width.
pub fn levels(depth_at: impl Fn(f64) -> f64) -> Vec<f64> {
    let n = 512;
    let mut d: Vec<f64> = (0..n)
        .map(|i| depth_at((i as f64 + 0.5) / n as f64))
        .filter(|&q| q > 0.0)
        .collect();
    d.sort_by(f64::total_cmp);
    d.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1e-12));
    if d.len() <= MAX_LEVELS {
        return d;
    }
    let q = d.last().copied().unwrap_or(0.0);
    (1..=MAX_LEVELS)
        .map(|k| q * k as f64 / MAX_LEVELS as f64)
        .collect()
}

/// The bodies [`FeTables::new`] solves for `faults`: both healthy gears and
/// every crack's depth levels.
pub fn bodies(faults: &[crate::gear::fault::FaultSpec]) -> usize {
    2 + faults
        .iter()
        .map(|f| match &f.kind {
            FaultKind::Crack(c) => levels(|u| c.depth_at(u)).len(),
            FaultKind::Breakage(_) | FaultKind::Spall(_) | FaultKind::Wear(_) => 0,
        })
        .sum::<usize>()
}

/// One body of `gear`'s tooth 0 (healthy or cracked), solved at the FE positions.
fn body(
    pair: &GearPair,
    i: usize,
    mat: &Material,
    crack: Option<&Crack>,
    options: FeOptions,
) -> Result<(Vec<f64>, FeStats), FeError> {
    let g = &pair.gears[i];
    let fe = match crack {
        Some(c) => ToothFe::cracked(g, mat, c, options)?,
        None => ToothFe::new(g, mat, Tooth0::Healthy, options)?,
    };
    let radii: Vec<f64> = RollSpan::new(pair, FE_INTERVALS)
        .grid()
        .into_iter()
        .map(|s| RollSpan::radius(pair, i, s))
        .collect();
    let c = fe.compliances(&radii)?;
    Ok((c, fe.stats))
}

impl FeTables {
    /// Solve every body `pair` and `faults` need (in parallel), with the
    /// element size of [`FeOptions::for_module`], in plane stress or strain.
    pub fn new(
        pair: &GearPair,
        mat: &Material,
        faults: &FaultMap,
        plane: crate::fe::Plane,
    ) -> Result<FeTables, FeError> {
        let t0 = std::time::Instant::now();
        let options = FeOptions {
            plane,
            ..FeOptions::for_module(pair.normal_module_m)
        };
        // (gear index, crack) for every body.
        let mut jobs: Vec<(usize, Option<Crack>)> = vec![(0, None), (1, None)];
        let mut cracks = Vec::new();
        for f in &faults.faults {
            if let FaultKind::Crack(c) = &f.kind {
                let depth_m = levels(|u| c.depth_at(u));
                for &q in &depth_m {
                    jobs.push((
                        f.on.index(),
                        Some(Crack {
                            depth_m: q,
                            angle_rad: c.angle_rad,
                            start: c.start,
                        }),
                    ));
                }
                cracks.push(CrackLevels {
                    on: f.on,
                    tooth: f.tooth,
                    angle_rad: c.angle_rad,
                    start: c.start,
                    depth_m,
                    compliance: Vec::new(),
                });
            }
        }
        let solved = jobs
            .par_iter()
            .map(|(i, c)| body(pair, *i, mat, c.as_ref(), options))
            .collect::<Result<Vec<_>, FeError>>()?;
        let mut it = solved.into_iter();
        let mut stats = Vec::new();
        let mut next = || {
            it.next().map(|(c, s)| {
                stats.push(s);
                c
            })
        };
        let healthy = [next().unwrap_or_default(), next().unwrap_or_default()];
        for c in &mut cracks {
            c.compliance = (0..c.depth_m.len())
                .map(|_| next().unwrap_or_default())
                .collect();
        }
        Ok(FeTables {
            span: RollSpan::new(pair, FE_INTERVALS),
            healthy,
            cracks,
            stats,
            seconds: t0.elapsed().as_secs_f64(),
        })
    }

    /// The compliance at the FE positions of `member`'s tooth `tooth` with a
    /// crack of depth `q` (m); the healthy body's without a crack there.
    ///
    /// Between the solved depths the crack's added compliance
    /// `a(q) = c(q) − c(0)` is read as a power law through the two levels
    /// around `q`, `a = a_k (q / q_k)^p`, `p = ln(a_{k+1}/a_k) / ln(q_{k+1}/q_k)`
    /// (below the first level with the exponent of the first two, or 2, the
    /// small-crack limit: the energy release rate of an edge crack grows as
    /// its depth, so the added compliance as its square; Tada, Paris & Irwin,
    /// *The Stress Analysis of Cracks Handbook*, 3rd ed., 2000, §1 and the
    /// compliance method of §2). Where a level adds nothing (a crack the load
    /// closes) it is linear in `q²`. On a tapered front of the seed-spur
    /// pinion this reads the directly solved body within 0.5 %
    /// (`tests/fe_switch.rs`).
    pub fn cracked(&self, member: Member, tooth: u32, q: f64) -> Vec<f64> {
        let healthy = &self.healthy[member.index()];
        let Some(c) = self
            .cracks
            .iter()
            .find(|c| c.on == member && c.tooth == tooth)
        else {
            return healthy.clone();
        };
        let d = &c.depth_m;
        if d.is_empty() || q <= 0.0 {
            return healthy.clone();
        }
        // The level at or above q (the last one beyond the deepest).
        let hi = d.iter().position(|&x| q <= x).unwrap_or(d.len() - 1);
        let (lo, hi) = if hi == 0 {
            (None, 0)
        } else {
            (Some(hi - 1), hi)
        };
        (0..healthy.len())
            .map(|i| {
                let h = healthy[i];
                let added = |k: usize| c.compliance[k].get(i).copied().unwrap_or(h) - h;
                let (q1, a1) = (d[hi], added(hi));
                let a = match lo {
                    Some(k) if added(k) > 0.0 && a1 > 0.0 => {
                        let p = (a1 / added(k)).ln() / (q1 / d[k]).ln();
                        a1 * (q / q1).powf(p)
                    }
                    Some(k) => {
                        let (q0, a0) = (d[k], added(k));
                        a0 + (a1 - a0) * (q * q - q0 * q0) / (q1 * q1 - q0 * q0)
                    }
                    None => {
                        let p = match d.get(1) {
                            Some(&q2) if a1 > 0.0 && added(1) > 0.0 => {
                                (added(1) / a1).ln() / (q2 / q1).ln()
                            }
                            _ => 2.0,
                        };
                        a1 * (q / q1).powf(p)
                    }
                };
                h + a
            })
            .collect()
    }

    /// `values` at the FE positions read at roll position `s` from the start
    /// of the path (Catmull–Rom between the positions, clamped to the span).
    pub fn at(&self, values: &[f64], s: f64) -> f64 {
        let n = values.len();
        if n < 2 {
            return values.first().copied().unwrap_or(0.0);
        }
        let x = self.span.index(s).min((n - 1) as f64);
        let i = (x.floor() as usize).min(n - 2);
        let t = x - i as f64;
        // Within the piece (approach, path, recess) that holds the interval.
        let (lo, hi) = self.span.piece(i);
        let hi = hi.min(n - 1);
        let p = |k: usize| values[k];
        let (p1, p2) = (p(i), p(i + 1));
        // Ghost points at a piece's ends continue the parabola through its
        // last three positions (exact for a quadratic up to the ends).
        let long = hi - lo >= 2;
        let p0 = if i > lo {
            p(i - 1)
        } else if long {
            3.0 * p1 - 3.0 * p2 + p(i + 2)
        } else {
            2.0 * p1 - p2
        };
        let p3 = if i + 1 < hi {
            p(i + 2)
        } else if long {
            3.0 * p2 - 3.0 * p1 + p0
        } else {
            2.0 * p2 - p1
        };
        0.5 * (2.0 * p1
            + (p2 - p0) * t
            + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t * t
            + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t * t * t)
    }
}

/// Shared tables (the slice counts the convergence tries all use one set).
pub type Shared = Arc<FeTables>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_front_is_one_level_and_a_tapered_one_is_four() {
        assert_eq!(levels(|u| if u < 0.5 { 1e-3 } else { 0.0 }), vec![1e-3]);
        let l = levels(|u| 2e-3 * (1.0 - u));
        assert_eq!(l.len(), MAX_LEVELS);
        assert!((l[3] - 2e-3 * (1.0 - 0.5 / 512.0)).abs() < 1e-15);
        assert!((l[0] - l[3] / 4.0).abs() < 1e-15);
        assert!(levels(|_| 0.0).is_empty());
    }

    #[test]
    fn the_interpolation_is_exact_on_a_quadratic_and_at_the_positions() {
        let t = FeTables {
            span: RollSpan {
                step_m: 0.2,
                before: 0,
                intervals: 10,
                points: 11,
            },
            healthy: [vec![], vec![]],
            cracks: vec![],
            stats: vec![],
            seconds: 0.0,
        };
        // Catmull-Rom reproduces a quadratic exactly, with the parabolic ghosts up to the ends.
        let f = |s: f64| 1.0 + 0.3 * s - 0.2 * s * s;
        let v: Vec<f64> = (0..11).map(|k| f(2.0 * k as f64 / 10.0)).collect();
        for k in 0..11 {
            let s = 2.0 * k as f64 / 10.0;
            assert!((t.at(&v, s) - f(s)).abs() < 1e-14);
        }
        for s in [0.05, 0.33, 0.77, 1.51, 1.97] {
            assert!((t.at(&v, s) - f(s)).abs() < 1e-12, "{s}");
        }
        assert!((t.at(&v, -1.0) - v[0]).abs() < 1e-14);
        assert!((t.at(&v, 5.0) - v[10]).abs() < 1e-14);
    }
}
