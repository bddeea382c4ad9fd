//! Runs the (trial, method) DAgger jobs of many experiments (the points of a sweep) on one
//! rayon pool. Jobs are dispatched in point order from one shared counter, so points finish
//! roughly in order and each is written as soon as its last job ends (what a resumed sweep
//! can skip). A point's shared policies and each trial's data are built by the first job that
//! needs them, and a trial's data is freed once both methods have used it.
//!
//! Results do not depend on the thread count or the order jobs finish in: every random
//! stream derives from (seed, trial, purpose), and [`runner::assemble`] sorts the rows.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use indicatif::ProgressBar;
use rayon::prelude::*;

use crate::config::ExperimentSpec;
use crate::dagger::{self, IterationRecord};
use crate::runner::{self, RunResult, TrialReferences};
use crate::trial::{Shared, TrialData};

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

/// Runs every (trial, method) of every spec in `specs` on the current rayon pool, ticking
/// `bar` once per DAgger iteration, and calls `done(i, result)` once point `i` has finished
/// (on the worker that ran its last job). After `done` fails, no new job starts and the
/// first error is returned.
///
/// # Errors
/// The first error `done` returned.
pub fn run_points<E: Send>(
    specs: &[&ExperimentSpec],
    bar: &ProgressBar,
    done: impl Fn(usize, RunResult) -> Result<(), E> + Sync,
) -> Result<(), E> {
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
    let failed = AtomicBool::new(false);
    let error: Mutex<Option<E>> = Mutex::new(None);
    let tick = || bar.inc(1);
    let workers = rayon::current_num_threads().max(1);
    (0..workers).into_par_iter().for_each(|_| loop {
        if failed.load(Ordering::Relaxed) {
            return;
        }
        let Some(&(p, t, m)) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) else {
            return;
        };
        let point = &points[p];
        let spec = point.spec;
        let shared = point.shared.get_or_init(|| Shared::build(spec));
        let data = point.trial(t, shared);
        let method = spec.config.experiment.methods[m];
        let rows = dagger::run(spec, shared, &data, method, &tick);
        drop(data);
        lock(&point.records).extend(rows);
        if point.remaining.fetch_sub(1, Ordering::AcqRel) == 1 {
            let records = std::mem::take(&mut *lock(&point.records));
            let mut references = std::mem::take(&mut *lock(&point.references));
            references.sort_by_key(|r| r.0);
            let result = runner::assemble(spec, records, &references, shared.expert.clone().err());
            if let Err(e) = done(p, result) {
                failed.store(true, Ordering::Relaxed);
                lock(&error).get_or_insert(e);
            }
        }
    });
    bar.finish_and_clear();
    match error.into_inner().unwrap_or_else(PoisonError::into_inner) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
