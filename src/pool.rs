//! Lending a busy worker to the rest of the rayon pool.
//!
//! The scheduler runs whole jobs (an expert, a trial) on the pool's workers, one job per
//! worker at a time. Rayon splits a job's parallel parts (the expert's Jacobians along its
//! plan, in tasks of 16 time steps) into tasks that only an *idle* worker steals; a worker
//! deep in a long trial job never is, so the expert's Jacobians would run on the expert's
//! worker alone and its serial chain would set the wall time of a run on few threads.
//!
//! A job that may lend its worker runs inside [`lending`]; long loops in it call [`lend`]
//! between steps, which then runs one pending task of another job, if there is one, before
//! returning. Jobs on the critical path (the expert) do not lend, so stolen trial work never
//! delays them. A worker that must wait for another job ([`help_until`]) runs its tasks
//! meanwhile. Which worker runs a task never changes its result: every task computes the
//! same bits wherever it runs.

use std::cell::Cell;

thread_local! {
    /// Whether the job running on this thread lends it ([`lending`]).
    static LENDING: Cell<bool> = const { Cell::new(false) };
}

/// Runs `job` with this thread lent to the pool: [`lend`] inside it runs other jobs' tasks.
pub fn lending<R>(job: impl FnOnce() -> R) -> R {
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            LENDING.with(|l| l.set(self.0));
        }
    }
    let _restore = Restore(LENDING.with(|l| l.replace(true)));
    job()
}

/// Inside [`lending`] on a rayon worker: runs one pending task of the pool, if any (another
/// job's parallel part; a task stolen this way does not lend in turn). Elsewhere: nothing.
/// Costs about a failed steal (well under a microsecond) when there is nothing to run.
pub fn lend() {
    if LENDING.with(Cell::get) {
        // The stolen task runs with lending off: it may belong to a job on the critical path.
        let _ = not_lending(rayon::yield_now);
    }
}

/// Waits until `ready` gives a value, running other jobs' pending tasks meanwhile instead of
/// blocking (a worker that waits for the expert helps build it); sleeps 50 µs whenever
/// there is nothing to run.
pub fn help_until<T>(mut ready: impl FnMut() -> Option<T>) -> T {
    loop {
        if let Some(v) = ready() {
            return v;
        }
        if not_lending(rayon::yield_now) != Some(rayon::Yield::Executed) {
            std::thread::sleep(std::time::Duration::from_micros(50));
        }
    }
}

/// Runs `f` with lending off on this thread (restored afterwards).
pub fn not_lending<R>(f: impl FnOnce() -> R) -> R {
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            LENDING.with(|l| l.set(self.0));
        }
    }
    let _restore = Restore(LENDING.with(|l| l.replace(false)));
    f()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use std::time::{Duration, Instant};

    #[test]
    fn a_lending_job_runs_a_task_that_another_job_left_pending() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("a pool of two threads");
        let deadline = Instant::now() + Duration::from_secs(20);
        let (task_done, lender_started) = (AtomicBool::new(false), AtomicBool::new(false));
        let (lender, runner) = (AtomicUsize::new(usize::MAX), AtomicUsize::new(usize::MAX));
        let wait = |flag: &AtomicBool| {
            while !flag.load(Ordering::Acquire) && Instant::now() < deadline {
                std::hint::spin_loop();
            }
        };
        // One worker splits off a task (pending on its own deque) and then waits outside
        // rayon until the task has run; the other is inside a lending job that only calls
        // `lend`, so it can run the task only through `lend`.
        pool.install(|| {
            rayon::join(
                || {
                    wait(&lender_started);
                    rayon::join(
                        || wait(&task_done),
                        || {
                            let me = rayon::current_thread_index().unwrap_or(usize::MAX - 1);
                            runner.store(me, Ordering::Release);
                            task_done.store(true, Ordering::Release);
                        },
                    );
                },
                || {
                    let me = rayon::current_thread_index().unwrap_or(usize::MAX - 1);
                    lender.store(me, Ordering::Release);
                    lender_started.store(true, Ordering::Release);
                    lending(|| {
                        while !task_done.load(Ordering::Acquire) && Instant::now() < deadline {
                            lend();
                        }
                    });
                },
            );
        });
        assert!(task_done.load(Ordering::Acquire));
        assert_eq!(
            runner.load(Ordering::Acquire),
            lender.load(Ordering::Acquire),
            "the pending task ran on its own worker, not on the lending one"
        );
    }

    #[test]
    fn lend_outside_a_lending_job_runs_nothing_and_the_flag_is_restored() {
        assert!(!LENDING.with(Cell::get));
        lending(|| {
            assert!(LENDING.with(Cell::get));
            not_lending(|| assert!(!LENDING.with(Cell::get)));
            assert!(LENDING.with(Cell::get));
        });
        assert!(!LENDING.with(Cell::get));
        lend();
    }
}
