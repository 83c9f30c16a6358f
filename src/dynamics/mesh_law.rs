//! The mesh law every dynamic model shares: static transmission error,
//! contact force with backlash (loaded or nominal-path law), damping and
//! flank friction (module docs of [`crate::dynamics`] for the equations).

use std::f64::consts::PI;

use super::Drivetrain;
use super::excitation::Excitation;
pub use crate::config::{FrictionModel, FrictionName};
use crate::stiffness::loaded::GapTable;

/// The mesh law every model shares: STE, contact force with backlash, friction.
pub(crate) struct MeshLaw<'a> {
    pub(crate) rb: [f64; 2],
    /// `1 / I_p`, `1 / I_g`, `1 / m_e`: multiplications, not divisions, on
    /// the solver's critical path (the result differs by rounding only).
    pub(crate) inv_i: [f64; 3],
    pub(crate) cm: f64,
    pub(crate) bl: f64,
    pub(crate) mu: f64,
    pub(crate) friction: FrictionModel,
    /// Nominal speeds of pinion and gear.
    pub(crate) omega: [f64; 2],
    pub(crate) loa: f64,
    /// 1 / (cos β_b L̄): normal load per unit contact length per unit transverse force.
    pub(crate) per_length: f64,
    pub(crate) ste_mean: f64,
    pub(crate) ste_h: [f64; 4],
    pub(crate) has_ste_harmonics: bool,
    /// Eccentricities `(e, φ)` of pinion and gear (the STE at shaft rates).
    pub(crate) ecc: [(f64, f64); 2],
    pub(crate) wm: f64,
    pub(crate) tp: f64,
    pub(crate) tg: f64,
    pub(crate) f_mean: f64,
    /// The loaded mesh law's gaps (None: the nominal-path law `k(Ω t) δ`).
    pub(crate) gaps: Option<&'a GapTable>,
    /// Damping time τ of the loaded law, `c_ij = τ k_ij` with `τ = c_m / k̄`.
    pub(crate) tau: f64,
    /// Penetration over which a slice's damping ramps in (loaded law).
    pub(crate) ramp: f64,
    /// `m_e r_b1 / I_p`: the pinion's rotation per unit relative displacement
    /// (the centre-of-mass split of the relative motion).
    pub(crate) pinion_share: f64,
    /// `1 / cos β_b`: normal force per transverse force (friction acts on the normal load).
    pub(crate) normal_per_transverse: f64,
    /// What the last gap-table evaluation found (a search hint).
    pub(crate) hint: crate::stiffness::gap_table::SearchHint,
    /// `1 / v_0`: the inverse of the sliding speed of the regularised sign
    /// ([`SLIDING_REGULARISATION_M_S`]).
    pub(crate) inv_v0: f64,
    /// A speed that changes during the record (None: the constant `omega`).
    pub(crate) profile: Option<&'a super::SpeedProfile>,
}

/// Per friction group (0 approach, 1 recess): the transverse load `P` it
/// carries and `P X1`, its load times the load-weighted distance from T1.
pub(crate) type Groups = [[f64; 2]; 2];

/// The mesh force (N), its tangent stiffness (N/m) and the friction groups.
pub(crate) type MeshForce = (f64, f64, Groups);

/// A model's state derivative with what the recording reads beside it, so
/// that a recorded sample evaluates the law once.
pub(crate) struct Rhs<const N: usize> {
    pub(crate) dy: [f64; N],
    /// The mesh deflection δ (net of the STE) and its rate.
    pub(crate) deflection: (f64, f64),
    /// The mesh force it used.
    pub(crate) mesh: MeshForce,
    /// The friction power ([`MeshLaw::friction`]), W.
    pub(crate) friction_power_w: f64,
}

/// The friction groups of the nominal-path excitation `ex` for a force `f`.
#[inline(always)]
pub(crate) fn groups_of(f: f64, ex: &Excitation) -> Groups {
    let f = f.abs();
    [
        [f * ex[1], f * ex[1] * ex[2]],
        [f * ex[3], f * ex[3] * ex[4]],
    ]
}

impl<'a> MeshLaw<'a> {
    /// The law of `model` on a mesh of mean stiffness `k_mean` at mesh
    /// frequency `fm` (with the loaded law's `gaps`, if any), before the load
    /// is balanced ([`MeshLaw::balance_load`]).
    pub(crate) fn new(
        model: &Drivetrain,
        gaps: Option<&'a GapTable>,
        k_mean: f64,
        fm: f64,
    ) -> MeshLaw<'a> {
        let me = model.equivalent_mass_kg();
        let omega = model.pinion_speed_rad_s;
        let [rb1, rb2] = model.base_radius_m;
        MeshLaw {
            rb: model.base_radius_m,
            inv_i: [
                1.0 / model.pinion_inertia_kg_m2,
                1.0 / model.gear_inertia_kg_m2,
                1.0 / me,
            ],
            cm: 2.0 * model.mesh_damping_ratio * (k_mean * me).sqrt(),
            bl: model.backlash_m,
            mu: model.friction_coefficient,
            friction: model.friction_model,
            omega: [omega, omega * rb1 / rb2],
            loa: model.line_of_action_m,
            per_length: 1.0 / (model.base_helix_angle_rad.cos() * model.mean_contact_length_m),
            ste_mean: model.ste_mean_m,
            ste_h: model.ste_harmonics_m,
            has_ste_harmonics: model.ste_harmonics_m.iter().any(|&a| a != 0.0)
                || model.eccentricity_m.iter().any(|&e| e != 0.0),
            ecc: [0, 1].map(|i| (model.eccentricity_m[i], model.eccentricity_phase_rad[i])),
            wm: 2.0 * PI * fm,
            tp: model.pinion_torque_nm,
            tg: 0.0,
            f_mean: 0.0,
            gaps,
            tau: 2.0 * model.mesh_damping_ratio * (me / k_mean).sqrt(),
            // 5 % of the mean static deflection: keeps the law homogeneous in the load.
            ramp: (0.05 * model.pinion_torque_nm.abs() / rb1 / k_mean).max(1e-12),
            pinion_share: me * rb1 / model.pinion_inertia_kg_m2,
            normal_per_transverse: 1.0 / model.base_helix_angle_rad.cos(),
            hint: Default::default(),
            inv_v0: 1.0 / SLIDING_REGULARISATION_M_S,
            profile: None,
        }
    }

    /// Nominal pinion angle at time `t`: `Ω t`, or with a speed profile its
    /// integral `∫₀ᵗ Ω dt` ([`super::SpeedProfile::angle`]).
    #[inline(always)]
    pub(crate) fn angle(&self, t: f64) -> f64 {
        match self.profile {
            None => self.omega[0] * t,
            Some(p) => p.angle(t),
        }
    }

    /// Nominal speeds of pinion and gear at time `t`, rad/s.
    #[inline(always)]
    pub(crate) fn nominal_speeds(&self, t: f64) -> [f64; 2] {
        match self.profile {
            None => self.omega,
            Some(p) => {
                let w = p.speed(t);
                [w, w * self.rb[0] / self.rb[1]]
            }
        }
    }

    /// What the accelerating frame adds to the angular accelerations of the
    /// pinion's and the gear's deviations from their nominal rotations at
    /// time `t`, rad/s² (zero at constant speed).
    ///
    /// With `x_i = θ_i − φ_i(t)` each deviation feels `−α_i` (d'Alembert:
    /// Meirovitch, *Methods of Analytical Dynamics* (1970) §1.9, the
    /// inertial force of a non-inertial frame). The speed-controlled drive
    /// keeps the rigid-body rotation on the profile by adding the train's
    /// inertia torque `(I_p + I_g (r_b1/r_b2)²) α_1` to `T_p`, the brake's
    /// `T_g` unchanged; so the pinion's deviation gains
    /// `I_g (r_b1/r_b2)² α_1 / I_p` and the gear's `−α_2`, `α_2 = α_1 r_b1/r_b2`.
    /// In the mean the mesh then carries `F̄ + I_g α_2 / r_b2`: the force that
    /// accelerates the gear.
    #[inline(always)]
    pub(crate) fn inertial(&self, t: f64) -> [f64; 2] {
        match self.profile {
            None => [0.0, 0.0],
            Some(p) => {
                let [rb1, rb2] = self.rb;
                let a1 = p.accel(t);
                let ratio = rb1 / rb2;
                [
                    ratio * ratio * a1 * self.inv_i[0] / self.inv_i[1],
                    -a1 * ratio,
                ]
            }
        }
    }

    /// Input and load torques `(T_p, T_g)` at time `t`: the balanced pair,
    /// scaled by the profile's torque factor ([`super::SpeedProfile::torque_factor`]).
    #[inline(always)]
    pub(crate) fn torques(&self, t: f64) -> (f64, f64) {
        match self.profile {
            None => (self.tp, self.tg),
            Some(p) => {
                let f = p.torque_factor(t);
                (self.tp * f, self.tg * f)
            }
        }
    }

    /// The mean mesh force at time `t` (`F̄`, scaled by the torque factor).
    #[inline(always)]
    pub(crate) fn mean_force(&self, t: f64) -> f64 {
        match self.profile {
            None => self.f_mean,
            Some(p) => self.f_mean * p.torque_factor(t),
        }
    }

    /// [`MeshLaw::inertial`] on the relative coordinate `u = r_b1 x1 − r_b2 x2`
    /// (the single-dof model's), m/s².
    #[inline(always)]
    pub(crate) fn relative_inertial(&self, t: f64) -> f64 {
        if self.profile.is_none() {
            return 0.0;
        }
        let [a1, a2] = self.inertial(t);
        self.rb[0] * a1 - self.rb[1] * a2
    }

    /// [`MeshLaw::ste`] under a speed profile: the mesh harmonics at
    /// `(h+1) z1 φ(t)` and the eccentricities at their shaft's `φ_i(t) + φ0`,
    /// differentiated with the speed and acceleration of the profile.
    fn ste_profiled(&self, p: &super::SpeedProfile, t: f64) -> [f64; 3] {
        let mut out = [self.ste_mean, 0.0, 0.0];
        let (phi, w, a) = (p.angle(t), p.speed(t), p.accel(t));
        let z1 = self.wm / self.omega[0];
        let mut add = |amp: f64, n: f64, phase0: f64| {
            let (s, c) = (n * phi + phase0).sin_cos();
            let (wn, an) = (n * w, n * a);
            out[0] += amp * s;
            out[1] += amp * wn * c;
            out[2] += amp * (an * c - wn * wn * s);
        };
        for (h, &amp) in self.ste_h.iter().enumerate() {
            if amp != 0.0 {
                add(amp, (h + 1) as f64 * z1, 0.0);
            }
        }
        let ratio = self.rb[0] / self.rb[1];
        for (i, &(e, phase0)) in self.ecc.iter().enumerate() {
            if e != 0.0 {
                add(e, if i == 0 { 1.0 } else { ratio }, phase0);
            }
        }
        out
    }

    /// Set the mean mesh force `F̄` and the load torque `T_g` that balance the
    /// input torque `T_p` and the mean friction moments over the excitation
    /// `table` at the nominal speeds, so the rigid-body motion keeps its
    /// nominal speed (a speed-controlled drive): `F̄ r_b1 + M̄1(F̄) = T_p` and
    /// `T_g = r_b2 F̄ + M̄2(F̄)`, solved by fixed point (M̄ is linear in F̄ for
    /// constant μ: one pass suffices).
    pub(crate) fn balance_load(&mut self, table: &[[Excitation; 3]], pinion_torque_nm: f64) {
        let [rb1, rb2] = self.rb;
        let law = &*self;
        let mean_friction = |f: f64| {
            let (mut s1, mut s2) = (0.0, 0.0);
            for row in table {
                let (a1, a2, _) = law.friction(&groups_of(f, &row[1]), law.omega);
                s1 += a1;
                s2 += a2;
            }
            (s1 / table.len() as f64, s2 / table.len() as f64)
        };
        let mut f_mean = pinion_torque_nm / rb1;
        for _ in 0..20 {
            let (m1, _) = mean_friction(f_mean);
            let next = (pinion_torque_nm - m1) / rb1;
            let done = (next - f_mean).abs() <= 1e-12 * f_mean.abs();
            f_mean = next;
            if done {
                break;
            }
        }
        let gear_torque = rb2 * f_mean + mean_friction(f_mean).1;
        self.tg = gear_torque;
        self.f_mean = f_mean;
    }
}

impl MeshLaw<'_> {
    /// The mesh force, the stiffness and the friction groups at time `t`
    /// with pinion deviation `x1`, deflection `d` and rate `dd`; `ex` is the
    /// nominal-path excitation `[k, w_a, X1_a, w_r, X1_r]` at the stage time.
    ///
    /// Loaded law (gear-physics.md §9.4): the sum over the slices in contact
    /// at the actual pinion angle `Ω t + x1`; beyond the backlash the back
    /// flanks with their own gaps and phase (the table's `back`).
    /// Nominal-path law: `(k δ + c_m δ̇)⁺` at the nominal angle.
    #[inline(always)]
    pub(crate) fn mesh_force(
        &self,
        t: f64,
        x1: f64,
        d: f64,
        dd: f64,
        ex: &Excitation,
    ) -> MeshForce {
        let Some(g) = self.gaps else {
            let f = self.force(d, dd, ex[0]);
            return (f, ex[0], groups_of(f, ex));
        };
        let th = self.angle(t) + x1;
        let (c, sign) = if d >= -self.bl {
            (
                g.force_hinted(th, d, dd, self.tau, self.ramp, &self.hint),
                1.0,
            )
        } else {
            // Back flanks: their own gaps at the mirrored angle (or, for a
            // table without them, the drive flank's).
            let (table, angle) = match &g.back {
                Some(b) => (&b.0, b.1 - th),
                None => (g, th),
            };
            (
                table.force_hinted(angle, -(d + self.bl), -dd, self.tau, self.ramp, &self.hint),
                -1.0,
            )
        };
        (
            sign * c.force_n,
            c.stiffness_n_per_m,
            [
                [c.load_n[0], c.load_roll_nm[0]],
                [c.load_n[1], c.load_roll_nm[1]],
            ],
        )
    }

    /// `(e, ė, ë)` of the static transmission error.
    #[inline(always)]
    pub(crate) fn ste(&self, t: f64) -> [f64; 3] {
        let mut out = [self.ste_mean, 0.0, 0.0];
        if !self.has_ste_harmonics {
            return out;
        }
        if let Some(p) = self.profile {
            return self.ste_profiled(p, t);
        }
        for (h, &a) in self.ste_h.iter().enumerate() {
            if a != 0.0 {
                let w = (h + 1) as f64 * self.wm;
                let (s, c) = (w * t).sin_cos();
                out[0] += a * s;
                out[1] += a * w * c;
                out[2] -= a * w * w * s;
            }
        }
        for (i, &(e, phi)) in self.ecc.iter().enumerate() {
            if e != 0.0 {
                let w = self.omega[i];
                let (s, c) = (w * t + phi).sin_cos();
                out[0] += e * s;
                out[1] += e * w * c;
                out[2] -= e * w * w * s;
            }
        }
        out
    }

    /// Mesh force for deflection `d`, rate `dd`, stiffness `k`: zero in the
    /// backlash, back-flank contact beyond it, never pulling.
    #[inline(always)]
    pub(crate) fn force(&self, d: f64, dd: f64, k: f64) -> f64 {
        if d > 0.0 {
            (k * d + self.cm * dd).max(0.0)
        } else if d < -self.bl {
            (k * (d + self.bl) + self.cm * dd).min(0.0)
        } else {
            0.0
        }
    }

    /// Set the sliding speed of the regularised sign for the time step `dt`:
    /// [`SLIDING_REGULARISATION_M_S`], or more where the friction's linear
    /// band would be too steep for the explicit step. Within the band the
    /// friction acts on the mesh as a damping rate: near the pitch point
    /// `v_s ≈ tan α_w δ̇` and the moments `μ F_n λ X_i` with `X_i ≈ r_bi tan α_w`
    /// give `δ̈ ≈ −μ F_n tan² α_w / (m_e v_0) δ̇`; that rate times `dt` is
    /// kept at most ½ (RK4's real-axis stability limit is 2.79), so
    /// `v_0 ≥ 2 μ F̄_n tan² α_w dt / m_e` (F̄_n = |T_p| / (r_b1 cos β_b); with
    /// Benedict–Kelley μ at its 0.15 clip). With `tan α_w = T1T2 / (r_b1 + r_b2)`.
    pub(crate) fn regularise_for_step(&mut self, dt: f64) {
        let mu = match self.friction {
            FrictionModel::Constant => self.mu.abs(),
            FrictionModel::BenedictKelley { .. } => 0.15,
        };
        let tan_w = self.loa / (self.rb[0] + self.rb[1]);
        let f_n = (self.tp / self.rb[0]).abs() * self.normal_per_transverse;
        let steep = 2.0 * mu * f_n * tan_w * tan_w * dt * self.inv_i[2];
        let v0 = SLIDING_REGULARISATION_M_S.max(steep);
        if v0.is_finite() && v0 > 0.0 {
            self.inv_v0 = 1.0 / v0;
        }
    }

    /// Friction coefficient of a contact group carrying the transverse load
    /// `f_abs` (normal load per length from it and the mean contact length).
    #[inline(always)]
    pub(crate) fn mu(&self, f_abs: f64, vs: f64, ve: f64) -> f64 {
        match self.friction {
            FrictionModel::Constant => self.mu,
            FrictionModel::BenedictKelley {
                viscosity_cp,
                roughness_factor,
            } => benedict_kelley(
                f_abs * self.per_length,
                vs,
                ve,
                viscosity_cp,
                roughness_factor,
            ),
        }
    }

    /// Friction moments `(M1, M2)` on pinion and gear and the friction power
    /// for the friction groups `groups` (transverse load `P` and `P X1` of
    /// each) at absolute speeds `w`: with `X1` the load-weighted distance
    /// from T1 of a group, `X2 = T1T2 − X1` and `v_s = ω1 X1 − ω2 X2` its
    /// sliding speed, `M_i = Σ μ λ P_n X_i`, λ = sign v_s (the sign change at
    /// the pitch point), power `= −Σ μ P_n |v_s| ≤ 0`. The sliding force is μ
    /// times the normal load `P_n = P / cos β_b` (gear-physics.md §9.4).
    #[inline(always)]
    pub(crate) fn friction(&self, groups: &Groups, w: [f64; 2]) -> (f64, f64, f64) {
        if self.mu == 0.0 && matches!(self.friction, FrictionModel::Constant) {
            return (0.0, 0.0, 0.0);
        }
        let (mut m1, mut m2, mut p) = (0.0, 0.0, 0.0);
        let npt = self.normal_per_transverse;
        let constant = matches!(self.friction, FrictionModel::Constant);
        for &[pg, px] in groups {
            // An empty group has P = P X1 = 0 and adds nothing: no branch
            // needed for the constant law.
            let (pn, pxn) = (pg * npt, px * npt);
            let px2 = self.loa * pn - pxn;
            // P_n v_s, without dividing by the load.
            let pvs = w[0] * pxn - w[1] * px2;
            let mu = if constant {
                self.mu
            } else if pg > 0.0 {
                let x1 = px / pg;
                let x2 = self.loa - x1;
                self.mu(pg, w[0] * x1 - w[1] * x2, w[0] * x1 + w[1] * x2)
            } else {
                0.0
            };
            // The regularised sign tanh(v_s / v_0): P_n v_s / (P_n v_0), an
            // empty group (P_n = 0, P_n v_s = 0) gives 0.
            let ml = mu * regularised_sign(pvs * self.inv_v0, pn.max(f64::MIN_POSITIVE));
            m1 += ml * pxn;
            m2 += ml * px2;
            // The friction power −Σ μ P_n v_s tanh(v_s / v_0) ≤ 0: dissipative.
            p -= ml * pvs;
        }
        (m1, m2, p)
    }
}

/// `tanh(a / b)` for `b > 0`, the division and the libm call left out where
/// the result is ±1 anyway: `1 − tanh x = 2 / (e^{2x} + 1) < 2^−54` (half an
/// ulp below 1) from x ≈ 18.7 on, and glibc's `tanh` returns exactly ±1 from
/// |x| = 22 on; `|a| ≥ 22 b` means `|a / b| ≥ 22 (1 − 2^−52)` > 18.7. The
/// value is bit-identical to `(a / b).tanh()` (the loaded law's sliding speeds
/// are mostly far beyond `v_0`, so this is the common case of the hot path).
#[inline(always)]
fn regularised_sign(a: f64, b: f64) -> f64 {
    if a.abs() >= 22.0 * b {
        1f64.copysign(a)
    } else {
        (a / b).tanh()
    }
}

/// Sliding speed `v_0` of the regularised sign of the friction force,
/// `λ = tanh(v_s / v_0)` in place of `sgn(v_s)`, m/s.
///
/// The Coulomb direction `sgn(v_s)` (gear-physics.md §7) switches where the
/// sliding speed passes through zero, at the pitch point; there the
/// vibration's own speed (`Δω1 X1 − Δω2 X2`) exceeds the nominal sliding
/// speed of a contact point close to the pitch point and flips the sign back
/// and forth, so the friction moments chatter, and the response does not
/// repeat from one revolution to the next (seed-spur: change 2e-3, issue 24).
/// The smoothened Coulomb law of gear-dynamics models with sliding friction
/// (Vaishya & Singh, JSV 248 (2001) 671–694, and He, Gunda & Singh, JSV 301
/// (2007) 927–949, use a hyperbolic-tangent smoothing of the sign) makes the
/// force continuous in the speed: it is the Coulomb one wherever
/// |v_s| ≫ v_0 and linear (viscous, `μ F_n v_s / v_0`) within ±v_0. With
/// v_0 = 0.01 m/s the band is ±v_0 / (ω1 + ω2) of roll distance around the
/// pitch point: ±0.018 mm at the seed's 3785 rpm, ±0.07 mm at 1000 rpm (a
/// path of contact of about 15 mm); the friction power stays ≤ 0
/// (`v_s tanh(v_s / v_0) ≥ 0`). At a load where that band would be too steep
/// for the time step the driver widens it (`MeshLaw::regularise_for_step`).
/// The Coulomb sign did not become periodic (seed-spur: a change of 5.7e-4
/// from one revolution to the next, unchanged over 60 revolutions), so a
/// settling criterion that accepts a limit cycle would not have helped.
pub const SLIDING_REGULARISATION_M_S: f64 = 0.01;

/// Benedict & Kelley (1961), ASLE Trans. 4: 59–70, in the SI form of
/// gear-physics.md §7: `μ = 0.0127 C_R log10(29.66 W' / (η0 V_s V_e²))`, with
/// W' the normal load per unit contact length (N/m), η0 the oil viscosity (cP),
/// V_s the sliding and V_e the entraining (sum) speed (m/s), C_R the roughness
/// factor. It diverges at the pitch point (V_s → 0): V_s is held at
/// ≥ 0.05 m/s and μ clipped to [0, 0.15].
pub fn benedict_kelley(
    load_per_length_n_per_m: f64,
    sliding_m_s: f64,
    entraining_m_s: f64,
    viscosity_cp: f64,
    roughness_factor: f64,
) -> f64 {
    let arg = 29.66 * load_per_length_n_per_m
        / (viscosity_cp
            * sliding_m_s.abs().max(0.05)
            * (entraining_m_s * entraining_m_s).max(1e-6));
    if arg <= 1.0 {
        0.0
    } else {
        (0.0127 * roughness_factor * arg.log10()).min(0.15)
    }
}
