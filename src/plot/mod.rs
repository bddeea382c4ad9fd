//! `dad plot`: the paper's learning curves (Figs. 2–6: cost per DAgger iteration over
//! trials) as SVG files, from finished result folders. Per experiment three charts —
//! best-so-far cost, the iteration's own cost, and the multi-step test error — with every
//! method as a line and the `expert` and `zero` references as dashed horizontal lines. The
//! line is the statistic the verdicts use ([`Statistic::Geometric`]: the geometric mean
//! with its 95 % interval, on a log axis), or the arithmetic mean ± standard error, which
//! one failed trial can set ([`Statistic::Mean`]). The drawing itself is [`chart`].

pub mod chart;

use std::path::PathBuf;

pub use chart::{Chart, Point, Scale, Series};

use crate::report::load::{Experiment, ReportError, Row};
use crate::stats::{mean, stderr, t_quantile_975};

/// The methods that are references, not learners: drawn as horizontal lines.
pub const REFERENCES: [&str; 2] = ["expert", "zero"];

/// One chart of an experiment: file-name suffix, what is plotted, and the row's value.
struct Figure {
    suffix: &'static str,
    what: &'static str,
    field: fn(&Row) -> f64,
}

/// The three charts [`experiment_figures`] draws.
const FIGURES: [Figure; 3] = [
    Figure {
        suffix: "best",
        what: "best-so-far cost",
        field: |r| r.best_cost,
    },
    Figure {
        suffix: "cost",
        what: "iteration cost",
        field: |r| r.cost,
    },
    Figure {
        suffix: "test_error",
        what: "multi-step test error",
        field: |r| r.test_error,
    },
];

/// What a chart's line shows at each DAgger iteration, over trials.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Statistic {
    /// exp(mean ln v) over the positive values, with the 95 % t interval of the logs
    /// exponentiated, on a log axis: the scale of the verdicts' geometric-mean ratios, which
    /// one capped trial does not set. Non-positive values are left out.
    #[default]
    Geometric,
    /// The arithmetic mean ± one standard error.
    Mean,
}

impl Statistic {
    /// `geometric` or `mean` (the command line's names).
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Geometric => "geometric",
            Statistic::Mean => "mean",
        }
    }

    /// The point at `x` of `values` (the finite ones).
    fn point(self, x: f64, values: &[f64]) -> Point {
        match self {
            Statistic::Mean => Point::mean_stderr(x, mean(values), stderr(values)),
            Statistic::Geometric => {
                let logs: Vec<f64> = values
                    .iter()
                    .filter(|v| **v > 0.0)
                    .map(|v| v.ln())
                    .collect();
                let m = mean(&logs);
                let half = if logs.len() >= 2 {
                    t_quantile_975(logs.len() - 1) * stderr(&logs)
                } else {
                    f64::NAN
                };
                Point {
                    x,
                    value: m.exp(),
                    low: (m - half).exp(),
                    high: (m + half).exp(),
                }
            }
        }
    }

    /// The subtitle's words.
    fn describe(self) -> &'static str {
        match self {
            Statistic::Geometric => "geometric mean with its 95 % interval",
            Statistic::Mean => "mean ± standard error",
        }
    }
}

/// `statistic` over trials of `field` at each DAgger iteration of `method`, in iteration
/// order (the unit is the field's: cost, or test error). Non-finite values (an errored
/// trial's NaN) are left out of their iteration; an iteration with none left has a NaN
/// value, which the chart does not draw.
pub fn curve(
    e: &Experiment,
    method: &str,
    field: fn(&Row) -> f64,
    statistic: Statistic,
) -> Vec<Point> {
    let mut iterations: Vec<usize> = e
        .rows
        .iter()
        .filter(|r| r.method == method)
        .map(|r| r.iteration)
        .collect();
    iterations.sort_unstable();
    iterations.dedup();
    iterations
        .into_iter()
        .map(|k| {
            let v: Vec<f64> = e
                .rows
                .iter()
                .filter(|r| r.method == method && r.iteration == k)
                .map(field)
                .filter(|v| v.is_finite())
                .collect();
            statistic.point(k as f64, &v)
        })
        .collect()
}

/// The charts of one experiment as (file name, SVG text): `<name>_<preset>_best.svg`
/// (best-so-far cost on the selecting roll-outs, `Row::best_cost`), `…_cost.svg` (each
/// iteration's own cost, `Row::cost`) and `…_test_error.svg` (multi-step error on held-out
/// trajectories, `Row::test_error`). Every method in the file is a line, `statistic` over
/// trials per iteration; a reference (`expert`, `zero`) is a dashed horizontal line at its
/// last iteration's value. A method whose values are all NaN (the references' test error) is
/// left out of that chart, and a chart with no line left is not returned. A method keeps its
/// colour across the three charts.
pub fn experiment_figures(e: &Experiment, statistic: Statistic) -> Vec<(String, String)> {
    let methods = e.methods();
    let mut out = Vec::new();
    for fig in &FIGURES {
        let series: Vec<Series> = methods
            .iter()
            .enumerate()
            .filter_map(|(i, m)| {
                let reference = REFERENCES.contains(&m.as_str());
                let mut points = curve(e, m, fig.field, statistic);
                points.retain(|p| p.value.is_finite());
                if reference {
                    points = points.pop().into_iter().collect();
                }
                (!points.is_empty()).then(|| Series {
                    label: m.clone(),
                    colour: i,
                    points,
                    reference,
                })
            })
            .collect();
        if series.is_empty() {
            continue;
        }
        let chart = Chart {
            title: format!("{} ({}): {}", e.name(), e.preset(), fig.what),
            subtitle: format!(
                "{} over {} trials{}",
                statistic.describe(),
                e.trials(),
                if series.iter().any(|s| s.reference) {
                    "; dashed: references"
                } else {
                    ""
                }
            ),
            x_label: "DAgger iteration".into(),
            y_label: fig.what.into(),
            series,
            log: statistic == Statistic::Geometric,
        };
        out.push((
            format!("{}_{}_{}.svg", e.name(), e.preset(), fig.suffix),
            chart::svg(&chart),
        ));
    }
    out
}

/// Why `dad plot` failed.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A folder is not a finished result, or the set is mixed (exit 2).
    #[error(transparent)]
    Load(#[from] ReportError),
    /// A chart cannot be written (exit 1).
    #[error("cannot write {0}")]
    Write(String),
}

/// Runs `dad plot` ([`run`]) and returns the written paths for stdout, one a line.
///
/// # Errors
/// [`crate::Error::Run`] when a chart cannot be written, [`crate::Error::Input`] otherwise.
pub fn run_command(args: &PlotArgs) -> Result<String, crate::Error> {
    match run(args) {
        Ok(paths) => Ok(paths.iter().map(|p| format!("{}\n", p.display())).collect()),
        Err(e @ PlotError::Write(_)) => Err(crate::Error::Run(e.to_string())),
        Err(e) => Err(crate::Error::Input(e.to_string())),
    }
}

/// `dad plot` settings.
#[derive(Debug, Clone, Default)]
pub struct PlotArgs {
    /// Result folders (`dad run` outputs, or folders holding them).
    pub dirs: Vec<PathBuf>,
    /// The folder to write the SVG files into (default: the first DIR).
    pub out: Option<PathBuf>,
    /// What each line shows (default: the geometric mean with its interval).
    pub statistic: Statistic,
}

/// Runs `dad plot`: writes every experiment's charts into the out folder (created if
/// missing) and returns their paths, in experiment order. Two experiments with the same
/// name and preset (the same config run into two folders) get `_2`, `_3`, … before `.svg`.
///
/// # Errors
/// [`PlotError::Load`] for a folder that is not a finished result or a mixed set, before
/// anything is written; [`PlotError::Write`] when the out folder or a file cannot be written.
pub fn run(args: &PlotArgs) -> Result<Vec<PathBuf>, PlotError> {
    let experiments = crate::report::load::find(&args.dirs)?;
    let out = args.out.clone().unwrap_or_else(|| args.dirs[0].clone());
    std::fs::create_dir_all(&out)
        .map_err(|e| PlotError::Write(format!("{}: {e}", out.display())))?;
    let mut written: Vec<PathBuf> = Vec::new();
    for e in &experiments {
        for (name, svg) in experiment_figures(e, args.statistic) {
            let stem = name.trim_end_matches(".svg");
            let name = (1..)
                .map(|n| match n {
                    1 => name.clone(),
                    _ => format!("{stem}_{n}.svg"),
                })
                .find(|n| !written.contains(&out.join(n)))
                .expect("an unused name");
            let path = out.join(&name);
            crate::store::write_atomic(&out, &name, svg.as_bytes())
                .map_err(|err| PlotError::Write(format!("{}: {err}", path.display())))?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An experiment of the cartpole config with `rows` (method, iteration, trial,
    /// cost; test error NaN for the references).
    fn experiment(rows: &[(&str, usize, u32, f64)]) -> Experiment {
        let (cfg, source) =
            crate::config::load_str("cartpole", include_str!("../../configs/cartpole.toml"), &[])
                .unwrap();
        let spec = crate::config::validate::validate(cfg, &source).unwrap();
        Experiment {
            dir: PathBuf::from("results/cartpole"),
            cost_cap: spec.task.cost_cap,
            seeds: vec![0],
            config: spec.config,
            rows: rows
                .iter()
                .map(|&(m, k, t, c)| Row {
                    trial: t,
                    method: m.into(),
                    iteration: k,
                    cost: c,
                    best_cost: c,
                    fresh_cost: c,
                    stable_fraction: 1.0,
                    test_error: if REFERENCES.contains(&m) {
                        f64::NAN
                    } else {
                        c / 100.0
                    },
                    validation_error: f64::NAN,
                    dataset_size: 0,
                    status: crate::dagger::Status::Ok,
                    seconds: 0.0,
                })
                .collect(),
        }
    }

    #[test]
    fn curve_is_the_mean_and_stderr_over_trials_per_iteration() {
        let e = experiment(&[
            ("dagger", 0, 0, 1.0),
            ("dagger", 0, 1, 3.0),
            ("dagger", 1, 0, 2.0),
            ("dagger", 1, 1, f64::NAN),
        ]);
        let c = curve(&e, "dagger", |r| r.cost, Statistic::Mean);
        assert_eq!(c.len(), 2);
        assert_eq!(
            (c[0].x, c[0].value, c[0].low, c[0].high),
            (0.0, 2.0, 1.0, 3.0)
        );
        // The NaN trial is left out: one value, no band.
        assert_eq!(c[1].value, 2.0);
        assert!(c[1].low.is_nan() && c[1].high.is_nan());
    }

    #[test]
    fn the_geometric_curve_is_not_set_by_one_capped_trial() {
        // Nine trials at 100 and one capped at 1e6: the mean is 1e5 + 90, the geometric
        // mean 10^2.4 ≈ 251, with an interval around it on the logs.
        let mut rows: Vec<(&str, usize, u32, f64)> =
            (0..9).map(|t| ("dagger", 0, t, 100.0)).collect();
        rows.push(("dagger", 0, 9, 1e6));
        let e = experiment(&rows);
        let mean = curve(&e, "dagger", |r| r.cost, Statistic::Mean);
        assert!((mean[0].value - 100_090.0).abs() < 1e-6);
        let g = curve(&e, "dagger", |r| r.cost, Statistic::Geometric);
        assert!(
            (g[0].value - 10f64.powf(2.4)).abs() < 1e-9,
            "{}",
            g[0].value
        );
        assert!(g[0].low < g[0].value && g[0].value < g[0].high);
        // The interval is symmetric on the logs: low · high = value².
        assert!((g[0].low * g[0].high / (g[0].value * g[0].value) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn test_error_chart_leaves_out_the_references_and_the_others_keep_them() {
        let e = experiment(&[
            ("dagger", 0, 0, 100.0),
            ("dagger", 1, 0, 90.0),
            ("dagger+dad", 0, 0, 100.0),
            ("dagger+dad", 1, 0, 80.0),
            ("expert", 0, 0, 50.0),
            ("zero", 0, 0, 400.0),
        ]);
        let figs = experiment_figures(&e, Statistic::Geometric);
        let names: Vec<&str> = figs.iter().map(|f| f.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "cartpole_authors_best.svg",
                "cartpole_authors_cost.svg",
                "cartpole_authors_test_error.svg"
            ]
        );
        assert_eq!(figs[0].1.matches("<polyline").count(), 4);
        assert_eq!(figs[0].1.matches("stroke-dasharray").count(), 4); // 2 lines + 2 swatches
        assert_eq!(figs[2].1.matches("<polyline").count(), 2);
        assert!(!figs[2].1.contains(">expert<"));
    }
}
