//! Opt-in counters for measuring kernels inside a real run: with the environment variable
//! `DAD_PROFILE=1`, `dad run` prints to stderr, at the end, the time, flops and rate of the
//! RFF Gram updates (the lower triangle of ΨᵀΨ: full blocks of rows, and the partial blocks
//! made at solves) and of the cross products ΨᵀY, and the counts of the work (true-system
//! steps, model predictions, fit rows and solves, iLQR passes, syntheses) that
//! `scripts/bench_reference.py` repeats. Off, a counter costs one relaxed load per call.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::Instant;

/// True when `DAD_PROFILE` is set to `1` (read once per process).
pub fn enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| std::env::var("DAD_PROFILE").is_ok_and(|v| v.trim() == "1"))
}

/// Calls, nanoseconds and floating-point operations of one kernel, summed over threads.
#[derive(Default)]
pub struct Counter {
    calls: AtomicU64,
    nanos: AtomicU64,
    flops: AtomicU64,
}

/// The RFF Gram update G += ΨᵀΨ (its lower triangle) of full blocks (`RffFit`'s block
/// accumulation; features and ΨᵀY excluded).
pub static GRAM: Counter = Counter::new();
/// The same of a partial last block, made into a copy of the statistics at each solve (the
/// rows that wait for their block).
pub static GRAM_TAIL: Counter = Counter::new();
/// The cross product C += ΨᵀY of every block, full or partial.
pub static CROSS: Counter = Counter::new();

impl Counter {
    /// A zero counter.
    pub const fn new() -> Counter {
        Counter {
            calls: AtomicU64::new(0),
            nanos: AtomicU64::new(0),
            flops: AtomicU64::new(0),
        }
    }

    /// Runs `f`, adding its wall time and `flops` when profiling is on.
    pub fn time<R>(&self, flops: u64, f: impl FnOnce() -> R) -> R {
        if !enabled() {
            return f();
        }
        let t = Instant::now();
        let r = f();
        let ns = t.elapsed().as_nanos() as u64;
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.nanos.fetch_add(ns, Ordering::Relaxed);
        self.flops.fetch_add(flops, Ordering::Relaxed);
        r
    }

    /// (calls, seconds, GFLOP/s) so far.
    pub fn read(&self) -> (u64, f64, f64) {
        let s = self.nanos.load(Ordering::Relaxed) as f64 * 1e-9;
        let f = self.flops.load(Ordering::Relaxed) as f64;
        let rate = if s > 0.0 { f / s * 1e-9 } else { f64::NAN };
        (self.calls.load(Ordering::Relaxed), s, rate)
    }
}

/// A count of events and of their items (calls and rows, steps and lanes).
pub struct Tally {
    name: &'static str,
    events: AtomicU64,
    items: AtomicU64,
}

impl Tally {
    const fn new(name: &'static str) -> Tally {
        Tally {
            name,
            events: AtomicU64::new(0),
            items: AtomicU64::new(0),
        }
    }
    /// Adds one event of `items` items when profiling is on.
    #[inline]
    pub fn add(&self, items: usize) {
        if enabled() {
            self.events.fetch_add(1, Ordering::Relaxed);
            self.items.fetch_add(items as u64, Ordering::Relaxed);
        }
    }
}

/// Lockstep steps of roll-outs on the true system (items: trajectories advanced).
pub static SIM_STEPS: Tally = Tally::new("true-system steps (lockstep calls, trajectory-steps)");
/// Batched model predictions of DaD's roll-outs, validation and test errors (items: states).
pub static PREDICTIONS: Tally = Tally::new("model roll-out steps (batched calls, predictions)");
/// Rows added to a learner's sufficient statistics (events: `add` calls).
pub static FIT_ROWS: Tally = Tally::new("fit rows added (add calls, rows)");
/// RFF fits started (items: the rows of the bandwidth heuristic's pairwise distances).
pub static STARTS: Tally = Tally::new("rff starts (starts, bandwidth sample rows)");
/// DaD iterations some of whose training roll-outs went non-finite, so that the error
/// filter's threshold is the mean over the finite ones (items: the non-finite roll-outs).
pub static DIVERGED: Tally =
    Tally::new("dad iterations with non-finite training roll-outs (iterations, roll-outs)");
/// Solves of a learner's normal equations (items: feature width p).
pub static SOLVES: Tally = Tally::new("fit solves (solves, sum of widths)");
/// iLQR backward passes (the expert's included).
pub static ILQR: Tally = Tally::new("ilqr backward passes (passes, -)");
/// Controller syntheses on a learned model (LQR, iLQR, open loop).
pub static SYNTHESES: Tally = Tally::new("syntheses (calls, -)");

/// The report lines when profiling is on, else `None`.
pub fn report() -> Option<String> {
    if !enabled() {
        return None;
    }
    let mut out = String::new();
    for (what, unit, counter) in [
        ("rff gram update", "blocks", &GRAM),
        (
            "rff gram update of partial blocks at solves",
            "calls",
            &GRAM_TAIL,
        ),
        ("rff cross product (all blocks)", "calls", &CROSS),
    ] {
        let (calls, s, rate) = counter.read();
        out.push_str(&format!(
            "profile: {what}: {calls} {unit}, {s:.3} s, {rate:.1} GFLOP/s (per thread)\n"
        ));
    }
    for t in [
        &SIM_STEPS,
        &PREDICTIONS,
        &FIT_ROWS,
        &STARTS,
        &DIVERGED,
        &SOLVES,
        &ILQR,
        &SYNTHESES,
    ] {
        let (e, i) = (
            t.events.load(Ordering::Relaxed),
            t.items.load(Ordering::Relaxed),
        );
        out.push_str(&format!("profile: {}: {e} {i}\n", t.name));
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_counter_adds_calls_and_flops_when_on() {
        let c = Counter::new();
        let v = c.time(10, || 3);
        assert_eq!(v, 3);
        let (calls, _, _) = c.read();
        assert_eq!(calls, u64::from(enabled()));
    }
}
