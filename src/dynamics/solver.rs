//! Time integrators over a fixed-size state: classical RK4 (one step) and an
//! adaptive Dormand–Prince 5(4) with dense output.
//!
//! * RK4: Kutta (1901); any numerical-analysis text, e.g. Hairer, Nørsett &
//!   Wanner, *Solving Ordinary Differential Equations I*, 2nd ed. (1993), §II.1.
//!   The mesh excitation is passed per stage (start, middle, end of the step)
//!   so that the caller decides where a stiffness jump is sampled.
//! * Dormand & Prince, "A family of embedded Runge–Kutta formulae",
//!   J. Comput. Appl. Math. 6 (1980) 19–26: the 7-stage FSAL tableau, 5th-order
//!   solution, 4th-order embedded error estimate; error norm and step-size
//!   control of Hairer, Nørsett & Wanner (1993) §II.4 (safety 0.9, factor in
//!   [0.2, 5]). Dense output: the 4th-order continuous extension of
//!   Shampine, "Some practical Runge–Kutta formulas", Math. Comp. 46 (1986)
//!   135–150, in the form of Hairer et al.'s DOPRI5 (`CONTD5`).

/// One classical RK4 step of `y' = f(t, y, ex)` from `t` to `t + h`, with the
/// excitation `ex[0]` at the start, `ex[1]` at the middle and `ex[2]` at the
/// end. `k1`: the first stage `f(t, y, ex[0])` when the caller already has it
/// (it evaluated the right-hand side at the grid point to record it): three
/// evaluations instead of four, the same result.
#[inline(always)]
pub fn rk4_step<const N: usize, E>(
    y: &mut [f64; N],
    t: f64,
    h: f64,
    ex: &[E; 3],
    k1: Option<&[f64; N]>,
    f: impl Fn(f64, &[f64; N], &E) -> [f64; N],
) {
    let k1 = match k1 {
        Some(k1) => *k1,
        None => f(t, y, &ex[0]),
    };
    let k2 = f(t + 0.5 * h, &axpy(y, &k1, 0.5 * h), &ex[1]);
    let k3 = f(t + 0.5 * h, &axpy(y, &k2, 0.5 * h), &ex[1]);
    let k4 = f(t + h, &axpy(y, &k3, h), &ex[2]);
    for i in 0..N {
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[inline(always)]
fn axpy<const N: usize>(y: &[f64; N], k: &[f64; N], h: f64) -> [f64; N] {
    std::array::from_fn(|i| y[i] + h * k[i])
}

/// Linear combination `y + h Σ c_j k_j`.
#[inline(always)]
fn comb<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    std::array::from_fn(|i| y[i] + h * terms.iter().map(|(c, k)| c * k[i]).sum::<f64>())
}

/// The adaptive step fell below the resolution of the time variable.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the adaptive step fell to {step_s:.3e} s at t = {time_s:.6} s")]
pub struct StepUnderflow {
    pub time_s: f64,
    pub step_s: f64,
}

/// Adaptive Dormand–Prince 5(4) integrator that is asked for the state at
/// increasing output times and interpolates them with its dense output.
pub struct DormandPrince<const N: usize> {
    t: f64,
    y: [f64; N],
    /// f(t, y) (first-same-as-last).
    k1: [f64; N],
    h: f64,
    rtol: f64,
    atol: [f64; N],
    hmax: f64,
    /// Start, length and continuous-extension coefficients of the last accepted step.
    t0: f64,
    h0: f64,
    cont: [[f64; N]; 5],
    pub accepted: u64,
    pub rejected: u64,
    pub evaluations: u64,
}

// Dormand & Prince (1980), Table 2 (RK5(4)7M).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A21: f64 = 1.0 / 5.0;
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// 5th-order weights (also the 7th stage's row: FSAL).
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// 5th minus 4th-order weights (the error estimate).
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Shampine's dense-output weights (DOPRI5 `D1..D7`; D2 = 0).
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

impl<const N: usize> DormandPrince<N> {
    /// Start at `(t, y)` with a first trial step `h`, relative tolerance `rtol`,
    /// absolute tolerances `atol` per component and largest step `hmax`.
    pub fn new(
        t: f64,
        y: [f64; N],
        h: f64,
        rtol: f64,
        atol: [f64; N],
        hmax: f64,
        f: &impl Fn(f64, &[f64; N]) -> [f64; N],
    ) -> Self {
        let k1 = f(t, &y);
        DormandPrince {
            t,
            y,
            k1,
            h: h.min(hmax),
            rtol,
            atol,
            hmax,
            t0: t,
            h0: 0.0,
            cont: [y, [0.0; N], [0.0; N], [0.0; N], [0.0; N]],
            accepted: 0,
            rejected: 0,
            evaluations: 1,
        }
    }

    /// The state at `target` (≥ the previous target), stepping as far as needed.
    pub fn state_at(
        &mut self,
        target: f64,
        f: &impl Fn(f64, &[f64; N]) -> [f64; N],
    ) -> Result<[f64; N], StepUnderflow> {
        while self.t < target {
            self.step(f)?;
        }
        if self.h0 == 0.0 {
            return Ok(self.y);
        }
        let th = (target - self.t0) / self.h0;
        let th1 = 1.0 - th;
        let c = &self.cont;
        Ok(std::array::from_fn(|i| {
            c[0][i] + th * (c[1][i] + th1 * (c[2][i] + th * (c[3][i] + th1 * c[4][i])))
        }))
    }

    fn step(&mut self, f: &impl Fn(f64, &[f64; N]) -> [f64; N]) -> Result<(), StepUnderflow> {
        loop {
            let h = self.h.min(self.hmax);
            let (t, y, k1) = (self.t, &self.y, &self.k1);
            let k2 = f(t + C[1] * h, &comb(y, h, &[(A21, k1)]));
            let k3 = f(t + C[2] * h, &comb(y, h, &[(A3[0], k1), (A3[1], &k2)]));
            let k4 = f(
                t + C[3] * h,
                &comb(y, h, &[(A4[0], k1), (A4[1], &k2), (A4[2], &k3)]),
            );
            let k5 = f(
                t + C[4] * h,
                &comb(
                    y,
                    h,
                    &[(A5[0], k1), (A5[1], &k2), (A5[2], &k3), (A5[3], &k4)],
                ),
            );
            let k6 = f(
                t + h,
                &comb(
                    y,
                    h,
                    &[
                        (A6[0], k1),
                        (A6[1], &k2),
                        (A6[2], &k3),
                        (A6[3], &k4),
                        (A6[4], &k5),
                    ],
                ),
            );
            let y5 = comb(
                y,
                h,
                &[
                    (B[0], k1),
                    (B[2], &k3),
                    (B[3], &k4),
                    (B[4], &k5),
                    (B[5], &k6),
                ],
            );
            let k7 = f(t + h, &y5);
            self.evaluations += 6;
            let mut acc = 0.0;
            for i in 0..N {
                let err = h
                    * (E[0] * k1[i]
                        + E[2] * k3[i]
                        + E[3] * k4[i]
                        + E[4] * k5[i]
                        + E[5] * k6[i]
                        + E[6] * k7[i]);
                let sc = self.atol[i] + self.rtol * y[i].abs().max(y5[i].abs());
                acc += (err / sc).powi(2);
            }
            let err = (acc / N as f64).sqrt();
            if !err.is_finite() {
                self.h *= 0.2;
                self.rejected += 1;
            } else if err <= 1.0 {
                let dy: [f64; N] = std::array::from_fn(|i| y5[i] - y[i]);
                let bspl: [f64; N] = std::array::from_fn(|i| h * k1[i] - dy[i]);
                self.cont = [
                    *y,
                    dy,
                    bspl,
                    std::array::from_fn(|i| dy[i] - h * k7[i] - bspl[i]),
                    std::array::from_fn(|i| {
                        h * (D[0] * k1[i]
                            + D[2] * k3[i]
                            + D[3] * k4[i]
                            + D[4] * k5[i]
                            + D[5] * k6[i]
                            + D[6] * k7[i])
                    }),
                ];
                self.t0 = t;
                self.h0 = h;
                self.t = t + h;
                self.y = y5;
                self.k1 = k7;
                self.accepted += 1;
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                self.h = h * fac;
                return Ok(());
            } else {
                self.h = h * (0.9 * err.powf(-0.2)).max(0.2);
                self.rejected += 1;
            }
            if self.h < 1e-14 * self.t.abs().max(1e-3) {
                return Err(StepUnderflow {
                    time_s: self.t,
                    step_s: self.h,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y'' = −y: the dense output between steps follows cos/sin to the tolerance.
    #[test]
    fn dense_output_follows_the_exact_solution() {
        let f = |_t: f64, y: &[f64; 2]| [y[1], -y[0]];
        let mut dp = DormandPrince::new(0.0, [1.0, 0.0], 0.1, 1e-10, [1e-12; 2], 1.0, &f);
        let mut worst: f64 = 0.0;
        for i in 1..=2000 {
            let t = i as f64 * 0.01;
            let y = dp.state_at(t, &f).unwrap();
            worst = worst
                .max((y[0] - t.cos()).abs())
                .max((y[1] + t.sin()).abs());
        }
        assert!(worst < 1e-8, "dense output error {worst:e}");
        // Far fewer steps than output points: the output really is interpolated.
        assert!(dp.accepted < 1000, "{} steps", dp.accepted);
    }

    /// A step from a known first stage is the same step, bit for bit.
    #[test]
    fn rk4_from_a_known_first_stage_is_the_same_step() {
        let f = |t: f64, y: &[f64; 2], e: &f64| [y[1] * e, -y[0].sin() + t.cos()];
        let ex = [1.0, 1.5, 2.0];
        let (mut a, mut b) = ([0.3, -0.2], [0.3, -0.2]);
        for i in 0..50 {
            let t = i as f64 * 0.05;
            rk4_step(&mut a, t, 0.05, &ex, None, f);
            let k1 = f(t, &b, &ex[0]);
            rk4_step(&mut b, t, 0.05, &ex, Some(&k1), f);
        }
        assert_eq!(a, b);
        assert!(a[0] != 0.3, "the state moved");
    }

    /// RK4's error on y' = y over [0, 1] falls 16× when the step halves.
    #[test]
    fn rk4_is_fourth_order() {
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut y = [1.0];
            for i in 0..n {
                rk4_step(&mut y, i as f64 * h, h, &[(); 3], None, |_, y, _| [y[0]]);
            }
            (y[0] - 1f64.exp()).abs()
        };
        let ratio = err(20) / err(40);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }
}
