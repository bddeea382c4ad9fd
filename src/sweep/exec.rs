//! Runs the (trial, method) DAgger jobs of many experiments (the points of a sweep) on one
//! rayon pool. Jobs are dispatched in point order from one shared counter, so points finish
//! roughly in order and each is written as soon as its last job ends (what a resumed sweep
//! can skip). A point's shared policies and each trial's data are built by the first job that
//! needs them, and a trial's data is freed once both methods have used it.
//!
//! Results do not depend on the thread count or the order jobs finish in: every random
//! stream derives from (seed, trial, purpose), and [`runner::assemble`] sorts the rows.
//!
//! Numerical failures inside a trial are results (a `status` in trials.csv). A panic, which
//! is a bug, fails only its point: the point is not written (so a re-run retries it), its
//! other jobs are skipped, and every other point goes on.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use indicatif::ProgressBar;
use rayon::prelude::*;

use crate::config::ExperimentSpec;
use crate::dagger::{self, IterationRecord};
use crate::runner::{self, RunResult, TrialReferences};
use crate::trial::{ExpertCache, Shared, TrialData};

/// A trial's data: not built yet, built with the number of jobs still to use it, or freed.
enum Slot {
    Empty,
    Ready(Arc<TrialData>, usize),
    Freed,
}

/// One experiment in flight.
struct Point<'a> {
    spec: &'a ExperimentSpec,
    shared: OnceLock<Shared>,
    trials: Vec<Mutex<Slot>>,
    references: Mutex<Vec<TrialReferences>>,
    records: Mutex<Vec<IterationRecord>>,
    remaining: AtomicUsize,
    /// Why the point failed (a job panicked), if it did.
    failed: Mutex<Option<String>>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Point<'_> {
    /// Trial `t`'s data, built on first use; freed after its last user takes it.
    fn trial(&self, t: usize, shared: &Shared) -> Arc<TrialData> {
        let mut slot = lock(&self.trials[t]);
        let users = self.spec.config.experiment.methods.len();
        let (data, left) = match std::mem::replace(&mut *slot, Slot::Freed) {
            Slot::Ready(data, left) => (data, left),
            // `Freed` cannot be seen here: each trial has exactly `users` jobs.
            Slot::Empty | Slot::Freed => {
                let data = Arc::new(TrialData::build(self.spec, shared, t as u32));
                lock(&self.references).push((data.trial, data.references.clone()));
                (data, users)
            }
        };
        if left > 1 {
            *slot = Slot::Ready(data.clone(), left - 1);
        }
        data
    }
}

/// The message of a panic payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs every (trial, method) of every spec in `specs` on the current rayon pool, ticking
/// `bar` once per DAgger iteration, and calls `done(i, result)` once point `i` has finished
/// (on the worker that ran its last job). Returns the points that failed (a job panicked)
/// with the reason, in point order; `done` is not called for them. After `done` fails, no
/// new job starts and the first error is returned.
///
/// # Errors
/// The first error `done` returned.
pub fn run_points<E: Send>(
    specs: &[&ExperimentSpec],
    bar: &ProgressBar,
    done: impl Fn(usize, RunResult) -> Result<(), E> + Sync,
) -> Result<Vec<(usize, String)>, E> {
    run_points_cached(specs, bar, &ExpertCache::new(), done)
}

/// [`run_points`] with the experts taken from (and added to) `experts`.
///
/// # Errors
/// The first error `done` returned.
pub fn run_points_cached<E: Send>(
    specs: &[&ExperimentSpec],
    bar: &ProgressBar,
    experts: &ExpertCache,
    done: impl Fn(usize, RunResult) -> Result<(), E> + Sync,
) -> Result<Vec<(usize, String)>, E> {
    faer::set_global_parallelism(faer::Par::Seq);
    let points: Vec<Point> = specs
        .iter()
        .map(|spec| {
            let e = &spec.config.experiment;
            Point {
                spec,
                shared: OnceLock::new(),
                trials: (0..e.trials).map(|_| Mutex::new(Slot::Empty)).collect(),
                references: Mutex::new(Vec::new()),
                records: Mutex::new(Vec::new()),
                remaining: AtomicUsize::new(e.trials * e.methods.len()),
                failed: Mutex::new(None),
            }
        })
        .collect();
    // (point, trial, method), point-major, so points complete in order.
    let jobs: Vec<(usize, usize, usize)> = points
        .iter()
        .enumerate()
        .flat_map(|(p, point)| {
            let e = &point.spec.config.experiment;
            (0..e.trials).flat_map(move |t| (0..e.methods.len()).map(move |m| (p, t, m)))
        })
        .collect();
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let error: Mutex<Option<E>> = Mutex::new(None);
    let tick = || bar.inc(1);
    let workers = rayon::current_num_threads().max(1);
    (0..workers).into_par_iter().for_each(|_| loop {
        if stop.load(Ordering::Relaxed) {
            return;
        }
        let Some(&(p, t, m)) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) else {
            return;
        };
        let point = &points[p];
        let spec = point.spec;
        if lock(&point.failed).is_none() {
            let job = catch_unwind(AssertUnwindSafe(|| {
                let shared = point
                    .shared
                    .get_or_init(|| Shared::build_cached(spec, experts));
                let data = point.trial(t, shared);
                dagger::run(
                    spec,
                    shared,
                    &data,
                    spec.config.experiment.methods[m],
                    &tick,
                )
            }));
            match job {
                Ok(rows) => lock(&point.records).extend(rows),
                Err(payload) => {
                    let msg = panic_message(payload.as_ref());
                    lock(&point.failed).get_or_insert(format!("panicked: {msg}"));
                }
            }
        }
        if point.remaining.fetch_sub(1, Ordering::AcqRel) != 1 || lock(&point.failed).is_some() {
            continue;
        }
        let records = std::mem::take(&mut *lock(&point.records));
        let mut references = std::mem::take(&mut *lock(&point.references));
        references.sort_by_key(|r| r.0);
        let expert_error = point
            .shared
            .get()
            .and_then(|s| s.expert.as_ref().err().cloned());
        let mut result = runner::assemble(spec, records, &references, expert_error);
        result.expert_note = point.shared.get().and_then(|s| s.expert_note.clone());
        if let Err(e) = done(p, result) {
            stop.store(true, Ordering::Relaxed);
            lock(&error).get_or_insert(e);
        }
    });
    bar.finish_and_clear();
    if let Some(e) = error.into_inner().unwrap_or_else(PoisonError::into_inner) {
        return Err(e);
    }
    Ok(points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| lock(&p.failed).clone().map(|why| (i, why)))
        .collect())
}
