//! The training's figures as SVG (plotters' SVG backend, no fonts loaded: text is left to the
//! viewer, as in the study's report).
//!
//! - `training`: the seed's Fig. 4.3, the antagonist's (attacker's) mean game score per update,
//!   phase one's iterations, then each phase-two run, the trainee of each update marked.
//! - `style`: the seed's Fig. 4.4 in the principal-component plane: every phase-two defender
//!   and the warm-start on PC1–PC2 and PC1–PC3, the chosen three highlighted.

use fencing_policies::Role;
use fencing_study::report::figures::{colour, range, svg, FONT};
use plotters::prelude::*;

use super::style::StyleSelection;
use super::LogLine;

/// Fig. 4.3: the antagonist's mean score over training.
pub fn training(log: &[LogLine]) -> String {
    svg((1000, 420), |root| {
        // x: phase one's updates, then each phase-two run's, one after another.
        let mut x = 0.0;
        let mut series: Vec<(String, Vec<(f64, f64, Role)>)> = Vec::new();
        let mut key = None;
        for l in log {
            let k = (l.phase, l.run);
            if key != Some(k) {
                key = Some(k);
                let label = if l.phase == 1 { "phase one".to_owned() } else { format!("phase two, run {}", l.run) };
                series.push((label, Vec::new()));
            }
            x += 1.0;
            series.last_mut().expect("pushed above").1.push((x, l.attacker_mean_score, l.trainee));
        }
        let (y0, y1) = range(log.iter().map(|l| l.attacker_mean_score));
        let mut chart = ChartBuilder::on(root)
            .caption("Antagonist's mean game score during training (cf. the seed's Fig. 4.3)", (FONT, 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..(x + 1.0), y0..y1)
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().x_desc("PPO update (phase one, then each phase-two run)").y_desc("attacker's mean score per game").label_style((FONT, 11)).draw().map_err(|e| e.to_string())?;
        for (i, (label, points)) in series.iter().enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1)), c.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
            // Filled: the attacker learned in that update; hollow: the defender did.
            chart
                .draw_series(points.iter().map(|&(x, y, who)| {
                    let style = if who == Role::Attacker { c.filled() } else { c.stroke_width(1) };
                    Circle::new((x, y), 3, style)
                }))
                .map_err(|e| e.to_string())?;
        }
        chart.configure_series_labels().label_font((FONT, 11)).background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| e.to_string())?;
        Ok(())
    })
}

/// Fig. 4.4: the defenders' styles on the principal components.
pub fn style(selection: &StyleSelection) -> String {
    svg((1000, 440), |root| {
        let panels = root.split_evenly((1, 2));
        for (panel, (cx, cy)) in panels.iter().zip([(0usize, 1usize), (0, 2)]) {
            let all: Vec<_> = selection.candidates.iter().chain(&selection.others).collect();
            let (x0, x1) = range(all.iter().map(|d| d.components[cx]));
            // Room on the right for the labels written beside the points.
            let x1 = x1 + 0.45 * (x1 - x0);
            let (y0, y1) = range(all.iter().map(|d| d.components[cy]));
            let ratio = |k: usize| selection.explained_variance_ratio.get(k).copied().unwrap_or(0.0) * 100.0;
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("Defender styles, PC{} vs PC{}", cx + 1, cy + 1), (FONT, 15))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(format!("PC{} ({:.0} % of variance)", cx + 1, ratio(cx)))
                .y_desc(format!("PC{} ({:.0} % of variance)", cy + 1, ratio(cy)))
                .label_style((FONT, 11))
                .draw()
                .map_err(|e| e.to_string())?;
            for (i, d) in selection.candidates.iter().enumerate() {
                let chosen = selection.chosen.iter().position(|&k| k == i);
                let label = match chosen {
                    Some(k) => format!("characterized-{} ({})", k + 1, d.name),
                    None => d.name.clone(),
                };
                let c = if chosen.is_some() { colour(3) } else { RGBColor(127, 127, 127) };
                let p = (d.components[cx], d.components[cy]);
                chart.draw_series(std::iter::once(Circle::new(p, if chosen.is_some() { 6 } else { 4 }, c.filled()))).map_err(|e| e.to_string())?;
                chart.draw_series(std::iter::once(Text::new(label, p, (FONT, 11)))).map_err(|e| e.to_string())?;
            }
            for d in &selection.others {
                let p = (d.components[cx], d.components[cy]);
                chart.draw_series(std::iter::once(TriangleMarker::new(p, 6, colour(0).filled()))).map_err(|e| e.to_string())?;
                chart.draw_series(std::iter::once(Text::new(d.name.clone(), p, (FONT, 11)))).map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    })
}
