//! # gearscope
//!
//! A helical gear pair with a broken pinion tooth: involute geometry and 3D
//! meshes, time-varying mesh stiffness by the potential-energy and slice
//! methods, a torsional dynamic model solved with a fixed-step RK4, and the
//! spectra and condition indicators used to detect the fault.
//!
//! The core modules ([`config`], [`gear`], [`stiffness`], [`dynamics`],
//! [`signal`], [`report`]) are plain Rust: no Rerun, no printing, no files.
//! The optional [`viz`] module (cargo feature `viz`, on by default) is the
//! only place that converts results to Rerun types.
//!
//! ```
//! let case = gearscope::config::Case::from_preset("seed").unwrap();
//! let pair = &case.pair;
//! assert!(pair.contact_ratio_transverse > 1.0);
//! ```

pub mod analysis;
pub mod budget;
pub mod config;
pub mod contact;
pub mod course;
pub mod dynamics;
pub mod fe;
pub mod gear;
pub mod io;
pub mod measured;
pub mod presets;
pub mod report;
pub mod response;
pub mod runup;
pub mod signal;
pub mod stiffness;
pub mod sweep;
pub mod validity;
#[cfg(feature = "viz")]
pub mod viz;

/// Involute function `inv α = tan α − α` (any gear text, e.g. Niemann & Winter, Maschinenelemente II, §21).
pub fn inv(alpha: f64) -> f64 {
    alpha.tan() - alpha
}

/// Inverse of the involute function by Newton iteration (converges in < 10 steps for 0 < α < 1.4 rad).
pub fn inv_inverse(value: f64) -> f64 {
    // Starting guess from the series inv α ≈ α³/3.
    let mut a = (3.0 * value).cbrt().min(1.3);
    for _ in 0..50 {
        let f = inv(a) - value;
        let df = a.tan().powi(2); // d(inv α)/dα = tan² α
        let step = f / df.max(1e-12);
        a -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    a
}
