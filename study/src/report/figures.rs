//! The report's figures, drawn with plotters' SVG backend into strings that the HTML inlines.
//!
//! No font is loaded: without plotters' `ttf`/`ab_glyph` features text is laid out with a
//! crude size estimate and written as SVG `<text>` elements, which the browser renders with its
//! own fonts. So the figures need no fontconfig or system font.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::study_one::{HrGroup, ParticipantSpread, PolicyScores, RankStat, RobotStyle};
use super::study_two::PolicyScore;

/// A figure's drawing area.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Res = Result<(), String>;

fn e<E: std::fmt::Display>(x: E) -> String {
    x.to_string()
}

/// The font family every figure names (the viewer picks the face).
pub const FONT: &str = "sans-serif";

/// The `i`-th colour of the figures' palette (matplotlib's tab10 without its grey).
pub fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(188, 189, 34),
    ];
    C[i % C.len()]
}

/// Draw into an SVG string of `size`; a drawing that fails gives a figure that says why.
pub fn svg(size: (u32, u32), draw: impl FnOnce(&Area<'_>) -> Res) -> String {
    let mut out = String::new();
    let result = {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(e)
            .and_then(|_| draw(&root))
            .and_then(|_| root.present().map_err(e))
    };
    match result {
        Ok(()) => out,
        Err(why) => format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"60\"><text x=\"10\" y=\"30\">figure not drawn: {}</text></svg>",
            size.0,
            super::markup::escape(&why)
        ),
    }
}

/// A vertical error bar from `lo` to `hi` at `x` with caps `cap` wide (data units): plotters'
/// `ErrorBar` needs a feature the workspace does not enable, and three paths are all it is.
fn error_bar(x: f64, lo: f64, hi: f64, cap: f64, c: RGBColor) -> [PathElement<(f64, f64)>; 3] {
    let style = c.stroke_width(1);
    [
        PathElement::new(vec![(x, lo), (x, hi)], style),
        PathElement::new(vec![(x - cap, lo), (x + cap, lo)], style),
        PathElement::new(vec![(x - cap, hi), (x + cap, hi)], style),
    ]
}

/// An axis range covering the finite `values` with 8 % padding ((0, 1) for none).
pub fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9);
    if hi - lo < 1e-12 {
        return (lo - 1.0, hi + 1.0);
    }
    (lo - pad, hi + pad)
}

fn scatter(area: &Area<'_>, title: &str, xd: &str, yd: &str, pts: &[(f64, f64)]) -> Res {
    let (x0, x1) = range(pts.iter().map(|p| p.0));
    let (y0, y1) = range(pts.iter().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 15))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    // Score variances run to 10⁵–10⁶ points²: plotters' default ten labels of six digits and
    // decimals ran into each other (Fig. 4.5 a), so fewer labels, in k or M where the axis reaches that far.
    chart
        .configure_mesh()
        .x_desc(xd)
        .y_desc(yd)
        .x_labels(5)
        .y_labels(6)
        .x_label_formatter(&|v| axis_label(*v, x0, x1))
        .y_label_formatter(&|v| axis_label(*v, y0, y1))
        .label_style((FONT, 11))
        .draw()
        .map_err(e)?;
    chart
        .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour(0).filled())))
        .map_err(e)?;
    Ok(())
}

/// Fig. 4.5 a: score variance against each participant's maximum and mean score.
pub fn spread(spread: &[ParticipantSpread]) -> String {
    svg((900, 360), |root| {
        let panels = root.split_evenly((1, 2));
        let max: Vec<(f64, f64)> = spread.iter().map(|s| (s.variance, s.max)).collect();
        let mean: Vec<(f64, f64)> = spread.iter().map(|s| (s.variance, s.mean)).collect();
        scatter(
            &panels[0],
            "Score variance vs maximum score",
            "variance of game scores",
            "maximum score",
            &max,
        )?;
        scatter(
            &panels[1],
            "Score variance vs mean score",
            "variance of game scores",
            "mean score",
            &mean,
        )
    })
}

/// Fig. 4.5 b: share of sections ticking each adjective, per heart-rate group.
pub fn adjectives(groups: &[HrGroup]) -> String {
    svg((1000, 420), |root| {
        let names: Vec<String> = groups
            .first()
            .map(|g| g.adjectives.iter().map(|a| a.0.replace('_', " ")).collect())
            .unwrap_or_default();
        let n = names.len().max(1);
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Adjectives by section heart-rate level l (share of the group's sections)",
                (FONT, 15),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..1.05)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .x_label_formatter(&|v| category_label(&names, *v))
            .y_desc("share")
            .label_style((FONT, 10))
            .draw()
            .map_err(e)?;
        let k = groups.len().max(1) as f64;
        let w = 0.8 / k;
        for (gi, g) in groups.iter().enumerate() {
            let c = colour(gi);
            chart
                .draw_series(g.adjectives.iter().enumerate().map(|(i, a)| {
                    let x0 = i as f64 - 0.4 + gi as f64 * w;
                    let share = if a.2.is_finite() { a.2 } else { 0.0 };
                    Rectangle::new([(x0, 0.0), (x0 + w * 0.92, share)], c.filled())
                }))
                .map_err(e)?
                .label(format!("{} (n = {})", g.name, g.sections))
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 11))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)
    })
}

/// Fig. 4.5 c: mean ± SE of the score per game position, one panel per policy, with the best
/// participant's mean as a red dashed line.
pub fn learning(scores: &[PolicyScores]) -> String {
    let cols = scores.len().clamp(1, 4);
    svg((1100, 340), |root| {
        let panels = root.split_evenly((1, cols));
        let all = scores.iter().flat_map(|s| {
            s.positions
                .iter()
                .flat_map(|p| [p.mean - p.se.unwrap_or(0.0), p.mean + p.se.unwrap_or(0.0)])
                .chain(s.best_participant_mean)
        });
        let (y0, y1) = range(all);
        for (s, area) in scores.iter().zip(panels.iter()) {
            let last = s.positions.iter().map(|p| p.position).max().unwrap_or(1) as f64;
            let mut chart = ChartBuilder::on(area)
                .caption(&s.policy, (FONT, 14))
                .margin(10)
                .x_label_area_size(32)
                .y_label_area_size(50)
                .build_cartesian_2d(0.5..(last + 0.5), y0..y1)
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_labels(last as usize)
                .x_label_formatter(&|v| whole_number(*v))
                .y_label_formatter(&|v| axis_label(*v, y0, y1))
                .x_desc("game")
                .y_desc("score")
                .label_style((FONT, 10))
                .draw()
                .map_err(e)?;
            chart
                .draw_series(s.positions.iter().flat_map(|p| {
                    let se = p.se.unwrap_or(0.0);
                    error_bar(p.position as f64, p.mean - se, p.mean + se, 0.08, colour(0))
                }))
                .map_err(e)?;
            chart
                .draw_series(LineSeries::new(
                    s.positions.iter().map(|p| (p.position as f64, p.mean)),
                    colour(0),
                ))
                .map_err(e)?;
            if let Some(best) = s.best_participant_mean {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(0.5, best), (last + 0.5, best)],
                        6,
                        4,
                        RED.stroke_width(2),
                    ))
                    .map_err(e)?;
            }
        }
        Ok(())
    })
}

fn rank_panel(area: &Area<'_>, title: &str, stats: &[RankStat], top: f64) -> Res {
    let n = stats.len().max(1);
    let labels: Vec<String> = stats.iter().map(|s| s.label.clone()).collect();
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 14))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|v| category_label(&labels, *v))
        .y_desc("mean rank (1 = least)")
        .label_style((FONT, 10))
        .draw()
        .map_err(e)?;
    for (k, (name, pick)) in [
        (
            "enjoyment",
            (|s: &RankStat| (s.enjoyment_mean, s.enjoyment_se))
                as fn(&RankStat) -> (f64, Option<f64>),
        ),
        ("difficulty", |s: &RankStat| {
            (s.difficulty_mean, s.difficulty_se)
        }),
    ]
    .into_iter()
    .enumerate()
    {
        let c = colour(k);
        let x = |i: usize| i as f64 - 0.35 + k as f64 * 0.37;
        chart
            .draw_series(stats.iter().enumerate().map(|(i, s)| {
                Rectangle::new([(x(i), 0.0), (x(i) + 0.33, pick(s).0.max(0.0))], c.filled())
            }))
            .map_err(e)?
            .label(name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
        chart
            .draw_series(stats.iter().enumerate().flat_map(|(i, s)| {
                let (m, se) = pick(s);
                let se = se.unwrap_or(0.0);
                error_bar(x(i) + 0.165, m - se, m + se, 0.05, BLACK)
            }))
            .map_err(e)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 11))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(e)
}

/// Fig. 4.6: mean enjoyment and difficulty ranks per policy and per section.
pub fn rankings(per_policy: &[RankStat], per_section: &[RankStat]) -> String {
    let top = per_policy.len().max(per_section.len()) as f64 + 0.8;
    svg((1000, 360), |root| {
        let panels = root.split_evenly((1, 2));
        rank_panel(&panels[0], "Ranks per policy", per_policy, top)?;
        rank_panel(&panels[1], "Ranks per section", per_section, top)
    })
}

/// Each policy's bat-motion style on the first principal components.
pub fn style(robot: &RobotStyle) -> String {
    svg((900, 400), |root| {
        let panels = root.split_evenly((1, 2));
        for (panel, (a, b)) in panels.iter().zip([(0usize, 1usize), (0, 2)]) {
            let pts: Vec<(f64, f64, &str)> = robot
                .policies
                .iter()
                .map(|p| {
                    (
                        p.components.get(a).copied().unwrap_or(0.0),
                        p.components.get(b).copied().unwrap_or(0.0),
                        p.policy.as_str(),
                    )
                })
                .collect();
            let (x0, x1) = range(pts.iter().map(|p| p.0).chain([0.0]));
            let (y0, y1) = range(pts.iter().map(|p| p.1).chain([0.0]));
            let ratio = |i: usize| {
                robot
                    .explained_variance_ratio
                    .get(i)
                    .copied()
                    .unwrap_or(f64::NAN)
                    * 100.0
            };
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("Robot bat style: PC{} vs PC{}", a + 1, b + 1),
                    (FONT, 14),
                )
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(50)
                .build_cartesian_2d(x0 - 0.5..x1 + 0.5, y0 - 0.5..y1 + 0.5)
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc(format!("PC{} ({:.1} %)", a + 1, ratio(a)))
                .y_desc(format!("PC{} ({:.1} %)", b + 1, ratio(b)))
                .label_style((FONT, 10))
                .draw()
                .map_err(e)?;
            for (i, p) in pts.iter().enumerate() {
                chart
                    .draw_series([Circle::new((p.0, p.1), 6, colour(i).filled())])
                    .map_err(e)?;
                chart
                    .draw_series([Text::new(
                        p.2.to_owned(),
                        (p.0, p.1),
                        (FONT, 11).into_font(),
                    )])
                    .map_err(e)?;
            }
        }
        Ok(())
    })
}

/// Study two: score against game position per policy, with the regression line.
pub fn regression(scores: &[PolicyScore]) -> String {
    let cols = scores.len().clamp(1, 4);
    svg((900, 360), |root| {
        let panels = root.split_evenly((1, cols));
        let (y0, y1) = range(scores.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
        for (k, (s, area)) in scores.iter().zip(panels.iter()).enumerate() {
            let last = s.points.iter().map(|p| p.0).fold(1.0, f64::max);
            let mut chart = ChartBuilder::on(area)
                .caption(&s.policy, (FONT, 14))
                .margin(10)
                .x_label_area_size(32)
                .y_label_area_size(50)
                .build_cartesian_2d(0.5..(last + 0.5), y0..y1)
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_labels(last as usize)
                .x_label_formatter(&|v| whole_number(*v))
                .y_label_formatter(&|v| axis_label(*v, y0, y1))
                .x_desc("game")
                .y_desc("score")
                .label_style((FONT, 10))
                .draw()
                .map_err(e)?;
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|&p| Circle::new(p, 3, colour(k).mix(0.6).filled())),
                )
                .map_err(e)?;
            if let Some(r) = &s.regression.value {
                chart
                    .draw_series(LineSeries::new(
                        [1.0, last].map(|x| (x, r.intercept + r.slope * x)),
                        BLACK.stroke_width(2),
                    ))
                    .map_err(e)?;
            }
        }
        Ok(())
    })
}

/// A label of an axis running from `lo` to `hi`, short and distinct from its neighbours: in k
/// or M when the axis reaches 10⁵ or 10⁶, with as many decimals as about five labels over the
/// range need (`130k`, `-7650`, `0.25`).
pub fn axis_label(v: f64, lo: f64, hi: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let reach = lo.abs().max(hi.abs());
    let (unit, suffix) = if reach >= 1e6 {
        (1e6, "M")
    } else if reach >= 1e5 {
        (1e3, "k")
    } else {
        (1.0, "")
    };
    let step = ((hi - lo).abs() / unit / 5.0).max(1e-12);
    let decimals = (-step.log10()).ceil().clamp(0.0, 4.0) as usize;
    let x = v / unit;
    let x = if x.abs() < 0.5 * 10f64.powi(-(decimals as i32)) { 0.0 } else { x };
    format!("{x:.decimals$}{suffix}")
}

/// A game position's label: `3`, not `3.0`; nothing between whole numbers.
fn whole_number(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round() as i64)
    } else {
        String::new()
    }
}

/// The label of a category axis at `v`: the category's name at whole numbers, nothing between.
fn category_label(labels: &[String], v: f64) -> String {
    let i = v.round();
    if (v - i).abs() < 1e-6 && i >= 0.0 {
        labels.get(i as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}
