//! Writes the authors' DaD demo data set (`dad::demo`: 50 cartpole trajectories × 50 steps
//! under a random linear policy, transition noise off) as a trajectory CSV, optionally
//! followed by TEST held-out trajectories marked `split = test`.
//!
//! `cargo run --release --example demo_data -- OUT.csv [SEED] [TEST]`

use anyhow::Context;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = args
        .next()
        .context("usage: demo_data OUT.csv [SEED] [TEST]")?;
    let seed: u64 = match args.next() {
        Some(s) => s.parse().context("SEED: expected an integer")?,
        None => 0,
    };
    let test: usize = match args.next() {
        Some(s) => s.parse().context("TEST: expected a count")?,
        None => 0,
    };
    let file = if test > 0 {
        dad::demo::file_with_test(seed, test)
    } else {
        dad::demo::file(seed)
    };
    std::fs::write(&out, file.to_csv()).with_context(|| format!("{out}: cannot write"))?;
    Ok(())
}
