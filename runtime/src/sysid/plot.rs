//! The fit's figure: a recording's bat trajectory, recorded and simulated before and after the
//! fit, as SVG (plotters' SVG backend, as the training's and the report's figures).

use fencing_study::report::figures::{colour, range, svg, Area, FONT};
use nalgebra::Isometry3;
use plotters::prelude::*;

use super::recording::Recording;

/// One panel over time: `series` (values, label, colour index, line width) on `area`, the
/// y axis from `y_from` (or the data's lowest) to the data's highest.
fn panel(
    area: &Area<'_>,
    caption: &str,
    y_desc: &str,
    t: &[f64],
    series: &[(&[f64], &str, usize, u32)],
    y_from: Option<f64>,
) -> Result<(), String> {
    let t1 = t.last().copied().unwrap_or(1.0).max(0.01);
    let (lo, hi) = range(series.iter().flat_map(|(v, ..)| v.iter().copied()));
    let y0 = y_from.unwrap_or(lo);
    let y1 = if hi > y0 { hi } else { y0 + 1e-6 };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 14))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart.configure_mesh().x_desc("time (s)").y_desc(y_desc).label_style((FONT, 10)).draw().map_err(|e| e.to_string())?;
    for &(values, label, c, width) in series {
        let c = colour(c);
        chart
            .draw_series(LineSeries::new(t.iter().copied().zip(values.iter().copied()), c.stroke_width(width)))
            .map_err(|e| e.to_string())?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 10))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// Five panels over time: the bat centre's x, y and z, recorded and simulated with the start
/// and the fitted parameters, then both simulations' position error (mm) and orientation error.
pub fn trajectories(recording: &Recording, before: &[Isometry3<f64>], after: &[Isometry3<f64>]) -> String {
    let name = recording.path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    svg((1000, 1100), |root| {
        let panels = root.split_evenly((5, 1));
        let t: Vec<f64> = recording.samples.iter().map(|s| s.command.time_s).collect();
        for (axis, area) in panels.iter().take(3).enumerate() {
            let rec: Vec<f64> = recording.samples.iter().map(|s| s.bat.translation.vector[axis]).collect();
            let b: Vec<f64> = before.iter().map(|p| p.translation.vector[axis]).collect();
            let a: Vec<f64> = after.iter().map(|p| p.translation.vector[axis]).collect();
            let label = ["x", "y", "z"][axis];
            let series = [(&rec[..], "recorded", 0, 3), (&b[..], "simulated, start parameters", 1, 1), (&a[..], "simulated, fitted parameters", 2, 1)];
            panel(area, &format!("{name}: bat centre {label}, recorded and simulated"), &format!("{label} (m)"), &t, &series, None)?;
        }
        let distance = |sim: &[Isometry3<f64>]| -> Vec<f64> {
            recording.samples.iter().zip(sim).map(|(s, p)| 1e3 * (p.translation.vector - s.bat.translation.vector).norm()).collect()
        };
        let angle = |sim: &[Isometry3<f64>]| -> Vec<f64> { recording.samples.iter().zip(sim).map(|(s, p)| p.rotation.angle_to(&s.bat.rotation)).collect() };
        let (db, da) = (distance(before), distance(after));
        let series = [(&db[..], "start parameters", 1, 1), (&da[..], "fitted parameters", 2, 1)];
        panel(&panels[3], &format!("{name}: position error of the simulated bat centre"), "error (mm)", &t, &series, Some(0.0))?;
        let (eb, ea) = (angle(before), angle(after));
        let series = [(&eb[..], "start parameters", 1, 1), (&ea[..], "fitted parameters", 2, 1)];
        panel(&panels[4], &format!("{name}: orientation error of the simulated bat"), "angle (rad)", &t, &series, Some(0.0))
    })
}
