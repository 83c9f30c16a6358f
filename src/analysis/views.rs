//! What the recording's animated and short-time views show, computed in the
//! core so that `viz` only converts to Rerun types: the animation frames
//! (times, pinion angles, gear poses, every slice in contact with its load)
//! and the short-time spectra of the faulty acceleration.

use crate::analysis::{Condition, RunResult};
use crate::config::Case;
use crate::gear::mesh::mesh_poses;
use crate::signal::{self, Window};
use crate::stiffness::loaded::GapModel;

/// Pixel height of the finite-element teeth picture.
pub const TEETH_PICTURE_PX: usize = 420;

/// The finite-element picture of the faulty wheel's tooth 0 (the pinion's
/// when no fault has a body to show): healthy, and beside it with the first
/// fault on that wheel's tooth 0 — its crack at the deepest, or its stump
/// when the break leaves one — under the run's force per unit face width
/// `T / (r_b1 b)` at mid path ([`crate::fe::picture`]); the two bodies are
/// built in parallel. `None` if the healthy body cannot be built (the
/// recording then shows no picture); a faulty body that cannot leaves its panel out.
pub fn teeth(case: &Case) -> Option<crate::fe::picture::TeethPicture> {
    use crate::fe::picture::{Panel, teeth_picture};
    use crate::fe::{FeOptions, Tooth0, ToothFe};
    use crate::gear::FaultKind;
    let pair = &case.pair;
    let fault = case.faults.iter().find(|f| {
        f.tooth == 0
            && match &f.kind {
                FaultKind::Crack(_) => true,
                FaultKind::Breakage(b) => b.remaining_height(0.0) > 0.0,
                FaultKind::Spall(_) | FaultKind::Wear(_) => false,
            }
    });
    let i = fault.map_or(0, |f| f.on.index());
    let g = &pair.gears[i];
    let opt = FeOptions {
        plane: case.model.fe_plane,
        ..FeOptions::for_module(pair.normal_module_m)
    };
    let rc = pair.contact_radii(pair.roll_start_m + 0.5 * pair.path_of_contact_m())[i];
    // The two bodies in parallel.
    let (healthy, faulty) = rayon::join(
        || ToothFe::new(g, &case.material, Tooth0::Healthy, opt).ok(),
        || match fault.map(|f| &f.kind) {
            Some(FaultKind::Crack(c)) => ToothFe::cracked(
                g,
                &case.material,
                &crate::gear::fault::Crack {
                    depth_m: c.depth_m,
                    angle_rad: c.angle_rad,
                    start: c.start,
                },
                opt,
            )
            .ok()
            .map(|fe| (fe, format!("cracked {:.2} mm", c.depth_m * 1e3))),
            Some(FaultKind::Breakage(b)) if b.break_radius_m(g, 0.0) > rc + 0.3e-3 => ToothFe::new(
                g,
                &case.material,
                Tooth0::Broken {
                    break_radius_m: b.break_radius_m(g, 0.0),
                },
                opt,
            )
            .ok()
            .map(|fe| (fe, "broken".to_string())),
            _ => None,
        },
    );
    let healthy = healthy?;
    let who = if i == 0 { "pinion" } else { "gear" };
    let mut panels = vec![Panel {
        fe: &healthy,
        name: format!("{who} tooth, healthy"),
    }];
    if let Some((fe, name)) = &faulty {
        panels.push(Panel {
            fe,
            name: format!("{who} tooth 0, {name}"),
        });
    }
    let force =
        case.operating.pinion_torque_nm.abs() / (pair.gears[0].base_radius_m * pair.face_width_m);
    teeth_picture(&panels, &case.material, rc, force, TEETH_PICTURE_PX).ok()
}

/// Revolutions of the response the recording shows at full rate.
pub const SHOWN_REVOLUTIONS: u32 = 6;
/// Animation frames per mesh cycle.
pub const FRAMES_PER_MESH: u32 = 16;

/// One slice in contact at one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameContact {
    /// Tooth pair number J (pinion tooth J mod z1 meets the gear).
    pub pair: i64,
    /// Axial position of the slice centre, m.
    pub z_m: f64,
    /// Roll distance from T1 of its contact point, m.
    pub roll_m: f64,
    /// Its load over the static deflection (loaded law) or its stiffness
    /// (nominal-path law): an equivalent stiffness that colours the line, N/m.
    pub stiffness_n_per_m: f64,
    /// Outside the window of involute contact (extended contact, loaded law).
    pub extended: bool,
    /// Normal load per unit length of contact line at the run torque, N/m
    /// (ISO 6336-1's w = F_bn / contact-line length): the slice's transverse
    /// force along the line of action `F_bt,s = k_s (δ − g_s)` (loaded law)
    /// or its share `F_bt k_s / Σ k` of `F_bt = T / r_b1` (nominal-path law)
    /// is `F_bt,s / cos β_b` along the flank normal, and its contact line
    /// `Δb / cos β_b` long (ISO 21771: inclined at β_b on the base plane), so
    /// w = F_bt,s / Δb.
    pub load_n_per_m: f64,
    /// On a faulty tooth of either wheel (faulty run only): pair J meets
    /// pinion tooth J mod z1 and gear tooth J mod z2.
    pub on_fault: bool,
    /// The nominal contact point lies in missing material (a broken tooth
    /// where it should carry): drawn, carrying nothing.
    pub missing: bool,
}

/// The animation of one run: pinion angle `Ω t` at each frame.
#[derive(Debug, Clone, Default)]
pub struct Frames {
    pub time_s: Vec<f64>,
    pub pinion_angle_rad: Vec<f64>,
    /// Pinion and gear rotation angles ([`mesh_poses`]).
    pub poses: Vec<(f64, f64)>,
    /// The slices in contact at each frame (faulty run, else healthy).
    pub contacts: Vec<Vec<FrameContact>>,
    /// A slice's nominal stiffness at mid path, the colour scale's full load, N/m.
    pub reference_stiffness_n_per_m: f64,
    /// Width of one slice, m.
    pub slice_width_m: f64,
}

impl Frames {
    /// The largest load per unit length over all frames, N/m (the top of
    /// the load colour scale the 3D lines and the plane of action share).
    pub fn max_load_n_per_m(&self) -> f64 {
        self.contacts
            .iter()
            .flatten()
            .map(|c| c.load_n_per_m)
            .fold(0.0, f64::max)
    }
}

/// `v` sampled on `n` equal steps over `period`, at angle `th` (periodic, linear).
fn interpolate_periodic(v: &[f64], n: usize, th: f64, period: f64) -> f64 {
    if n == 0 {
        return f64::NAN;
    }
    let (i, j, w) = crate::stiffness::periodic_index(th, period, n);
    v[i] * (1.0 - w) + v[j] * w
}

/// The animation frames of [`SHOWN_REVOLUTIONS`] revolutions at
/// [`FRAMES_PER_MESH`] frames per mesh cycle. With the loaded law the slices
/// in contact are those of the static solution at the run torque (gap below
/// the static loaded transmission error at that angle, gear-physics.md §9.3),
/// each with its load over the deflection; with the nominal-path law, the
/// slices on the path with their stiffness. `gaps` is the run's gap model
/// (built once by the pipeline, [`crate::analysis::run`]; `None` with the
/// nominal-path law, as `result.loaded`).
pub fn frames(case: &Case, result: &RunResult, gaps: Option<&GapModel>) -> Frames {
    let pair = &case.pair;
    let omega = case.operating.pinion_speed_rad_s;
    let z1 = pair.gears[0].teeth;
    let n = SHOWN_REVOLUTIONS * z1 * FRAMES_PER_MESH;
    let dtheta = std::f64::consts::TAU / (z1 * FRAMES_PER_MESH) as f64;
    let thetas: Vec<f64> = (0..n).map(|i| i as f64 * dtheta).collect();
    let faulty = result.faulty.is_some();
    let model = &result.stiffness.model;
    let slice_width_m = pair.face_width_m / model.slices as f64;
    let gm = gaps.zip(result.loaded.as_ref());
    let mut buf = Vec::new();
    let teeth = [z1 as i64, pair.gears[1].teeth as i64];
    let on_fault = |j: i64| {
        faulty
            && case
                .faults
                .iter()
                .any(|f| j.rem_euclid(teeth[f.on.index()]) == f.tooth as i64)
    };
    let force = case.operating.pinion_torque_nm.abs() / pair.gears[0].base_radius_m;
    let contacts = thetas
        .iter()
        .map(|&th| match &gm {
            Some((gm, l)) => {
                let st = match (&l.faulty, faulty) {
                    (Some(f), true) => f,
                    _ => &l.healthy,
                };
                let d = interpolate_periodic(&st.lte_m, st.angle_rad.len(), th, st.period_rad());
                gm.slices(th, faulty, &mut buf);
                let mut out: Vec<FrameContact> = buf
                    .iter()
                    .filter(|s| s.gap_m < d)
                    .map(|s| FrameContact {
                        pair: s.pair,
                        z_m: (s.slice as f64 + 0.5) * slice_width_m,
                        roll_m: s.roll_m,
                        stiffness_n_per_m: s.stiffness_n_per_m * (d - s.gap_m) / d,
                        extended: !s.on_path,
                        load_n_per_m: s.stiffness_n_per_m * (d - s.gap_m) / slice_width_m,
                        on_fault: on_fault(s.pair),
                        missing: false,
                    })
                    .collect();
                // Where the broken tooth should carry: its nominal contact
                // points in missing material, carrying nothing.
                if faulty {
                    out.extend(
                        model
                            .slice_contacts(th, true)
                            .into_iter()
                            .filter(|c| c.stiffness_n_per_m <= 0.0)
                            .map(|c| FrameContact {
                                pair: c.pair,
                                z_m: c.z_m,
                                roll_m: c.roll_m,
                                stiffness_n_per_m: 0.0,
                                extended: false,
                                load_n_per_m: 0.0,
                                on_fault: on_fault(c.pair),
                                missing: true,
                            }),
                    );
                }
                out
            }
            None => {
                let cs = model.slice_contacts(th, faulty);
                let ksum: f64 = cs.iter().map(|c| c.stiffness_n_per_m).sum();
                cs.into_iter()
                    .map(|c| FrameContact {
                        pair: c.pair,
                        z_m: c.z_m,
                        roll_m: c.roll_m,
                        stiffness_n_per_m: c.stiffness_n_per_m,
                        extended: false,
                        load_n_per_m: if ksum > 0.0 {
                            force * c.stiffness_n_per_m / ksum / slice_width_m
                        } else {
                            0.0
                        },
                        on_fault: on_fault(c.pair),
                        missing: c.stiffness_n_per_m <= 0.0,
                    })
                    .collect()
            }
        })
        .collect();
    Frames {
        time_s: thetas.iter().map(|t| t / omega).collect(),
        poses: thetas.iter().map(|&t| mesh_poses(pair, t)).collect(),
        pinion_angle_rad: thetas,
        contacts,
        reference_stiffness_n_per_m: model.pair_stiffness_per_width(0.5 * pair.path_of_contact_m())
            * slice_width_m,
        slice_width_m,
    }
}

/// A spectrogram of a condition's acceleration: short-time amplitude
/// spectra (Allen & Rabiner 1977, the STFT; Randall, *Vibration-based
/// Condition Monitoring*, 2011, §3.6) over the shown revolutions.
#[derive(Debug, Clone, Default)]
pub struct Spectrogram {
    /// Centre time of each window, s.
    pub time_s: Vec<f64>,
    /// Frequency of each row, Hz (up to the `fmax` asked for).
    pub freq_hz: Vec<f64>,
    /// Amplitude, m/s², `[column][row]`.
    pub amplitude: Vec<Vec<f64>>,
    /// Window length, s (a quarter of a pinion revolution).
    pub window_s: f64,
}

/// Windows per pinion revolution of the spectrogram's window, steps per revolution.
const SPECTROGRAM_WINDOWS_PER_REV: usize = 4;
const SPECTROGRAM_STEPS_PER_REV: usize = 16;
/// Zero padding factor (interpolates the spectrum, no new resolution).
const SPECTROGRAM_PADDING: usize = 4;

/// The spectrogram of `cond`'s acceleration up to `fmax_hz`: Hann windows a
/// quarter revolution long (the impulse of a broken tooth, once per
/// revolution, then shows as a vertical broadband stripe), every 1/16
/// revolution, zero-padded ×4. Amplitudes are corrected for the window's
/// coherent gain, so a steady tone reads its amplitude.
pub fn spectrogram(cond: &Condition, fmax_hz: f64) -> Spectrogram {
    let r = &cond.response;
    let fs = r.sample_rate_hz();
    // Windows a quarter of a pinion revolution long whichever shaft the
    // condition's figures refer to (a gear fault shows a stripe every z2 / z1
    // pinion revolutions, twice in the shown span).
    let fr = cond
        .shaft(crate::gear::Member::Pinion)
        .map_or(cond.sidebands.rotation_frequency_hz, |s| {
            s.rotation_frequency_hz
        });
    let t0 = r.time_s.first().copied().unwrap_or(0.0);
    spectrogram_of(&r.acceleration_m_s2, t0, fs, fr, fmax_hz)
}

/// [`spectrogram`] of the signal `x` sampled at `fs` from time `t0`, for a
/// pinion rotating at `fr`.
pub fn spectrogram_of(x: &[f64], t0: f64, fs: f64, fr: f64, fmax_hz: f64) -> Spectrogram {
    let spr = (fs / fr).round().max(1.0) as usize;
    let win = (spr / SPECTROGRAM_WINDOWS_PER_REV).max(16);
    let hop = (spr / SPECTROGRAM_STEPS_PER_REV).max(1);
    let pad = win * SPECTROGRAM_PADDING;
    let w = Window::Hann.coefficients(win);
    let gain: f64 = w.iter().sum();
    let end = (spr * SHOWN_REVOLUTIONS as usize).min(x.len());
    let mut out = Spectrogram {
        window_s: win as f64 / fs,
        ..Default::default()
    };
    let mut buf = vec![0.0; pad];
    let mut start = 0;
    while start + win <= end {
        let seg = &x[start..start + win];
        let mean = seg.iter().sum::<f64>() / win as f64;
        buf.iter_mut().for_each(|b| *b = 0.0);
        for (b, (v, wk)) in buf.iter_mut().zip(seg.iter().zip(&w)) {
            *b = (v - mean) * wk;
        }
        // A rectangular window over the padded buffer keeps the Hann
        // weighting applied above; rescale from its gain (`pad`) to Hann's.
        let s = signal::amplitude_spectrum(&buf, fs, Window::Rectangular);
        let rows = s.freq_hz.iter().take_while(|f| **f <= fmax_hz).count();
        if out.freq_hz.is_empty() {
            out.freq_hz = s.freq_hz[..rows].to_vec();
        }
        out.amplitude.push(
            s.amplitude[..rows]
                .iter()
                .map(|a| a * pad as f64 / gain)
                .collect(),
        );
        out.time_s.push(t0 + start as f64 / fs + 0.5 * out.window_s);
        start += hop;
    }
    out
}

/// Min–max decimation (for a plot) of `(t, v)` into `bins` bins: each bin gives its
/// minimum and maximum in time order, so the envelope of a long record (and
/// every impulse in it) survives at a few thousand points.
pub fn min_max(t: &[f64], v: &[f64], bins: usize) -> (Vec<f64>, Vec<f64>) {
    let n = t.len().min(v.len());
    if n <= 2 * bins {
        return (t[..n].to_vec(), v[..n].to_vec());
    }
    let per = n.div_ceil(bins);
    let (mut to, mut vo) = (Vec::with_capacity(2 * bins), Vec::with_capacity(2 * bins));
    for s in (0..n).step_by(per) {
        let e = (s + per).min(n);
        let (mut lo, mut hi) = (s, s);
        for i in s..e {
            if v[i] < v[lo] {
                lo = i;
            }
            if v[i] > v[hi] {
                hi = i;
            }
        }
        for i in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            to.push(t[i]);
            vo.push(v[i]);
        }
    }
    (to, vo)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A steady tone reads its amplitude in every column at its frequency
    /// (the gain correction), within the Hann window's scalloping loss at
    /// the ×4-padded bin spacing (< 0.1 dB, Harris 1978).
    #[test]
    fn a_steady_tone_reads_its_amplitude_in_the_spectrogram() {
        let fs = 76_800.0;
        let f0 = 1200.0;
        let x: Vec<f64> = (0..(fs * 0.2) as usize)
            .map(|i| 3.0 * (std::f64::consts::TAU * f0 * i as f64 / fs).sin())
            .collect();
        let sg = spectrogram_of(&x, 0.0, fs, 63.0, 4000.0);
        assert!(sg.time_s.len() > 10);
        for col in &sg.amplitude {
            let (k, a) = col
                .iter()
                .enumerate()
                .fold((0, 0.0), |m, (k, a)| if *a > m.1 { (k, *a) } else { m });
            // The padded bin spacing is fs / (4 · window) = 63 Hz here.
            assert!(
                (sg.freq_hz[k] - f0).abs() <= 0.5 * 63.0 + 1e-9,
                "{}",
                sg.freq_hz[k]
            );
            assert!((a / 3.0 - 1.0).abs() < 0.02, "{a}");
        }
    }
}
