//! Composite Gauss–Legendre quadrature (8 points per panel) with a
//! panel-doubling convergence test.

/// Nodes and weights of the 8-point Gauss–Legendre rule on [−1, 1]
/// (Abramowitz & Stegun, Table 25.4).
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// ∫_a^b f with `panels` equal panels of 8-point Gauss–Legendre.
/// `f` may return several integrands at once.
pub fn integrate<const N: usize>(
    f: impl Fn(f64) -> [f64; N],
    a: f64,
    b: f64,
    panels: usize,
) -> [f64; N] {
    let mut acc = [0.0; N];
    if b <= a {
        return acc;
    }
    let h = (b - a) / panels as f64;
    for p in 0..panels {
        let lo = a + h * p as f64;
        let mid = lo + 0.5 * h;
        for &(x, w) in &GL8 {
            let v = f(mid + 0.5 * h * x);
            for k in 0..N {
                acc[k] += 0.5 * h * w * v[k];
            }
        }
    }
    acc
}

/// Doubles the panel count from `start` until the largest relative change of
/// any component is below `rel_tol`; returns the value and the panels used.
pub fn integrate_converged<const N: usize>(
    f: impl Fn(f64) -> [f64; N] + Copy,
    a: f64,
    b: f64,
    start: usize,
    rel_tol: f64,
) -> ([f64; N], usize, f64) {
    let mut p = start.max(1);
    let mut prev = integrate(f, a, b, p);
    loop {
        let next = integrate(f, a, b, 2 * p);
        let change = (0..N)
            .map(|k| {
                let scale = next[k].abs().max(1e-300);
                (next[k] - prev[k]).abs() / scale
            })
            .fold(0.0, f64::max);
        p *= 2;
        if change < rel_tol || p >= 1024 {
            return (next, p, change);
        }
        prev = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_of_degree_15_is_exact_on_one_panel() {
        let [v] = integrate(|x: f64| [x.powi(15) + 3.0 * x.powi(14)], 0.0, 2.0, 1);
        let exact = 2f64.powi(16) / 16.0 + 3.0 * 2f64.powi(15) / 15.0;
        assert!((v - exact).abs() / exact < 1e-13, "{v} vs {exact}");
    }

    #[test]
    fn converged_integral_of_a_singular_like_function() {
        // ∫_0^1 1/(x+0.01)^2 dx = 1/0.01 − 1/1.01
        let (v, panels, _) =
            integrate_converged(|x: f64| [1.0 / (x + 0.01).powi(2)], 0.0, 1.0, 1, 1e-10);
        let exact = 100.0 - 1.0 / 1.01;
        assert!((v[0] - exact).abs() / exact < 1e-9);
        assert!(panels > 2);
    }
}
