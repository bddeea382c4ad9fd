//! `dad plot`: on a small real run it writes the three charts, each a balanced SVG document
//! with one polyline per drawn method and a legend naming each; a hand-made result whose
//! costs span four decades gets a log axis; a folder that is not a result exits 2 with one
//! line naming it.

mod common;

use std::path::Path;

use common::{dad, small_run};

/// `dad plot DIR --out OUT`; the printed paths.
fn plot(dir: &Path, out: &Path) -> Vec<String> {
    plot_with(dir, out, &[])
}

/// `dad plot DIR --out OUT EXTRA…`: the printed paths.
fn plot_with(dir: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let o = dad()
        .arg("plot")
        .arg(dir)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

/// Panics unless every start tag of `svg` is closed in order (self-closing tags count as
/// closed); a crude well-formedness check without an XML crate.
fn assert_balanced(svg: &str) {
    let mut open: Vec<&str> = Vec::new();
    for piece in svg.split('<').skip(1) {
        let tag = piece.split('>').next().unwrap();
        if let Some(closing) = tag.strip_prefix('/') {
            assert_eq!(open.pop(), Some(closing.trim()), "unbalanced </{closing}>");
        } else if !tag.ends_with('/') {
            open.push(tag.split_whitespace().next().unwrap());
        }
    }
    assert!(open.is_empty(), "unclosed {open:?}");
}

/// The methods in trials.csv's `method` column, in first-seen order.
fn methods(trials: &str) -> Vec<String> {
    let mut lines = trials.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let m = head.iter().position(|h| *h == "method").unwrap();
    let mut out: Vec<String> = Vec::new();
    for l in lines {
        let name = l.split(',').nth(m).unwrap().to_string();
        if !out.contains(&name) {
            out.push(name);
        }
    }
    out
}

#[test]
fn plot_on_a_small_run_writes_three_charts_with_a_line_and_a_legend_entry_per_method() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("cartpole");
    small_run(&run);
    let out = dir.path().join("figs");
    let printed = plot(&run, &out);
    let names = ["best", "cost", "test_error"].map(|s| format!("cartpole_authors_{s}.svg"));
    let want: Vec<String> = names
        .iter()
        .map(|n| out.join(n).display().to_string())
        .collect();
    assert_eq!(printed, want);
    let all = methods(&std::fs::read_to_string(run.join("trials.csv")).unwrap());
    assert!(all.iter().any(|m| m == "expert"), "{all:?}");
    for name in &names {
        let svg = std::fs::read_to_string(out.join(name)).unwrap();
        assert!(svg.starts_with("<svg"), "{name}");
        assert!(svg.trim_end().ends_with("</svg>"), "{name}");
        assert_balanced(&svg);
        // The references have no test error: that chart draws the learners only.
        let drawn: Vec<&String> = all
            .iter()
            .filter(|m| !(name.contains("test_error") && (*m == "expert" || *m == "zero")))
            .collect();
        assert_eq!(svg.matches("<polyline").count(), drawn.len(), "{name}");
        for m in drawn {
            assert!(
                svg.contains(&format!(">{m}</text>")),
                "{name}: no legend {m}"
            );
            assert!(
                svg.contains(&format!("<title>{m}</title>")),
                "{name}: no line {m}"
            );
        }
    }
}

#[test]
fn costs_spanning_decades_get_a_log_axis() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("template");
    small_run(&template);
    let fake = dir.path().join("capped");
    std::fs::create_dir_all(&fake).unwrap();
    std::fs::copy(template.join("config.toml"), fake.join("config.toml")).unwrap();
    let mut csv = String::from("trial,method,iteration,cost,best_cost,fresh_cost,stable_fraction,validation_error,test_error,dataset_size,status,seconds\n");
    for t in 0..2 {
        for k in 0..3 {
            // dagger's first iteration is a capped failure in both trials.
            let capped = if k == 0 { 1e6 } else { 120.0 + t as f64 };
            for (method, c) in [("dagger", capped), ("dagger+dad", 100.0 + k as f64)] {
                csv.push_str(&format!(
                    "{t},{method},{k},{c},{c},{c},1,0.1,0.1,40,ok,0.001\n"
                ));
            }
        }
    }
    std::fs::write(fake.join("trials.csv"), csv).unwrap();
    std::fs::write(fake.join("done"), "0\n").unwrap();
    plot(&fake, &fake);
    let svg = std::fs::read_to_string(fake.join("cartpole_authors_cost.svg")).unwrap();
    assert!(svg.contains("(log scale)"));
    for tick in [">100</text>", ">1e4</text>", ">1e6</text>"] {
        assert!(svg.contains(tick), "no tick {tick}");
    }
    // The geometric mean (the default) is drawn on a log axis even where the values span
    // no decade; the arithmetic mean only past two decades: its test errors (all 0.1) are
    // one value, a linear axis.
    let svg = std::fs::read_to_string(fake.join("cartpole_authors_test_error.svg")).unwrap();
    assert!(svg.contains("(log scale)"));
    assert!(svg.contains("geometric mean with its 95 % interval over 2 trials"));
    let means = dir.path().join("means");
    plot_with(&fake, &means, &["--statistic", "mean"]);
    let svg = std::fs::read_to_string(means.join("cartpole_authors_test_error.svg")).unwrap();
    assert!(!svg.contains("(log scale)"));
    assert!(svg.contains("mean ± standard error over 2 trials"));
    let svg = std::fs::read_to_string(means.join("cartpole_authors_cost.svg")).unwrap();
    assert!(svg.contains("(log scale)"));
}

#[test]
fn a_folder_that_is_not_a_result_exits_2_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = dad().arg("plot").arg(&empty).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains(&format!("{}: not a dad result folder", empty.display())),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(&empty).unwrap().count(), 0);
}
