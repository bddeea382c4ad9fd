//! The jobs of many experiments (the points of a sweep, or `dad run`'s one) on one rayon
//! pool. Jobs are dispatched in point order from one shared counter, so points finish
//! roughly in order and each is handed to `done` as soon as its last job ends (what a
//! resumed sweep can skip).
//!
//! A point's jobs, in dispatch order:
//!
//! - when the trials' loops use the expert ([`Shared::loops_need_expert`]): one job per
//!   trial; the first to start builds the point's shared policies (expert included) and the
//!   others wait for it;
//! - otherwise: the expert first, then one job per trial on the policies without it
//!   ([`Shared::without_expert`], the same data and rows), then one job per trial for its
//!   reference rows (they wait for the expert if it is still being built). The expert's
//!   serial optimisation then no longer holds up the trials.
//!
//! Trial jobs lend their worker ([`crate::pool`]): between the time steps of their roll-outs
//! they take tasks the expert offers (its Jacobians along the plan), so those are shared
//! between the workers while the expert's serial chain (forward and backward passes) runs
//! on one; a reference job waiting for the expert, and a worker with no job left, serve
//! them too. The expert does not lend (README "Run time" has what this gives on two
//! threads).
//!
//! A trial job builds the trial's data and runs every method's DAgger loop on it in lockstep
//! (`dagger::run_methods`: identical iterations are computed once), then frees the data.
//!
//! Numerical failures inside a trial are results (a `status` in trials.csv). A panic, which
//! is a bug, fails only its point: the point is not handed to `done` (so a re-run retries
//! it), its other jobs are skipped, and every other point goes on.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock, PoisonError};

use indicatif::ProgressBar;

use super::{assemble, PointFailed, RunResult, TrialReferences};
use crate::config::ExperimentSpec;
use crate::dagger::{self, IterationRecord};
use crate::data::Trajectory;
use crate::trajio::{RUN_INITIAL, RUN_TEST};
use crate::trial::{reference_results, ExpertCache, Shared, TrialData};

/// How [`run_points_with`] runs its points.
#[derive(Clone, Copy)]
pub struct RunOptions<'a> {
    /// Experts built so far (shared by points with the same system, task and controller).
    pub experts: &'a ExpertCache,
    /// Keep every trajectory collected on the true system in the results
    /// ([`RunResult::trajectories`], `dad run --save-trajectories`).
    pub keep_trajectories: bool,
}

/// One unit of work of a point.
#[derive(Debug, Clone, Copy)]
enum Job {
    /// Build the shared policies, the expert included.
    Expert,
    /// Trial `t`'s data and every method's DAgger loop on it.
    Trial(usize),
    /// Trial `t`'s reference rows (when the trial job ran without the expert).
    References(usize),
}

/// The trajectories of one trial as [`RunResult::trajectories`] lists them.
type TrialTrajectories = Vec<(u32, String, usize, Trajectory)>;

/// One experiment in flight.
struct Point<'a> {
    spec: &'a ExperimentSpec,
    /// Whether the trials' loops use the expert ([`Shared::loops_need_expert`]).
    loops_need_expert: bool,
    /// The shared policies with the expert.
    shared: OnceLock<Shared>,
    /// The shared policies without the expert, for loops that do not use it.
    early: OnceLock<Shared>,
    references: Mutex<Vec<TrialReferences>>,
    records: Mutex<Vec<IterationRecord>>,
    /// Per trial, its trajectories (with [`RunOptions::keep_trajectories`]).
    trajectories: Mutex<Vec<TrialTrajectories>>,
    remaining: AtomicUsize,
    /// Why the point failed (a job panicked), if it did.
    failed: Mutex<Option<String>>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl<'a> Point<'a> {
    fn new(spec: &'a ExperimentSpec) -> Point<'a> {
        let trials = spec.config.experiment.trials;
        let mut point = Point {
            spec,
            loops_need_expert: Shared::loops_need_expert(spec),
            shared: OnceLock::new(),
            early: OnceLock::new(),
            references: Mutex::new(Vec::new()),
            records: Mutex::new(Vec::new()),
            trajectories: Mutex::new(vec![Vec::new(); trials]),
            remaining: AtomicUsize::new(0),
            failed: Mutex::new(None),
        };
        point.remaining = AtomicUsize::new(point.jobs().len());
        point
    }

    /// The point's jobs in dispatch order (see the module doc).
    fn jobs(&self) -> Vec<Job> {
        let trials = self.spec.config.experiment.trials;
        if self.loops_need_expert {
            return (0..trials).map(Job::Trial).collect();
        }
        std::iter::once(Job::Expert)
            .chain((0..trials).map(Job::Trial))
            .chain((0..trials).map(Job::References))
            .collect()
    }

    /// The shared policies with the expert, built by the first job that asks.
    fn full(&self, experts: &ExpertCache) -> &Shared {
        self.shared
            .get_or_init(|| crate::pool::not_lending(|| Shared::build_cached(self.spec, experts)))
    }

    fn run(&self, job: Job, options: RunOptions, tick: &(dyn Fn() + Sync)) {
        let spec = self.spec;
        match job {
            Job::Expert => {
                self.full(options.experts);
            }
            Job::Trial(t) => crate::pool::lending(|| {
                let shared = if self.loops_need_expert {
                    self.full(options.experts)
                } else {
                    self.early.get_or_init(|| Shared::without_expert(spec))
                };
                let data = TrialData::build_data(spec, shared, t as u32);
                let methods = &spec.config.experiment.methods;
                let runs = dagger::run_methods(spec, shared, &data, methods, tick).runs;
                if self.loops_need_expert {
                    let refs = reference_results(spec, shared, data.trial);
                    lock(&self.references).push((data.trial, refs));
                }
                let mut kept = Vec::new();
                if options.keep_trajectories {
                    let TrialData {
                        trial,
                        initial,
                        test,
                        ..
                    } = data;
                    for (name, set) in [(RUN_INITIAL, initial), (RUN_TEST, test)] {
                        kept.extend(set.into_iter().map(|tr| (trial, name.to_string(), 0, tr)));
                    }
                }
                let mut records = Vec::new();
                for (method, (rows, collected)) in methods.iter().zip(runs) {
                    records.extend(rows);
                    if options.keep_trajectories {
                        let name = method.as_str();
                        kept.extend(
                            collected
                                .into_iter()
                                .map(|c| (t as u32, name.to_string(), c.iteration, c.trajectory)),
                        );
                    }
                }
                lock(&self.records).extend(records);
                lock(&self.trajectories)[t] = kept;
            }),
            Job::References(t) => {
                // The Expert job was dispatched first: wait for it (helping it) unless it
                // failed.
                let built = crate::pool::help_until(|| match self.shared.get() {
                    Some(shared) => Some(Some(shared)),
                    None => lock(&self.failed).is_some().then_some(None),
                });
                if let Some(shared) = built {
                    let refs = reference_results(spec, shared, t as u32);
                    lock(&self.references).push((t as u32, refs));
                }
            }
        }
    }

    /// The point's result, once its last job has ended.
    fn result(&self) -> RunResult {
        let records = std::mem::take(&mut *lock(&self.records));
        let mut references = std::mem::take(&mut *lock(&self.references));
        references.sort_by_key(|r| r.0);
        let shared = self.shared.get();
        let expert_error = shared.and_then(|s| s.expert.as_ref().err().cloned());
        let mut result = assemble(self.spec, records, &references, expert_error);
        result.expert_note = shared.and_then(|s| s.expert_note.clone());
        result.trajectories = std::mem::take(&mut *lock(&self.trajectories))
            .into_iter()
            .flatten()
            .collect();
        result
    }
}

/// The message of a panic payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs every job of every spec in `specs` on the current rayon pool, ticking `bar` once
/// per DAgger iteration, and calls `done(i, result)` once point `i` has finished (on the
/// worker that ran its last job). Returns the points that failed (a job panicked) with the
/// reason, in point order; `done` is not called for them. After `done` fails, no new job
/// starts and the first error is returned.
///
/// # Errors
/// The first error `done` returned.
pub fn run_points<E: Send>(
    specs: &[&ExperimentSpec],
    bar: &ProgressBar,
    done: impl Fn(usize, RunResult) -> Result<(), E> + Sync,
) -> Result<Vec<(usize, PointFailed)>, E> {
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
) -> Result<Vec<(usize, PointFailed)>, E> {
    let options = RunOptions {
        experts,
        keep_trajectories: false,
    };
    run_points_with(specs, bar, options, done)
}

/// [`run_points`] with `options`.
///
/// # Errors
/// The first error `done` returned.
pub fn run_points_with<E: Send>(
    specs: &[&ExperimentSpec],
    bar: &ProgressBar,
    options: RunOptions,
    done: impl Fn(usize, RunResult) -> Result<(), E> + Sync,
) -> Result<Vec<(usize, PointFailed)>, E> {
    faer::set_global_parallelism(faer::Par::Seq);
    let points: Vec<Point> = specs.iter().map(|spec| Point::new(spec)).collect();
    // (point, job), point-major, so points complete in order.
    let jobs: Vec<(usize, Job)> = points
        .iter()
        .enumerate()
        .flat_map(|(p, point)| point.jobs().into_iter().map(move |j| (p, j)))
        .collect();
    let next = AtomicUsize::new(0);
    // Jobs that have ended (run, failed or skipped).
    let finished = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let error: Mutex<Option<E>> = Mutex::new(None);
    let tick = || bar.inc(1);
    // One worker loop per thread of the pool. A broadcast, unlike a parallel iterator, cannot
    // hand a worker loop to a thread that is already inside a job (one waiting in a join
    // runs pending tasks), which would nest the loop in that job.
    rayon::broadcast(|_| {
        crate::pool::scheduled(|| loop {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            let Some(&(p, job)) = jobs.get(next.fetch_add(1, Ordering::Relaxed)) else {
                // No job left to start: help the ones still running until they end.
                crate::pool::help_until(|| {
                    (finished.load(Ordering::Acquire) == jobs.len()).then_some(())
                });
                return;
            };
            let point = &points[p];
            if lock(&point.failed).is_none() {
                let ran = catch_unwind(AssertUnwindSafe(|| point.run(job, options, &tick)));
                if let Err(payload) = ran {
                    let message = panic_message(payload.as_ref());
                    lock(&point.failed).get_or_insert(message);
                }
            }
            finished.fetch_add(1, Ordering::AcqRel);
            if point.remaining.fetch_sub(1, Ordering::AcqRel) != 1 || lock(&point.failed).is_some()
            {
                continue;
            }
            if let Err(e) = done(p, point.result()) {
                stop.store(true, Ordering::Relaxed);
                lock(&error).get_or_insert(e);
            }
        })
    });
    bar.finish_and_clear();
    if let Some(e) = error.into_inner().unwrap_or_else(PoisonError::into_inner) {
        return Err(e);
    }
    Ok(points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let message = lock(&p.failed).clone()?;
            Some((i, PointFailed { message }))
        })
        .collect())
}
