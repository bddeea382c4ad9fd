//! The `dad` binary: parse the command line, dispatch to the library, map its error to the
//! exit code (0 success, 2 bad input, 1 a failure while running): [`cli`].

mod cli;

use clap::Parser;

/// mimalloc instead of glibc's malloc: the numerics allocate many small matrices (faer's
/// `Mat::from_fn` in the planners' passes, one column per state), and glibc spent 12 % of a
/// cartpole run in malloc/free (perf). Results do not depend on the allocator.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let parsed = cli::Cli::parse();
    if let Err(e) = cli::dispatch(parsed) {
        let msg = e.to_string();
        eprintln!("error: {}", msg.lines().next().unwrap_or("unknown error"));
        std::process::exit(cli::exit_code(&e));
    }
}
