//! Work estimates before the work: from a validated case, how many solid
//! vertices, stiffness evaluations, gap-table breakpoints, time steps and
//! samples a command will produce, the memory they need and roughly how long
//! they take; a command refuses, before it allocates anything, a case whose
//! estimate exceeds the budget, naming the key that drives the size.
//!
//! The estimates are upper-side approximations from the sizes the code
//! allocates (the layouts of `gear::mesh`, `stiffness`, `stiffness::loaded`,
//! `dynamics`, `analysis`); the time rates were measured with the divan
//! benchmarks on a 2-core 2.5 GHz machine (`benches/core.rs`) and are meant
//! to within a factor of a few, enough to tell a minute from a day.
//!
//! This file is the budget, the estimate and the check; the estimates
//! themselves are in `simulation.rs` (a run's stages, a sweep, `contact`) and
//! `inputs.rs` (measured signals, sweep tables).

mod inputs;
mod simulation;

pub use inputs::{
    ANALYZE_BYTES_PER_SAMPLE, analyze, analyze_max_bytes, file_bytes_per_sample, speed_comb, tables,
};
pub use simulation::{
    condition, contact, gap_tables, run, solids, solver_factor, steps_per_mesh, stiffness, sweep,
};

/// Limits a command must stay within.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    pub memory_bytes: f64,
    pub seconds: f64,
}

/// Default memory budget: 4 GiB, what a laptop can spare.
pub const DEFAULT_MEMORY_GB: f64 = 4.0;
/// Default time budget: 30 minutes (a sweep's budget is per shard).
pub const DEFAULT_MINUTES: f64 = 30.0;

impl Default for Budget {
    fn default() -> Self {
        Budget {
            memory_bytes: DEFAULT_MEMORY_GB * GB,
            seconds: DEFAULT_MINUTES * 60.0,
        }
    }
}

const GB: f64 = 1e9;

/// One part of a command's work.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Part {
    pub what: &'static str,
    /// Number of items (vertices, evaluations, breakpoints, samples, ...).
    pub count: f64,
    pub bytes: f64,
    pub seconds: f64,
    /// The config keys (with their values) that drive this part's size.
    pub keys: String,
}

/// A command's work estimate: its parts.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Estimate {
    pub parts: Vec<Part>,
}

/// A case whose estimated work exceeds the budget.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BudgetError {
    #[error(
        "{} would need about {} of memory, beyond the budget of {} (largest part: {}, {:.3e} items, driven by {}); reduce those keys or raise the budget with --max-memory-gb",
        .0.command, .0.need, .0.budget, .0.what, .0.count, .0.keys
    )]
    Memory(Overrun),
    #[error(
        "{} would take about {}, beyond the budget of {} (largest part: {}, {:.3e} items, driven by {}); reduce those keys, shard a sweep, or raise the budget with --max-minutes",
        .0.command, .0.need, .0.budget, .0.what, .0.count, .0.keys
    )]
    Time(Overrun),
}

/// What a refused estimate needs, against which budget, and its largest part.
#[derive(Debug, Clone, PartialEq)]
pub struct Overrun {
    pub command: String,
    pub need: String,
    pub budget: String,
    pub what: &'static str,
    pub count: f64,
    pub keys: String,
}

/// `1.23 GB`, `456 MB`, `12 kB`.
pub fn bytes_text(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.2} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.0} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}

/// `3.2 s`, `4.5 min`, `2.1 h`, `3.0 days`.
pub fn seconds_text(s: f64) -> String {
    if s >= 2.0 * 86400.0 {
        format!("{:.1} days", s / 86400.0)
    } else if s >= 7200.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s >= 120.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{s:.1} s")
    }
}

impl Estimate {
    pub fn bytes(&self) -> f64 {
        self.parts.iter().map(|p| p.bytes).sum()
    }
    pub fn seconds(&self) -> f64 {
        self.parts.iter().map(|p| p.seconds).sum()
    }

    /// All parts of both estimates (work done one after the other, memory held together).
    pub fn and(mut self, other: Estimate) -> Estimate {
        self.parts.extend(other.parts);
        self
    }

    /// The parts scaled by `n` (n runs of the same size, each holding its memory).
    pub fn times(mut self, n: f64, memory_too: bool) -> Estimate {
        for p in &mut self.parts {
            p.count *= n;
            p.seconds *= n;
            if memory_too {
                p.bytes *= n;
            }
        }
        self
    }

    /// Refuse an estimate beyond `budget`; `command` names what is refused.
    pub fn check(&self, command: &str, budget: &Budget) -> Result<(), BudgetError> {
        // The estimate `need` of one resource against its `limit`, named by its
        // largest part by `of`; a NaN estimate is refused too.
        let over = |need: f64, limit: f64, of: fn(&Part) -> f64, text: fn(f64) -> String| {
            (need.is_nan() || need > limit).then(|| {
                let p = self
                    .parts
                    .iter()
                    .max_by(|a, b| of(a).total_cmp(&of(b)))
                    .cloned()
                    .unwrap_or_else(empty_part);
                Overrun {
                    command: command.to_string(),
                    need: text(need),
                    budget: text(limit),
                    what: p.what,
                    count: p.count,
                    keys: p.keys,
                }
            })
        };
        if let Some(o) = over(self.bytes(), budget.memory_bytes, |p| p.bytes, bytes_text) {
            return Err(BudgetError::Memory(o));
        }
        if let Some(o) = over(self.seconds(), budget.seconds, |p| p.seconds, seconds_text) {
            return Err(BudgetError::Time(o));
        }
        Ok(())
    }

    /// One line per part, for `--verbose`-style reports.
    pub fn table(&self) -> String {
        let mut s = String::new();
        for p in &self.parts {
            s += &format!(
                "  {:<34} {:>10.3e} items {:>10} {:>10}  ({})\n",
                p.what,
                p.count,
                bytes_text(p.bytes),
                seconds_text(p.seconds),
                p.keys
            );
        }
        s += &format!(
            "  {:<34} {:>16} {:>10} {:>10}\n",
            "total",
            "",
            bytes_text(self.bytes()),
            seconds_text(self.seconds())
        );
        s
    }
}

fn empty_part() -> Part {
    Part {
        what: "nothing",
        count: 0.0,
        bytes: 0.0,
        seconds: 0.0,
        keys: String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Case;
    use crate::dynamics::SolverKind;
    use simulation::stiffness_fault_checks;

    /// The measured-signal estimate against `scripts/analyze-10m.sh`: the
    /// 10-million-sample CSV (86 MB) and 16-bit WAV (20 MB) each peaked at
    /// 2.47 GB before the FFT-length cut (1.61 GB after it); the estimate
    /// counts their samples from the file size and lands within 10 % of the
    /// former peak for both, on the upper side of the present one.
    #[test]
    fn the_analyze_estimate_matches_the_ten_million_sample_files() {
        for (file, bytes) in [("a.csv", 86e6), ("a.wav", 20e6)] {
            let e = analyze(bytes, file_bytes_per_sample(std::path::Path::new(file)));
            let mem = e.parts[0].bytes;
            assert!((mem / 2.47e9 - 1.0).abs() < 0.1, "{file}: {mem:e} B");
            assert!(mem > 1.61e9, "{file}: {mem:e} B below the measured peak");
        }
    }

    fn seed_with(edit: impl Fn(&str) -> String) -> Case {
        let text = edit(crate::presets::get("seed").unwrap());
        Case::from_toml(&text).unwrap()
    }

    /// The Dormand–Prince estimate counts RK4-equivalent steps (4 evaluations
    /// each): the evaluations the solver took at 1e-6 are below it, and the
    /// tighter tolerance costs more in the estimate than in the run.
    #[test]
    fn the_adaptive_solver_estimate_covers_its_evaluations() {
        let dp = |tol: f64| {
            seed_with(|t| {
                t.replace(
                    "ste_harmonics_um = []",
                    &format!(
                        "ste_harmonics_um = []\nsolver = \"dormand-prince\"\nsolver_tolerance = {tol:e}\nrecord_revolutions = 2"
                    ),
                )
            })
        };
        let case = dp(1e-6);
        let r = crate::analysis::run(&case, &Default::default(), &|_| {}).unwrap();
        let est = condition(&case).parts[0].count;
        let evals = r.healthy.response.rhs_evaluations as f64;
        assert!(
            4.0 * est >= evals,
            "estimated {est:e} RK4 steps, {evals:e} evaluations"
        );
        // Within a factor 200 (about 100 with the finite-element tooth, whose
        // stiffer mesh the solver takes in fewer evaluations than the beam's).
        assert!(
            4.0 * est < 200.0 * evals,
            "estimated {est:e} RK4 steps, {evals:e} evaluations"
        );
        // 1e-9 against 1e-6: 178× in the estimate, the run (13× a decade pair measured) less.
        let ratio = condition(&dp(1e-9)).parts[0].count / est;
        assert!(ratio > 100.0, "{ratio}");
        assert_eq!(solver_factor(SolverKind::Rk4), 1.0);
    }

    /// The seed case with its fault block replaced by `block` repeated `n`
    /// times (the seed's own block if `None`), its `slices = 0` (converged)
    /// replaced by `model` (more keys of `[model]`).
    fn with_faults(n: usize, block: Option<&str>, model: &str) -> Case {
        seed_with(|t| {
            let i = t.find("[[fault]]").unwrap();
            let j = t.find("# What the paper").unwrap();
            let b = block.unwrap_or(&t[i..j]);
            format!("{}{}{}", &t[..i], b.repeat(n), &t[j..]).replace("slices = 0 ", model)
        })
    }

    /// The faults the stiffness curves examine, counted (every scan of the
    /// fault list adds its length, every cracked-table lookup one), in a
    /// one-thread pool so that the count is this case's alone.
    fn counted_lookups(case: &Case) -> f64 {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        pool.install(|| {
            crate::gear::fault::lookups::take();
            std::hint::black_box(crate::stiffness::report(case));
            crate::gear::fault::lookups::take() as f64
        })
    }

    /// Every fault is looked up at every slice evaluation: the fault checks
    /// the estimate counts for many faults (over one) are on the upper side
    /// of the lookups the stiffness curves make, counted in the code, and
    /// within a factor of 20 of them: for broken teeth (the seed's fault,
    /// slices converged), spalls (also looked up under the contact) and
    /// cracks (whose slice tables are looked up by tooth: a list scanned per
    /// evaluation counted 6400 a slice for 50 cracks). No clock: the time of
    /// one check (`S_PER_FAULT_CHECK`) is the benchmark `stiffness_1000_faults`'.
    #[test]
    fn the_stiffness_estimate_covers_the_fault_count() {
        let spall = "[[fault]]\nname = \"s\"\nkind = \"spall\"\non = \"pinion\"\ntooth = 0\nspall_length_mm = 3.0\nspall_width_fraction = 0.6\nspall_centre_axial = 0.5\nspall_depth_um = 100.0\n\n";
        let crack = "[[fault]]\nname = \"c\"\nkind = \"crack\"\non = \"pinion\"\ntooth = 3\ncrack_depth_mm = 1.0\ncrack_angle_deg = 45.0\n\n";
        for (what, block, n, model) in [
            ("broken teeth", None, 1000, "slices = 0\n"),
            ("spalls", Some(spall), 1000, "slices = 16\n"),
            // The beam: the finite elements would solve a body per crack.
            (
                "cracks",
                Some(crack),
                50,
                "slices = 16\ntooth_compliance = \"pe\"\n",
            ),
        ] {
            let (one, many) = (with_faults(1, block, model), with_faults(n, block, model));
            assert_eq!(many.faults.len(), n);
            assert_eq!(many.model.slices.is_none(), model.contains("= 0"));
            let measured = counted_lookups(&many) - counted_lookups(&one);
            let estimated = stiffness_fault_checks(&many) - stiffness_fault_checks(&one);
            assert!(
                estimated >= measured && estimated < 20.0 * measured,
                "{n} {what}: estimated {estimated:.3e} fault checks, counted {measured:.3e}"
            );
        }
    }

    /// The loaded law's gap tables look the faults up at every row slice
    /// they compute: the fault checks the estimate counts for many broken
    /// teeth (over one) are on the upper side of the lookups counted in the
    /// code while the tables are built, and within a factor of 20.
    #[test]
    fn the_gap_table_estimate_covers_the_fault_count() {
        let checks = |c: &Case| {
            gap_tables(c)
                .parts
                .iter()
                .find(|p| p.what == simulation::GAP_FAULT_CHECKS)
                .map_or(0.0, |p| p.count)
        };
        let counted = |c: &Case| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap();
            pool.install(|| {
                let st = crate::stiffness::report(c);
                crate::gear::fault::lookups::take();
                std::hint::black_box(crate::analysis::gap_tables(c, &st));
                crate::gear::fault::lookups::take() as f64
            })
        };
        // A coarse angle step keeps the debug build's count quick.
        let coarse = |n: usize| {
            let mut c = with_faults(n, None, "slices = 8 ");
            c.model.angle_step_rad = 0.5f64.to_radians();
            c
        };
        let (one, many) = (coarse(1), coarse(40));
        assert_eq!(many.model.contact, crate::config::ContactLaw::Loaded);
        let measured = counted(&many) - counted(&one);
        let estimated = checks(&many) - checks(&one);
        assert!(measured > 0.0, "no lookups counted");
        assert!(
            estimated >= measured && estimated < 20.0 * measured,
            "40 broken teeth: estimated {estimated:.3e} fault checks in the gap tables, counted {measured:.3e}"
        );
    }

    /// The speed comb sums every line of every stage at every trial speed:
    /// the estimate's count is on the upper side of the lines the refinement
    /// evaluates (counted in the code) and within a factor of 20, with no
    /// stage and with 32 (the most `--mesh` allows; each of order 38 to 100,
    /// so that their lines are distinct), at `--rpm-search` 2 and 20 %.
    #[test]
    fn the_speed_comb_estimate_covers_the_stages() {
        use crate::measured::train::{Stage, Train};
        let (fs, rpm, teeth, n) = (20_000.0, 3785.0, 19u32, 200_000usize);
        let fr = rpm / 60.0 * 0.992;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let th = 2.0 * std::f64::consts::PI * fr * i as f64 / fs;
                (1.0 + 0.2 * th.cos()) * (19.0 * th).cos()
            })
            .collect();
        let many: Vec<Stage> = (0..32)
            .map(|k| Stage {
                driving: 100 - 2 * k,
                driven: 100 - 2 * k,
            })
            .collect();
        for stages in [&[][..], &many[..]] {
            for search in [0.02, 0.2] {
                let orders = crate::measured::comb_orders(teeth as usize, &Train::new(stages));
                crate::measured::speed::comb::take();
                crate::measured::speed::refine(&x, fs, rpm / 60.0, &orders, search);
                let counted = crate::measured::speed::comb::take() as f64;
                let est = speed_comb(n as f64, fs, rpm, teeth, stages, search).parts[0].count;
                assert!(
                    est >= counted && est < 20.0 * counted,
                    "{} stages at ±{search}: estimated {est:.3e} lines, counted {counted:.3e}",
                    stages.len()
                );
            }
        }
    }
}
