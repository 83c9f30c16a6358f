//! Triangulation of a 2-D domain (constrained Delaunay with Ruppert–Chew
//! refinement, `spade`) and the quadratic mesh built on it.
//!
//! A [`Domain`] is closed boundary loops (already discretised: their spacing
//! sets the local element size at the boundary), open slits (a crack: a
//! polyline from a boundary vertex into the body) and interior seed points
//! (the grading inside). The refinement keeps every inner angle above
//! [`Domain::min_angle_deg`] and every area below [`Domain::max_area_m2`]
//! (Shewchuk, *Delaunay refinement algorithms for triangular mesh
//! generation*, Comput. Geom. 22 (2002) 21–74, the algorithm `spade`
//! adapts). Triangles are kept when their centroid lies inside the domain by
//! the even–odd rule over all loops.
//!
//! A slit is opened after triangulation, as `scripts/fe/gear_fe.py`
//! (`open_slit`) does: its nodes, all but the tip, are duplicated for the
//! triangles on the side of the slit normal `n = (−d_y, d_x)`, giving two
//! coincident traction-free faces.

use std::collections::HashMap;

use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};

use super::FeError;
use super::element::{barycentric, signed_area};

/// The domain to mesh, SI.
#[derive(Debug, Clone, Default)]
pub struct Domain {
    /// Closed loops (the last point is not repeated): the outer boundary and
    /// any holes.
    pub loops: Vec<Vec<[f64; 2]>>,
    /// Open polylines inside the domain whose first point is a vertex of a loop
    /// (a crack mouth) and whose last point is the tip.
    pub slits: Vec<Vec<[f64; 2]>>,
    /// Interior points that set the element size inside.
    pub seeds: Vec<[f64; 2]>,
    /// Smallest inner angle the refinement enforces (≤ 30°).
    pub min_angle_deg: f64,
    /// Largest triangle area.
    pub max_area_m2: f64,
}

/// A slit after opening: the node pairs of its two faces.
#[derive(Debug, Clone, Default)]
pub struct Slit {
    /// (node on the side opposite the normal, its duplicate on the normal's
    /// side), every slit node but the tip, P2 midpoints included.
    pub pairs: Vec<[usize; 2]>,
    /// Unit normal of the slit (pointing to the duplicated side).
    pub normal: [f64; 2],
    /// Mouth and tip.
    pub mouth_m: [f64; 2],
    pub tip_m: [f64; 2],
}

/// A mesh of P2 triangles. Nodes `0..corners` are triangle corners, the rest
/// edge midpoints.
#[derive(Debug, Clone)]
pub struct Mesh {
    pub nodes: Vec<[f64; 2]>,
    /// Corner nodes 0..3, midpoints 3 (0–1), 4 (1–2), 5 (2–0); counter-clockwise.
    pub triangles: Vec<[usize; 6]>,
    pub corners: usize,
    /// Boundary edges (corner, midpoint, corner), the domain on their left;
    /// the faces of slits included.
    pub boundary: Vec<[usize; 3]>,
    pub slits: Vec<Slit>,
}

/// A slit opened on a [`LinearMesh`]: its (original, duplicate) corner
/// pairs, mouth and tip.
pub type OpenedSlit = (Vec<[usize; 2]>, [f64; 2], [f64; 2]);

/// Linear triangles: corner coordinates and connectivity (counter-clockwise).
#[derive(Debug, Clone)]
pub struct LinearMesh {
    pub nodes: Vec<[f64; 2]>,
    pub triangles: Vec<[usize; 3]>,
}

pub fn inside_loops(loops: &[Vec<[f64; 2]>], p: [f64; 2]) -> bool {
    let mut odd = false;
    for l in loops {
        let n = l.len();
        for i in 0..n {
            let (a, b) = (l[i], l[(i + 1) % n]);
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if x > p[0] {
                    odd = !odd;
                }
            }
        }
    }
    odd
}

/// Constrained Delaunay triangulation of `domain` with quality refinement.
pub fn triangulate(domain: &Domain) -> Result<LinearMesh, FeError> {
    let mut pts: Vec<Point2<f64>> = Vec::new();
    let mut edges: Vec<[usize; 2]> = Vec::new();
    let mut index: HashMap<[u64; 2], usize> = HashMap::new();
    let mut add = |p: [f64; 2], pts: &mut Vec<Point2<f64>>| -> usize {
        let key = [p[0].to_bits(), p[1].to_bits()];
        *index.entry(key).or_insert_with(|| {
            pts.push(Point2::new(p[0], p[1]));
            pts.len() - 1
        })
    };
    for l in &domain.loops {
        if l.len() < 3 {
            return Err(FeError::Mesh(
                "a boundary loop has fewer than 3 points".into(),
            ));
        }
        let ids: Vec<usize> = l.iter().map(|&p| add(p, &mut pts)).collect();
        for i in 0..ids.len() {
            edges.push([ids[i], ids[(i + 1) % ids.len()]]);
        }
    }
    for s in &domain.slits {
        let ids: Vec<usize> = s.iter().map(|&p| add(p, &mut pts)).collect();
        for w in ids.windows(2) {
            edges.push([w[0], w[1]]);
        }
    }
    for &p in &domain.seeds {
        add(p, &mut pts);
    }
    let n_input = pts.len();
    let mut conflicts = 0usize;
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::try_bulk_load_cdt(pts, edges, |_| conflicts += 1)
            .map_err(|e| FeError::Mesh(format!("triangulation failed: {e:?}")))?;
    if conflicts > 0 {
        return Err(FeError::Mesh(format!(
            "{conflicts} boundary segments cross one another"
        )));
    }
    if cdt.num_vertices() != n_input {
        return Err(FeError::Mesh("duplicate input points".into()));
    }
    let params = RefinementParameters::<f64>::new()
        .with_angle_limit(AngleLimit::from_deg(domain.min_angle_deg.min(30.0)))
        .with_max_allowed_area(domain.max_area_m2)
        .with_max_additional_vertices(20 * n_input + 10_000);
    let result = cdt.refine(params);
    if !result.refinement_complete {
        return Err(FeError::Mesh(
            "the quality refinement ran out of vertices".into(),
        ));
    }
    let mut renum = vec![usize::MAX; cdt.num_vertices()];
    let mut nodes = Vec::new();
    let mut triangles = Vec::new();
    for f in cdt.inner_faces() {
        let vs = f.vertices();
        let p = vs.map(|v| {
            let q = v.position();
            [q.x, q.y]
        });
        let c = [
            (p[0][0] + p[1][0] + p[2][0]) / 3.0,
            (p[0][1] + p[1][1] + p[2][1]) / 3.0,
        ];
        if !inside_loops(&domain.loops, c) {
            continue;
        }
        let mut t = [0usize; 3];
        for (k, v) in vs.iter().enumerate() {
            let i = v.fix().index();
            if renum[i] == usize::MAX {
                renum[i] = nodes.len();
                nodes.push(p[k]);
            }
            t[k] = renum[i];
        }
        if signed_area(nodes[t[0]], nodes[t[1]], nodes[t[2]]) < 0.0 {
            t.swap(1, 2);
        }
        triangles.push(t);
    }
    if triangles.is_empty() {
        return Err(FeError::Mesh("no triangle inside the domain".into()));
    }
    Ok(LinearMesh { nodes, triangles })
}

fn on_segment(p: [f64; 2], s: [f64; 2], t: [f64; 2]) -> Option<f64> {
    let d = [t[0] - s[0], t[1] - s[1]];
    let len = d[0].hypot(d[1]);
    let (dx, dy) = (d[0] / len, d[1] / len);
    let r = [p[0] - s[0], p[1] - s[1]];
    let along = r[0] * dx + r[1] * dy;
    let off = -r[0] * dy + r[1] * dx;
    (off.abs() < 1e-9 * len && along > -1e-9 * len && along < len * (1.0 - 1e-9)).then_some(along)
}

impl LinearMesh {
    /// Open the slit of polyline `slit` (mouth first, tip last): duplicate its
    /// nodes but the tip for the triangles on the normal's side. Returns the
    /// (original, duplicate) corner pairs. The slit is taken as the straight
    /// segment mouth–tip (the cracks here are straight).
    pub fn open_slit(&mut self, slit: &[[f64; 2]]) -> Result<Vec<[usize; 2]>, FeError> {
        let (s, t) = match (slit.first(), slit.last()) {
            (Some(&s), Some(&t)) if slit.len() >= 2 => (s, t),
            _ => return Err(FeError::Mesh("a slit needs two points".into())),
        };
        let len = (t[0] - s[0]).hypot(t[1] - s[1]);
        let n = [-(t[1] - s[1]) / len, (t[0] - s[0]) / len];
        let on: Vec<usize> = (0..self.nodes.len())
            .filter(|&i| on_segment(self.nodes[i], s, t).is_some())
            .collect();
        if on.len() < 2 {
            return Err(FeError::Mesh("the slit has no nodes in the mesh".into()));
        }
        let mut dup = HashMap::new();
        let mut pairs = Vec::new();
        for &i in &on {
            let j = self.nodes.len();
            self.nodes.push(self.nodes[i]);
            dup.insert(i, j);
            pairs.push([i, j]);
        }
        for tri in &mut self.triangles {
            let p = tri.map(|i| self.nodes[i]);
            let c = [
                (p[0][0] + p[1][0] + p[2][0]) / 3.0 - s[0],
                (p[0][1] + p[1][1] + p[2][1]) / 3.0 - s[1],
            ];
            if c[0] * n[0] + c[1] * n[1] > 0.0 {
                for v in tri.iter_mut() {
                    if let Some(&j) = dup.get(v) {
                        *v = j;
                    }
                }
            }
        }
        Ok(pairs)
    }

    /// The P2 mesh: a midpoint node on every edge (shared by its two triangles),
    /// the boundary edges, and the slits' node pairs (`slits`: the corner
    /// pairs from [`LinearMesh::open_slit`] with each slit's mouth and tip).
    pub fn quadratic(self, slits: Vec<OpenedSlit>) -> Mesh {
        let corners = self.nodes.len();
        let mut nodes = self.nodes;
        let mut mid: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
        let mut triangles = Vec::with_capacity(self.triangles.len());
        for t in &self.triangles {
            let mut m = [0usize; 3];
            for (k, (a, b)) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
                .into_iter()
                .enumerate()
            {
                let key = (a.min(b), a.max(b));
                let e = mid.entry(key).or_insert_with(|| {
                    let (pa, pb) = (nodes[a], nodes[b]);
                    nodes.push([(pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0]);
                    (nodes.len() - 1, 0)
                });
                e.1 += 1;
                m[k] = e.0;
            }
            triangles.push([t[0], t[1], t[2], m[0], m[1], m[2]]);
        }
        let mut boundary = Vec::new();
        for t in &triangles {
            for (a, m, b) in [(t[0], t[3], t[1]), (t[1], t[4], t[2]), (t[2], t[5], t[0])] {
                if mid[&(a.min(b), a.max(b))].1 == 1 {
                    boundary.push([a, m, b]);
                }
            }
        }
        let slits = slits
            .into_iter()
            .map(|(corner_pairs, mouth, tip)| {
                let len = (tip[0] - mouth[0]).hypot(tip[1] - mouth[1]);
                let normal = [-(tip[1] - mouth[1]) / len, (tip[0] - mouth[0]) / len];
                let mut pairs = corner_pairs;
                // The midpoints of the slit's edges: the two faces' edges have
                // the same end positions.
                let key = |i: usize| [nodes[i][0].to_bits(), nodes[i][1].to_bits()];
                let mut by_key: HashMap<[[u64; 2]; 2], Vec<usize>> = HashMap::new();
                for &[a, m, b] in &boundary {
                    let on = |i: usize| on_segment(nodes[i], mouth, tip).is_some();
                    if (on(a) || on(b)) && on(m) {
                        let (ka, kb) = (key(a), key(b));
                        by_key
                            .entry(if ka < kb { [ka, kb] } else { [kb, ka] })
                            .or_default()
                            .push(m);
                    }
                }
                for ms in by_key.values() {
                    if let [m1, m2] = ms[..] {
                        // Order as (opposite side, normal side): the duplicate side's
                        // edge uses a duplicated node.
                        pairs.push(order_pair(&nodes, m1, m2, normal, &triangles));
                    }
                }
                Slit {
                    pairs,
                    normal,
                    mouth_m: mouth,
                    tip_m: tip,
                }
            })
            .collect();
        Mesh {
            nodes,
            triangles,
            corners,
            boundary,
            slits,
        }
    }
}

/// Order two coincident midpoint nodes as (the one whose triangle lies
/// opposite the normal, the one on the normal's side).
fn order_pair(
    nodes: &[[f64; 2]],
    m1: usize,
    m2: usize,
    normal: [f64; 2],
    triangles: &[[usize; 6]],
) -> [usize; 2] {
    let side = |m: usize| {
        triangles
            .iter()
            .find(|t| t[3..].contains(&m))
            .map(|t| {
                let c = [
                    (nodes[t[0]][0] + nodes[t[1]][0] + nodes[t[2]][0]) / 3.0 - nodes[m][0],
                    (nodes[t[0]][1] + nodes[t[1]][1] + nodes[t[2]][1]) / 3.0 - nodes[m][1],
                ];
                c[0] * normal[0] + c[1] * normal[1]
            })
            .unwrap_or(0.0)
    };
    if side(m1) > 0.0 { [m2, m1] } else { [m1, m2] }
}

impl Mesh {
    /// Corner coordinates of triangle `t`.
    pub fn corners_of(&self, t: usize) -> [[f64; 2]; 3] {
        let tri = &self.triangles[t];
        [self.nodes[tri[0]], self.nodes[tri[1]], self.nodes[tri[2]]]
    }

    /// The triangle containing `p` and its barycentric coordinates.
    pub fn locate(&self, p: [f64; 2]) -> Option<(usize, [f64; 3])> {
        let mut best: Option<(usize, [f64; 3], f64)> = None;
        for t in 0..self.triangles.len() {
            let l = barycentric(self.corners_of(t), p);
            let worst = l[0].min(l[1]).min(l[2]);
            if worst >= 0.0 {
                return Some((t, l));
            }
            if best.is_none_or(|b| worst > b.2) {
                best = Some((t, l, worst));
            }
        }
        // On an edge within round-off.
        best.filter(|b| b.2 > -1e-9).map(|b| (b.0, b.1))
    }

    /// Total area.
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let v = self.corners_of(t);
                signed_area(v[0], v[1], v[2])
            })
            .sum()
    }
}
