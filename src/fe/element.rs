//! The quadratic (P2, 6-node) triangle of 2-D linear elasticity.
//!
//! Nodes: the corners 0, 1, 2 and the edge midpoints 3 (0–1), 4 (1–2),
//! 5 (2–0); straight sides. Shape functions in the barycentric coordinates
//! `L_i` (Zienkiewicz, Taylor & Zhu, *The Finite Element Method: Its Basis
//! and Fundamentals*, 7th ed., §6.5, eq. 6.38):
//! `N_i = L_i (2 L_i − 1)` at the corners, `N_3 = 4 L_0 L_1`,
//! `N_4 = 4 L_1 L_2`, `N_5 = 4 L_2 L_0` at the midpoints.
//!
//! The element stiffness `K_e = ∫ Bᵀ D B dA` has a quadratic integrand on a
//! straight triangle, so the three-point rule at the edge midpoints (weights
//! A/3, exact for degree 2; Zienkiewicz et al., Table 6.3) integrates it
//! exactly. Strain `ε = (ε_xx, ε_yy, γ_xy)`, unit thickness: a force per unit
//! thickness (N/m) gives displacements in m, so compliances come out in m²/N
//! per unit face width.

pub use crate::config::Plane;

/// The elasticity matrix D (σ = D ε) of an isotropic material, per unit
/// thickness. Plane stress: `E/(1 − ν²) [[1, ν, 0], [ν, 1, 0], [0, 0, (1 − ν)/2]]`;
/// plane strain: `E/((1 + ν)(1 − 2ν)) [[1 − ν, ν, 0], [ν, 1 − ν, 0], [0, 0, (1 − 2ν)/2]]`
/// (Timoshenko & Goodier, *Theory of Elasticity*, 3rd ed., §16 and §17).
pub fn elasticity(e_pa: f64, nu: f64, plane: Plane) -> [[f64; 3]; 3] {
    match plane {
        Plane::Stress => {
            let c = e_pa / (1.0 - nu * nu);
            [
                [c, c * nu, 0.0],
                [c * nu, c, 0.0],
                [0.0, 0.0, c * (1.0 - nu) / 2.0],
            ]
        }
        Plane::Strain => {
            let c = e_pa / ((1.0 + nu) * (1.0 - 2.0 * nu));
            [
                [c * (1.0 - nu), c * nu, 0.0],
                [c * nu, c * (1.0 - nu), 0.0],
                [0.0, 0.0, c * (1.0 - 2.0 * nu) / 2.0],
            ]
        }
    }
}

/// Signed area of the triangle (a, b, c): positive when counter-clockwise.
pub fn signed_area(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
}

/// Barycentric coordinates of `p` in the triangle of corners `v`.
pub fn barycentric(v: [[f64; 2]; 3], p: [f64; 2]) -> [f64; 3] {
    let a = signed_area(v[0], v[1], v[2]);
    [
        signed_area(p, v[1], v[2]) / a,
        signed_area(v[0], p, v[2]) / a,
        signed_area(v[0], v[1], p) / a,
    ]
}

/// The six P2 shape functions at barycentric coordinates `l`.
pub fn shape(l: [f64; 3]) -> [f64; 6] {
    [
        l[0] * (2.0 * l[0] - 1.0),
        l[1] * (2.0 * l[1] - 1.0),
        l[2] * (2.0 * l[2] - 1.0),
        4.0 * l[0] * l[1],
        4.0 * l[1] * l[2],
        4.0 * l[2] * l[0],
    ]
}

/// Gradients (∂/∂x, ∂/∂y) of the six shape functions at `l`, for corners `v`.
/// `∇L_i` is constant on a straight triangle: `∇L_0 = (y_1 − y_2, x_2 − x_1)/(2A)`
/// and cyclic.
pub fn shape_gradients(v: [[f64; 2]; 3], l: [f64; 3]) -> [[f64; 2]; 6] {
    let a2 = 2.0 * signed_area(v[0], v[1], v[2]);
    let g = |i: usize| {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        [(v[j][1] - v[k][1]) / a2, (v[k][0] - v[j][0]) / a2]
    };
    let gl = [g(0), g(1), g(2)];
    let mut out = [[0.0; 2]; 6];
    for i in 0..3 {
        for d in 0..2 {
            out[i][d] = (4.0 * l[i] - 1.0) * gl[i][d];
        }
    }
    for (m, (i, j)) in [(0, 1), (1, 2), (2, 0)].into_iter().enumerate() {
        for d in 0..2 {
            out[3 + m][d] = 4.0 * (l[i] * gl[j][d] + l[j] * gl[i][d]);
        }
    }
    out
}

/// The 12 × 12 stiffness matrix of one P2 triangle with corners `v`
/// (counter-clockwise), dofs ordered (u_x, u_y) node by node.
pub fn stiffness(v: [[f64; 2]; 3], d: &[[f64; 3]; 3]) -> [[f64; 12]; 12] {
    let area = signed_area(v[0], v[1], v[2]);
    let mut k = [[0.0; 12]; 12];
    const POINTS: [[f64; 3]; 3] = [[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]];
    for l in POINTS {
        let g = shape_gradients(v, l);
        // B (3 × 12): ε_xx = ∂u/∂x, ε_yy = ∂v/∂y, γ_xy = ∂u/∂y + ∂v/∂x.
        let mut b = [[0.0; 12]; 3];
        for (n, gn) in g.iter().enumerate() {
            b[0][2 * n] = gn[0];
            b[1][2 * n + 1] = gn[1];
            b[2][2 * n] = gn[1];
            b[2][2 * n + 1] = gn[0];
        }
        let w = area / 3.0;
        // DB (3 × 12).
        let mut db = [[0.0; 12]; 3];
        for r in 0..3 {
            for c in 0..12 {
                db[r][c] = d[r][0] * b[0][c] + d[r][1] * b[1][c] + d[r][2] * b[2][c];
            }
        }
        for i in 0..12 {
            for j in 0..12 {
                k[i][j] += w * (b[0][i] * db[0][j] + b[1][i] * db[1][j] + b[2][i] * db[2][j]);
            }
        }
    }
    k
}

/// Strain (ε_xx, ε_yy, γ_xy) at barycentric `l` from the element's nodal
/// displacements `u` (12 values).
pub fn strain(v: [[f64; 2]; 3], l: [f64; 3], u: &[f64; 12]) -> [f64; 3] {
    let g = shape_gradients(v, l);
    let mut e = [0.0; 3];
    for (n, gn) in g.iter().enumerate() {
        let (ux, uy) = (u[2 * n], u[2 * n + 1]);
        e[0] += gn[0] * ux;
        e[1] += gn[1] * uy;
        e[2] += gn[1] * ux + gn[0] * uy;
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_partition_unity_and_reproduce_linear_fields() {
        let v = [[0.1, 0.2], [1.3, 0.1], [0.4, 0.9]];
        let nodes = [
            v[0],
            v[1],
            v[2],
            [(v[0][0] + v[1][0]) / 2.0, (v[0][1] + v[1][1]) / 2.0],
            [(v[1][0] + v[2][0]) / 2.0, (v[1][1] + v[2][1]) / 2.0],
            [(v[2][0] + v[0][0]) / 2.0, (v[2][1] + v[0][1]) / 2.0],
        ];
        let l = [0.2, 0.5, 0.3];
        let n = shape(l);
        assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        // A quadratic field f = x² + xy is reproduced by its nodal values.
        let f = |p: [f64; 2]| p[0] * p[0] + p[0] * p[1];
        let p = [
            l[0] * v[0][0] + l[1] * v[1][0] + l[2] * v[2][0],
            l[0] * v[0][1] + l[1] * v[1][1] + l[2] * v[2][1],
        ];
        let fh: f64 = (0..6).map(|i| n[i] * f(nodes[i])).sum();
        assert!((fh - f(p)).abs() < 1e-13);
        let g = shape_gradients(v, l);
        let gx: f64 = (0..6).map(|i| g[i][0] * f(nodes[i])).sum();
        assert!((gx - (2.0 * p[0] + p[1])).abs() < 1e-12);
    }

    #[test]
    fn element_stiffness_is_symmetric_with_three_rigid_modes() {
        let v = [[0.0, 0.0], [2.0, 0.3], [0.5, 1.1]];
        let d = elasticity(200e9, 0.3, Plane::Stress);
        let k = stiffness(v, &d);
        let nodes = [v[0], v[1], v[2], [1.0, 0.15], [1.25, 0.7], [0.25, 0.55]];
        for i in 0..12 {
            for j in 0..12 {
                assert!((k[i][j] - k[j][i]).abs() < 1e-6 * k[0][0].abs());
            }
        }
        // Rigid translation and rotation give no force.
        type Mode = Box<dyn Fn([f64; 2]) -> [f64; 2]>;
        let modes: [Mode; 3] = [
            Box::new(|_| [1.0, 0.0]),
            Box::new(|_| [0.0, 1.0]),
            Box::new(|p| [-p[1], p[0]]),
        ];
        for m in &modes {
            let u: Vec<f64> = nodes.iter().flat_map(|&p| m(p)).collect();
            for row in &k {
                let f: f64 = row.iter().zip(&u).map(|(a, b)| a * b).sum();
                assert!(f.abs() < 1e-9 * k[0][0].abs());
            }
        }
    }
}
