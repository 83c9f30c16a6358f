//! The estimates of reading inputs: a measured signal for `analyze` (and
//! the largest file the memory budget lets a reader take) and the sweep
//! tables `merge` joins.

use super::{Estimate, Part, bytes_text};

/// Peak memory of `analyze` per sample read: 2.47 GB for 10 million samples
/// with the speed refined (`scripts/analyze-10m.sh`), rounded up, as measured
/// before the cut below; the same files now peak at 1.61 GB (161 B a
/// sample, CSV and WAV alike), and the constant is kept on the upper side. An upper
/// side at every length since the record is cut to a length the FFT plans
/// cheaply (`signal::fast_fft_len_at_most`; before, 2.1 M samples at 317
/// samples a revolution peaked at 998 MB, 475 B a sample): measured
/// (release, mono 16-bit WAV, the speed refined or `--rpm-search 0`) at most
/// 187 B a sample from 250 000 to 4 M samples (48 MB at 250 000, 93 MB at
/// 500 000, 166 MB at 1 000 000 and at 1 000 003, 182 MB at 2²⁰, 198 MB at
/// 1.1 M, 318 MB at 2 M, 375 MB at 2.1 M, 630 MB at 4 M). Every value read
/// counts, so a tachometer channel counts its own samples: its pulses
/// (8 B each, at most one every 2 samples) and the speed of each revolution
/// (16 B, at most one every 8 samples) are within them (a pulse every 2
/// samples at 32 a revolution, 1 M frames: 164 MB against 516 MB); a
/// `--baseline` counts its file too (1 M + 1 M samples: 217 MB against 516 MB).
pub const ANALYZE_BYTES_PER_SAMPLE: f64 = 256.0;
/// Time of `analyze` per sample read, end to end (reading, speed, order
/// tracking, spectra, indicators): 15.2 s for 10 million samples from a
/// CSV (`scripts/analyze-10m.sh`, release, a busy 2-core machine; 7.8 s
/// on a quieter one after the FFT-length cut).
const S_PER_SAMPLE_MEASURED: f64 = 1.5e-6;

/// Bytes a sample takes in a measured file, by its extension: a 16-bit WAV
/// 2, a MAT file's doubles 8, CSV text about 9 (`-0.01234,` per value,
/// measured 8.6 on the 10-million-sample file).
pub fn file_bytes_per_sample(path: &std::path::Path) -> f64 {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("wav") => 2.0,
        Some("mat") => 8.0,
        _ => 9.0,
    }
}

/// Reading `bytes` of a measured signal of `bytes / bytes_per_sample`
/// samples and analysing them. The reader also refuses more values than the
/// memory budget holds at [`ANALYZE_BYTES_PER_SAMPLE`], whatever the file.
pub fn analyze(bytes: f64, bytes_per_sample: f64) -> Estimate {
    let samples = bytes / bytes_per_sample.max(1.0);
    Estimate {
        parts: vec![Part {
            what: "measured samples",
            count: samples,
            bytes: bytes + samples * ANALYZE_BYTES_PER_SAMPLE,
            seconds: samples * S_PER_SAMPLE_MEASURED,
            keys: format!("the input file's {}", bytes_text(bytes)),
        }],
    }
}

/// One line of the speed comb at one trial speed: an interpolated amplitude
/// and a sum (`measured::speed::refine_in`). Measured (release, a busy
/// 2-core machine): 32 `--mesh` stages at `--rpm-search 20` on a 1 M-sample
/// WAV took 0.44 s more than none (1.12 s against 0.68 s), for about
/// 6.8e7 lines (1.36e7 counted at 200 000 samples, the grid growing with
/// the samples): 6.5 ns a line; taken as 8 ns.
const S_PER_COMB_LINE: f64 = 8e-9;

/// The speed comb of `measured::speed::refine` over `samples` samples at
/// `fs` Hz, `search` (a fraction) about `rpm`, for a gear of `teeth` teeth
/// and `stages`: every trial speed of its grid sums the amplitude at every
/// comb line. An upper count, from what is known before the analysis: at
/// most 15 lines a mesh (harmonics 1–3, sidebands ±2: `comb_orders`), the
/// grid a quarter bin at the highest line (3 × the highest mesh order + 2,
/// or the highest below fs / 2 at the fastest trial speed),
/// `(samples / fs) · 8 · search · f_r · o_max` trial speeds and at most
/// 2 000 001. Nothing (no refinement) when `search` is 0. The analysis holds
/// no more memory for it (the orders only); the count is tested against the
/// code's own in `the_speed_comb_estimate_covers_the_stages`.
pub fn speed_comb(
    samples: f64,
    fs: f64,
    rpm: f64,
    teeth: u32,
    stages: &[crate::measured::train::Stage],
    search: f64,
) -> Estimate {
    if search <= 0.0 || samples <= 0.0 || fs <= 0.0 {
        return Estimate::default();
    }
    let tr = crate::measured::train::Train::new(stages);
    let top = tr
        .mesh_orders
        .iter()
        .copied()
        .fold(f64::from(teeth), f64::max);
    let fr = rpm / 60.0;
    // Lines above the spectrum's end (fs / 2) at the fastest trial speed are left out.
    let o_max = (3.0 * top + 2.0).min(fs / (2.0 * fr * (1.0 + search)));
    let grid = (8.0 * search * fr * o_max * samples / fs)
        .ceil()
        .clamp(1.0, 2e6)
        + 1.0;
    let lines = 15.0 * (1.0 + stages.len() as f64);
    let count = grid * lines;
    Estimate {
        parts: vec![Part {
            what: "speed comb (lines × trial speeds)",
            count,
            bytes: 0.0,
            seconds: count * S_PER_COMB_LINE,
            keys: format!(
                "--mesh {} stages, --rpm-search {} %, {samples:.3e} samples",
                stages.len(),
                100.0 * search
            ),
        }],
    }
}

/// The largest measured file (bytes) whose [`analyze`] estimate fits
/// `memory_bytes`: the limit of a reader for a stream without a size (a
/// FIFO, a device) and for a file the estimate let through.
pub fn analyze_max_bytes(memory_bytes: f64, bytes_per_sample: f64) -> u64 {
    let per_byte = 1.0 + ANALYZE_BYTES_PER_SAMPLE / bytes_per_sample.max(1.0);
    (memory_bytes.max(0.0) / per_byte) as u64
}

/// Reading sweep tables of `bytes` on disk (JSON Lines): the text and the
/// rows parsed from it (a row of ~30 numbers is ~600 bytes of text, 300 in memory).
pub fn tables(bytes: f64) -> Estimate {
    Estimate {
        parts: vec![Part {
            what: "sweep table rows",
            count: bytes / 600.0,
            bytes: bytes * 2.0,
            seconds: bytes * 20e-9,
            keys: format!("the shards' {}", bytes_text(bytes)),
        }],
    }
}
