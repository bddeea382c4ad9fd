//! Why a learned model's steady-state LQR does or does not hold the goal on the true system:
//! for each trial of an LQR config, the models both methods learn from the same initial data
//! (DAgger iteration 0), the LQR each gets, and that policy's closed loop on the *true*
//! linearisation at the goal.
//!
//! `cargo run --release --example lqr_diagnosis -- configs/baxter.toml [--iteration K] [--set KEY=VALUE]...`
//!
//! With `--iteration K` (default 0) each method's models are refitted, as `dad run` fits
//! them, on the data set of its own DAgger iteration K (which differs between the methods
//! from iteration 1 on: each collects with its own policies).
//!
//! Per trial and method it prints: ρ(A − BK) on the model (what the LQR designed) and
//! ρ(A* − B*K) with the true A*, B* (what the arm gets; ≥ 1 is unstable), ‖A − A*‖ and
//! ‖B − B*‖ (max-abs entries), the trim ‖ū − ū*‖∞ against the true trim, the feed-forward
//! ‖k‖∞, and the model's one-step and multi-step errors on the trial's test trajectories.

use anyhow::{bail, Context};
use dad::config::load::load;
use dad::config::validate::validate;
use dad::control::dare::spectral_radius;
use dad::control::lqr::{linearize, Lqr};
use dad::dad::{learner_seed, multistep_error, Fitter};
use dad::dagger::run_collecting;
use dad::learn::oracle::TrueModel;
use dad::learn::Model;
use dad::registry::ControllerConfig;
use dad::rng::{stream, Purpose};
use dad::trial::{Shared, TrialData};
use faer::Mat;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        bail!("usage: lqr_diagnosis CONFIG [--set KEY=VALUE]...");
    };
    for pair in args[1..].chunks(2) {
        if !matches!(pair, [f, _] if f == "--set" || f == "--iteration") {
            bail!("unexpected argument {:?}: usage: lqr_diagnosis CONFIG [--iteration K] [--set KEY=VALUE]...", pair[0]);
        }
    }
    let flag = |name: &str| -> Vec<String> {
        args[1..]
            .chunks(2)
            .filter(|c| c[0] == name)
            .filter_map(|c| c.get(1).cloned())
            .collect()
    };
    let sets = flag("--set");
    let iteration: usize = match flag("--iteration").first() {
        Some(k) => k.parse().context("--iteration")?,
        None => 0,
    };
    let (config, source) = load(path.as_ref(), &sets)?;
    let spec = validate(config, &source)?;
    let ControllerConfig::Lqr(lqr) = spec.config.controller.clone() else {
        bail!("{path}: the controller is not lqr");
    };
    let (sys, task) = (spec.system.as_ref(), &spec.task);
    let truth = TrueModel::new(sys);
    let x_ref = task.reference_at(task.horizon).clone();
    let expert = lqr
        .solve(&truth, sys, task)
        .context("LQR on the true model")?;
    let star = linearize(
        &truth,
        sys,
        x_ref.as_ref(),
        expert.u_ref.as_ref(),
        lqr.error_map_step,
    )?;
    println!(
        "{}: expert ρ(A* − B*K*) = {:.4}; drift = {:?}, trim = {:?}",
        sys.name(),
        expert.rho,
        lqr.drift,
        lqr.trim
    );
    println!("trial method      rho_model rho_true  |A-A*|   |B-B*|   |u-u*|   |k|      one-step  multi-step");
    let shared = Shared::build(&spec);
    let seed = spec.config.experiment.seed;
    for trial in 0..spec.config.experiment.trials as u32 {
        let data = TrialData::build(&spec, &shared, trial);
        let project = |x: &mut [f64]| sys.project(x);
        let learner_seed = learner_seed(seed, trial, iteration);
        let fitter = Fitter {
            learner: spec.learner.as_ref(),
            dad: &spec.config.dad,
            project: &project,
        };
        for method in spec.config.experiment.methods.clone() {
            // The data set of `method` at DAgger iteration `iteration`.
            let mut set = data.initial.clone();
            if iteration > 0 {
                let (_, collected) = run_collecting(&spec, &shared, &data, method, &|| {});
                set.extend(
                    collected
                        .into_iter()
                        .filter(|(k, _)| *k <= iteration)
                        .map(|(_, t)| t),
                );
            }
            // Fitted as `dad run` fits it at that iteration: the same split and seeds.
            let mut rng = stream(seed, trial, Purpose::Dad, iteration as u32);
            let model = fitter
                .fit(method.fit_kind(), &set, learner_seed, &mut rng)?
                .model;
            report(
                trial,
                method.as_str(),
                model.as_ref(),
                &lqr,
                &spec,
                &star,
                &expert.u_ref,
                &data,
                &project,
            );
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn report(
    trial: u32,
    method: &str,
    model: &dyn Model,
    lqr: &Lqr,
    spec: &dad::config::ExperimentSpec,
    star: &dad::control::lqr::Linearization,
    u_star: &faer::Col<f64>,
    data: &TrialData,
    project: &(dyn Fn(&mut [f64]) + Sync),
) {
    let (sys, task) = (spec.system.as_ref(), &spec.task);
    let multi = multistep_error(model, &data.test, project);
    let one: f64 = {
        let one_step: Vec<_> = data.test.iter().flat_map(|t| t.segments(1)).collect();
        multistep_error(model, &one_step, project)
    };
    let policy = match lqr.solve(model, sys, task) {
        Ok(p) => p,
        Err(e) => {
            println!("{trial:5} {method:11} LQR failed: {e}");
            return;
        }
    };
    let lin = match linearize(
        model,
        sys,
        star.x_ref.as_ref(),
        policy.u_ref.as_ref(),
        lqr.error_map_step,
    ) {
        Ok(l) => l,
        Err(e) => {
            println!("{trial:5} {method:11} linearisation failed: {e}");
            return;
        }
    };
    // u − ū = F ẽ on the kept error coordinates: the true closed loop is A* + B* F.
    let f = Mat::from_fn(sys.control_dim(), star.keep.len(), |i, j| {
        policy.feedback[(i, star.keep[j])]
    });
    let rho_true = spectral_radius((&star.a + &star.b * &f).as_ref()).unwrap_or(f64::NAN);
    let rho_model = spectral_radius((&lin.a + &lin.b * &f).as_ref()).unwrap_or(f64::NAN);
    println!(
        "{trial:5} {method:11} {rho_model:9.4} {rho_true:9.4} {:8.3} {:8.4} {:8.3} {:8.3} {one:9.4} {multi:10.4}",
        (&lin.a - &star.a).norm_max(),
        (&lin.b - &star.b).norm_max(),
        (&policy.u_ref - u_star).norm_max(),
        policy.feedforward.norm_max(),
    );
}
