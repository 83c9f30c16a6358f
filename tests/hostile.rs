//! The hostile catalogue (issue 25): files, signals and output paths made
//! as an attacker would, each generated here at run time (small files;
//! sparse where the size matters) and each asserting the exit code, one line
//! naming the field, the value and what is allowed, the child's peak memory
//! (getrusage) under the budget where memory is the attack, and no temporary
//! left behind.
#![cfg(unix)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// What one child did: its exit code (128 + signal if killed), stderr, stdout, peak RSS.
struct Ran {
    code: i32,
    stderr: String,
    stdout: String,
    peak_mb: f64,
}

/// Run the binary with `args` (stdout and stderr to files, so nothing
/// blocks); kill it after `limit` (a hang is a failure: code 137).
///
/// The peak memory: a child's `ru_maxrss` (getrusage) starts from the RSS
/// of the process it was forked from (Linux keeps the high-water mark across
/// `execve`), here the whole test harness. So the child is started through
/// GNU `time -f %M` (a small process: its child's `ru_maxrss` is the
/// binary's own) where it exists; else the peak is the child's `VmHWM`
/// (the high-water mark of its own address space since `execve`), polled
/// every 10 ms, a lower bound. With `signal_after`, the binary is started
/// directly (the signal must reach it, not `time`).
fn run_with(
    args: &[&std::ffi::OsStr],
    limit: Duration,
    signal_after: Option<(Duration, i32)>,
) -> Ran {
    let dir = tempfile::tempdir().unwrap();
    let (out, err, peak) = (
        dir.path().join("out"),
        dir.path().join("err"),
        dir.path().join("peak"),
    );
    let bin = assert_cmd::cargo::cargo_bin("gearscope");
    let time = Path::new("/usr/bin/time");
    let timed = signal_after.is_none() && time.exists();
    let mut cmd = if timed {
        let mut c = std::process::Command::new(time);
        c.args(["-f", "%M", "-o"]).arg(&peak).arg(&bin);
        c
    } else {
        std::process::Command::new(&bin)
    };
    let mut child = cmd
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .unwrap();
    let pid = child.id() as i32;
    let t0 = std::time::Instant::now();
    let mut sent = false;
    let mut hwm_kb = 0.0f64;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if !timed
            && let Ok(st) = std::fs::read_to_string(format!("/proc/{pid}/status"))
            && let Some(l) = st.lines().find(|l| l.starts_with("VmHWM:"))
        {
            let kb: f64 = l
                .split_whitespace()
                .nth(1)
                .and_then(|v| v.parse().ok())
                .unwrap_or(0.0);
            hwm_kb = hwm_kb.max(kb);
        }
        if let Some((after, sig)) = signal_after
            && !sent
            && t0.elapsed() >= after
        {
            // SAFETY: signalling our own child.
            unsafe { libc::kill(pid, sig) };
            sent = true;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    use std::os::unix::process::ExitStatusExt;
    let code = status
        .code()
        .or_else(|| status.signal().map(|s| 128 + s))
        .unwrap_or(-1);
    let peak_kb = if timed {
        // The last line (GNU time writes "Command exited with non-zero status N" before it).
        std::fs::read_to_string(&peak)
            .ok()
            .and_then(|t| t.lines().last().and_then(|l| l.trim().parse().ok()))
            .unwrap_or(f64::NAN)
    } else {
        hwm_kb
    };
    Ran {
        code,
        stderr: std::fs::read_to_string(&err).unwrap(),
        stdout: std::fs::read_to_string(&out).unwrap(),
        peak_mb: peak_kb / 1024.0,
    }
}

fn run(args: &[&std::ffi::OsStr]) -> Ran {
    run_with(args, Duration::from_secs(120), None)
}

/// `args` as OS strings.
macro_rules! a {
    ($($x:expr),* $(,)?) => { &[$(std::ffi::OsStr::new(&$x)),*] };
}

/// Exit code 2, one line, no panic, every fragment in the line.
#[track_caller]
fn refused(r: &Ran, fragments: &[&str]) {
    let line = r.stderr.trim();
    assert_eq!(r.code, 2, "{line}");
    assert_eq!(line.lines().count(), 1, "{line}");
    assert!(!line.contains("panicked"), "{line}");
    for f in fragments {
        assert!(line.contains(f), "`{f}` missing in: {line}");
    }
}

/// No `.part` file in `dir`.
#[track_caller]
fn no_temporary(dir: &Path) {
    let parts: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".part"))
        .collect();
    assert!(parts.is_empty(), "{parts:?}");
}

const ANALYZE: [&str; 6] = ["--rpm", "3785", "--teeth", "19", "--sample-rate", "20000"];

fn analyze(file: &Path, extra: &[&str]) -> Ran {
    let mut v: Vec<&std::ffi::OsStr> = vec!["analyze".as_ref(), file.as_os_str()];
    v.extend(ANALYZE.iter().map(|s| std::ffi::OsStr::new(*s)));
    v.extend(extra.iter().map(|s| std::ffi::OsStr::new(*s)));
    run(&v)
}

// ---------- MAT level 5, written here ----------

fn el(out: &mut Vec<u8>, ty: u32, data: &[u8]) {
    out.extend(ty.to_le_bytes());
    out.extend((data.len() as u32).to_le_bytes());
    out.extend(data);
    while !out.len().is_multiple_of(8) {
        out.push(0);
    }
}

/// A double matrix with these declared dimensions and values.
fn mat_matrix(name: &str, dims: &[i32], v: &[f64]) -> Vec<u8> {
    let mut body = Vec::new();
    el(&mut body, 6, &[6, 0, 0, 0, 0, 0, 0, 0]);
    let d: Vec<u8> = dims.iter().flat_map(|x| x.to_le_bytes()).collect();
    el(&mut body, 5, &d);
    el(&mut body, 1, name.as_bytes());
    let data: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    el(&mut body, 9, &data);
    let mut out = Vec::new();
    el(&mut out, 14, &body);
    out
}

fn compressed(inner: &[u8], level: flate2::Compression) -> Vec<u8> {
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), level);
    z.write_all(inner).unwrap();
    let z = z.finish().unwrap();
    let mut out = Vec::new();
    out.extend(15u32.to_le_bytes());
    out.extend((z.len() as u32).to_le_bytes());
    out.extend(z);
    out
}

fn mat_file(path: &Path, body: &[u8]) {
    let mut b = format!("{:<116}", "MATLAB 5.0 MAT-file, hostile catalogue").into_bytes();
    b.extend([0u8; 8]);
    b.extend([0x00, 0x01, b'I', b'M']);
    b.extend(body);
    std::fs::write(path, b).unwrap();
}

/// Cause 1: declared sizes that do not match the data, a negative and an
/// overflowing dimension: one line naming the variable (was a panic, 101).
#[test]
fn mat_dimensions_that_lie_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let v: Vec<f64> = (0..250).map(|i| (i as f64 * 0.1).sin()).collect();
    for (name, dims, want) in [
        ("short", vec![100, 3], "do not hold its 250 values"),
        (
            "negative",
            vec![-250, 1],
            "dimension -250; allowed 0 to 2147483647",
        ),
        ("overflow", vec![i32::MAX, i32::MAX, i32::MAX], "overflow"),
    ] {
        let p = dir.path().join(format!("{name}.mat"));
        mat_file(&p, &mat_matrix("accel", &dims, &v));
        let r = analyze(&p, &[]);
        refused(&r, &["MAT", "accel", want]);
    }
}

/// Cause 2: a decompression bomb stops at the cap the budget gives (peak
/// memory under the budget), 10 000 nested compressed elements stop at the
/// nesting limit (was a stack overflow, 134), a bad zlib stream is one line.
#[test]
fn mat_bombs_nesting_and_bad_streams_are_one_line_within_the_budget() {
    let dir = tempfile::tempdir().unwrap();
    // 400 MB of doubles inflated from about 400 kB, compressed in chunks
    // (the harness itself never holds them).
    let n = 50_000_000usize;
    let mut body = Vec::new();
    el(&mut body, 6, &[6, 0, 0, 0, 0, 0, 0, 0]);
    el(
        &mut body,
        5,
        &[(n as i32).to_le_bytes(), 1i32.to_le_bytes()].concat(),
    );
    el(&mut body, 1, b"boom");
    body.extend(9u32.to_le_bytes());
    body.extend(((8 * n) as u32).to_le_bytes());
    let mut head = Vec::new();
    head.extend(14u32.to_le_bytes());
    head.extend(((body.len() + 8 * n) as u32).to_le_bytes());
    head.extend(body);
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
    z.write_all(&head).unwrap();
    let zeros = vec![0u8; 1 << 20];
    for _ in 0..(8 * n) >> 20 {
        z.write_all(&zeros).unwrap();
    }
    z.write_all(&zeros[..(8 * n) % (1 << 20)]).unwrap();
    let z = z.finish().unwrap();
    let mut bomb = Vec::new();
    bomb.extend(15u32.to_le_bytes());
    bomb.extend((z.len() as u32).to_le_bytes());
    bomb.extend(z);
    let p = dir.path().join("bomb.mat");
    mat_file(&p, &bomb);
    assert!(std::fs::metadata(&p).unwrap().len() < 1_000_000);
    let r = analyze(&p, &["--max-memory-gb", "0.1"]);
    // Refused at the declared size against the values limit, or at the inflate cap.
    refused(&r, &["bomb.mat"]);
    assert!(r.peak_mb < 100.0, "peak {} MB", r.peak_mb);

    // 10 000 compressed elements, each inside the one before.
    let mut nested = mat_matrix("x", &[100, 1], &[0.0; 100]);
    for _ in 0..10_000 {
        nested = compressed(&nested, flate2::Compression::none());
    }
    let p = dir.path().join("nested.mat");
    mat_file(&p, &nested);
    let r = analyze(&p, &[]);
    refused(&r, &["nested 3 deep; allowed up to 2"]);

    let mut bad = compressed(
        &mat_matrix("x", &[100, 1], &[1.0; 100]),
        flate2::Compression::best(),
    );
    let k = bad.len();
    bad[k - 12..].fill(0xA5);
    let p = dir.path().join("badzlib.mat");
    mat_file(&p, &bad);
    let r = analyze(&p, &[]);
    refused(&r, &["not a valid zlib stream"]);
}

/// Cause 3: a device, a link to one, and a FIFO have no size to estimate
/// from: read up to the budget's limit and refused there (was read until
/// memory ran out), for measured files, run files, sweep bases and shards.
#[test]
fn streams_without_a_size_are_read_up_to_the_limit_only() {
    let dir = tempfile::tempdir().unwrap();
    let r = analyze(Path::new("/dev/zero"), &["--max-memory-gb", "0.2"]);
    refused(
        &r,
        &[
            "/dev/zero",
            "a character device of more than",
            "bytes; allowed up to",
        ],
    );
    assert!(r.peak_mb < 200.0, "peak {} MB", r.peak_mb);
    let link = dir.path().join("zero.mat");
    std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
    let r = analyze(&link, &["--max-memory-gb", "0.2"]);
    refused(&r, &["zero.mat", "character device"]);
    assert!(r.peak_mb < 200.0, "peak {} MB", r.peak_mb);

    // A baseline that is a device is refused before the main file is analysed.
    let main = dir.path().join("main.csv");
    let text: String = (0..200_000)
        .map(|i| format!("{:.6}\n", (i as f64 * 0.3766).sin()))
        .collect();
    std::fs::write(&main, text).unwrap();
    let r = analyze(
        &main,
        &["--baseline", "/dev/zero", "--max-memory-gb", "0.2"],
    );
    refused(&r, &["/dev/zero", "character device"]);
    assert!(r.peak_mb < 200.0, "peak {} MB", r.peak_mb);

    let r = run(a!["run", "/dev/zero", "--no-recording", "--quiet"]);
    refused(&r, &["/dev/zero", "allowed up to 16777216 bytes"]);
    assert!(r.peak_mb < 200.0, "peak {} MB", r.peak_mb);

    // A shard is parsed line by line as it is read: `/dev/zero`, one endless
    // line, stops at the longest line a sweep writes (it was read up to half
    // the default 4 GB budget and peaked at 1.96 GB).
    let m = dir.path().join("m");
    let r = run(a!["merge", "/dev/zero", "--out", m]);
    refused(&r, &["/dev/zero", "line 1 is longer than 16777216 bytes"]);
    assert!(r.peak_mb < 100.0, "peak {} MB", r.peak_mb);

    let sweep = dir.path().join("s.toml");
    std::fs::write(
        &sweep,
        "base = \"/dev/zero\"\n[[axis]]\nkey = \"operating.speed_rpm\"\nvalues = [2000.0]\n",
    )
    .unwrap();
    let r = run(a![
        "sweep",
        sweep,
        "--no-recording",
        "--quiet",
        "--out-dir",
        dir.path()
    ]);
    refused(&r, &["base", "allowed up to 16777216 bytes"]);

    // A FIFO fed without end.
    let fifo = dir.path().join("feed.csv");
    let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid C path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let f2 = fifo.clone();
    let feeder = std::thread::spawn(move || {
        let mut w = std::fs::OpenOptions::new().write(true).open(&f2).unwrap();
        let line = b"0.1,0.2\n".repeat(8192);
        while w.write_all(&line).is_ok() {}
    });
    let r = analyze(&fifo, &["--max-memory-gb", "0.2"]);
    refused(&r, &["feed.csv", "a FIFO or pipe of more than"]);
    assert!(r.peak_mb < 200.0, "peak {} MB", r.peak_mb);
    feeder.join().unwrap();

    // A shard streamed without end in lines of a fair length (a header, then
    // blank lines): refused at half the budget, without holding what it read.
    let fifo = dir.path().join("shard.jsonl");
    let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid C path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let f2 = fifo.clone();
    let feeder = std::thread::spawn(move || {
        let mut w = std::fs::OpenOptions::new().write(true).open(&f2).unwrap();
        let blank = [b" ".repeat(4095), b"\n".to_vec()].concat();
        let _ = w.write_all(b"{\"axes\":[]}\n");
        while w.write_all(&blank).is_ok() {}
    });
    let r = run(a!["merge", fifo, "--max-memory-gb", "0.2", "--out", m]);
    refused(
        &r,
        &[
            "shard.jsonl",
            "a FIFO or pipe of more than 100000000 bytes",
            "memory budget",
        ],
    );
    assert!(r.peak_mb < 50.0, "peak {} MB", r.peak_mb);
    feeder.join().unwrap();
    no_temporary(dir.path());
}

/// Cause 4: one huge CSV line of separators (was 5.3 GB against 4 GB).
#[test]
fn one_huge_csv_line_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("wide.csv");
    std::fs::write(&p, "1,".repeat(2_000_000) + "1\n").unwrap();
    let r = analyze(&p, &[]);
    refused(&r, &["line 1: 2000001 columns; allowed: 1 to 65535"]);
    assert!(r.peak_mb < 200.0, "peak {} MB", r.peak_mb);
}

/// The 44-byte header of a 16-bit PCM WAV at 20 kHz with `channels`
/// channels claiming `frames` frames.
fn wav_header(channels: u16, frames: u32) -> Vec<u8> {
    let block = 2 * u32::from(channels);
    let mut h = Vec::new();
    h.extend(b"RIFF");
    h.extend((36 + block * frames).to_le_bytes());
    h.extend(b"WAVEfmt ");
    h.extend(16u32.to_le_bytes());
    h.extend(1u16.to_le_bytes());
    h.extend(channels.to_le_bytes());
    h.extend(20_000u32.to_le_bytes());
    h.extend((20_000 * block).to_le_bytes());
    h.extend((block as u16).to_le_bytes());
    h.extend(16u16.to_le_bytes());
    h.extend(b"data");
    h.extend((block * frames).to_le_bytes());
    h
}

/// A 16-bit mono WAV header claiming `samples`, its data sparse (zeros).
fn sparse_wav(path: &Path, samples: u32) {
    let h = wav_header(1, samples);
    std::fs::write(path, &h).unwrap();
    let f = std::fs::OpenOptions::new().write(true).open(path).unwrap();
    f.set_len(h.len() as u64 + 2 * samples as u64).unwrap();
}

/// A 16-bit mono WAV at 20 kHz of `samples` samples: a z = 19 mesh tone at
/// 3785 rpm with its second harmonic and shaft-rate modulation.
fn tone_wav(path: &Path, samples: u32) {
    sparse_wav(path, samples);
    let fr = 3785.0 / 60.0;
    let data: Vec<u8> = (0..samples)
        .flat_map(|i| {
            let th = 2.0 * std::f64::consts::PI * fr * f64::from(i) / 20_000.0;
            let v = (1.0 + 0.2 * th.cos()) * (19.0 * th).cos() + 0.3 * (38.0 * th).cos();
            ((v / 4.0 * 32767.0) as i16).to_le_bytes()
        })
        .collect();
    let mut f = std::fs::OpenOptions::new().write(true).open(path).unwrap();
    use std::io::Seek;
    f.seek(std::io::SeekFrom::Start(44)).unwrap();
    f.write_all(&data).unwrap();
}

/// Issue 25 (the estimate against the FFT lengths): 2.1 M samples at
/// 20 kHz and 3785 rpm resample to 317 samples a revolution and 6623
/// revolutions, 2 099 491 = 317 × 6623 samples, which the FFT planner took
/// whole by Bluestein's algorithm: 998 MB peak (release) against the
/// estimate's 542 MB. The revolutions are cut to a count the planner
/// factors (6615 = 3³·5·7²): 375 MB. The child's peak (getrusage through
/// `time`) is under the estimate.
#[test]
fn the_analyze_estimate_covers_a_record_of_awkward_length() {
    let dir = tempfile::tempdir().unwrap();
    let x = dir.path().join("x.wav");
    let n = 2_100_000u32;
    tone_wav(&x, n);
    let r = analyze(&x, &["--rpm-search", "0"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let size = std::fs::metadata(&x).unwrap().len() as f64;
    let est = gearscope::budget::analyze(size, 2.0).parts[0].bytes / 1e6;
    assert!(
        r.peak_mb * 1.048_576 < est,
        "peak {:.0} MB, estimated {est:.0} MB",
        r.peak_mb * 1.048_576
    );
    assert!(
        r.stdout.contains("6615 revolutions × 317 samples"),
        "{}",
        r.stdout
    );
}

/// A 16-bit two-channel WAV at 20 kHz of `frames` frames: the tone of
/// [`tone_wav`] and a tachometer pulse every `every` samples.
fn tach_wav(path: &Path, frames: u32, every: u32) {
    let mut h = wav_header(2, frames);
    let fr = 3785.0 / 60.0;
    for i in 0..frames {
        let th = 2.0 * std::f64::consts::PI * fr * f64::from(i) / 20_000.0;
        let v = (1.0 + 0.2 * th.cos()) * (19.0 * th).cos();
        h.extend(((v / 4.0 * 32767.0) as i16).to_le_bytes());
        h.extend((if i % every == 0 { 20_000i16 } else { 0 }).to_le_bytes());
    }
    std::fs::write(path, h).unwrap();
}

/// Cause 5 (analyze), estimate against measure: the speed comb of 32
/// `--mesh` stages is in the estimate (refused under a budget that the same
/// file without stages runs in); a tachometer pulse every 2 samples at 32
/// pulses a revolution (the most pulses a signal can have, at a speed the
/// sample rate resolves) and a `--baseline` beside the recording peak under
/// the estimate (measured release: 164 MB against 516 MB for the
/// tachometer, 217 MB against 516 MB for the baseline).
#[test]
fn the_stages_the_tachometer_and_the_baseline_are_in_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let x = dir.path().join("x.wav");
    tone_wav(&x, 200_000);
    // Reading 200 000 samples is estimated at 0.3 s, their speed comb with
    // 32 stages at ±20 % at 0.5 s, without stages at 7 ms: 0.4 s lets the
    // second through and not the first.
    let budget = ["--rpm-search", "20", "--max-minutes", "0.00667"];
    let r = analyze(&x, &budget);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let mut args = budget.to_vec();
    for k in 0..32 {
        args.push("--mesh");
        args.push(["100:100", "98:98", "96:96", "94:94"][k % 4]);
    }
    let r = analyze(&x, &args);
    refused(&r, &["speed comb", "--mesh 32 stages", "beyond the budget"]);

    let t = dir.path().join("t.wav");
    tach_wav(&t, 1_000_000, 2);
    let r = analyze(
        &t,
        &["--tach", "2", "--column", "1", "--pulses-per-rev", "32"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("tachometer"), "{}", r.stdout);
    let size = std::fs::metadata(&t).unwrap().len() as f64;
    let est = gearscope::budget::analyze(size, 2.0).parts[0].bytes / 1e6;
    let peak = r.peak_mb * 1.048_576;
    assert!(
        peak < est,
        "tachometer: peak {peak:.0} MB, estimated {est:.0} MB"
    );

    let (a, b) = (dir.path().join("a.wav"), dir.path().join("b.wav"));
    tone_wav(&a, 1_000_000);
    tone_wav(&b, 1_000_003);
    let r = analyze(
        &a,
        &["--rpm-search", "0", "--baseline", b.to_str().unwrap()],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("NA4*"), "{}", r.stdout);
    let est: f64 = [&a, &b]
        .iter()
        .map(|p| {
            let size = std::fs::metadata(p).unwrap().len() as f64;
            gearscope::budget::analyze(size, 2.0).parts[0].bytes / 1e6
        })
        .sum();
    let peak = r.peak_mb * 1.048_576;
    assert!(
        peak < est,
        "baseline: peak {peak:.0} MB, estimated {est:.0} MB"
    );
}

/// A WAV header whose data chunk claims what the file does not hold: 2³¹
/// samples (beyond the budget's values), 2²⁰ samples in a 300-byte file
/// (reserved 8 MB for them before reading one; found by tests/fuzz_readers),
/// and a valid-bits field of 40 000: one line each, the memory of a small file.
#[test]
fn wav_headers_that_claim_what_the_file_lacks_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let header = |data_len: u32, valid_bits: Option<u16>| {
        let mut h = Vec::new();
        h.extend(b"RIFF");
        h.extend(u32::MAX.to_le_bytes());
        h.extend(b"WAVEfmt ");
        let ext = valid_bits.is_some();
        h.extend(if ext { 40u32 } else { 16 }.to_le_bytes());
        h.extend(if ext { 0xFFFEu16 } else { 1 }.to_le_bytes());
        h.extend(1u16.to_le_bytes());
        h.extend(20_000u32.to_le_bytes());
        h.extend(40_000u32.to_le_bytes());
        h.extend(2u16.to_le_bytes());
        h.extend(16u16.to_le_bytes());
        if let Some(v) = valid_bits {
            h.extend(22u16.to_le_bytes());
            h.extend(v.to_le_bytes());
            h.extend(0u32.to_le_bytes());
            h.extend([
                0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00, 0x38,
                0x9b, 0x71,
            ]);
        }
        h.extend(b"data");
        h.extend(data_len.to_le_bytes());
        h.extend([0x11u8; 256]);
        h
    };
    for (name, bytes, want) in [
        (
            "huge.wav",
            header(u32::MAX - 1, None),
            "the file holds more than 15625000 values",
        ),
        (
            "short.wav",
            header(2 << 20, None),
            "data chunk declares 1048576 samples; the file's 300 bytes cannot hold them",
        ),
        ("bits.wav", header(256, Some(40_000)), "WAV: "),
    ] {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let r = analyze(&p, &[]);
        refused(&r, &[name, want]);
        assert!(r.peak_mb < 100.0, "{name}: peak {} MB", r.peak_mb);
    }
}

/// Cause 5 (analyze): `--baseline` counts both recordings; a tachometer
/// pulse every other sample is an implausible speed; 40 000 `--mesh` stages.
#[test]
fn what_analyze_costs_is_estimated_or_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (x, b) = (dir.path().join("x.wav"), dir.path().join("b.wav"));
    // 2.5 M samples each: 0.64 GB estimated alone, 1.28 GB together.
    sparse_wav(&x, 2_500_000);
    sparse_wav(&b, 2_500_000);
    let r = analyze(
        &x,
        &["--max-memory-gb", "1", "--baseline", b.to_str().unwrap()],
    );
    refused(&r, &["memory", "beyond the budget of 1.00 GB"]);

    // Signal and tach: a pulse every second sample.
    let p = dir.path().join("tach.csv");
    let mut s = String::from("tach,x\n");
    for i in 0..200_000 {
        s += &format!("{},{}\n", i % 2, (i as f64 * 0.37).sin());
    }
    std::fs::write(&p, s).unwrap();
    let r = analyze(&p, &["--tach", "tach", "--column", "x"]);
    refused(&r, &["--tach `tach`", "600000 rpm", "allowed up to"]);

    let mut args = vec![];
    for _ in 0..40_000 {
        args.push("--mesh");
        args.push("19:31");
    }
    let r = analyze(&p, &args);
    refused(&r, &["--mesh (stages) = 40000", "[0, 32]"]);
}

/// Cause 17: a byte-order mark is not part of the first header; without a
/// header the first sample stays a sample; 1e307 is refused, not NaN.
#[test]
fn a_byte_order_mark_and_overflowing_values() {
    let dir = tempfile::tempdir().unwrap();
    let fs = 20_000.0;
    let sig = |i: usize| (2.0 * std::f64::consts::PI * 1198.6 * i as f64 / fs).sin();
    let mut with = String::from("\u{feff}time,accel\n");
    let mut without = String::from("\u{feff}");
    for i in 0..40_000 {
        with += &format!("{:.8},{:.6}\n", i as f64 / fs, sig(i));
        without += &format!("{:.6}\n", sig(i));
    }
    let p = dir.path().join("bom.csv");
    std::fs::write(&p, with).unwrap();
    let r = run(a!["analyze", p, "--rpm", "3785", "--teeth", "19", "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["channel"], "accel");
    assert!((v["sample_rate_hz"].as_f64().unwrap() - fs).abs() < 1e-3);
    let p = dir.path().join("bom-bare.csv");
    std::fs::write(&p, without).unwrap();
    let r = analyze(&p, &["--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["channel"], "column 1");

    let p = dir.path().join("huge.csv");
    let mut s = String::new();
    for i in 0..40_000 {
        s += &format!("{:e}\n", 1e307 * sig(i));
    }
    std::fs::write(&p, s).unwrap();
    let r = analyze(&p, &[]);
    refused(&r, &["signal sample", "allowed up to 1e30"]);
}

/// Cause 17: every indicator of a signal in a unit 1e25 times larger or
/// smaller is the same number (the moment ratios are scale-free), never NaN
/// or 0 from an eighth power that overflowed or underflowed; beyond what the
/// eighth powers hold (1e50, 1e-100) the signal is refused in one line.
#[test]
fn indicators_are_the_same_in_any_unit_the_analysis_can_hold() {
    let dir = tempfile::tempdir().unwrap();
    let fs = 20_000.0;
    let mut seed = 12345u64;
    let base: Vec<f64> = (0..40_000)
        .map(|i| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let t = i as f64 / fs;
            (2.0 * std::f64::consts::PI * 1198.6 * t).sin()
                + 0.4 * (2.0 * std::f64::consts::PI * 3.0 * 63.08 * t).sin()
                + 0.3 * noise
        })
        .collect();
    let file = |scale: f64| {
        let p = dir.path().join(format!("s{scale:e}.csv"));
        let text: String = base.iter().map(|v| format!("{:e}\n", v * scale)).collect();
        std::fs::write(&p, text).unwrap();
        p
    };
    let keys = ["kurtosis", "fm4", "m6a", "m8a", "na4", "crest_factor"];
    let of = |scale: f64| {
        let r = analyze(&file(scale), &["--json"]);
        assert_eq!(r.code, 0, "scale {scale:e}: {}", r.stderr);
        let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        keys.map(|k| {
            v["diagnosis"]["indicators"][k].as_f64().unwrap_or_else(|| {
                panic!(
                    "scale {scale:e}: {k} is {}",
                    v["diagnosis"]["indicators"][k]
                )
            })
        })
    };
    let unit = of(1.0);
    for scale in [1e25, 1e-25] {
        for (k, (a, b)) in keys.iter().zip(unit.iter().zip(of(scale))) {
            assert!(
                a.is_finite() && ((b - a) / a).abs() < 1e-6,
                "scale {scale:e}: {k} {b} vs {a} at unit scale"
            );
        }
    }
    refused(
        &analyze(&file(1e50), &[]),
        &["signal sample", "allowed up to 1e30"],
    );
    refused(
        &analyze(&file(1e-100), &[]),
        &["signal", "allowed from 1e-30"],
    );
}

// ---------- sweeps ----------

fn sweep_file(dir: &Path, axes: &str) -> PathBuf {
    let p = dir.join("s.toml");
    std::fs::write(&p, format!("base = \"seed\"\n{axes}")).unwrap();
    p
}

/// Causes 7, 8: keys on two axes, non-numeric keys, missing keys, 2⁶⁴ points:
/// one line before any work (was exit 0 with every row an error).
#[test]
fn sweep_keys_that_cannot_mean_anything_are_refused_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let ax = |k: &str| format!("[[axis]]\nkey = \"{k}\"\nvalues = [1.0, 2.0]\n");
    for (axes, want) in [
        (
            ax("operating.speed_rpm") + &ax("operating.speed_rpm"),
            "already set by axis[0]",
        ),
        (ax("title"), "`title` is a string in the base run file; an axis sets numbers only"),
        (ax("pair"), "`pair` is a table"),
        (ax("operating.no_such_key"), "no key `no_such_key`"),
        (
            "[[axis]]\nkeys = [\"operating.speed_rpm\", \"operating.speed_rpm\"]\nvalues = [1.0]\n".into(),
            "already set by axis[0]",
        ),
        (
            (0..4)
                .map(|k| format!("[[axis]]\nkey = \"{}\"\nrange = {{ start = 1.0, stop = 2.0, count = 65536 }}\n", ["operating.speed_rpm", "operating.torque_nm", "pair.face_width_mm", "pair.helix_angle_rad"][k]))
                .collect::<String>(),
            "1.845e19 points",
        ),
    ] {
        let p = sweep_file(dir.path(), &axes);
        let t0 = std::time::Instant::now();
        let r = run(a!["sweep", p, "--no-recording", "--quiet", "--out-dir", dir.path()]);
        refused(&r, &[want]);
        assert!(t0.elapsed() < Duration::from_secs(20), "{:?}", t0.elapsed());
        assert!(!dir.path().join("sweep.csv").exists());
    }
}

// ---------- outputs ----------

/// Cause 11: SIGTERM and SIGHUP during a sweep remove every temporary and
/// exit with 143 and 129 (the old table kept) or the sweep had finished.
#[test]
fn sigterm_and_sighup_remove_the_temporaries() {
    let dir = tempfile::tempdir().unwrap();
    let p = sweep_file(
        dir.path(),
        "[[axis]]\nkey = \"operating.speed_rpm\"\nrange = { start = 2000.0, stop = 6000.0, count = 24 }\n",
    );
    for (sig, code) in [(libc::SIGTERM, 143), (libc::SIGHUP, 129)] {
        for delay in [100u64, 800] {
            let out = dir.path().join(format!("o{sig}-{delay}"));
            std::fs::create_dir(&out).unwrap();
            std::fs::write(out.join("sweep.csv"), "old\n").unwrap();
            let r = run_with(
                a!["sweep", p, "--no-recording", "--quiet", "--out-dir", out],
                Duration::from_secs(300),
                Some((Duration::from_millis(delay), sig)),
            );
            no_temporary(&out);
            let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
            if r.code == code {
                assert_eq!(csv, "old\n");
                assert_eq!(r.stderr.trim().lines().count(), 1, "{}", r.stderr);
            } else {
                assert_eq!(r.code, 0, "signal {sig} after {delay} ms: {}", r.stderr);
            }
        }
    }
}

/// Causes 12, 13, 16: a FIFO is written through (not replaced), a link to a
/// file keeps being a link, a name too long for its temporary and a folder
/// are refused before the work.
#[test]
fn output_targets_that_are_not_plain_files() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("summary.json");
    let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid C path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let f2 = fifo.clone();
    let reader = std::thread::spawn(move || std::fs::read_to_string(&f2).unwrap());
    let r = run(a!["run", "--no-recording", "--quiet", "--summary", fifo]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let got = reader.join().unwrap();
    assert!(got.contains('{'), "{got}");
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );

    let real = dir.path().join("real.json");
    std::fs::write(&real, "old").unwrap();
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let r = run(a!["run", "--no-recording", "--quiet", "--summary", link]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(std::fs::read_to_string(&real).unwrap().contains('{'));
    no_temporary(dir.path());

    // `/dev/stdout` redirected to a file: written through after the tables
    // printed before it (a rename would have left the descriptor on the old file).
    let r = run(a!["run", "--no-recording", "--summary", "/dev/stdout"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let (table, json) = (r.stdout.find("indicator"), r.stdout.find("\"conditions\""));
    assert!(
        table.is_some() && json.is_some() && table < json,
        "{}",
        r.stdout
    );

    let long = dir.path().join(format!("{}.json", "n".repeat(245)));
    let t0 = std::time::Instant::now();
    let r = run(a!["run", "--no-recording", "--quiet", "--summary", long]);
    refused(&r, &["250 bytes; allowed up to 238"]);
    assert!(t0.elapsed() < Duration::from_secs(10));

    let r = run(a!["run", "--quiet", "--out", dir.path()]);
    refused(&r, &["is a folder; give a file name"]);
    assert!(t0.elapsed() < Duration::from_secs(20));

    // `merge` checks its outputs before it reads a shard: the shard here is
    // `/dev/zero`, which would be read (and refused) first otherwise.
    let long = dir.path().join("m".repeat(235));
    let r = run(a!["merge", "/dev/zero", "--out", long]);
    refused(&r, &[".csv`: its name has 239 bytes", "allowed up to 238"]);
}

/// Cause 5 (run): the fault count and the adaptive solver's tolerance are in
/// the estimate (10⁵ faults were estimated at 0.7 s and ran past 60 s;
/// Dormand–Prince at 1e-9 estimated 0.6 s, ran past 60 s): refused at once
/// under a one-minute budget, naming the key.
#[test]
fn what_run_costs_is_in_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let seed = gearscope::presets::get("seed").unwrap();
    let (i, j) = (
        seed.find("[[fault]]").unwrap(),
        seed.find("# What the paper").unwrap(),
    );
    let many = dir.path().join("faults.toml");
    std::fs::write(
        &many,
        format!("{}{}{}", &seed[..i], seed[i..j].repeat(20_000), &seed[j..]),
    )
    .unwrap();
    let t0 = std::time::Instant::now();
    let r = run(a![
        "run",
        many,
        "--no-recording",
        "--quiet",
        "--max-minutes",
        "1"
    ]);
    refused(&r, &["beyond the budget of 60.0 s", "20000 faults"]);
    let dp = dir.path().join("dp.toml");
    std::fs::write(
        &dp,
        seed.replace(
            "ste_harmonics_um = []",
            "ste_harmonics_um = []\nsolver = \"dormand-prince\"\nsolver_tolerance = 1e-9",
        ),
    )
    .unwrap();
    let r = run(a![
        "run",
        dp,
        "--no-recording",
        "--quiet",
        "--max-minutes",
        "1"
    ]);
    refused(
        &r,
        &[
            "beyond the budget of 60.0 s",
            "dynamics.solver_tolerance = 1e-9",
        ],
    );
    assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", t0.elapsed());
}

/// Cause 6: the sweep's estimate is over every point: a point beyond the
/// budget between invalid corners and middle (was estimated at 0 and run)
/// refuses the sweep before any work.
#[test]
fn the_sweep_estimate_sees_every_point() {
    let dir = tempfile::tempdir().unwrap();
    let p = sweep_file(
        dir.path(),
        "[[axis]]\nkey = \"model.angle_step_deg\"\nvalues = [-1.0, 0.001, -1.0, -1.0]\n",
    );
    let r = run(a![
        "sweep",
        p,
        "--no-recording",
        "--quiet",
        "--out-dir",
        dir.path()
    ]);
    refused(
        &r,
        &[
            "sweep shard 1/1 (4 points)",
            "model.angle_step_deg = 0.001",
            "beyond the budget of 4.00 GB",
        ],
    );
    assert!(r.peak_mb < 500.0, "peak {} MB", r.peak_mb);
    assert!(!dir.path().join("sweep.csv").exists());
}

/// Cause 6, beyond the points estimated one by one (20 000): the shard is
/// estimated from probes, and every point is checked against the budget
/// before it runs, so a point beyond it that the probes miss (index 1 of
/// 40 001, the probes take every second point) is not run: its row carries
/// the budget's message (it ran before: 2.5 GB and 59 s).
#[test]
fn a_point_the_probes_miss_is_checked_before_it_runs() {
    let dir = tempfile::tempdir().unwrap();
    let mut values = vec!["-1.0"; 40_001];
    values[1] = "0.001";
    let p = sweep_file(
        dir.path(),
        &format!(
            "[[axis]]\nkey = \"model.angle_step_deg\"\nvalues = [{}]\n",
            values.join(", ")
        ),
    );
    let r = run(a![
        "sweep",
        p,
        "--no-recording",
        "--quiet",
        "--out-dir",
        dir.path()
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.peak_mb < 1000.0, "peak {} MB", r.peak_mb);
    let text = std::fs::read_to_string(dir.path().join("sweep.jsonl")).unwrap();
    let (_, rows) = gearscope::sweep::read_jsonl(&text).unwrap();
    assert_eq!(rows.len(), 40_001);
    let spike = rows.iter().find(|r| r.index == 1).unwrap();
    assert!(
        spike.error.contains("point 1 would need about")
            && spike.error.contains("beyond the budget"),
        "{}",
        spike.error
    );
}

/// Cause 9: `merge` knows the whole: shards carry the sweep's identity, the
/// shard count and their points; a missing shard is named, a header-only
/// shard or one of another sweep refused; `--allow-partial` marks the table.
#[test]
fn merge_refuses_an_incomplete_or_mixed_set() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let axis = |v: &str| format!("[[axis]]\nkey = \"operating.speed_rpm\"\nvalues = [{v}]\n");
    let p = sweep_file(d, &axis("3000.0, 3785.0, 4500.0"));
    for i in 1..=3 {
        let r = run(a![
            "sweep",
            p,
            "--no-recording",
            "--quiet",
            "--shard",
            format!("{i}/3"),
            "--out-dir",
            d
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    }
    let other = d.join("other");
    std::fs::create_dir(&other).unwrap();
    let q = other.join("s.toml");
    std::fs::write(
        &q,
        format!("base = \"seed\"\n{}", axis("3000.0, 3785.0, 5000.0")),
    )
    .unwrap();
    let r = run(a![
        "sweep",
        q,
        "--no-recording",
        "--quiet",
        "--shard",
        "2/3",
        "--out-dir",
        other
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let shard = |i: usize| d.join(format!("sweep-shard-{i}-of-3.jsonl"));
    let out = d.join("merged");
    let merge = |files: &[PathBuf], extra: &[&str]| {
        let mut v: Vec<&std::ffi::OsStr> = vec!["merge".as_ref()];
        v.extend(files.iter().map(|f| f.as_os_str()));
        v.extend(["--out".as_ref(), out.as_os_str()]);
        v.extend(extra.iter().map(std::ffi::OsStr::new));
        run(&v)
    };
    refused(
        &merge(&[shard(1), shard(3)], &[]),
        &[
            "shards 2 of 3 missing (2 of 3 points given)",
            "--allow-partial",
        ],
    );
    refused(&merge(&[shard(2)], &[]), &["shards 1, 3 of 3 missing"]);
    refused(
        &merge(
            &[shard(1), other.join("sweep-shard-2-of-3.jsonl"), shard(3)],
            &[],
        ),
        &["shards of different sweeps do not merge"],
    );
    let head_only = d.join("head.jsonl");
    let text = std::fs::read_to_string(shard(2)).unwrap();
    std::fs::write(&head_only, text.lines().next().unwrap()).unwrap();
    refused(
        &merge(&[shard(1), head_only, shard(3)], &[]),
        &["shard 2/3 holds 0 of its 1 points"],
    );
    assert!(!out.with_extension("jsonl").exists());
    let r = merge(&[shard(1), shard(3)], &["--allow-partial"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.contains("shards 2 of 3 missing"), "{}", r.stderr);
    let merged = std::fs::read_to_string(d.join("merged.jsonl")).unwrap();
    assert!(
        merged.lines().next().unwrap().contains("\"partial\":true"),
        "{merged}"
    );
    // The CSV alone says it too, in its first header.
    let csv = std::fs::read_to_string(d.join("merged.csv")).unwrap();
    assert!(csv.starts_with("point (partial set"), "{csv}");
    let r = merge(&[shard(1), shard(2), shard(3)], &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let merged = std::fs::read_to_string(d.join("merged.jsonl")).unwrap();
    assert!(
        merged.lines().next().unwrap().contains("\"partial\":false"),
        "{merged}"
    );
    assert_eq!(merged.lines().count(), 4);
    let csv = std::fs::read_to_string(d.join("merged.csv")).unwrap();
    assert!(csv.starts_with("point,"), "{csv}");
    no_temporary(d);
}

/// Cause 10: the sweep's two tables are one set: a disk that fills after
/// the CSV is complete (the hook's budget is the process's, over all its
/// outputs: the CSV fits, the JSON Lines after it does not) leaves the old
/// pair, not the new CSV beside the old JSONL, and no temporary.
#[test]
fn the_sweep_tables_are_written_all_or_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = sweep_file(
        d,
        "[[axis]]\nkey = \"operating.speed_rpm\"\nvalues = [3785.0]\n",
    );
    let r = run(a!["sweep", p, "--no-recording", "--quiet", "--out-dir", d]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let len = |e: &str| {
        std::fs::metadata(d.join(format!("sweep.{e}")))
            .unwrap()
            .len()
    };
    let csv = len("csv");
    std::fs::write(d.join("sweep.csv"), "old csv\n").unwrap();
    std::fs::write(d.join("sweep.jsonl"), "old jsonl\n").unwrap();
    let o = std::process::Command::new(assert_cmd::cargo::cargo_bin("gearscope"))
        .args(["sweep"])
        .arg(&p)
        .args(["--no-recording", "--quiet", "--out-dir"])
        .arg(d)
        .env(
            "GEARSCOPE_INJECT_DISK_FULL_AFTER_BYTES",
            (csv + 1).to_string(),
        )
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("sweep.jsonl") && err.contains("No space left"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("sweep.csv")).unwrap(),
        "old csv\n"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("sweep.jsonl")).unwrap(),
        "old jsonl\n"
    );
    no_temporary(d);
}

/// `run`'s outputs are one set (cause 10): a disk that fills while the CSV
/// files are written leaves the old summary and every old CSV, not the new
/// summary beside old tables, and no temporary.
#[test]
fn the_run_outputs_are_written_all_or_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let csv = d.join("csv");
    std::fs::create_dir(&csv).unwrap();
    let summary = d.join("summary.json");
    let names = ["response_healthy.csv", "indicators.csv"];
    std::fs::write(&summary, "old summary\n").unwrap();
    for n in names {
        std::fs::write(csv.join(n), "old\n").unwrap();
    }
    // The summary (a few kB) fits; the first response CSV (MBs) does not.
    let o = std::process::Command::new(assert_cmd::cargo::cargo_bin("gearscope"))
        .args(["run", "--no-recording", "--quiet", "--summary"])
        .arg(&summary)
        .arg("--csv")
        .arg(&csv)
        .env("GEARSCOPE_INJECT_DISK_FULL_AFTER_BYTES", "200000")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("No space left"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert_eq!(std::fs::read_to_string(&summary).unwrap(), "old summary\n");
    for n in names {
        assert_eq!(
            std::fs::read_to_string(csv.join(n)).unwrap(),
            "old\n",
            "{n}"
        );
    }
    no_temporary(d);
    no_temporary(&csv);
    // Without the full disk the whole set is new.
    let r = run(a![
        "run",
        "--no-recording",
        "--quiet",
        "--summary",
        summary,
        "--csv",
        csv
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        std::fs::read_to_string(&summary)
            .unwrap()
            .contains("conditions")
    );
    for n in names {
        assert_ne!(
            std::fs::read_to_string(csv.join(n)).unwrap(),
            "old\n",
            "{n}"
        );
    }
}

/// A valid MAT file (one compressed and one plain 100-sample matrix) and a
/// valid 16-bit WAV, with the 32-bit words at the positions `claims` picks
/// overwritten by the values it gives: sizes, dimensions and types that lie.
fn claimed(base: &[u8], claims: &[(u16, u32)]) -> Vec<u8> {
    let mut b = base.to_vec();
    for (at, v) in claims {
        let at = (*at as usize % (b.len() / 4)) * 4;
        b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    }
    b
}

fn mat_base() -> Vec<u8> {
    let v: Vec<f64> = (0..100).map(|i| (i as f64 * 0.3).sin()).collect();
    let m = mat_matrix("x", &[100, 1], &v);
    let mut body = compressed(&m, flate2::Compression::fast());
    body.extend(&m);
    let mut b = format!("{:<116}", "MATLAB 5.0 MAT-file").into_bytes();
    b.extend([0u8; 8]);
    b.extend([0x00, 0x01, b'I', b'M']);
    b.extend(body);
    b
}

fn wav_base() -> Vec<u8> {
    let mut c = std::io::Cursor::new(Vec::new());
    let spec = hound::WavSpec {
        channels: 2,
        sample_rate: 20_000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::new(&mut c, spec).unwrap();
    for i in 0..200 {
        w.write_sample(((i as f64 * 0.3).sin() * 3000.0) as i16)
            .unwrap();
    }
    w.finalize().unwrap();
    c.into_inner()
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(512))]
    /// Headers that claim sizes (the MAT and WAV readers, as the fuzz target
    /// `signal_csv` does with any bytes): a recording of finite samples or a
    /// one-line error, never a panic, never more values than the limit.
    #[test]
    fn mat_and_wav_headers_that_claim_sizes(claims in proptest::collection::vec((0u16..2000, proptest::prelude::any::<u32>()), 1..4)) {
        use gearscope::measured::input;
        let opts = input::ReadOptions { sample_rate: Some(1000.0), max_values: 10_000, max_bytes: 1 << 20 };
        for r in [
            input::parse_mat(claimed(&mat_base(), &claims).as_slice(), &opts),
            input::parse_wav(claimed(&wav_base(), &claims).as_slice(), &opts),
        ] {
            match r {
                Ok(rec) => {
                    let values: usize = rec.channels.iter().map(|c| c.samples.len()).sum();
                    proptest::prop_assert!(values <= 10_000);
                    proptest::prop_assert!(rec.channels.iter().all(|c| c.samples.iter().all(|v| v.is_finite())));
                }
                Err(e) => proptest::prop_assert!(!e.to_string().contains(['\n', '\r']), "{}", e),
            }
        }
    }
}

/// Cause 14: a reader that closes stdout at once (`| true`) cuts the
/// printed text only: the summary and the CSV folder are written (was
/// killed by SIGPIPE, exit 141, before writing anything), and a line says so.
#[test]
fn a_closed_stdout_never_loses_a_file_output() {
    let dir = tempfile::tempdir().unwrap();
    let (summary, csv) = (dir.path().join("s.json"), dir.path().join("csv"));
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("gearscope"))
        .args(["run", "--no-recording", "--summary"])
        .arg(&summary)
        .arg("--csv")
        .arg(&csv)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("stdout was closed early"), "{err}");
    assert!(
        std::fs::read_to_string(&summary)
            .unwrap()
            .contains("conditions")
    );
    assert!(csv.join("indicators.csv").exists());
    no_temporary(dir.path());
    no_temporary(&csv);
}

/// Causes 10, 11: a signal while `run`'s outputs are being written (sent
/// when the n-th temporary of the set appears) leaves no temporary and the
/// set whole: every target old, or every target new. A writer used to go on
/// creating the next temporaries after the signal thread had removed the
/// registered ones (`.psd_faulty.csv.PID.part` and `.indicators.csv.PID.part`
/// were left when SIGTERM came with the sixth temporary).
#[test]
fn a_signal_while_the_outputs_are_written_leaves_no_temporary() {
    let names = [
        "response_healthy.csv",
        "spectrum_healthy.csv",
        "response_faulty.csv",
        "spectrum_faulty.csv",
        "psd_healthy.csv",
        "psd_faulty.csv",
        "indicators.csv",
    ];
    let parts = |dirs: &[&Path]| -> Vec<String> {
        dirs.iter()
            .flat_map(|d| std::fs::read_dir(d).unwrap())
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".part"))
            .collect()
    };
    for (sig, code, after) in [
        (libc::SIGTERM, 143, 2),
        (libc::SIGHUP, 129, 5),
        (libc::SIGTERM, 143, 6),
        (libc::SIGINT, 130, 7),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let (summary, csv) = (dir.path().join("s.json"), dir.path().join("csv"));
        std::fs::create_dir(&csv).unwrap();
        std::fs::write(&summary, "old\n").unwrap();
        for n in names {
            std::fs::write(csv.join(n), "old\n").unwrap();
        }
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("gearscope"))
            .args(["run", "--no-recording", "--quiet", "--summary"])
            .arg(&summary)
            .arg("--csv")
            .arg(&csv)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        while child.try_wait().unwrap().is_none() && t0.elapsed() < Duration::from_secs(120) {
            if parts(&[dir.path(), &csv]).len() >= after {
                // SAFETY: signalling our own child.
                unsafe { libc::kill(child.id() as i32, sig) };
                break;
            }
            std::thread::sleep(Duration::from_micros(500));
        }
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            parts(&[dir.path(), &csv]),
            Vec::<String>::new(),
            "signal {sig} at {after}: {err}"
        );
        let old = std::iter::once(summary.clone())
            .chain(names.iter().map(|n| csv.join(n)))
            .filter(|p| std::fs::read_to_string(p).unwrap() == "old\n")
            .count();
        match o.status.code() {
            // All old and said so, or (the signal after the commit) all new
            // and said complete.
            Some(c) if c == code => assert!(
                (old == 8 && !err.contains("complete"))
                    || (old == 0 && err.contains("8 outputs written before are complete")),
                "signal {sig} at {after}: {old} of 8 old: {err}"
            ),
            Some(0) => assert_eq!(old, 0),
            c => panic!("signal {sig} at {after}: {c:?} {err}"),
        }
    }
}

/// A signal right after `run`'s outputs are committed (the testing hook
/// `GEARSCOPE_TEST_SIGNAL_AT=commit:N` sends it there and waits until it is
/// handled) says the outputs are complete, not that they were removed, and
/// every one is new; one after the command has its result
/// (`finish:N`) is ignored: exit 0, nothing said. Before, both printed
/// "the outputs being written were removed" and exited 143/130.
#[test]
fn a_signal_after_the_outputs_are_committed_tells_the_truth() {
    let names = [
        "response_healthy.csv",
        "spectrum_healthy.csv",
        "response_faulty.csv",
        "spectrum_faulty.csv",
        "psd_healthy.csv",
        "psd_faulty.csv",
        "indicators.csv",
    ];
    for (at, sig, code) in [
        ("commit", libc::SIGTERM, 143),
        ("commit", libc::SIGINT, 130),
        ("finish", libc::SIGTERM, 0),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let (summary, csv) = (dir.path().join("s.json"), dir.path().join("csv"));
        std::fs::create_dir(&csv).unwrap();
        std::fs::write(&summary, "old\n").unwrap();
        for n in names {
            std::fs::write(csv.join(n), "old\n").unwrap();
        }
        let o = std::process::Command::new(assert_cmd::cargo::cargo_bin("gearscope"))
            .args(["run", "--no-recording", "--quiet", "--summary"])
            .arg(&summary)
            .arg("--csv")
            .arg(&csv)
            .env("GEARSCOPE_TEST_SIGNAL_AT", format!("{at}:{sig}"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{at}:{sig}: {err}");
        let old = std::iter::once(summary.clone())
            .chain(names.iter().map(|n| csv.join(n)))
            .filter(|p| std::fs::read_to_string(p).unwrap() == "old\n")
            .count();
        assert_eq!(old, 0, "{at}:{sig}: {old} of 8 old");
        no_temporary(dir.path());
        no_temporary(&csv);
        if code == 0 {
            assert_eq!(err.trim(), "", "{at}:{sig}");
        } else {
            assert_eq!(err.trim().lines().count(), 1, "{err}");
            assert!(
                err.contains(
                    "no output was being written; the 8 outputs written before are complete"
                ),
                "{at}:{sig}: {err}"
            );
            assert!(!err.contains("removed"), "{err}");
        }
    }
}
