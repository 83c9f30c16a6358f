//! The gap table of the dynamic mesh law (gear-physics.md §9.4): the sorted
//! gaps and prefix sums of every slice within reach over a grid of pinion
//! angles, stored per angle interval so that one search gives the exact
//! linear interpolation between rows, with the back flanks' own table.

use std::f64::consts::PI;

use super::loaded::{GapModel, SliceGap, back_phase, sort_by_gap};
use super::slice_rows::SliceRows;

/// Prefix sums through one breakpoint, by friction group (0 approach, 1 recess):
/// `Σ k`, `Σ k g`, `Σ k X1`, `Σ k g X1` over the slices with gaps up to `g`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Breakpoint {
    pub g: f64,
    pub k: [f64; 2],
    pub kg: [f64; 2],
    pub kx: [f64; 2],
    pub kgx: [f64; 2],
}

/// The gap table of the dynamic mesh law (gear-physics.md §9.4): at every
/// pinion angle of a grid over the excitation period, the sorted gaps with
/// prefix sums, so that the force at any deflection is a search.
///
/// Stored per grid *interval* `[θ_i, θ_i+1]`: the union of both rows' gaps,
/// row i's prefix sums through each and the change to row i+1's. The force is
/// linear in the prefix sums at a given deflection, so blending the sums with
/// the interpolation weight and evaluating once gives exactly the linear
/// interpolation of the two rows' forces, with one search instead of two.
#[derive(Debug, Clone)]
pub struct GapTable {
    pub dtheta_rad: f64,
    inv_dtheta: f64,
    /// `1 / rows()`.
    inv_rows: f64,
    pub period_rad: f64,
    /// Start of each stored interval in `gaps`, `base`, `delta` (one more than stored).
    offsets: Vec<u32>,
    /// Start and end of each logical interval's (angle index's) breakpoints:
    /// intervals equal to the one a base pitch earlier share its storage, so
    /// a fault's table holds only the intervals the fault changes beside one
    /// healthy mesh cycle; one load on the hot path.
    spans: Vec<(u32, u32)>,
    /// The merged gaps, contiguous, for the search.
    gaps: Vec<f64>,
    /// Row i's prefix sums through each merged gap and row i+1's minus
    /// row i's, side by side in two cache lines (the solver reads both).
    sums: Vec<SumPair>,
    /// Gaps above this were left out.
    pub gap_limit_m: f64,
    /// The back flanks' table and [`back_phase`]: back-flank contact at pinion
    /// angle θ is drive-flank contact of this table at `phase − θ`.
    pub back: Option<Box<(GapTable, f64)>>,
    /// The slices themselves instead of merged intervals, for a mesh that
    /// repeats only over a long span ([`GapTable::build_direct`]).
    direct: Option<Box<SliceRows>>,
}

/// What the previous evaluation of a merged table found, for the next to
/// start from (the solver keeps one per simulation; any value gives the same
/// result, only the time differs).
#[derive(Debug, Clone, Default)]
pub struct SearchHint {
    /// The active-set count: the set changes by a few slices between stages.
    count: std::cell::Cell<usize>,
    /// `(⌊θ / Δθ⌋, that modulo the rows, the rows)`: the next row from the
    /// change of the first, without the modulo's multiplications on the
    /// solver's critical path.
    row: std::cell::Cell<(i64, usize, usize)>,
}

/// What the loaded mesh law gives for one state: total force, tangent
/// stiffness, and per friction group the load and the load × roll from T1.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactForce {
    pub force_n: f64,
    pub stiffness_n_per_m: f64,
    pub load_n: [f64; 2],
    pub load_roll_nm: [f64; 2],
}

/// One breakpoint's prefix sums of row i (`base`) and their change to row
/// i+1 (`delta`), without the gap (the search reads that from its own
/// array): 128 bytes aligned on a cache line, so a force evaluation touches
/// two lines of this table instead of up to four.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct SumPair {
    /// `[k, kg, kx, kgx]` by friction group, as in [`Breakpoint`].
    base: [[f64; 2]; 4],
    delta: [[f64; 2]; 4],
}

impl SumPair {
    fn new(base: &Breakpoint, delta: &Breakpoint) -> SumPair {
        let f = |b: &Breakpoint| [b.k, b.kg, b.kx, b.kgx];
        SumPair {
            base: f(base),
            delta: f(delta),
        }
    }

    /// `base + w delta` field by field (the gap is left at zero).
    #[inline(always)]
    fn lerp(&self, w: f64) -> Breakpoint {
        let l = |j: usize| {
            let (a, b) = (self.base[j], self.delta[j]);
            [a[0] + w * b[0], a[1] + w * b[1]]
        };
        Breakpoint {
            g: 0.0,
            k: l(0),
            kg: l(1),
            kx: l(2),
            kgx: l(3),
        }
    }
}

impl Breakpoint {
    fn minus(&self, o: &Breakpoint) -> Breakpoint {
        let d = |a: [f64; 2], b: [f64; 2]| [a[0] - b[0], a[1] - b[1]];
        Breakpoint {
            g: self.g,
            k: d(self.k, o.k),
            kg: d(self.kg, o.kg),
            kx: d(self.kx, o.kx),
            kgx: d(self.kgx, o.kgx),
        }
    }
    fn close(&self, o: &Breakpoint) -> bool {
        let c = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()) + 1e-18;
        c(self.g, o.g)
            && (0..2).all(|g| {
                c(self.k[g], o.k[g])
                    && c(self.kg[g], o.kg[g])
                    && c(self.kx[g], o.kx[g])
                    && c(self.kgx[g], o.kgx[g])
            })
    }
}

/// [`GapTable::force_hinted`] of a direct table, out of line: the slice
/// sums are long, and the merged tables' inlined path stays small.
#[inline(never)]
fn direct_force(
    rows: &SliceRows,
    theta: f64,
    d: f64,
    dd: f64,
    tau: f64,
    ramp: f64,
) -> ContactForce {
    rows.force(theta, d, dd, tau, ramp)
}

/// `⌊x⌋` and `x − ⌊x⌋` for `x` below its truncation `xi` (a negative non-integer).
#[cold]
#[inline(never)]
fn floor_below(x: f64, xi: i64) -> (i64, f64) {
    let xi = xi - 1;
    (xi, x - xi as f64)
}

/// A row's prefix sums through each distinct gap of its sorted slices
/// `(gap, stiffness, friction roll from T1)`, grouped by `pitch` (approach/recess).
fn row_sums(slices: impl Iterator<Item = (f64, f64, f64)>, pitch: f64) -> Vec<Breakpoint> {
    let mut row: Vec<Breakpoint> = Vec::new();
    let mut acc = Breakpoint::default();
    for (g, k, x) in slices {
        let grp = usize::from(x >= pitch);
        acc.g = g;
        acc.k[grp] += k;
        acc.kg[grp] += k * g;
        acc.kx[grp] += k * x;
        acc.kgx[grp] += k * g * x;
        match row.last_mut() {
            Some(last) if last.g == g => *last = acc,
            _ => row.push(acc),
        }
    }
    row
}

impl GapTable {
    /// Build over `revolutions` pinion revolutions at about `dtheta`
    /// (rounded to a whole number of rows per angular pitch, so a healthy
    /// mesh cycle repeats row for row).
    pub fn build(gaps: &GapModel, faulty: bool, revolutions: u32, dtheta: f64) -> GapTable {
        use rayon::prelude::*;
        let period = 2.0 * PI * revolutions as f64;
        let z1 = gaps.model.pair.gears[0].teeth as usize;
        let per_pitch = ((2.0 * PI / z1 as f64 / dtheta).round() as usize).max(1);
        let n = per_pitch * z1 * revolutions as usize;
        let dtheta = period / n as f64;
        let pitch = gaps.model.pair.roll_pitch_m;
        let row_with = |i: usize, faulty: bool, buf: &mut Vec<SliceGap>| {
            gaps.slices(i as f64 * dtheta, faulty, buf);
            sort_by_gap(buf);
            // Friction arm: the contact stays near the path end in corner contact.
            row_sums(
                buf.iter()
                    .map(|s| (s.gap_m, s.stiffness_n_per_m, s.roll_m - s.outside_m)),
                pitch,
            )
        };
        // Without position errors the healthy mesh repeats every base pitch:
        // compute one pitch of healthy rows and copy it wherever no faulty
        // tooth is within reach (the whole healthy table, most of a faulty one).
        let periodic = !gaps.mods.has_tooth_errors(0) && !gaps.mods.has_tooth_errors(1);
        let base: Vec<Vec<Breakpoint>> = if periodic {
            (0..per_pitch)
                .into_par_iter()
                .map_init(Vec::new, |buf, i| row_with(i, false, buf))
                .collect()
        } else {
            Vec::new()
        };
        let row = |i: usize, buf: &mut Vec<SliceGap>| {
            if periodic && !(faulty && gaps.touches_fault(i as f64 * dtheta)) {
                base[i % per_pitch].clone()
            } else {
                row_with(i, faulty, buf)
            }
        };
        // Rows are computed in parallel chunks and dropped once the merge no
        // longer needs them (a pitch behind), so a long hunting period costs
        // the stored intervals only, not every row.
        let compute = |range: std::ops::Range<usize>| -> Vec<Vec<Breakpoint>> {
            range
                .into_par_iter()
                .map_init(Vec::new, |buf, i| row(i, buf))
                .collect()
        };
        GapTable::from_row_fn(n, per_pitch, period, gaps.gap_limit_m, compute)
    }

    /// Merge each row with the next into the stored intervals; `compute`
    /// gives the rows of an index range.
    fn from_row_fn(
        n: usize,
        per_pitch: usize,
        period: f64,
        limit: f64,
        compute: impl Fn(std::ops::Range<usize>) -> Vec<Vec<Breakpoint>>,
    ) -> GapTable {
        let n = n.max(1);
        let same = |a: &[Breakpoint], b: &[Breakpoint]| {
            a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.close(q))
        };
        let chunk = 2048.max(per_pitch);
        let mut rows: Vec<Option<Vec<Breakpoint>>> = vec![None; n];
        let mut computed = 0;
        let mut map = Vec::with_capacity(n);
        let mut offsets = vec![0u32];
        let (mut gaps, mut sums) = (Vec::new(), Vec::new());
        let zero = Breakpoint::default();
        let empty: Vec<Breakpoint> = Vec::new();
        for i in 0..n {
            while computed < n && computed <= i + 1 {
                let end = (computed + chunk).min(n);
                for (k, r) in compute(computed..end).into_iter().enumerate() {
                    rows[computed + k] = Some(r);
                }
                computed = end;
            }
            // Drop what the merge no longer needs (row 0 closes the period).
            if i > per_pitch + 1 {
                let old = i - per_pitch - 2;
                if old > 0 {
                    rows[old] = None;
                }
            }
            let get = |k: usize| rows[k].as_deref().unwrap_or(&empty);
            let j = (i + 1) % n;
            if i >= per_pitch
                && same(get(i), get(i - per_pitch))
                && same(get(j), get((j + n - per_pitch) % n))
            {
                map.push(map[i - per_pitch]);
                continue;
            }
            map.push((offsets.len() - 1) as u32);
            let (a, b) = (get(i), get(j));
            let (mut ia, mut ib) = (0, 0);
            while ia < a.len() || ib < b.len() {
                let ga = a.get(ia).map_or(f64::INFINITY, |p| p.g);
                let gb = b.get(ib).map_or(f64::INFINITY, |p| p.g);
                let g = ga.min(gb);
                if ga == g {
                    ia += 1;
                }
                if gb == g {
                    ib += 1;
                }
                let sa = if ia > 0 { a[ia - 1] } else { zero };
                let sb = if ib > 0 { b[ib - 1] } else { zero };
                gaps.push(g);
                sums.push(SumPair::new(&sa, &sb.minus(&sa)));
            }
            // A +∞ sentinel ends every interval: the upward walk needs no bound check.
            gaps.push(f64::INFINITY);
            sums.push(SumPair::new(&zero, &zero));
            offsets.push(gaps.len() as u32);
        }
        let spans = map
            .iter()
            .map(|&p| (offsets[p as usize], offsets[p as usize + 1] - 1))
            .collect();
        GapTable {
            dtheta_rad: period / n as f64,
            inv_dtheta: n as f64 / period,
            inv_rows: 1.0 / n as f64,
            period_rad: period,
            spans,
            offsets,
            gaps,
            sums,
            gap_limit_m: limit,
            back: None,
            direct: None,
        }
    }

    /// The table of `full` (every error in its gaps) over `period_revs`
    /// pinion revolutions, stored as the slices of `span_revs` revolutions
    /// with the gear's tooth errors added at each evaluation
    /// ([`super::slice_rows`]): for a mesh whose gear tooth errors repeat
    /// only over the hunting period, which merged would not fit in memory.
    pub fn build_direct(
        full: &GapModel,
        faulty: bool,
        span_revs: u32,
        period_revs: u32,
        dtheta: f64,
    ) -> GapTable {
        let (rows, dtheta) = SliceRows::build(full, faulty, span_revs, period_revs, dtheta);
        let period = 2.0 * PI * f64::from(period_revs);
        GapTable {
            dtheta_rad: dtheta,
            inv_dtheta: 1.0 / dtheta,
            inv_rows: 1.0 / rows.total_rows() as f64,
            period_rad: period,
            offsets: vec![0],
            spans: Vec::new(),
            gaps: Vec::new(),
            sums: Vec::new(),
            gap_limit_m: full.gap_limit_m,
            back: None,
            direct: Some(Box::new(rows)),
        }
    }

    /// [`GapTable::build_direct`] of the drive flanks with the back flanks' one.
    pub fn build_direct_both(
        full: &GapModel,
        faulty: bool,
        span_revs: u32,
        period_revs: u32,
        dtheta: f64,
    ) -> GapTable {
        let mut t = GapTable::build_direct(full, faulty, span_revs, period_revs, dtheta);
        let back =
            GapTable::build_direct(&full.back_flank(), faulty, span_revs, period_revs, dtheta);
        t.back = Some(Box::new((back, back_phase(&full.model.pair))));
        t
    }

    /// Slices stored by a direct table (32 bytes each), 0 for a merged one.
    pub fn direct_slices(&self) -> usize {
        self.direct.as_ref().map_or(0, |d| d.stored_slices())
    }

    /// A table from given slices per row, `(gap, stiffness, roll from T1)`
    /// over one revolution (tests and what-if studies); `pitch_roll_m`
    /// splits the slices into the approach and recess friction groups.
    pub fn from_rows(
        rows: &[Vec<(f64, f64, f64)>],
        pitch_roll_m: f64,
        gap_limit_m: f64,
    ) -> GapTable {
        let sums: Vec<Vec<Breakpoint>> = rows
            .iter()
            .map(|r| {
                let mut r = r.clone();
                r.sort_by(|a, b| a.0.total_cmp(&b.0));
                row_sums(r.into_iter(), pitch_roll_m)
            })
            .collect();
        let n = sums.len().max(1);
        GapTable::from_row_fn(n, n, 2.0 * PI, gap_limit_m, |r| sums[r].to_vec())
    }

    /// Angles of the grid over the period.
    pub fn rows(&self) -> usize {
        match &self.direct {
            Some(d) => d.total_rows(),
            None => self.spans.len(),
        }
    }

    /// Build the drive-flank table and attach the back flanks' one.
    pub fn build_both(gaps: &GapModel, faulty: bool, revolutions: u32, dtheta: f64) -> GapTable {
        let mut t = GapTable::build(gaps, faulty, revolutions, dtheta);
        let back = GapTable::build(&gaps.back_flank(), faulty, revolutions, dtheta);
        t.back = Some(Box::new((back, back_phase(&gaps.model.pair))));
        t
    }

    /// Intervals stored (the others share one a base pitch or more earlier).
    pub fn stored_rows(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Merged breakpoints stored (memory: 136 bytes each: the gap and its sums), sentinels left out.
    pub fn breakpoints(&self) -> usize {
        self.gaps.len() - self.stored_rows()
    }

    /// Start and end of interval `i`'s breakpoints.
    #[inline(always)]
    fn span(&self, i: usize) -> (usize, usize) {
        let (a, b) = self.spans[i];
        (a as usize, b as usize)
    }

    /// Number of breakpoints of interval `i` with gaps strictly below `x`,
    /// walking from the count `hint` (the previous evaluation's: the active
    /// set changes by a few slices between stages). Updates the hint.
    #[inline(always)]
    fn count_below_from(&self, i: usize, x: f64, hint: &std::cell::Cell<usize>) -> (usize, usize) {
        let (a, b) = self.span(i);
        // Includes the interval's +∞ sentinel at index b − a.
        let g = &self.gaps[a..=b];
        let mut m = hint.get().min(b - a);
        while g[m] < x {
            m += 1;
        }
        while m > 0 && g[m - 1] >= x {
            m -= 1;
        }
        hint.set(m);
        (a, m)
    }

    /// The sums through the first `m` breakpoints at interpolation weight `w`.
    #[inline(always)]
    fn sums(&self, start: usize, m: usize, w: f64) -> Breakpoint {
        if m == 0 {
            Breakpoint::default()
        } else {
            self.sums[start + m - 1].lerp(w)
        }
    }

    /// Row `i`'s prefix sums over the gaps strictly below `x`.
    #[inline(always)]
    fn below(&self, i: usize, x: f64) -> Breakpoint {
        let (a, b) = self.span(i);
        let m = self.gaps[a..b].partition_point(|&g| g < x);
        self.sums(a, m, 0.0)
    }

    /// [`Self::force_hinted`] without a hint: the loaded mesh law at pinion angle `theta`.
    #[inline]
    pub fn force(&self, theta: f64, d: f64, dd: f64, tau: f64, ramp: f64) -> ContactForce {
        self.force_hinted(theta, d, dd, tau, ramp, &SearchHint::default())
    }

    /// The row below pinion angle `theta` (modulo the period) and the
    /// weight of the next one, from the row `last` of the previous
    /// evaluation when the angle moved by at most a period (updated).
    #[inline(always)]
    fn row_of(&self, theta: f64, last: &std::cell::Cell<(i64, usize, usize)>) -> (usize, f64) {
        // A merged table's rows.
        let n = self.spans.len();
        let x = theta * self.inv_dtheta;
        // floor without a libm call: truncation, one below for a negative
        // non-integer angle (the start's only: out of line, so the common
        // case's row does not wait for the test).
        let mut xi = x as i64;
        let mut w = x - xi as f64;
        if w < 0.0 {
            (xi, w) = floor_below(x, xi);
        }
        let n64 = n as i64;
        let (xp, ip, np) = last.get();
        let dx = xi.wrapping_sub(xp);
        let i = if np == n && dx.unsigned_abs() <= n as u64 {
            // The row index modulo the period: one wrap at most.
            let mut i = ip as i64 + dx;
            if i < 0 {
                i += n64;
            } else if i >= n64 {
                i -= n64;
            }
            i
        } else {
            // No floating-point remainder, no integer division.
            let mut i = xi - ((x * self.inv_rows) as i64) * n64;
            while i < 0 {
                i += n64;
            }
            while i >= n64 {
                i -= n64;
            }
            i
        };
        last.set((xi, i as usize, n));
        (i as usize, w)
    }

    /// The loaded mesh law at pinion angle `theta` (rows interpolated
    /// linearly) for deflection `d`, rate `dd` and damping time `tau`
    /// (c_ij = τ k_ij), with each slice's damping ramped in over its first
    /// `ramp` of penetration (Hunt & Crossley, J. Appl. Mech. 42 (1975)
    /// 440–445: contact damping grows with the indentation, so the force is
    /// continuous when a slice enters contact):
    /// `f_ij = k_ij max(p + τ δ̇ min(1, p/ramp), 0)`, `p = δ − g_ij > 0`.
    /// `hint` holds the active-set count of the previous call (the solver
    /// keeps one per simulation; the result is the same without it).
    ///
    /// Inlined into the solver's stages (the merged search is short: a call
    /// and the result's round trip through memory were a fifth of its cost);
    /// a direct table's evaluation stays out of line.
    #[inline(always)]
    pub fn force_hinted(
        &self,
        theta: f64,
        d: f64,
        dd: f64,
        tau: f64,
        ramp: f64,
        hint: &SearchHint,
    ) -> ContactForce {
        match &self.direct {
            Some(rows) => direct_force(rows, theta, d, dd, tau, ramp),
            None => self.merged_force(theta, d, dd, tau, ramp, hint),
        }
    }

    /// [`Self::force_hinted`] of a merged table.
    #[inline(always)]
    fn merged_force(
        &self,
        theta: f64,
        d: f64,
        dd: f64,
        tau: f64,
        ramp: f64,
        hint: &SearchHint,
    ) -> ContactForce {
        let (i, w) = self.row_of(theta, &hint.row);
        let v = tau * dd;
        let mut out = ContactForce::default();
        let (start, ma) = self.count_below_from(i, d, &hint.count);
        if v >= -ramp {
            // The ramp's lower end is a few breakpoints below: walk down.
            let mut mb = ma;
            while mb > 0 && self.gaps[start + mb - 1] >= d - ramp {
                mb -= 1;
            }
            let a = self.sums(start, ma, w);
            if ma == mb {
                // No slice within its ramp: every active slice fully damped.
                let dv = d + v;
                for g in 0..2 {
                    out.load_n[g] = a.k[g] * dv - a.kg[g];
                    out.load_roll_nm[g] = a.kx[g] * dv - a.kgx[g];
                }
            } else {
                let b = self.sums(start, mb, w);
                let inv_ramp = 1.0 / ramp;
                for g in 0..2 {
                    let lin = |k: f64, kg: f64| k * d - kg;
                    let ramp_part = |ka: f64, kga: f64, kb: f64, kgb: f64| {
                        kb + ((ka - kb) * d - (kga - kgb)) * inv_ramp
                    };
                    out.load_n[g] =
                        lin(a.k[g], a.kg[g]) + v * ramp_part(a.k[g], a.kg[g], b.k[g], b.kg[g]);
                    out.load_roll_nm[g] = lin(a.kx[g], a.kgx[g])
                        + v * ramp_part(a.kx[g], a.kgx[g], b.kx[g], b.kgx[g]);
                }
            }
            out.stiffness_n_per_m = a.k[0] + a.k[1];
        } else {
            // Fast separation: only slices with p ≥ −τ δ̇ push, each with k (δ* − g).
            let ds = d + v;
            let mut ms = ma;
            while ms > 0 && self.gaps[start + ms - 1] >= ds {
                ms -= 1;
            }
            let a = self.sums(start, ms, w);
            for g in 0..2 {
                out.load_n[g] = a.k[g] * ds - a.kg[g];
                out.load_roll_nm[g] = a.kx[g] * ds - a.kgx[g];
            }
            let full = self.sums(start, ma, w);
            out.stiffness_n_per_m = full.k[0] + full.k[1];
        }
        out.force_n = out.load_n[0] + out.load_n[1];
        out
    }

    /// Static deflection at `theta` under the transverse force `f` (no damping).
    pub fn static_deflection(&self, theta: f64, f: f64) -> f64 {
        // The force is continuous and increasing in δ: bracket, then bisect.
        let mut lo = -self.gap_limit_m;
        let mut hi = self.gap_limit_m.max(1e-9);
        while self.force(theta, hi, 0.0, 0.0, 1.0).force_n < f {
            if hi > 1.0 {
                return hi;
            }
            lo = hi;
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.force(theta, mid, 0.0, 0.0, 1.0).force_n < f {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < 1e-15 {
                break;
            }
        }
        0.5 * (lo + hi)
    }

    /// Tangent stiffness of row `i` at deflection `d`.
    fn row_stiffness(&self, i: usize, d: f64) -> f64 {
        match &self.direct {
            Some(rows) => rows.row_stiffness(i, d),
            None => self.below(i, d).k.iter().sum::<f64>(),
        }
    }

    /// Largest tangent stiffness at deflection `d` over the rows.
    pub fn max_stiffness_at(&self, d: f64) -> f64 {
        (0..self.rows())
            .map(|i| self.row_stiffness(i, d))
            .fold(0.0, f64::max)
    }

    /// Least and largest tangent stiffness at deflection `d` over the rows.
    pub fn tangent_stiffness_range_at(&self, d: f64) -> (f64, f64) {
        (0..self.rows())
            .map(|i| self.row_stiffness(i, d))
            .fold((f64::INFINITY, 0.0), |(lo, hi), k| (lo.min(k), hi.max(k)))
    }

    /// Mean tangent stiffness at deflection `d` over the rows.
    pub fn mean_stiffness_at(&self, d: f64) -> f64 {
        let n = self.rows();
        (0..n).map(|i| self.row_stiffness(i, d)).sum::<f64>() / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hint carried from call to call gives the same force as none, bit
    /// for bit: angles stepping forward and back, across the period's end,
    /// negative, and jumping by more than a period.
    #[test]
    fn a_carried_hint_gives_the_same_force() {
        let rows: Vec<Vec<(f64, f64, f64)>> = (0..37)
            .map(|i| {
                (0..9)
                    .map(|j| {
                        let g = 1e-6 * (((i * 7 + j * 13) % 11) as f64 - 3.0);
                        (g, 1e8 * (1.0 + j as f64), 1e-3 * j as f64)
                    })
                    .collect()
            })
            .collect();
        let t = GapTable::from_rows(&rows, 4e-3, 1e-5);
        let hint = SearchHint::default();
        let mut th = -0.3;
        for k in 0..2000 {
            th += match k % 97 {
                0 => 7.0 * t.period_rad,
                50 => -3.5 * t.period_rad,
                _ if k % 5 == 0 => -0.01,
                _ => 0.023,
            };
            let d = 1e-6 * (2.0 + ((k % 17) as f64 - 8.0) * 0.4);
            let dd = 1e-3 * ((k % 7) as f64 - 3.0);
            let a = t.force_hinted(th, d, dd, 2e-5, 5e-7, &hint);
            let b = t.force(th, d, dd, 2e-5, 5e-7);
            assert_eq!(a, b, "angle {th}, deflection {d}");
        }
    }
}
