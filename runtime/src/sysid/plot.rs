//! The fit's figure: a recording's bat trajectory, recorded and simulated before and after the
//! fit, as SVG (plotters' SVG backend, as the training's and the report's figures).

use fencing_study::report::figures::{colour, range, svg, FONT};
use nalgebra::Isometry3;
use plotters::prelude::*;

use super::recording::Recording;

/// Five panels over time: the bat centre's x, y and z, recorded and simulated with the start
/// and the fitted parameters, then both simulations' position error (mm) and orientation error.
pub fn trajectories(recording: &Recording, before: &[Isometry3<f64>], after: &[Isometry3<f64>]) -> String {
    let name = recording.path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    svg((1000, 1100), |root| {
        let panels = root.split_evenly((5, 1));
        let t: Vec<f64> = recording.samples.iter().map(|s| s.command.time_s).collect();
        let t1 = t.last().copied().unwrap_or(1.0).max(0.01);
        for (axis, panel) in panels.iter().take(3).enumerate() {
            let rec: Vec<f64> = recording.samples.iter().map(|s| s.bat.translation.vector[axis]).collect();
            let b: Vec<f64> = before.iter().map(|p| p.translation.vector[axis]).collect();
            let a: Vec<f64> = after.iter().map(|p| p.translation.vector[axis]).collect();
            let (y0, y1) = range(rec.iter().chain(&b).chain(&a).copied());
            let label = ["x", "y", "z"][axis];
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{name}: bat centre {label}, recorded and simulated"), (FONT, 14))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(60)
                .build_cartesian_2d(0.0..t1, y0..y1)
                .map_err(|e| e.to_string())?;
            chart.configure_mesh().x_desc("time (s)").y_desc(format!("{label} (m)")).label_style((FONT, 10)).draw().map_err(|e| e.to_string())?;
            for (i, (series, what)) in [(&rec, "recorded"), (&b, "simulated, start parameters"), (&a, "simulated, fitted parameters")].into_iter().enumerate() {
                let c = colour(i);
                chart
                    .draw_series(LineSeries::new(t.iter().copied().zip(series.iter().copied()), c.stroke_width(if i == 0 { 3 } else { 1 })))
                    .map_err(|e| e.to_string())?
                    .label(what)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .label_font((FONT, 10))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        let distance = |sim: &[Isometry3<f64>]| -> Vec<f64> {
            recording.samples.iter().zip(sim).map(|(s, p)| 1e3 * (p.translation.vector - s.bat.translation.vector).norm()).collect()
        };
        let (db, da) = (distance(before), distance(after));
        let (_, d1) = range(db.iter().chain(&da).copied());
        let mut chart = ChartBuilder::on(&panels[3])
            .caption(format!("{name}: position error of the simulated bat centre"), (FONT, 14))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t1, 0.0..d1.max(1e-6))
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().x_desc("time (s)").y_desc("error (mm)").label_style((FONT, 10)).draw().map_err(|e| e.to_string())?;
        for (i, (series, what)) in [(&db, "start parameters"), (&da, "fitted parameters")].into_iter().enumerate() {
            let c = colour(i + 1);
            chart
                .draw_series(LineSeries::new(t.iter().copied().zip(series.iter().copied()), c.stroke_width(1)))
                .map_err(|e| e.to_string())?
                .label(what)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 10))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        let angle = |sim: &[Isometry3<f64>]| -> Vec<f64> { recording.samples.iter().zip(sim).map(|(s, p)| p.rotation.angle_to(&s.bat.rotation)).collect() };
        let (eb, ea) = (angle(before), angle(after));
        let (_, y1) = range(eb.iter().chain(&ea).copied());
        let mut chart = ChartBuilder::on(&panels[4])
            .caption(format!("{name}: orientation error of the simulated bat"), (FONT, 14))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t1, 0.0..y1.max(1e-6))
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().x_desc("time (s)").y_desc("angle (rad)").label_style((FONT, 10)).draw().map_err(|e| e.to_string())?;
        for (i, (series, what)) in [(&eb, "start parameters"), (&ea, "fitted parameters")].into_iter().enumerate() {
            let c = colour(i + 1);
            chart
                .draw_series(LineSeries::new(t.iter().copied().zip(series.iter().copied()), c.stroke_width(1)))
                .map_err(|e| e.to_string())?
                .label(what)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 10))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        Ok(())
    })
}
