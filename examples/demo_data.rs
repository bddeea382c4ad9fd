//! Writes the authors' DaD demo data set (`dad::demo`: 50 cartpole trajectories × 50 steps
//! under a random linear policy, transition noise off) as a trajectory CSV.
//!
//! `cargo run --release --example demo_data -- OUT.csv [SEED]`

use anyhow::Context;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = args.next().context("usage: demo_data OUT.csv [SEED]")?;
    let seed: u64 = match args.next() {
        Some(s) => s.parse().context("SEED: expected an integer")?,
        None => 0,
    };
    std::fs::write(&out, dad::demo::file(seed).to_csv())
        .with_context(|| format!("{out}: cannot write"))?;
    Ok(())
}
