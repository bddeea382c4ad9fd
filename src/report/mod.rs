//! `dad report`: finished result folders in, one Markdown report out — per experiment the
//! final costs (best-so-far on the roll-outs that chose it, the last iteration's own, and the
//! returned policy's on fresh roll-outs), the stable share and test errors; per comparison
//! the paired statistics; and a claims table that judges each claim of the paper by a rule
//! stated in the report ([`claims`]).

pub mod claims;
pub mod load;
pub mod multistep;

use std::fmt::Write as _;

pub use load::{find, Experiment, ReportError, Row};

use crate::stats::{mean, paired, stderr, Paired};
pub use crate::verdict::{fmt, p_value, ALPHA, MIN_TRIALS};

/// A per-trial value of a row.
pub type Field = fn(&Row) -> f64;

/// The paired comparison of method `b` against `a` on one field (lower is better).
pub type Comparison = Paired;

/// Compares the per-trial values `b` against `a` ([`crate::stats::paired`]).
pub fn compare(a: &[f64], b: &[f64]) -> Comparison {
    paired(a, b)
}

/// `ratio [lo, hi], W/L/T, p raw (Holm adjusted)`: a tested comparison as the report's
/// tables show it.
pub fn tested(c: &Comparison, p_adjusted: f64) -> String {
    format!(
        "{} [{}, {}], {}/{}/{}, p {} (Holm {})",
        fmt(c.geometric_mean_ratio),
        fmt(c.interval.0),
        fmt(c.interval.1),
        c.wins,
        c.losses,
        c.ties,
        p_value(c.wilcoxon_p),
        p_value(p_adjusted)
    )
}

/// `ratio of means, geometric mean [95 %], W/L/T, sign p, Wilcoxon p` cells for tables.
fn cells(c: &Comparison) -> [String; 5] {
    [
        fmt(c.ratio_of_means),
        format!(
            "{} [{}, {}]",
            fmt(c.geometric_mean_ratio),
            fmt(c.interval.0),
            fmt(c.interval.1)
        ),
        format!("{}/{}/{}", c.wins, c.losses, c.ties),
        p_value(c.sign_p),
        p_value(c.wilcoxon_p),
    ]
}

/// mean ± stderr of `v`.
fn mean_se(v: &[f64]) -> String {
    format!("{} ± {}", fmt(mean(v)), fmt(stderr(v)))
}

/// The fields compared, with their names.
pub const FIELDS: [(&str, Field); 4] = [
    ("fresh cost", |r| r.fresh_cost),
    ("best-so-far cost", |r| r.best_cost),
    ("iteration cost", |r| r.cost),
    ("test error", |r| r.test_error),
];

/// The whole report: the claims table first, then one section per experiment.
pub fn render(experiments: &[Experiment]) -> String {
    render_with(experiments, &[])
}

/// [`render`] with each experiment's figure files (`figures[i]` for experiment i, relative to
/// the report) linked in its section.
pub fn render_with(experiments: &[Experiment], figures: &[Vec<String>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# dad report\n");
    let _ = writeln!(
        s,
        "{} experiment folder(s). Costs are the final DAgger iteration's, mean ± standard error over trials; \
         **fresh cost** is the returned (best-so-far) policy on evaluation roll-outs that no selection saw, the \
         cost every verdict uses; **best-so-far** is the same policy on the roll-outs that chose it (optimistic); \
         **stable** is the share of the last iteration's evaluation roll-outs that neither crashed nor diverged. \
         Ratios are B / A (below 1: B is better), the geometric mean of per-trial ratios with a 95 % t interval on \
         the logs, W/L/T = B's wins/losses/ties; every Wilcoxon test is on the per-trial log ratios.\n",
        experiments.len()
    );
    s.push_str(&claims::render(experiments));
    s.push_str(&overview(experiments));
    s.push_str(&multistep::render(experiments));
    for (i, e) in experiments.iter().enumerate() {
        section(&mut s, e);
        for f in figures.get(i).into_iter().flatten() {
            let _ = writeln!(s, "\n![{f}]({f})");
        }
    }
    s
}

/// One row per experiment: each method's final fresh cost and DaD's paired ratios.
fn overview(experiments: &[Experiment]) -> String {
    let mut s = String::from(
        "\n## Overview: final fresh cost (mean ± stderr) and DaD's paired ratios (geometric mean [95 %], Wilcoxon p)\n\n",
    );
    s.push_str("| experiment | preset | trials | dagger | dagger_half | dagger+dad | expert | zero | dad / dagger | dad / dagger_half |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    for e in experiments {
        let methods = e.methods();
        let cost = |m: &str| {
            if methods.iter().any(|x| x == m) {
                mean_se(&e.finals(m, |r| r.fresh_cost))
            } else {
                "-".into()
            }
        };
        let ratio = |a: &str| {
            if a == "dagger_half" && !e.splits() {
                return "n/a: no split".to_string();
            }
            if !(methods.iter().any(|x| x == a) && methods.iter().any(|x| x == "dagger+dad")) {
                return "-".to_string();
            }
            let c = compare(
                &e.finals(a, |r| r.fresh_cost),
                &e.finals("dagger+dad", |r| r.fresh_cost),
            );
            format!(
                "{} [{}, {}], p {}",
                fmt(c.geometric_mean_ratio),
                fmt(c.interval.0),
                fmt(c.interval.1),
                p_value(c.wilcoxon_p)
            )
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            e.name(),
            e.preset(),
            e.trials(),
            cost("dagger"),
            cost("dagger_half"),
            cost("dagger+dad"),
            cost("expert"),
            cost("zero"),
            ratio("dagger"),
            ratio("dagger_half")
        );
    }
    s
}

/// One experiment's tables.
fn section(s: &mut String, e: &Experiment) {
    let _ = writeln!(
        s,
        "\n## {} (`dad.preset = \"{}\"`), {}\n",
        e.name(),
        e.preset(),
        e.dir.display()
    );
    let seeds = if e.seeds.len() > 1 {
        format!(
            " (seeds {} pooled)",
            e.seeds
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    } else {
        String::new()
    };
    let _ = writeln!(
        s,
        "{} trials{seeds}, {} DAgger iterations, {} DaD iterations, system {}, learner {}, controller {}; cost cap {}.\n",
        e.trials(),
        e.config.experiment.iterations,
        e.config.dad.iterations,
        e.config.system.name(),
        e.config.learner.name(),
        e.config.controller.name(),
        fmt(e.cost_cap)
    );
    let _ = writeln!(
        s,
        "| method | fresh cost | best-so-far cost | iteration cost | stable | test error |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for m in e.methods() {
        let f = |field: Field| e.finals(&m, field);
        let test = f(|r| r.test_error);
        let _ = writeln!(
            s,
            "| {m} | {} | {} | {} | {} | {} |",
            mean_se(&f(|r| r.fresh_cost)),
            mean_se(&f(|r| r.best_cost)),
            mean_se(&f(|r| r.cost)),
            fmt(mean(&f(|r| r.stable_fraction))),
            if test.iter().all(|v| v.is_nan()) {
                "-".into()
            } else {
                mean_se(&test)
            }
        );
    }
    let methods = e.methods();
    let has = |m: &str| methods.iter().any(|x| x == m);
    let mut pairs: Vec<(&str, &str)> = Vec::new();
    for (a, b) in [
        ("dagger", "dagger+dad"),
        ("dagger_half", "dagger+dad"),
        ("dagger", "dagger_half"),
        ("expert", "dagger"),
        ("expert", "dagger+dad"),
    ] {
        // Without a split `dagger_half` is `dagger`: its comparisons would be duplicates.
        let duplicate = (a == "dagger_half" || b == "dagger_half") && !e.splits();
        if has(a) && has(b) && !duplicate {
            pairs.push((a, b));
        }
    }
    if pairs.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\n| B vs A | on | ratio of means | geometric mean [95 %] | W/L/T | sign p | Wilcoxon p |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (a, b) in pairs {
        for (what, field) in FIELDS {
            let (xa, xb) = (e.finals(a, field), e.finals(b, field));
            if xa.iter().all(|v| v.is_nan()) || xb.iter().all(|v| v.is_nan()) {
                continue;
            }
            let c = cells(&compare(&xa, &xb));
            let _ = writeln!(
                s,
                "| {b} vs {a} | {what} | {} | {} | {} | {} | {} |",
                c[0], c[1], c[2], c[3], c[4]
            );
        }
    }
    against_expert(s, e);
}

/// How close a method's final policy gets to the expert, trial by trial: the fresh cost over
/// the expert's in the same trial (what "DAgger within 1.5× of the expert" is judged on),
/// counted within [`NEAR_EXPERT`], with the median and the largest ratio, which a mean of
/// costs hides.
fn against_expert(s: &mut String, e: &Experiment) {
    let methods = e.methods();
    if !methods.iter().any(|m| m == "expert") {
        return;
    }
    let expert = e.finals("expert", |r| r.fresh_cost);
    let mut rows = Vec::new();
    for m in ["dagger", "dagger_half", "dagger+dad"] {
        if !methods.iter().any(|x| x == m) {
            continue;
        }
        let own = e.finals(m, |r| r.fresh_cost);
        let p = paired(&expert, &own);
        let near = expert
            .iter()
            .zip(&own)
            .filter(|(x, y)| **x > 0.0 && (*y / *x) <= NEAR_EXPERT)
            .count();
        rows.push(format!(
            "| {m} | {} | {near} | {} | {} |",
            p.n,
            fmt(p.ratio_median),
            fmt(p.ratio_max)
        ));
    }
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\n| fresh cost over the expert's, per trial | trials | within {NEAR_EXPERT}× | median ratio | largest ratio |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for row in rows {
        let _ = writeln!(s, "{row}");
    }
}

/// The ratio to the expert's cost that counts as "within" it (is DAgger within 1.5× of the
/// expert on `cartpole_rff`?).
pub const NEAR_EXPERT: f64 = 1.5;

/// Runs `dad report` ([`run`]) and returns the line for stdout.
///
/// # Errors
/// [`crate::Error::Run`] when a file cannot be written, [`crate::Error::Input`] otherwise.
pub fn run_command(args: &ReportArgs) -> Result<String, crate::Error> {
    match run(args) {
        Ok(path) => Ok(format!("report: {}\n", path.display())),
        Err(e @ ReportError::Write(_)) => Err(crate::Error::Run(e.to_string())),
        Err(e) => Err(crate::Error::Input(e.to_string())),
    }
}

/// `dad report` settings.
#[derive(Debug, Clone, Default)]
pub struct ReportArgs {
    /// Result folders (`dad run` outputs, sweep folders, or folders holding them).
    pub dirs: Vec<std::path::PathBuf>,
    /// The Markdown file to write (default: REPORT.md in the first folder).
    pub out: Option<std::path::PathBuf>,
    /// What the figures' lines show (default: the geometric mean with its interval).
    pub statistic: crate::plot::Statistic,
    /// The folder the figures go to (default: the report's); the report links them by
    /// their path relative to its own folder.
    pub figures: Option<std::path::PathBuf>,
}

/// The path of the folder `to` relative to the folder `from` (both exist): `figures` for
/// `docs/figures` from `docs`, `../figures` from `docs/results`.
///
/// # Errors
/// The I/O error of resolving either folder.
fn relative(from: &std::path::Path, to: &std::path::Path) -> std::io::Result<std::path::PathBuf> {
    let (from, to) = (from.canonicalize()?, to.canonicalize()?);
    let common = from
        .components()
        .zip(to.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut rel = std::path::PathBuf::new();
    for _ in from.components().skip(common) {
        rel.push("..");
    }
    for c in to.components().skip(common) {
        rel.push(c);
    }
    Ok(rel)
}

/// Runs `dad report`: writes the report and its figures (SVG, beside it), returns its path.
///
/// # Errors
/// [`ReportError`] (exit 2) for a folder that is not a finished result or a mixed set.
pub fn run(args: &ReportArgs) -> Result<std::path::PathBuf, ReportError> {
    let experiments = find(&args.dirs)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.dirs[0].join("REPORT.md"));
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| ReportError::Write(out.display().to_string()))?;
    // The figures beside the report (`dad plot`'s charts), then the report that links them,
    // written last: the old report goes first, so a report on disk always comes with every
    // figure it links (a failed or killed write leaves no report, and a re-run redoes it).
    let fig_dir = args.figures.clone().unwrap_or_else(|| dir.clone());
    std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::create_dir_all(&fig_dir))
        .and_then(|()| crate::store::fsio::remove_if_present(&out))
        .map_err(|e| ReportError::Write(format!("{}: {e}", out.display())))?;
    let link_dir = relative(&dir, &fig_dir)
        .map_err(|e| ReportError::Write(format!("{}: {e}", fig_dir.display())))?;
    let mut figures = Vec::new();
    for e in &experiments {
        let mut names = Vec::new();
        for (file, svg) in crate::plot::experiment_figures(e, args.statistic) {
            crate::store::write_atomic(&fig_dir, &file, svg.as_bytes()).map_err(|err| {
                ReportError::Write(format!("{}: {err}", fig_dir.join(&file).display()))
            })?;
            let link = link_dir.join(&file);
            names.push(link.to_string_lossy().replace('\\', "/"));
        }
        figures.push(names);
    }
    crate::store::write_atomic(&dir, &name, render_with(&experiments, &figures).as_bytes())
        .map_err(|e| ReportError::Write(format!("{}: {e}", out.display())))?;
    Ok(out)
}
