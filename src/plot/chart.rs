//! One SVG line chart, written by hand (no plotting crate): x = DAgger iteration, one
//! polyline per series with a shaded band (its interval), dashed horizontal lines for
//! references, axis ticks and labels, and a legend to the right of the plot area. The
//! y-axis is logarithmic when the chart asks for it ([`Chart::log`]) or the plotted values
//! span more than [`LOG_SPAN`] (capped failures at 1e6 next to costs of ~100), provided
//! every value is positive; linear otherwise.

use std::fmt::Write as _;

/// The ratio max / min of the plotted means above which the y-axis is logarithmic (two
/// decades).
pub const LOG_SPAN: f64 = 100.0;

/// Line colours, by series colour index (matplotlib's "tab10").
pub const PALETTE: [&str; 10] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// One point of a series: a statistic over trials at a DAgger iteration and its band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// DAgger iteration (0-based).
    pub x: f64,
    /// The statistic over trials (a mean, a geometric mean), in the chart's y unit. A
    /// non-finite value is not drawn.
    pub value: f64,
    /// The band's lower edge, same unit; non-finite: no band there.
    pub low: f64,
    /// The band's upper edge, same unit; non-finite: no band there.
    pub high: f64,
}

impl Point {
    /// A mean with a band of ± one standard error.
    pub fn mean_stderr(x: f64, mean: f64, stderr: f64) -> Point {
        Point {
            x,
            value: mean,
            low: mean - stderr,
            high: mean + stderr,
        }
    }
    /// Whether the band is drawn here.
    fn has_band(&self) -> bool {
        self.low.is_finite() && self.high.is_finite() && self.high > self.low
    }
    /// The band's edges, or the value where there is no band.
    fn edges(&self) -> (f64, f64) {
        if self.has_band() {
            (self.low, self.high)
        } else {
            (self.value, self.value)
        }
    }
}

/// One line of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend's name (a method or a reference).
    pub label: String,
    /// Index into [`PALETTE`] (modulo its length), so a method keeps its colour across charts.
    pub colour: usize,
    /// The points, in increasing x. A reference has one point, drawn as a dashed horizontal
    /// line across the whole x range.
    pub points: Vec<Point>,
    /// Draw as a horizontal reference line.
    pub reference: bool,
}

/// A chart's text and lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Heading.
    pub title: String,
    /// Smaller second heading line (may be empty).
    pub subtitle: String,
    /// The x-axis label.
    pub x_label: String,
    /// The y-axis label (" (log scale)" is appended on a log axis).
    pub y_label: String,
    /// The lines, drawn and listed in the legend in this order.
    pub series: Vec<Series>,
    /// A logarithmic y-axis whenever every value is positive (a geometric mean's chart),
    /// not only past [`LOG_SPAN`].
    pub log: bool,
}

/// The y-axis mapping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// Linear from `lo` to `hi` with a tick every `step`.
    Linear {
        /// Bottom of the axis.
        lo: f64,
        /// Top of the axis.
        hi: f64,
        /// Tick spacing.
        step: f64,
    },
    /// log10 from 10^`lo` to 10^`hi`; values below the bottom are drawn at the bottom.
    Log {
        /// Bottom decade.
        lo: i32,
        /// Top decade.
        hi: i32,
    },
}

impl Scale {
    /// Chooses the axis for `points`: log when every finite value and band edge is
    /// positive and `log` asks for it or they span more than [`LOG_SPAN`], else linear with
    /// "nice" (1, 2, 5 × 10^k) ticks covering every value and band.
    pub fn choose<'a>(points: impl IntoIterator<Item = &'a Point> + Clone, log: bool) -> Scale {
        let finite = || points.clone().into_iter().filter(|p| p.value.is_finite());
        let min = finite().map(|p| p.value).fold(f64::INFINITY, f64::min);
        let max = finite().map(|p| p.value).fold(f64::NEG_INFINITY, f64::max);
        if !min.is_finite() {
            return Scale::Linear {
                lo: 0.0,
                hi: 1.0,
                step: 0.2,
            };
        }
        let mut lo = finite().map(|p| p.edges().0).fold(min, f64::min);
        let mut hi = finite().map(|p| p.edges().1).fold(max, f64::max);
        if min > 0.0 && (log || max / min > LOG_SPAN) {
            // A band reaching zero or below (a normal interval) is cut at the lowest value.
            let bottom = if lo > 0.0 { lo } else { min };
            let lo = bottom.log10().floor() as i32;
            let hi = (hi.log10().ceil() as i32).max(lo + 1);
            return Scale::Log { lo, hi };
        }
        // A cost band reaching below zero is the normal approximation's artefact: costs are
        // never negative, so the axis stops at 0.
        if min >= 0.0 {
            lo = lo.max(0.0);
        }
        if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
            let pad = if hi == 0.0 { 1.0 } else { 0.1 * hi.abs() };
            lo -= pad;
            hi += pad;
        }
        let step = nice_step((hi - lo) / 5.0);
        Scale::Linear {
            lo: (lo / step).floor() * step,
            hi: (hi / step).ceil() * step,
            step,
        }
    }

    /// Where `v` sits, 0 at the bottom of the axis and 1 at the top (clamped).
    pub fn frac(&self, v: f64) -> f64 {
        let f = match *self {
            Scale::Linear { lo, hi, .. } => (v - lo) / (hi - lo),
            Scale::Log { lo, hi } => {
                let l = if v > 0.0 { v.log10() } else { f64::from(lo) };
                (l - f64::from(lo)) / f64::from(hi - lo)
            }
        };
        f.clamp(0.0, 1.0)
    }

    /// (value, label) of each tick: every decade on a log axis (every n-th past ten decades,
    /// so at most eleven labels), every `step` on a linear one.
    pub fn ticks(&self) -> Vec<(f64, String)> {
        match *self {
            Scale::Log { lo, hi } => {
                let every = ((hi - lo + 9) / 10).max(1);
                (lo..=hi)
                    .filter(|k| (k - lo) % every == 0)
                    .map(|k| (10f64.powi(k), decade_label(k)))
                    .collect()
            }
            Scale::Linear { lo, hi, step } => {
                let n = ((hi - lo) / step).round() as i64;
                let first = (lo / step).round() as i64;
                (0..=n)
                    .map(|k| {
                        let v = (first + k) as f64 * step;
                        (v, linear_label(v, step))
                    })
                    .collect()
            }
        }
    }
}

/// The smallest 1, 2 or 5 × 10^k at or above `raw` (> 0).
fn nice_step(raw: f64) -> f64 {
    let e = 10f64.powf(raw.log10().floor());
    let m = raw / e;
    let nice = if m <= 1.0 + 1e-9 {
        1.0
    } else if m <= 2.0 + 1e-9 {
        2.0
    } else if m <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    nice * e
}

/// `0.01`, `0.1`, `1`, `10`, `100`, `1000`, else `1e6`, `1e-4`.
fn decade_label(k: i32) -> String {
    if (-2..=3).contains(&k) {
        linear_label(10f64.powi(k), 10f64.powi(k))
    } else {
        format!("1e{k}")
    }
}

/// A linear tick label with as many digits as `step` needs: `250`, `0.05`, `1.5e5`.
fn linear_label(v: f64, step: f64) -> String {
    if v.abs() < step * 1e-6 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        let e = a.log10().floor() as i32;
        let digits = (e - step.log10().floor() as i32).clamp(0, 3) as usize;
        let m = v / 10f64.powi(e);
        format!("{m:.digits$}e{e}")
    }
}

/// `&`, `<`, `>` and `"` escaped for SVG text and attributes.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Rough width in pixels of `s` at 12 px sans-serif (no font metrics without a crate).
fn text_width(s: &str) -> f64 {
    7.0 * s.chars().count() as f64
}

/// Canvas size in pixels.
const WIDTH: f64 = 760.0;
/// Canvas size in pixels.
const HEIGHT: f64 = 440.0;

/// The chart as an SVG document (`WIDTH` × `HEIGHT` pixels): `<svg …>` … `</svg>\n`, one
/// `<polyline>` per series and nothing else drawn as a polyline (bands are `<polygon>`s,
/// grid lines and legend swatches `<line>`s).
pub fn svg(chart: &Chart) -> String {
    let all: Vec<&Point> = chart.series.iter().flat_map(|s| &s.points).collect();
    let scale = Scale::choose(all.iter().copied(), chart.log);
    let ticks = scale.ticks();
    let xs = || {
        chart
            .series
            .iter()
            .filter(|s| !s.reference)
            .flat_map(|s| &s.points)
    };
    let x_lo = xs().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let x_hi = xs().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    let (x_lo, x_hi) = match (x_lo.is_finite(), x_hi.is_finite()) {
        (true, true) if x_hi > x_lo => (x_lo, x_hi),
        (true, true) => (x_lo, x_lo + 1.0),
        _ => (0.0, 1.0),
    };
    let tick_w = ticks.iter().map(|t| text_width(&t.1)).fold(0.0, f64::max);
    let legend_w = 40.0
        + chart
            .series
            .iter()
            .map(|s| text_width(&s.label))
            .fold(0.0, f64::max);
    let (left, right, top, bottom) = (30.0 + tick_w + 8.0, legend_w + 30.0, 56.0, 50.0);
    let (pw, ph) = (WIDTH - left - right, HEIGHT - top - bottom);
    let px = |x: f64| left + pw * (x - x_lo) / (x_hi - x_lo);
    let py = |v: f64| top + ph * (1.0 - scale.frac(v));

    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        s,
        r#"<rect width="{WIDTH}" height="{HEIGHT}" fill="white"/>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="20" font-size="15" text-anchor="middle">{}</text>"#,
        WIDTH / 2.0,
        escape(&chart.title)
    );
    if !chart.subtitle.is_empty() {
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="38" font-size="11" fill="#555" text-anchor="middle">{}</text>"##,
            WIDTH / 2.0,
            escape(&chart.subtitle)
        );
    }
    // Grid: 2 … 9 × 10^k between the decades of a short log axis, to read values between them.
    if let Scale::Log { lo, hi } = scale {
        if hi - lo <= 6 {
            for k in lo..hi {
                for m in 2..=9 {
                    let y = py(f64::from(m) * 10f64.powi(k));
                    let _ = writeln!(
                        s,
                        r##"<line x1="{left:.1}" x2="{:.1}" y1="{y:.1}" y2="{y:.1}" stroke="#f2f2f2"/>"##,
                        left + pw
                    );
                }
            }
        }
    }
    // Grid and y ticks.
    for (v, label) in &ticks {
        let y = py(*v);
        let _ = writeln!(
            s,
            r##"<line x1="{left:.1}" x2="{:.1}" y1="{y:.1}" y2="{y:.1}" stroke="#e4e4e4"/><text x="{:.1}" y="{:.1}" text-anchor="end">{label}</text>"##,
            left + pw,
            left - 6.0,
            y + 4.0
        );
    }
    // x ticks: every iteration, or a nice integer step past 12.
    let span = x_hi - x_lo;
    let step = if span <= 12.0 {
        1.0
    } else {
        nice_step(span / 8.0).round().max(1.0)
    };
    let mut x = (x_lo / step).ceil() * step;
    while x <= x_hi + 1e-9 {
        let _ = writeln!(
            s,
            r##"<line x1="{xp:.1}" x2="{xp:.1}" y1="{:.1}" y2="{:.1}" stroke="#333"/><text x="{xp:.1}" y="{:.1}" text-anchor="middle">{x}</text>"##,
            top + ph,
            top + ph + 4.0,
            top + ph + 18.0,
            xp = px(x)
        );
        x += step;
    }
    let _ = writeln!(
        s,
        r##"<rect x="{left:.1}" y="{top:.1}" width="{pw:.1}" height="{ph:.1}" fill="none" stroke="#333"/>"##
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        left + pw / 2.0,
        HEIGHT - 12.0,
        escape(&chart.x_label)
    );
    let y_label = match scale {
        Scale::Log { .. } => format!("{} (log scale)", chart.y_label),
        Scale::Linear { .. } => chart.y_label.clone(),
    };
    let _ = writeln!(
        s,
        r#"<text x="16" y="{yc:.1}" text-anchor="middle" transform="rotate(-90 16 {yc:.1})">{}</text>"#,
        escape(&y_label),
        yc = top + ph / 2.0
    );
    // Series: bands first, so no band covers a line.
    let drawn: Vec<(&Series, Vec<Point>)> = chart
        .series
        .iter()
        .map(|sr| {
            let mut pts: Vec<Point> = sr
                .points
                .iter()
                .filter(|p| p.value.is_finite())
                .copied()
                .collect();
            if sr.reference {
                pts = pts
                    .first()
                    .map(|p| vec![Point { x: x_lo, ..*p }, Point { x: x_hi, ..*p }])
                    .unwrap_or_default();
            }
            (sr, pts)
        })
        .collect();
    for (sr, pts) in &drawn {
        if !pts.iter().any(Point::has_band) {
            continue;
        }
        let upper = pts.iter().map(|p| (px(p.x), py(p.edges().1)));
        let lower = pts.iter().rev().map(|p| (px(p.x), py(p.edges().0)));
        let ring: Vec<String> = upper
            .chain(lower)
            .map(|(x, y)| format!("{x:.1},{y:.1}"))
            .collect();
        let _ = writeln!(
            s,
            r#"<polygon fill="{}" fill-opacity="0.15" stroke="none" points="{}"/>"#,
            PALETTE[sr.colour % PALETTE.len()],
            ring.join(" ")
        );
    }
    for (sr, pts) in &drawn {
        let line: Vec<String> = pts
            .iter()
            .map(|p| format!("{:.1},{:.1}", px(p.x), py(p.value)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline fill="none" stroke="{}" stroke-width="2"{} points="{}"><title>{}</title></polyline>"#,
            PALETTE[sr.colour % PALETTE.len()],
            if sr.reference {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            },
            line.join(" "),
            escape(&sr.label)
        );
    }
    // Legend, right of the plot area.
    let (lx, ly) = (left + pw + 14.0, top);
    let _ = writeln!(
        s,
        r##"<rect x="{lx:.1}" y="{ly:.1}" width="{:.1}" height="{:.1}" fill="white" stroke="#bbb"/>"##,
        legend_w,
        8.0 + 20.0 * chart.series.len() as f64
    );
    for (i, sr) in chart.series.iter().enumerate() {
        let y = ly + 16.0 + 20.0 * i as f64;
        let _ = writeln!(
            s,
            r#"<line x1="{:.1}" x2="{:.1}" y1="{y:.1}" y2="{y:.1}" stroke="{}" stroke-width="2"{}/><text x="{:.1}" y="{:.1}">{}</text>"#,
            lx + 8.0,
            lx + 30.0,
            PALETTE[sr.colour % PALETTE.len()],
            if sr.reference {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            },
            lx + 36.0,
            y + 4.0,
            escape(&sr.label)
        );
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(x: f64, mean: f64, stderr: f64) -> Point {
        Point::mean_stderr(x, mean, stderr)
    }

    #[test]
    fn means_spanning_more_than_two_decades_get_a_log_axis_with_decade_ticks() {
        let pts = [pt(0.0, 120.0, 5.0), pt(1.0, 1e6, 0.0)];
        let scale = Scale::choose(pts.iter(), false);
        assert_eq!(scale, Scale::Log { lo: 2, hi: 6 });
        let labels: Vec<String> = scale.ticks().into_iter().map(|t| t.1).collect();
        assert_eq!(labels, ["100", "1000", "1e4", "1e5", "1e6"]);
    }

    #[test]
    fn means_within_two_decades_get_a_linear_axis_covering_every_band() {
        let pts = [pt(0.0, 3.0, 1.0), pt(1.0, 250.0, 30.0)];
        let Scale::Linear { lo, hi, step } = Scale::choose(pts.iter(), false) else {
            panic!("expected a linear axis");
        };
        assert!((0.0..=2.0).contains(&lo) && hi >= 280.0, "{lo} {hi}");
        // 1, 2 or 5 × 10^k.
        let m = step / 10f64.powf(step.log10().floor());
        assert!(
            [1.0, 2.0, 5.0].iter().any(|n| (m - n).abs() < 1e-9),
            "{step}"
        );
    }

    #[test]
    fn a_geometric_chart_asks_for_a_log_axis_within_two_decades_and_a_band_sets_its_ends() {
        let pts = [
            Point {
                x: 0.0,
                value: 80.0,
                low: 60.0,
                high: 120.0,
            },
            Point {
                x: 1.0,
                value: 300.0,
                low: 250.0,
                high: 1500.0,
            },
        ];
        assert!(matches!(
            Scale::choose(pts.iter(), false),
            Scale::Linear { .. }
        ));
        assert_eq!(Scale::choose(pts.iter(), true), Scale::Log { lo: 1, hi: 4 });
    }

    #[test]
    fn a_zero_or_negative_mean_keeps_the_axis_linear() {
        let pts = [pt(0.0, 0.0, 0.0), pt(1.0, 1e6, 0.0)];
        assert!(matches!(
            Scale::choose(pts.iter(), false),
            Scale::Linear { .. }
        ));
        assert!(matches!(
            Scale::choose(pts.iter(), true),
            Scale::Linear { .. }
        ));
    }

    #[test]
    fn frac_maps_the_axis_ends_to_0_and_1_and_clamps() {
        let log = Scale::Log { lo: 1, hi: 3 };
        assert_eq!(log.frac(10.0), 0.0);
        assert_eq!(log.frac(1000.0), 1.0);
        assert!((log.frac(100.0) - 0.5).abs() < 1e-12);
        assert_eq!(log.frac(0.0), 0.0);
        assert_eq!(log.frac(1e9), 1.0);
        let lin = Scale::Linear {
            lo: 0.0,
            hi: 10.0,
            step: 2.0,
        };
        assert!((lin.frac(2.5) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn tick_labels_have_the_digits_of_their_step() {
        assert_eq!(linear_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(linear_label(250.0, 50.0), "250");
        assert_eq!(linear_label(150000.0, 50000.0), "1.5e5");
        assert_eq!(linear_label(1e-17, 0.1), "0");
        assert_eq!(decade_label(-3), "1e-3");
        assert_eq!(decade_label(-2), "0.01");
    }

    #[test]
    fn svg_has_one_polyline_per_series_and_skips_nan_points() {
        let chart = Chart {
            log: false,
            title: "a <b> & c".into(),
            subtitle: String::new(),
            x_label: "DAgger iteration".into(),
            y_label: "cost".into(),
            series: vec![
                Series {
                    label: "dagger".into(),
                    colour: 0,
                    points: vec![pt(0.0, 5.0, 1.0), pt(1.0, f64::NAN, 1.0), pt(2.0, 3.0, 0.5)],
                    reference: false,
                },
                Series {
                    label: "expert".into(),
                    colour: 1,
                    points: vec![pt(0.0, 2.0, f64::NAN)],
                    reference: true,
                },
            ],
        };
        let s = svg(&chart);
        assert!(s.starts_with("<svg") && s.ends_with("</svg>\n"));
        assert_eq!(s.matches("<polyline").count(), 2);
        assert!(!s.contains("NaN"));
        assert!(s.contains("a &lt;b&gt; &amp; c"));
        // The reference spans the x range: two points, one y.
        let line = s
            .lines()
            .find(|l| l.contains("stroke-dasharray") && l.contains("<polyline"))
            .unwrap();
        let pts: Vec<&str> = line
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .split(' ')
            .collect();
        assert_eq!(pts.len(), 2);
        assert_eq!(pts[0].split(',').nth(1), pts[1].split(',').nth(1));
    }
}
