//! Lending busy workers to the expert.
//!
//! The scheduler runs whole jobs (an expert, a trial) on the pool's workers, one job per
//! worker at a time. The expert's iLQR is a serial chain (forward and backward passes) with
//! one parallel part, the Jacobians along its plan; left to rayon, their tasks would be
//! stolen only by an *idle* worker, and a worker deep in a long trial job never is, so on few
//! threads the expert's chain set the wall time of a run.
//!
//! So on the scheduler's workers ([`scheduled`]) the expert offers such work on a board
//! ([`share`]: tasks 0..count, each taken once by whoever comes first; elsewhere `share` is a
//! plain rayon parallel map), and the trial jobs, which run inside [`lending`], call [`lend`]
//! between the time steps of their roll-outs: it runs the board's tasks, if there are any,
//! before returning. Only the board is served — never a rayon task of another trial, which
//! could be long and hold up the lender's own trial while its owner waits for it (that cost
//! the helicopter, whose expert is an exact LQR, 14 % of its two-thread wall time when `lend`
//! ran any pending rayon task). A worker waiting for the expert ([`help_until`]) serves the
//! board too. Which worker runs a task never changes its result: every task computes the same
//! bits wherever it runs.

use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::LocalKey;

thread_local! {
    /// Whether the job running on this thread lends it ([`lending`]).
    static LENDING: Cell<bool> = const { Cell::new(false) };
    /// Whether this thread is one of the scheduler's workers ([`scheduled`]).
    static SCHEDULED: Cell<bool> = const { Cell::new(false) };
}

/// Runs `worker` as one of the scheduler's workers: [`share`] inside it uses the board
/// (where lending jobs and waiting workers find the tasks) instead of rayon.
pub fn scheduled<R>(worker: impl FnOnce() -> R) -> R {
    with_flag(&SCHEDULED, true, worker)
}

/// Runs `f` with the thread-local `flag` set to `value`, restored afterwards (on unwind too).
fn with_flag<R>(flag: &'static LocalKey<Cell<bool>>, value: bool, f: impl FnOnce() -> R) -> R {
    struct Restore(&'static LocalKey<Cell<bool>>, bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            self.0.with(|c| c.set(self.1));
        }
    }
    let _restore = Restore(flag, flag.with(|c| c.replace(value)));
    f()
}

/// Work on the board: tasks anyone may take.
trait Offer: Send + Sync {
    /// Runs one untaken task; false when none is left.
    fn run_next(&self) -> bool;
}

/// The offers of the experts being built, newest last.
static BOARD: Mutex<Vec<Arc<dyn Offer>>> = Mutex::new(Vec::new());
/// `BOARD.len()`, read without the lock by [`lend`].
static OFFERS: AtomicUsize = AtomicUsize::new(0);

/// The lock of `m`, also when a panicking holder poisoned it (every critical section here
/// leaves its data whole).
fn locked<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

fn board() -> MutexGuard<'static, Vec<Arc<dyn Offer>>> {
    locked(&BOARD)
}

/// Tasks 0..count of `task`, each run once, and their results.
struct Tasks<R, F> {
    task: F,
    next: AtomicUsize,
    /// Tasks finished (or panicked) so far.
    done: AtomicUsize,
    results: Vec<Mutex<Option<R>>>,
}

impl<R: Send, F: Fn(usize) -> R + Send + Sync> Offer for Tasks<R, F> {
    fn run_next(&self) -> bool {
        let i = self.next.fetch_add(1, Ordering::AcqRel);
        if i >= self.results.len() {
            return false;
        }
        // A panic in a lender's hands leaves the slot empty: the owner runs the task again
        // itself, so the panic surfaces in the owner's job, not in the lender's.
        if let Ok(r) = catch_unwind(AssertUnwindSafe(|| (self.task)(i))) {
            *locked(&self.results[i]) = Some(r);
        }
        self.done.fetch_add(1, Ordering::AcqRel);
        true
    }
}

/// `task(i)` for i = 0..count, in any order and on any thread, with the results in index
/// order. On a scheduler worker ([`scheduled`]) the tasks go on the board: the caller runs
/// tasks until none is left untaken, while lending workers ([`lend`]) and waiting ones
/// ([`help_until`]) take others; it then waits for the ones they hold. Elsewhere they run as
/// a rayon parallel iterator. Each task must give the same result wherever it runs.
pub fn share<R, F>(count: usize, task: F) -> Vec<R>
where
    R: Send + 'static,
    F: Fn(usize) -> R + Send + Sync + 'static,
{
    if !SCHEDULED.with(Cell::get) {
        // Outside the scheduler's jobs nobody lends, and the pool's other workers are idle:
        // a parallel iterator is what they take.
        use rayon::prelude::*;
        return (0..count).into_par_iter().map(task).collect();
    }
    let job = Arc::new(Tasks {
        task,
        next: AtomicUsize::new(0),
        done: AtomicUsize::new(0),
        results: (0..count).map(|_| Mutex::new(None)).collect(),
    });
    let offer: Arc<dyn Offer> = job.clone();
    {
        let mut b = board();
        b.push(offer.clone());
        OFFERS.store(b.len(), Ordering::Release);
    }
    while job.run_next() {}
    {
        let mut b = board();
        b.retain(|o| !Arc::ptr_eq(o, &offer));
        OFFERS.store(b.len(), Ordering::Release);
    }
    while job.done.load(Ordering::Acquire) < count {
        std::thread::yield_now();
    }
    (0..count)
        .map(|i| {
            let slot = locked(&job.results[i]).take();
            slot.unwrap_or_else(|| (job.task)(i))
        })
        .collect()
}

/// Runs the board's tasks until none is left untaken; true when it ran any.
fn serve_board() -> bool {
    if OFFERS.load(Ordering::Acquire) == 0 {
        return false;
    }
    let offers: Vec<Arc<dyn Offer>> = board().clone();
    let mut ran = false;
    for offer in offers {
        // Board tasks run with lending off (they belong to a job on the critical path).
        while not_lending(|| offer.run_next()) {
            ran = true;
        }
    }
    ran
}

/// Runs `job` with this thread lent to the experts: [`lend`] inside it serves the board.
pub fn lending<R>(job: impl FnOnce() -> R) -> R {
    with_flag(&LENDING, true, job)
}

/// Inside [`lending`]: runs the board's tasks until none is left untaken. Elsewhere, or with
/// an empty board (one atomic load): nothing.
pub fn lend() {
    if LENDING.with(Cell::get) {
        serve_board();
    }
}

/// Waits until `ready` gives a value, serving the board meanwhile (a worker that waits for
/// the expert helps build it) and, when it is empty, running a pending rayon task; sleeps
/// 50 µs whenever there is nothing to run.
pub fn help_until<T>(mut ready: impl FnMut() -> Option<T>) -> T {
    loop {
        if let Some(v) = ready() {
            return v;
        }
        if !serve_board() && not_lending(rayon::yield_now) != Some(rayon::Yield::Executed) {
            std::thread::sleep(std::time::Duration::from_micros(50));
        }
    }
}

/// Runs `f` with lending off on this thread (restored afterwards).
pub fn not_lending<R>(f: impl FnOnce() -> R) -> R {
    with_flag(&LENDING, false, f)
}

/// Held by every unit test that counts who ran the board's tasks, and by unit tests whose
/// jobs lend (a scheduler run): the board is global to the test process, so a lender of one
/// test would otherwise take another test's tasks.
#[cfg(test)]
pub(crate) fn board_test() -> MutexGuard<'static, ()> {
    static BOARD_TESTS: Mutex<()> = Mutex::new(());
    locked(&BOARD_TESTS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicBool;
    use std::thread::ThreadId;
    use std::time::{Duration, Instant};

    /// Spins until `flag` is set or 20 s have passed.
    fn wait_for(flag: &AtomicBool) {
        let deadline = Instant::now() + Duration::from_secs(20);
        while !flag.load(Ordering::Acquire) && Instant::now() < deadline {
            std::hint::spin_loop();
        }
    }

    /// `share` of 8 tasks on this thread while another thread lends; task 0 (the owner's
    /// first) waits until the lender has run a task. Returns the results, the threads that
    /// produced them and whether the lender ran any.
    fn shared_with_a_lender(panic_off_owner: bool) -> (Vec<usize>, Vec<ThreadId>, bool) {
        let lender_ran = Arc::new(AtomicBool::new(false));
        let finished = Arc::new(AtomicBool::new(false));
        let owner = std::thread::current().id();
        let lender = {
            let (ran, finished) = (lender_ran.clone(), finished.clone());
            std::thread::spawn(move || {
                lending(|| {
                    while !finished.load(Ordering::Acquire) {
                        lend();
                    }
                });
                ran.load(Ordering::Acquire)
            })
        };
        let flag = lender_ran.clone();
        let out = scheduled(|| {
            share(8, move |i| {
                let me = std::thread::current().id();
                if me == owner && i == 0 {
                    wait_for(&flag);
                }
                if me != owner {
                    flag.store(true, Ordering::Release);
                    assert!(!panic_off_owner, "a task that fails away from its owner");
                }
                (i * i, me)
            })
        });
        finished.store(true, Ordering::Release);
        let ran = lender.join().expect("the lender does not panic");
        let (values, threads) = out.into_iter().unzip();
        (values, threads, ran)
    }

    #[test]
    fn a_lending_job_runs_the_boards_tasks_and_the_results_stay_in_order() {
        let _board = board_test();
        let (values, threads, ran) = shared_with_a_lender(false);
        assert!(ran, "the lender ran none of the tasks");
        assert_eq!(values, (0..8).map(|i| i * i).collect::<Vec<_>>());
        let me = std::thread::current().id();
        assert!(
            threads.iter().any(|t| *t != me),
            "every task ran on the owner"
        );
        assert_eq!(OFFERS.load(Ordering::Acquire), board().len());
    }

    #[test]
    fn a_task_that_panics_in_a_lenders_hands_is_run_again_by_its_owner() {
        let _board = board_test();
        let (values, threads, ran) = shared_with_a_lender(true);
        assert!(ran);
        assert_eq!(values, (0..8).map(|i| i * i).collect::<Vec<_>>());
        let me = std::thread::current().id();
        assert!(threads.iter().all(|t| *t == me));
    }

    #[test]
    fn outside_the_scheduler_share_is_a_parallel_map_in_order() {
        let _board = board_test();
        let squares = share(100, |i| i * i);
        assert_eq!(squares, (0..100).map(|i| i * i).collect::<Vec<_>>());
        assert_eq!(
            OFFERS.load(Ordering::Acquire),
            0,
            "nothing went on the board"
        );
    }

    #[test]
    fn lend_runs_no_rayon_task_of_another_job() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("a pool of two threads");
        let (lender_started, done) = (AtomicBool::new(false), AtomicBool::new(false));
        let (lender, runner) = (
            AtomicUsize::new(usize::MAX),
            AtomicUsize::new(usize::MAX - 1),
        );
        // One worker leaves a task pending on its deque for 300 ms while the other lends.
        pool.install(|| {
            rayon::join(
                || {
                    wait_for(&lender_started);
                    rayon::join(
                        || std::thread::sleep(Duration::from_millis(300)),
                        || {
                            runner.store(
                                rayon::current_thread_index().unwrap_or(9),
                                Ordering::Release,
                            )
                        },
                    );
                    done.store(true, Ordering::Release);
                },
                || {
                    lender.store(
                        rayon::current_thread_index().unwrap_or(8),
                        Ordering::Release,
                    );
                    lender_started.store(true, Ordering::Release);
                    lending(|| {
                        while !done.load(Ordering::Acquire) {
                            lend();
                        }
                    });
                },
            );
        });
        assert_ne!(
            runner.load(Ordering::Acquire),
            lender.load(Ordering::Acquire)
        );
    }

    #[test]
    fn lend_outside_a_lending_job_does_nothing_and_the_flag_is_restored() {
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
