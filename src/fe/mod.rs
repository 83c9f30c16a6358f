//! Tooth compliance from a 2-D finite-element model of the gear body.
//!
//! The body of one gear (every tooth, the root, the bore) is meshed from the
//! program's own profile ([`crate::gear::ToothProfile`]) with quadratic
//! (P2, 6-node) triangles graded towards the loaded tooth 0 ([`body`],
//! [`mesh`], [`element`]), clamped at the bore, in plane stress (or plane
//! strain), and its stiffness is factored once by a sparse Cholesky
//! decomposition ([`solve`], `faer`); every load position is then one
//! right-hand side. The definitions are those of the Python reference
//! (`scripts/fe/gear_fe.py`, `femcore.py`) and of the beam models
//! ([`crate::stiffness::profile_export`]):
//!
//! * the load acts on the loaded flank at the contact point of radius `r_c`,
//!   along the line of action, direction `(−sin α1, −cos α1)` in the tooth
//!   frame, spread as an elliptic pressure over a patch of half width
//!   [`FeOptions::patch_half_width_m`] (0.25 mm, about the Hertz half width
//!   of the seed pair; the result is insensitive to it by Saint-Venant's
//!   principle) and scaled to a unit resultant along the load;
//! * the compliance is the displacement along the load of the point where
//!   the force line crosses tooth 0's centreline, `(x_c − y_c tan α1, 0)`
//!   (Sainsot et al., J. Mech. Des. 126 (2004) 748–752, the `u_f` of their
//!   eq. 4), per unit force per unit face width (m²/N);
//! * the Hertz contact compliance is not in it: it stays analytic
//!   ([`crate::stiffness::pe::hertz_compliance`]).
//!
//! Faults are geometry ([`Tooth0`]): a broken tooth has its material above
//! the break radius removed; a crack is a slit with duplicated nodes whose
//! faces are in frictionless unilateral contact (a closing crack does not
//! overlap), and the load patch never lies on a crack face.

pub mod body;
pub mod element;
pub mod mesh;
pub mod picture;
pub mod solve;

use std::time::Instant;

pub use body::{Sizes, Tooth0};
pub use element::Plane;

use crate::config::Material;
use crate::gear::GearGeom;
use crate::gear::fault::Crack;
use crate::stiffness::pe::{CrackGeom, ToothBeam, ToothModel};

/// Why a finite-element model could not be built or evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeError {
    /// The domain could not be meshed (crossing boundary segments, a
    /// degenerate outline, a refinement that did not finish): the geometry
    /// or the element sizes are unusable.
    #[error("finite-element mesh: {0}")]
    Mesh(String),
    /// No node is held: the body would move as a rigid body.
    #[error("finite-element model: no node is clamped (the bore must hold the body)")]
    Unconstrained,
    /// The sparse factorisation failed (a stiffness that is not positive definite).
    #[error("finite-element solver: {0}")]
    Solver(String),
    /// A contact position whose load point or centreline point is not on the
    /// body (above a break, outside the tooth).
    #[error("contact radius {:.3} mm: {what}", radius_m * 1e3)]
    Position { radius_m: f64, what: String },
}

/// Mesh size and model options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeOptions {
    pub sizes: Sizes,
    pub plane: Plane,
    /// Unilateral contact of the crack faces (off: traction-free faces that
    /// may overlap, as the Python reference).
    pub crack_contact: bool,
    pub patch_half_width_m: f64,
    /// Smallest inner angle of the refined triangulation.
    pub min_angle_deg: f64,
}

impl FeOptions {
    /// The default: base size `h` = 0.4 mm scaled by the module
    /// (`h = m_n / 8`, 0.4 mm for the seed pair's 3.175 mm), the default
    /// size rules ([`Sizes::default_for`]), plane stress, crack contact on.
    pub fn for_module(normal_module_m: f64) -> FeOptions {
        FeOptions::with_h(normal_module_m / 8.0)
    }

    /// Options with base element size `h_m` ([`Sizes::default_for`]).
    pub fn with_h(h_m: f64) -> FeOptions {
        FeOptions {
            sizes: Sizes::default_for(h_m),
            plane: Plane::Stress,
            crack_contact: true,
            patch_half_width_m: 0.25e-3,
            min_angle_deg: 28.0,
        }
    }
}

/// Counts and times of one body model.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct FeStats {
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    pub mesh_s: f64,
    pub factor_s: f64,
}

/// The loaded tooth 0 of one gear body, factored.
pub struct ToothFe<'a> {
    gear: &'a GearGeom,
    beam: ToothModel<'a>,
    model: solve::Model,
    options: FeOptions,
    tooth0: Tooth0,
    pub stats: FeStats,
}

impl<'a> ToothFe<'a> {
    /// Build and factor the body of `gear` with tooth 0 as `tooth0`.
    pub fn new(
        gear: &'a GearGeom,
        material: &Material,
        tooth0: Tooth0,
        options: FeOptions,
    ) -> Result<ToothFe<'a>, FeError> {
        let t0 = Instant::now();
        let body = body::Body {
            gear,
            tooth0,
            sizes: options.sizes,
        };
        let domain = body.domain(options.min_angle_deg);
        let mut lin = mesh::triangulate(&domain)?;
        let mut slits = Vec::new();
        for s in &domain.slits {
            let pairs = lin.open_slit(s)?;
            if let (Some(&m), Some(&t)) = (s.first(), s.last()) {
                slits.push((pairs, m, t));
            }
        }
        let mesh = lin.quadratic(slits);
        let mesh_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let rb = gear.bore_radius_m * (1.0 + 1e-6);
        let elements = mesh.triangles.len();
        let nodes = mesh.nodes.len();
        let model = solve::Model::new(
            mesh,
            material.youngs_modulus_pa,
            material.poisson_ratio,
            options.plane,
            |_, p| [p[0].hypot(p[1]) < rb; 2],
            |_| 1.0,
            options.crack_contact,
        )?;
        let stats = FeStats {
            elements,
            nodes,
            dofs: model.dofs(),
            mesh_s,
            factor_s: t1.elapsed().as_secs_f64(),
        };
        Ok(ToothFe {
            gear,
            beam: ToothModel::new(gear, material, ToothBeam::RealProfile, false),
            model,
            options,
            tooth0,
            stats,
        })
    }

    /// Tooth 0 with `crack` (placed as [`CrackGeom`] places it, then moved
    /// onto the meshed outline at the same radius with its direction and depth
    /// kept: where the flank table follows the involute below the form circle
    /// (a root circle above the base circle, the seed gear's 48 teeth) the
    /// fillet point of the critical section lies up to 0.1 mm outside the
    /// outline; on the seed pinion the move is below 1 µm).
    pub fn cracked(
        gear: &'a GearGeom,
        material: &Material,
        crack: &Crack,
        options: FeOptions,
    ) -> Result<ToothFe<'a>, FeError> {
        let c = CrackGeom::new(gear, crack);
        let rs = c.start_m[0].hypot(c.start_m[1]);
        let th = gear.profile.half_angle_at(rs);
        let mouth = [rs * th.cos(), rs * th.sin()];
        let shift = [mouth[0] - c.start_m[0], mouth[1] - c.start_m[1]];
        let tooth0 = Tooth0::Cracked {
            start_m: mouth,
            tip_m: [c.tip_m[0] + shift[0], c.tip_m[1] + shift[1]],
        };
        ToothFe::new(gear, material, tooth0, options)
    }

    /// The solved model (mesh, displacements at points).
    pub fn model(&self) -> &solve::Model {
        &self.model
    }

    /// Load point, unit load direction and centreline point of a contact at
    /// radius `rc` (the definitions of [`crate::stiffness::profile_export`]).
    pub fn load_geometry(&self, rc: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let (a1, xc, yc) = self.beam.contact(rc);
        ([xc, yc], [-a1.sin(), -a1.cos()], [xc - yc * a1.tan(), 0.0])
    }

    /// The displacement field (all dofs) of a unit load per unit width at `rc`.
    pub fn displacements(&self, rc: f64) -> Result<Vec<f64>, FeError> {
        Ok(self.model.solve(&self.load_vector(rc)?))
    }

    /// The load vector (all dofs) of a unit load per unit width at `rc`: an
    /// elliptic pressure along the load over the flank within the patch half
    /// width of the load point, scaled to a unit resultant along the load.
    pub fn load_vector(&self, rc: f64) -> Result<Vec<f64>, FeError> {
        let err = |what: &str| FeError::Position {
            radius_m: rc,
            what: what.into(),
        };
        if let Tooth0::Broken { break_radius_m } = self.tooth0
            && rc >= break_radius_m
        {
            return Err(err("above the break: no material"));
        }
        if rc > self.gear.tip_radius_m || rc < self.gear.root_radius_m {
            return Err(err("not on the flank"));
        }
        let (pc, d, _) = self.load_geometry(rc);
        let a = self.options.patch_half_width_m;
        let m = &self.model.mesh;
        let slit_face = |i: usize| {
            m.slits.iter().any(|s| {
                let p = m.nodes[m.boundary[i][1]];
                let (st, tp) = (s.mouth_m, s.tip_m);
                let l = (tp[0] - st[0]).hypot(tp[1] - st[1]);
                let r = [p[0] - st[0], p[1] - st[1]];
                let along = (r[0] * (tp[0] - st[0]) + r[1] * (tp[1] - st[1])) / l;
                let off = (r[0] * (tp[1] - st[1]) - r[1] * (tp[0] - st[0])) / l;
                off.abs() < 1e-9 * l && along > -1e-12 && along < l
            })
        };
        let edges: Vec<usize> = (0..m.boundary.len())
            .filter(|&i| {
                let p = m.nodes[m.boundary[i][1]];
                p[1] > 0.0 && (p[0] - pc[0]).hypot(p[1] - pc[1]) < 1.5 * a && !slit_face(i)
            })
            .collect();
        if edges.is_empty() {
            return Err(err("no boundary edge under the load patch"));
        }
        let trac = |x: [f64; 2]| {
            let s = (x[0] - pc[0]).hypot(x[1] - pc[1]) / a;
            let p = (1.0 - s * s).max(0.0).sqrt();
            [d[0] * p, d[1] * p]
        };
        let mut f = self.model.traction_load(&edges, trac, 16);
        let res: f64 = f.chunks(2).map(|c| c[0] * d[0] + c[1] * d[1]).sum();
        if res <= 0.0 {
            return Err(err("the load patch carries no load"));
        }
        for v in &mut f {
            *v /= res;
        }
        Ok(f)
    }

    /// Tooth compliance (m²/N per unit face width) of a contact at radius `rc`.
    pub fn compliance(&self, rc: f64) -> Result<f64, FeError> {
        self.compliances(&[rc]).map(|c| c[0])
    }

    /// [`Self::compliance`] at every radius of `rc`, the loads solved together.
    pub fn compliances(&self, rc: &[f64]) -> Result<Vec<f64>, FeError> {
        let loads = rc
            .iter()
            .map(|&r| self.load_vector(r))
            .collect::<Result<Vec<_>, FeError>>()?;
        let refs: Vec<&[f64]> = loads.iter().map(Vec::as_slice).collect();
        let us = self.model.solve_many(&refs);
        rc.iter()
            .zip(&us)
            .map(|(&r, u)| {
                let (_, d, q) = self.load_geometry(r);
                let uq = self.model.displacement_at(u, q).ok_or(FeError::Position {
                    radius_m: r,
                    what: "the centreline point is outside the body".into(),
                })?;
                Ok(uq[0] * d[0] + uq[1] * d[1])
            })
            .collect()
    }
}

/// The tooth compliances of one gear along its path of contact: healthy and,
/// with `crack`, cracked (m²/N per unit face width).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PathCompliance {
    /// Contact radius on this gear at each position.
    pub contact_radius_m: Vec<f64>,
    pub healthy: Vec<f64>,
    pub cracked: Option<Vec<f64>>,
    pub stats: Vec<FeStats>,
}

/// Both gears of `pair`, each body healthy and (with `crack` on its tooth 0)
/// cracked, `n` positions at `(i + ½)/n` of the path of contact; the bodies
/// are built in parallel. The element size of each gear is
/// [`FeOptions::for_module`] of the pair's normal module unless `h_m` is given.
pub fn pair_compliances(
    pair: &crate::gear::GearPair,
    material: &Material,
    crack: Option<&Crack>,
    h_m: Option<f64>,
    n: usize,
) -> Result<[PathCompliance; 2], FeError> {
    use rayon::prelude::*;
    let options = h_m.map_or_else(
        || FeOptions::for_module(pair.normal_module_m),
        FeOptions::with_h,
    );
    let path = pair.path_of_contact_m();
    let radii = |i: usize| -> Vec<f64> {
        (0..n)
            .map(|k| pair.contact_radii(pair.roll_start_m + path * (k as f64 + 0.5) / n as f64)[i])
            .collect()
    };
    let jobs: Vec<(usize, bool)> = (0..2)
        .flat_map(|i| std::iter::once((i, false)).chain(crack.map(|_| (i, true))))
        .collect();
    let results: Vec<Result<(Vec<f64>, FeStats), FeError>> = jobs
        .par_iter()
        .map(|&(i, cracked)| {
            let g = &pair.gears[i];
            let fe = match (cracked, crack) {
                (true, Some(c)) => ToothFe::cracked(g, material, c, options)?,
                _ => ToothFe::new(g, material, Tooth0::Healthy, options)?,
            };
            let c = radii(i)
                .into_iter()
                .map(|rc| fe.compliance(rc))
                .collect::<Result<Vec<f64>, FeError>>()?;
            Ok((c, fe.stats))
        })
        .collect();
    let mut out: [PathCompliance; 2] = std::array::from_fn(|i| PathCompliance {
        contact_radius_m: radii(i),
        healthy: Vec::new(),
        cracked: None,
        stats: Vec::new(),
    });
    for (&(i, cracked), r) in jobs.iter().zip(results) {
        let (c, stats) = r?;
        out[i].stats.push(stats);
        if cracked {
            out[i].cracked = Some(c);
        } else {
            out[i].healthy = c;
        }
    }
    Ok(out)
}
