//! Runs the DaD part of the authors' demo job (`benches/dad_demo.rs`) a given number of
//! times in one process and prints the best and median time of one run and the final
//! validation error, for profilers that count instructions (`valgrind --tool=callgrind`),
//! where criterion's timed loop would make the count depend on the machine's speed.
//! `cargo run --release --example demo_dad_loop -- [RUNS]` (default 200).

use std::time::Instant;

use dad::learn::ridge::Ridge;

fn main() -> anyhow::Result<()> {
    let runs: usize = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 200,
    };
    let job = dad::demo::dad_job(0)?;
    let ridge = Ridge::default();
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs.max(1) {
        let mut rng = job.rng.clone();
        let start = Instant::now();
        let r = job
            .dad
            .run(&ridge, &job.train, &job.validation, None, 0, &mut rng)?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        last = Some((r.best_iteration, r.validation_error));
    }
    times.sort_by(f64::total_cmp);
    let (best_iteration, error) = last.unwrap_or_default();
    println!(
        "{} runs: best {:.3} ms, median {:.3} ms; selected iteration {best_iteration}, validation error {error:.17}",
        times.len(),
        times[0],
        times[times.len() / 2],
    );
    Ok(())
}
