//! Assembly, the sparse Cholesky factor (`faer`, factored once per body) and
//! what is computed from it: edge tractions, displacements at a point, and
//! crack-face contact.
//!
//! Crack faces in frictionless unilateral contact (Wriggers, *Computational
//! Contact Mechanics*, 2nd ed., §6.3, the Lagrange-multiplier form): for the
//! slit's node pairs `p` the normal gap `g_p = (u_p⁺ − u_p⁻)·n` (n points
//! to the duplicated side, so `g > 0` opens) must satisfy `g ≥ 0`, `λ ≥ 0`,
//! `λ g = 0`, with `λ_p` the contact force pushing the faces apart. With
//! `C` the gap operator (`g = C u`), `W = K⁻¹ Cᵀ` (one solve per pair, with
//! the same factor) and `G = C W`, the gaps are `g = g₀ + G λ` for the
//! open-crack solution `u₀`: a small linear complementarity problem, solved
//! here by projected Gauss–Seidel (G is symmetric positive definite, so it
//! converges; Cottle, Pang & Stone, *The Linear Complementarity Problem*,
//! §5.2), then `u = u₀ + W λ`. The factor is never rebuilt for contact.

use faer::Side;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, Triplet};

use super::FeError;
use super::element::{Plane, elasticity, shape, stiffness};
use super::mesh::Mesh;

/// A body: its mesh, clamped dofs, and the factor of the free-free stiffness.
pub struct Model {
    pub mesh: Mesh,
    /// Compact index of each dof (2 per node), `usize::MAX` when clamped.
    free: Vec<usize>,
    n_free: usize,
    llt: Llt<usize, f64>,
    /// The gap operator C of the slits' node pairs: rows of (dof, coefficient).
    gap_rows: Vec<Vec<(usize, f64)>>,
    /// Crack-face contact: `W = K⁻¹ Cᵀ` and `G = C W`.
    contact: Option<Contact>,
}

struct Contact {
    /// Column p of W, full dofs.
    w: Vec<Vec<f64>>,
    /// G = C W.
    g: Vec<Vec<f64>>,
}

/// Gauss–Legendre nodes and weights on [0, 1] (Newton on the Legendre
/// polynomial; Abramowitz & Stegun 25.4.29).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pm = if n <= 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 - x), 0.5 * w));
    }
    out
}

impl Model {
    /// Assemble and factor `K` for `mesh` with Young's modulus `e_pa`,
    /// Poisson's ratio `nu`; `clamped(node, p)` says which of a node's two
    /// directions are held (at zero). `stiffen(t)` multiplies triangle t's modulus.
    /// With `contact`, the slits' faces get unilateral contact.
    pub fn new(
        mesh: Mesh,
        e_pa: f64,
        nu: f64,
        plane: Plane,
        clamped: impl Fn(usize, [f64; 2]) -> [bool; 2],
        stiffen: impl Fn(usize) -> f64,
        contact: bool,
    ) -> Result<Model, FeError> {
        let nd = 2 * mesh.nodes.len();
        let mut free = vec![usize::MAX; nd];
        let mut n_free = 0;
        for (i, &p) in mesh.nodes.iter().enumerate() {
            let held = clamped(i, p);
            for c in 0..2 {
                if !held[c] {
                    free[2 * i + c] = n_free;
                    n_free += 1;
                }
            }
        }
        if n_free == nd {
            return Err(FeError::Unconstrained);
        }
        if n_free == 0 {
            return Err(FeError::Mesh("every node is clamped".into()));
        }
        let d = elasticity(e_pa, nu, plane);
        let mut trip = Vec::with_capacity(mesh.triangles.len() * 78);
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let f = stiffen(t);
            let k = stiffness(mesh.corners_of(t), &d);
            let dofs: [usize; 12] = std::array::from_fn(|j| free[2 * tri[j / 2] + j % 2]);
            for i in 0..12 {
                if dofs[i] == usize::MAX {
                    continue;
                }
                for j in 0..12 {
                    // Upper triangle: row ≤ column.
                    if dofs[j] == usize::MAX || dofs[i] > dofs[j] {
                        continue;
                    }
                    trip.push(Triplet::new(dofs[i], dofs[j], f * k[i][j]));
                }
            }
        }
        let kff = SparseColMat::<usize, f64>::try_new_from_triplets(n_free, n_free, &trip)
            .map_err(|e| FeError::Solver(format!("assembly: {e:?}")))?;
        let llt = kff
            .sp_cholesky(Side::Upper)
            .map_err(|e| FeError::Solver(format!("Cholesky: {e:?} (a body not held?)")))?;
        let mut model = Model {
            mesh,
            free,
            n_free,
            llt,
            gap_rows: Vec::new(),
            contact: None,
        };
        model.gap_rows = model.gap_operator();
        if contact && !model.gap_rows.is_empty() {
            model.contact = Some(model.contact_operator());
        }
        Ok(model)
    }

    /// Number of free dofs.
    pub fn dofs(&self) -> usize {
        self.n_free
    }

    fn gap_operator(&self) -> Vec<Vec<(usize, f64)>> {
        let mut rows = Vec::new();
        for s in &self.mesh.slits {
            for &[a, b] in &s.pairs {
                let mut r = Vec::new();
                for (node, sign) in [(b, 1.0), (a, -1.0)] {
                    for c in 0..2 {
                        let dof = 2 * node + c;
                        if self.free[dof] != usize::MAX {
                            r.push((dof, sign * s.normal[c]));
                        }
                    }
                }
                if !r.is_empty() {
                    rows.push(r);
                }
            }
        }
        rows
    }

    fn contact_operator(&self) -> Contact {
        let rows = &self.gap_rows;
        let n = rows.len();
        let mut rhs = faer::Mat::<f64>::zeros(self.n_free, n);
        for (p, r) in rows.iter().enumerate() {
            for &(dof, c) in r {
                rhs[(self.free[dof], p)] += c;
            }
        }
        self.llt.solve_in_place(rhs.as_mut());
        let w: Vec<Vec<f64>> = (0..n)
            .map(|p| {
                let mut u = vec![0.0; self.free.len()];
                for (dof, &k) in self.free.iter().enumerate() {
                    if k != usize::MAX {
                        u[dof] = rhs[(k, p)];
                    }
                }
                u
            })
            .collect();
        let g = rows
            .iter()
            .map(|r| {
                (0..n)
                    .map(|q| r.iter().map(|&(dof, c)| c * w[q][dof]).sum())
                    .collect()
            })
            .collect();
        Contact { w, g }
    }

    /// Displacements (all dofs, clamped ones 0) for the load vector `f`
    /// (all dofs), the crack faces in contact if the model has contact.
    pub fn solve(&self, f: &[f64]) -> Vec<f64> {
        self.solve_many(&[f]).pop().unwrap_or_default()
    }

    /// [`Self::solve`] for several load vectors at once (one blocked
    /// triangular solve: about 3 times faster than one by one at 81 loads).
    pub fn solve_many(&self, fs: &[&[f64]]) -> Vec<Vec<f64>> {
        let mut rhs = faer::Mat::<f64>::zeros(self.n_free, fs.len());
        for (j, f) in fs.iter().enumerate() {
            for (dof, &k) in self.free.iter().enumerate() {
                if k != usize::MAX {
                    rhs[(k, j)] = f[dof];
                }
            }
        }
        self.llt.solve_in_place(rhs.as_mut());
        (0..fs.len())
            .map(|j| {
                let mut u = vec![0.0; self.free.len()];
                for (dof, &k) in self.free.iter().enumerate() {
                    if k != usize::MAX {
                        u[dof] = rhs[(k, j)];
                    }
                }
                if let Some(c) = &self.contact {
                    let g0: Vec<f64> = self.gap_rows.iter().map(|r| gap(r, &u)).collect();
                    let lambda = c.multipliers(&g0);
                    for (p, &l) in lambda.iter().enumerate() {
                        if l != 0.0 {
                            for (ui, wi) in u.iter_mut().zip(&c.w[p]) {
                                *ui += l * wi;
                            }
                        }
                    }
                }
                u
            })
            .collect()
    }

    /// The normal gaps of the crack-face pairs for the displacements `u`
    /// (positive open; empty without a slit).
    pub fn crack_gaps(&self, u: &[f64]) -> Vec<f64> {
        self.gap_rows.iter().map(|r| gap(r, u)).collect()
    }

    /// Consistent load vector of the traction `t(x)` (N/m² per unit
    /// thickness) over the boundary edges `edges` (indices into
    /// `mesh.boundary`), `quad` Gauss points per edge.
    pub fn traction_load(
        &self,
        edges: &[usize],
        t: impl Fn([f64; 2]) -> [f64; 2],
        quad: usize,
    ) -> Vec<f64> {
        let mut f = vec![0.0; 2 * self.mesh.nodes.len()];
        let gl = gauss_legendre(quad);
        for &e in edges {
            let [a, m, b] = self.mesh.boundary[e];
            let (pa, pb) = (self.mesh.nodes[a], self.mesh.nodes[b]);
            let len = (pb[0] - pa[0]).hypot(pb[1] - pa[1]);
            for &(s, w) in &gl {
                let x = [pa[0] + s * (pb[0] - pa[0]), pa[1] + s * (pb[1] - pa[1])];
                let tr = t(x);
                let n = [
                    (1.0 - s) * (1.0 - 2.0 * s),
                    4.0 * s * (1.0 - s),
                    s * (2.0 * s - 1.0),
                ];
                for (node, ni) in [(a, n[0]), (m, n[1]), (b, n[2])] {
                    f[2 * node] += w * len * ni * tr[0];
                    f[2 * node + 1] += w * len * ni * tr[1];
                }
            }
        }
        f
    }

    /// Displacement at `p` (interpolated in its triangle), `None` outside the mesh.
    pub fn displacement_at(&self, u: &[f64], p: [f64; 2]) -> Option<[f64; 2]> {
        let (t, l) = self.mesh.locate(p)?;
        let n = shape(l);
        let tri = &self.mesh.triangles[t];
        let mut out = [0.0; 2];
        for (k, &node) in tri.iter().enumerate() {
            out[0] += n[k] * u[2 * node];
            out[1] += n[k] * u[2 * node + 1];
        }
        Some(out)
    }
}

fn gap(row: &[(usize, f64)], u: &[f64]) -> f64 {
    row.iter().map(|&(dof, c)| c * u[dof]).sum()
}

impl Contact {
    /// λ ≥ 0 with g = g₀ + G λ ≥ 0, λ g = 0 (projected Gauss–Seidel).
    fn multipliers(&self, g0: &[f64]) -> Vec<f64> {
        let n = g0.len();
        let mut lambda = vec![0.0; n];
        if g0.iter().all(|&g| g >= 0.0) {
            return lambda;
        }
        let scale = g0.iter().fold(0.0f64, |a, &g| a.max(g.abs()));
        for _ in 0..10_000 {
            let mut change = 0.0f64;
            for p in 0..n {
                let gp = g0[p] + (0..n).map(|q| self.g[p][q] * lambda[q]).sum::<f64>();
                let new = (lambda[p] - gp / self.g[p][p]).max(0.0);
                change = change.max(((new - lambda[p]) * self.g[p][p]).abs());
                lambda[p] = new;
            }
            if change < 1e-12 * scale {
                break;
            }
        }
        lambda
    }
}
