//! The synthetic accelerometer record of `scripts/synthetic-measurement.py`,
//! written by the program itself (the measured-signal lesson of `gearscope
//! publish` ships it without Python): a z = 19 mesh tone at a shaft speed
//! 0.8 % below 3785 rpm with its first harmonic, amplitude modulation at the
//! shaft rate and, unless healthy, an impulse once per revolution, plus
//! Gaussian noise; CSV with a time column and two channels (accel, tach).
//!
//! The noise comes from SplitMix64 (Steele, Lea & Flood, "Fast splittable
//! pseudorandom number generators", OOPSLA 2014) through the Box–Muller
//! transform (Box & Muller 1958), the same in the Python script, so both
//! write the same file (checked by `scripts/check-course.py`).

use std::fmt::Write as _;

/// Sample rate of the record (Hz).
pub const SAMPLE_RATE_HZ: f64 = 20_000.0;
/// Teeth of the gear the record is of (the seed pinion).
pub const TEETH: usize = 19;
/// The nominal speed the record is 0.8 % below (rpm; the seed case's).
pub const NOMINAL_RPM: f64 = 3785.0;
/// How far below the nominal speed the shaft turns (fraction).
pub const SLIP: f64 = 0.008;
/// Longest record written (s): 1.2 M samples, 40 MB of CSV.
pub const MAX_SECONDS: f64 = 60.0;

/// SplitMix64: the state advances by the golden-ratio increment and is mixed
/// by two multiply–xorshift rounds (Steele, Lea & Flood 2014, Fig. 1).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform on [0, 1) from the top 53 bits.
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
    /// Standard normal by Box–Muller (the cosine branch; the sine is dropped).
    fn gauss(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * (1.0 - u1).ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The record as CSV text (`time_s,accel,tach`), `seconds` long (at most
/// [`MAX_SECONDS`]); healthy: no impulse and 5 % modulation instead of 20 %.
pub fn csv(healthy: bool, seconds: f64) -> String {
    let seconds = seconds.clamp(0.0, MAX_SECONDS);
    let fr = NOMINAL_RPM / 60.0 * (1.0 - SLIP);
    let z = TEETH as f64;
    let mut rng = SplitMix64(if healthy { 2 } else { 1 });
    let n = (SAMPLE_RATE_HZ * seconds) as usize;
    let mut out = String::with_capacity(26 * n + 20);
    out.push_str("time_s,accel,tach\n");
    let am = if healthy { 0.05 } else { 0.2 };
    for i in 0..n {
        let t = i as f64 / SAMPLE_RATE_HZ;
        let th = 2.0 * std::f64::consts::PI * fr * t;
        let ph = (th / (2.0 * std::f64::consts::PI)) % 1.0;
        let mut v = (1.0 + am * th.cos()) * (z * th).cos() + 0.3 * (2.0 * z * th).cos();
        if !healthy && ph < 2e-3 {
            v += 2.0;
        }
        v += 0.05 * rng.gauss();
        let tach = if ph < 0.01 { 5.0 } else { 0.0 };
        let _ = writeln!(out, "{t:.7},{v:.5},{tach:.1}");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64 from seed 0: the first outputs of the reference
    /// implementation (Vigna's splitmix64.c, the published test values).
    #[test]
    fn splitmix_matches_the_reference_sequence() {
        let mut r = SplitMix64(0);
        assert_eq!(r.next(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next(), 0x6E78_9E6A_A1B9_65F4);
    }

    /// The noise is standard normal: mean 0 and variance 1 within the
    /// sampling error of 200 000 draws (σ/√n = 0.0022; 5σ bounds).
    #[test]
    fn the_noise_is_standard_normal() {
        let mut r = SplitMix64(7);
        let x: Vec<f64> = (0..200_000).map(|_| r.gauss()).collect();
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let v = x.iter().map(|a| (a - m).powi(2)).sum::<f64>() / n;
        assert!(m.abs() < 0.011, "{m}");
        assert!((v - 1.0).abs() < 0.016, "{v}");
    }

    /// The faulty record carries its impulse at the start of a revolution of a
    /// shaft 0.8 % slow: the rows with the impulse (value above 2.5) are a
    /// whole number of revolutions apart (the impulse lasts 0.002 rev, 0.032
    /// ms, shorter than a sample: a revolution's start may fall between two).
    #[test]
    fn the_faulty_record_has_one_impulse_per_slow_revolution() {
        let text = csv(false, 0.5);
        let rows: Vec<(f64, f64)> = text
            .lines()
            .skip(1)
            .map(|l| {
                let mut p = l.split(',');
                let t: f64 = p.next().unwrap().parse().unwrap();
                let v: f64 = p.next().unwrap().parse().unwrap();
                (t, v)
            })
            .collect();
        assert_eq!(rows.len(), 10_000);
        let hits: Vec<f64> = rows.iter().filter(|r| r.1 > 2.5).map(|r| r.0).collect();
        let firsts = hits;
        let period = 60.0 / (NOMINAL_RPM * (1.0 - SLIP));
        assert!(firsts.len() >= 10, "{}", firsts.len());
        for w in firsts.windows(2) {
            let k = (w[1] - w[0]) / period;
            assert!(k.round() >= 1.0 && (k - k.round()).abs() < 0.01, "{w:?}");
        }
        assert!(csv(true, 0.5).lines().skip(1).all(|l| {
            let v: f64 = l.split(',').nth(1).unwrap().parse().unwrap();
            v < 2.5
        }));
    }
}
