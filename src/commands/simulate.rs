//! `dad simulate`: replays each trajectory's true x_0 and recorded controls through a
//! registered simulator and writes the simulated trajectories in the trajectory format (the
//! same ids, splits, controls and extra columns): the sim-versus-log comparison, and exact
//! reference trajectories. Noise-free unless `--noise` (then transition and actuation noise
//! as configured, trajectory i drawing from stream (seed, 0, Collect, i)).

use std::path::PathBuf;

use serde::Deserialize;

use super::{emit, DataArgs};
use crate::config::load::load_str_as;
use crate::error::Error;
use crate::registry::SystemConfig;
use crate::rng::{stream, Purpose};
use crate::system::System;
use crate::trajio::TrajectoryFile;

/// The settings `dad simulate` parses: `[system.<name>]` alone.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SimConfig {
    system: SystemConfig,
}

/// `dad simulate` arguments.
#[derive(Debug, Clone, Default)]
pub struct SimulateArgs {
    /// A registered system (`dad list`), e.g. `cartpole`.
    pub system: String,
    /// Override a system parameter: `--set system.dt=0.02` (or `system.NAME.dt=0.02`).
    pub set: Vec<String>,
    /// The data file and its columns.
    pub data: DataArgs,
    /// Draw the simulator's noise (off by default).
    pub noise: bool,
    /// Seed of the noise with `--noise`.
    pub seed: u64,
    /// Output file (default: stdout).
    pub out: Option<PathBuf>,
}

/// Parses `--system NAME` with `--set system.KEY=VALUE` overrides into a checked system.
///
/// # Errors
/// [`Error::Config`] naming the key at fault.
pub fn build_system(name: &str, set: &[String]) -> Result<std::sync::Arc<dyn System>, Error> {
    let label = format!("<dad simulate --system {name}>");
    let text = format!("[system.{name}]\n");
    let overrides: Vec<String> = set
        .iter()
        .map(|s| match s.strip_prefix("system.") {
            Some(rest) if !rest.starts_with(&format!("{name}.")) => {
                format!("system.{name}.{rest}")
            }
            _ => s.clone(),
        })
        .collect();
    let (cfg, source): (SimConfig, _) = load_str_as(&label, &text, &overrides)?;
    cfg.system
        .validate()
        .map_err(|e| source.reject(&format!("system.{name}"), e))?;
    Ok(cfg.system.build())
}

/// Replays every trajectory of `file` through `system`; a replay stops at the first
/// non-finite state (its id is returned with the step).
pub fn replay(
    system: &dyn System,
    file: &TrajectoryFile,
    noise: Option<u64>,
) -> (TrajectoryFile, Vec<(String, usize)>) {
    let mut out = file.clone();
    let mut stopped = Vec::new();
    for (i, l) in out.trajectories.iter_mut().enumerate() {
        let mut rng = noise.map(|seed| stream(seed, 0, Purpose::Collect, i as u32));
        let tr = &mut l.trajectory;
        let mut states = tr.states.slice(0..1);
        for u in tr.controls.cols() {
            let x = states.col(states.len() - 1);
            let next = system.step(x, u, rng.as_mut());
            if !next.iter().all(|v| v.is_finite()) {
                stopped.push((l.id.clone(), states.len()));
                break;
            }
            states.push_col(next.as_ref());
        }
        tr.controls.truncate(states.len() - 1);
        l.extras.truncate(states.len());
        tr.states = states;
    }
    (out, stopped)
}

/// Runs `dad simulate`.
///
/// # Errors
/// Exit 2 for bad settings or data, or data whose dimensions are not the system's (nothing
/// written); exit 1 when the file cannot be written.
pub fn run(args: SimulateArgs) -> Result<String, Error> {
    let system = build_system(&args.system, &args.set)?;
    let file = args.data.read(None)?;
    if system.observed_dim() != system.state_dim() {
        return Err(Error::Input(format!(
            "--system {}: its simulator state ({}) is more than it observes ({}); a logged x_0 cannot start it",
            args.system,
            system.state_dim(),
            system.observed_dim()
        )));
    }
    if file.state_dim() != system.state_dim() || file.control_dim() != system.control_dim() {
        return Err(Error::Input(format!(
            "{}: {} states and {} controls, but {} has {} and {}",
            args.data.data.display(),
            file.state_dim(),
            file.control_dim(),
            args.system,
            system.state_dim(),
            system.control_dim()
        )));
    }
    let (out, stopped) = replay(system.as_ref(), &file, args.noise.then_some(args.seed));
    for (id, t) in &stopped {
        eprintln!("warning: traj {id}: the simulated state is not finite at t = {t}; the trajectory ends at t = {}", t - 1);
    }
    emit(args.out.as_deref(), out.to_csv())
}
