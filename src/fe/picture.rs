//! A picture of loaded teeth for the recording: the finite-element mesh of
//! tooth 0 and its root, deformed under the run's load (displacements
//! magnified) and coloured by the strain energy density, so that a student
//! sees where a tooth stores its deflection — the fillet's tension and
//! compression, the load point — and why a crack at the root matters.
//! Plain RGBA pixels: `viz` only hands them to the viewer.
//!
//! The strain energy density of plane elasticity is `w = ½ εᵀ D ε` (J/m³),
//! `D` the plane-stress or plane-strain elasticity matrix ([`super::element::elasticity`];
//! Timoshenko & Goodier, *Theory of Elasticity*, 3rd ed., 1970, §5 and §9),
//! taken at each element's centroid and shown on a logarithmic scale over
//! [`DECADES`] decades below the largest value of all panels.

use super::element::{barycentric, elasticity, strain};
use super::{FeError, ToothFe};
use crate::config::Material;

/// Decades of strain energy density the colour scale spans.
pub const DECADES: f64 = 3.0;

/// One panel: a body with tooth 0 loaded at one contact radius.
pub struct Panel<'a, 'b> {
    pub fe: &'b ToothFe<'a>,
    pub name: String,
}

/// The picture: panels side by side, tooth 0 upright in each.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TeethPicture {
    pub width_px: usize,
    pub height_px: usize,
    /// Row-major RGBA, transparent outside the body.
    #[serde(skip)]
    pub rgba: Vec<u8>,
    /// Each panel's name and the pixel column of its centre.
    pub panels: Vec<(String, f64)>,
    /// The displacements are drawn this many times their size.
    pub magnification: f64,
    /// The largest strain energy density (J/m³), the top of the colour scale.
    pub max_energy_density_j_m3: f64,
    /// Millimetres per pixel.
    pub mm_per_px: f64,
    /// The contact radius loaded, m, and the force per unit face width, N/m.
    pub contact_radius_m: f64,
    pub force_per_width_n_per_m: f64,
}

/// The colour of `t` ∈ [0, 1] on a viridis-like ramp (dark blue-violet to
/// yellow; readable on the viewer's dark background).
pub fn ramp(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [72.0, 30.0, 112.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let w = x - i as f64;
    std::array::from_fn(|c| (STOPS[i][c] + w * (STOPS[i + 1][c] - STOPS[i][c])).round() as u8)
}

/// The strain energy density `½ εᵀ D ε` (J/m³) at each element's centroid
/// of `fe`'s mesh for the displacements `u` (all dofs), `d` the elasticity matrix.
pub fn energy_densities(fe: &ToothFe, d: &[[f64; 3]; 3], u: &[f64]) -> Vec<f64> {
    let m = &fe.model.mesh;
    m.triangles
        .iter()
        .map(|t| {
            let v = [m.nodes[t[0]], m.nodes[t[1]], m.nodes[t[2]]];
            let ue: [f64; 12] = std::array::from_fn(|k| u[2 * t[k / 2] + k % 2]);
            let e = strain(v, [1.0 / 3.0; 3], &ue);
            let de: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| d[r][c] * e[c]).sum());
            0.5 * (0..3).map(|r| e[r] * de[r]).sum::<f64>()
        })
        .collect()
}

/// The magnification that draws the largest displacement `u_max` at 4 % of
/// the window's height `window`, rounded down to 1, 2 or 5 × 10ⁿ (1 for no
/// displacement).
fn magnification_for(window: f64, u_max: f64) -> f64 {
    if u_max > 0.0 {
        let raw = 0.04 * window / u_max;
        let e = 10f64.powf(raw.log10().floor());
        [5.0, 2.0, 1.0]
            .into_iter()
            .map(|k| k * e)
            .find(|&k| k <= raw)
            .unwrap_or(e)
    } else {
        1.0
    }
}

/// Draw `panels`, each loaded by `force_per_width_n_per_m` at contact
/// radius `rc` of tooth 0, `height_px` tall.
pub fn teeth_picture(
    panels: &[Panel],
    material: &Material,
    rc: f64,
    force_per_width_n_per_m: f64,
    height_px: usize,
) -> Result<TeethPicture, FeError> {
    let Some(first) = panels.first() else {
        return Err(FeError::Mesh("no panel to draw".into()));
    };
    let g = first.fe.gear;
    // The window in the tooth frame (x along the centreline, outwards): from
    // a tooth height below the root circle to just beyond the tip, and
    // across one pitch (tooth 0, its fillets and the spaces beside it).
    let depth = g.tip_radius_m - g.root_radius_m;
    let (x0, x1) = (g.root_radius_m - 0.9 * depth, g.tip_radius_m + 0.15 * depth);
    let half = 0.5 * std::f64::consts::TAU / g.teeth as f64 * g.root_radius_m;
    let px = (x1 - x0) / height_px as f64;
    let panel_w = (2.0 * half / px).ceil() as usize;
    let gap = height_px / 12;
    let width_px = panels.len() * panel_w + (panels.len() - 1) * gap;
    let d = elasticity(
        material.youngs_modulus_pa,
        material.poisson_ratio,
        first.fe.options.plane,
    );
    // Per panel: displacements and the energy density of every element.
    let mut solved = Vec::new();
    for p in panels {
        let u: Vec<f64> =
            p.fe.displacements(rc)?
                .into_iter()
                .map(|v| v * force_per_width_n_per_m)
                .collect();
        let w = energy_densities(p.fe, &d, &u);
        solved.push((u, w));
    }
    let inside = |q: [f64; 2]| q[0] > x0 && q[0] < x1 && q[1].abs() < half;
    let w_max = solved
        .iter()
        .zip(panels)
        .flat_map(|((_, w), p)| {
            let m = &p.fe.model.mesh;
            m.triangles
                .iter()
                .zip(w)
                .filter(|(t, _)| inside(m.nodes[t[0]]))
                .map(|(_, &w)| w)
        })
        .fold(0.0f64, f64::max);
    // The largest displacement in the window, drawn at 4 % of its height.
    let u_max = solved
        .iter()
        .zip(panels)
        .flat_map(|((u, _), p)| {
            let m = &p.fe.model.mesh;
            (0..m.nodes.len())
                .filter(move |&k| inside(m.nodes[k]))
                .map(move |k| u[2 * k].hypot(u[2 * k + 1]))
        })
        .fold(0.0f64, f64::max);
    let magnification = magnification_for(x1 - x0, u_max);
    let mut rgba = vec![0u8; width_px * height_px * 4];
    let mut names = Vec::new();
    for (k, (p, (u, w))) in panels.iter().zip(&solved).enumerate() {
        let left = k * (panel_w + gap);
        names.push((p.name.clone(), left as f64 + 0.5 * panel_w as f64));
        let m = &p.fe.model.mesh;
        // Tooth frame → pixel: the tooth upright, its loaded flank (y > 0) on the right.
        let to_px = |n: usize| {
            let q = [
                m.nodes[n][0] + magnification * u[2 * n],
                m.nodes[n][1] + magnification * u[2 * n + 1],
            ];
            [left as f64 + (q[1] + half) / px, (x1 - q[0]) / px]
        };
        let mut put = |c: usize, r: usize, rgb: [u8; 3]| {
            if c >= left && c < left + panel_w && r < height_px {
                let i = 4 * (r * width_px + c);
                rgba[i..i + 4].copy_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
            }
        };
        for (t, &wt) in m.triangles.iter().zip(w) {
            if !inside(m.nodes[t[0]]) && !inside(m.nodes[t[1]]) && !inside(m.nodes[t[2]]) {
                continue;
            }
            let v = [to_px(t[0]), to_px(t[1]), to_px(t[2])];
            let level = if w_max > 0.0 && wt > 0.0 {
                1.0 + (wt / w_max).log10() / DECADES
            } else {
                0.0
            };
            let fill = ramp(level);
            // The triangle's pixel span along x (k = 0) or y (k = 1).
            let span = |k: usize| {
                let lo = v.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
                let hi = v.iter().map(|p| p[k]).fold(0.0, f64::max);
                (lo.floor().max(0.0) as usize, hi.ceil() as usize)
            };
            let ((c0, c1), (r0, r1)) = (span(0), span(1));
            for r in r0..=r1.min(height_px.saturating_sub(1)) {
                for c in c0..=c1.min(width_px.saturating_sub(1)) {
                    let l = barycentric(v, [c as f64 + 0.5, r as f64 + 0.5]);
                    if l.iter().all(|&x| x >= -1e-9) {
                        // Element edges a little darker, so the grading shows.
                        let edge = l.iter().fold(f64::INFINITY, |a, &x| a.min(x)) < 0.06;
                        let rgb = if edge {
                            fill.map(|x| (f64::from(x) * 0.6) as u8)
                        } else {
                            fill
                        };
                        put(c, r, rgb);
                    }
                }
            }
        }
        // The outline (crack faces included) in white.
        for b in &m.boundary {
            let (a, e) = (to_px(b[0]), to_px(b[2]));
            let steps = ((e[0] - a[0]).hypot(e[1] - a[1]).ceil() as usize).max(1);
            for s in 0..=steps {
                let f = s as f64 / steps as f64;
                let (c, r) = (a[0] + f * (e[0] - a[0]), a[1] + f * (e[1] - a[1]));
                if c >= 0.0 && r >= 0.0 {
                    put(c as usize, r as usize, [235, 235, 235]);
                }
            }
        }
    }
    Ok(TeethPicture {
        width_px,
        height_px,
        rgba,
        panels: names,
        magnification,
        max_energy_density_j_m3: w_max,
        mm_per_px: px * 1e3,
        contact_radius_m: rc,
        force_per_width_n_per_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_runs_from_dark_to_bright() {
        let lum =
            |c: [u8; 3]| 0.3 * f64::from(c[0]) + 0.59 * f64::from(c[1]) + 0.11 * f64::from(c[2]);
        let mut prev = -1.0;
        for k in 0..=20 {
            let l = lum(ramp(k as f64 / 20.0));
            assert!(l > prev, "{k}");
            prev = l;
        }
        assert_eq!(ramp(-1.0), ramp(0.0));
        assert_eq!(ramp(2.0), [253, 231, 37]);
    }
}
