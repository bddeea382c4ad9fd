//! The paper's figures from finished `dad run` folders: for each shipped config found under
//! DIR (as `scripts/figures.sh` lays them out, `DIR/<config>/curves.csv`), one SVG chart of
//! the best-so-far cost per DAgger iteration normalised to the highest cost in the file (the
//! paper's charts), mean ± standard error over trials for every method and reference, and
//! `DIR/figures.csv`: every curves.csv row led by `config,figure`.
//!
//! `cargo run --release --example plot_curves -- DIR`

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context};

/// (config, the paper's figure).
const FIGURES: [(&str, &str); 8] = [
    ("cartpole", "2a"),
    ("cartpole_control_noise", "2b"),
    ("helicopter", "3a"),
    ("helicopter_linear", "3b"),
    ("helicopter_random_explore", "6a"),
    ("helicopter_no_explore", "6b"),
    ("erratic", "4"),
    ("baxter", "5"),
];

/// One method's curve: (iteration, normalised mean, normalised stderr).
struct Curve {
    method: String,
    points: Vec<(f64, f64, f64)>,
}

fn main() -> anyhow::Result<()> {
    let Some(dir) = std::env::args().nth(1) else {
        bail!("usage: plot_curves DIR");
    };
    let dir = Path::new(&dir);
    let mut all = String::new();
    let mut drawn = 0;
    for (config, figure) in FIGURES {
        let path = dir.join(config).join("curves.csv");
        if !dir.join(config).join("done").exists() {
            continue;
        }
        let text = std::fs::read_to_string(&path).with_context(|| format!("{}", path.display()))?;
        let mut lines = text.lines();
        let header = lines.next().unwrap_or_default();
        if all.is_empty() {
            let _ = writeln!(all, "config,figure,{header}");
        }
        let mut curves: Vec<Curve> = Vec::new();
        for line in lines {
            let _ = writeln!(all, "{config},{figure},{line}");
            let f: Vec<&str> = line.split(',').collect();
            let num = |i: usize| -> anyhow::Result<f64> {
                f.get(i)
                    .with_context(|| format!("{}: short row {line:?}", path.display()))?
                    .parse::<f64>()
                    .with_context(|| format!("{}: row {line:?}", path.display()))
            };
            let point = (num(1)?, num(6)?, num(7)?);
            match curves.iter_mut().find(|c| c.method == f[0]) {
                Some(c) => c.points.push(point),
                None => curves.push(Curve {
                    method: f[0].to_string(),
                    points: vec![point],
                }),
            }
        }
        let svg = chart(&format!("Fig. {figure}: {config}"), &curves);
        let out = dir.join(format!("fig{figure}_{config}.svg"));
        std::fs::write(&out, svg).with_context(|| format!("{}", out.display()))?;
        println!("{}", out.display());
        drawn += 1;
    }
    if drawn == 0 {
        bail!(
            "{}: no finished run folder of a shipped config",
            dir.display()
        );
    }
    let out = dir.join("figures.csv");
    std::fs::write(&out, all).with_context(|| format!("{}", out.display()))?;
    println!("{}", out.display());
    Ok(())
}

/// A line chart, 640 × 400: normalised cost (0 … 1, on a log axis when some curve is below
/// 1 %) against iteration, one colour per method, error bars of ± one standard error.
fn chart(title: &str, curves: &[Curve]) -> String {
    let (w, h, left, right, top, bottom) = (640.0, 400.0, 60.0, 150.0, 40.0, 50.0);
    let last = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.0))
        .fold(1.0, f64::max);
    let x = |i: f64| left + (w - left - right) * i / last;
    // Capped failures (cost 1e6) next to costs of ~100 need a log axis to show both.
    let smallest = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .filter(|v| *v > 0.0)
        .fold(1.0, f64::min);
    let decades = if smallest < 1e-2 {
        Some(smallest.log10().floor())
    } else {
        None
    };
    let y = |v: f64| match decades {
        Some(lo) => {
            let l = v.max(10f64.powf(lo)).log10();
            top + (h - top - bottom) * (l / lo).clamp(0.0, 1.0)
        }
        None => top + (h - top - bottom) * (1.0 - v.clamp(0.0, 1.05) / 1.05),
    };
    let ticks: Vec<(f64, String)> = match decades {
        Some(lo) => (0..=(-lo as i32))
            .map(|k| {
                let label = if k == 0 {
                    "1".into()
                } else {
                    format!("1e-{k}")
                };
                (10f64.powi(-k), label)
            })
            .collect(),
        None => (0..=5)
            .map(|k| (k as f64 / 5.0, format!("{:.1}", k as f64 / 5.0)))
            .collect(),
    };
    let colours = [
        "#1f77b4", "#d62728", "#2ca02c", "#7f7f7f", "#9467bd", "#ff7f0e",
    ];
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" font-size="14" text-anchor="middle">{title}</text>"#,
        (w - right + left) / 2.0
    );
    for (v, label) in &ticks {
        let _ = writeln!(
            s,
            r##"<line x1="{left}" x2="{}" y1="{y0:.1}" y2="{y0:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{label}</text>"##,
            w - right,
            left - 6.0,
            y(*v) + 4.0,
            y0 = y(*v)
        );
    }
    for i in 0..=(last as usize) {
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{i}</text>"#,
            x(i as f64),
            h - bottom + 18.0
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{}" text-anchor="middle">DAgger iteration</text>"#,
        (w - right + left) / 2.0,
        h - 12.0
    );
    let _ = writeln!(
        s,
        r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">normalised cost{}</text>"#,
        h / 2.0,
        h / 2.0,
        if decades.is_some() { " (log)" } else { "" }
    );
    for (ci, c) in curves.iter().enumerate() {
        let col = colours[ci % colours.len()];
        let path: Vec<String> = c
            .points
            .iter()
            .map(|&(i, m, _)| format!("{:.1},{:.1}", x(i), y(m)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline fill="none" stroke="{col}" stroke-width="2" points="{}"/>"#,
            path.join(" ")
        );
        for &(i, m, e) in &c.points {
            if e.is_finite() && e > 0.0 {
                let _ = writeln!(
                    s,
                    r#"<line x1="{xi:.1}" x2="{xi:.1}" y1="{:.1}" y2="{:.1}" stroke="{col}"/>"#,
                    y(m - e),
                    y(m + e),
                    xi = x(i)
                );
            }
        }
        let ly = top + 20.0 * ci as f64 + 10.0;
        let _ = writeln!(
            s,
            r#"<line x1="{}" x2="{}" y1="{ly}" y2="{ly}" stroke="{col}" stroke-width="2"/><text x="{}" y="{}">{}</text>"#,
            w - right + 12.0,
            w - right + 36.0,
            w - right + 42.0,
            ly + 4.0,
            c.method
        );
    }
    s.push_str("</svg>\n");
    s
}
