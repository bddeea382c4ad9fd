//! The `dad` binary: parse the command line, dispatch, map errors to exit codes
//! (0 success, 2 bad input, 1 a failure while running).

use clap::Parser;

fn main() {
    let cli = dad::cli::Cli::parse();
    if let Err(e) = dad::cli::dispatch(cli) {
        let msg = e.to_string();
        eprintln!("error: {}", msg.lines().next().unwrap_or("unknown error"));
        std::process::exit(e.exit_code());
    }
}
