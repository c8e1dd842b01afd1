//! The figure: the robot's true trajectories on the map, one panel per planner.

use std::path::Path;

use cardespot::pomdp::Evaluation;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::model::{Crossing, Place, Robot};

const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn err(e: impl std::fmt::Display) -> cardespot::Error {
    cardespot::Error::InvalidQuery(format!("cannot draw the figure: {e}"))
}

/// Draws the first `n` trajectories of each evaluation.
pub(crate) fn trajectories(
    path: &Path,
    panels: &[(&str, &Evaluation<Robot>)],
    n: usize,
) -> cardespot::Result<()> {
    let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    let root = BitMapBackend::new(path, (560 * panels.len() as u32, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly((1, panels.len()));
    for ((name, e), area) in panels.iter().zip(areas.iter()) {
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{name}: first {n} episodes (mean {:.1})", e.mean),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(30)
            .build_cartesian_2d(-1.0f64..5.0, -2.0f64..5.0)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .draw()
            .map_err(err)?;
        let flats = RGBColor(225, 235, 250);
        let river = RGBColor(120, 160, 220);
        let goal = RGBColor(200, 235, 200);
        chart
            .draw_series([
                Rectangle::new([(0.5, -2.0), (3.5, 3.0)], flats.filled()),
                Rectangle::new([(1.5, -2.0), (3.0, -0.5)], river.filled()),
                Rectangle::new([(1.5, 0.5), (3.0, 3.0)], river.filled()),
                Rectangle::new([(4.5, -2.0), (5.0, 5.0)], goal.filled()),
            ])
            .map_err(err)?;
        for ep in e.episodes.iter().take(n) {
            let end = ep.states.last().map(|s| Crossing::place(s.x, s.y));
            let color = match end {
                Some(Place::Goal) => RGBColor(20, 120, 40),
                Some(Place::River) | Some(Place::Away) => RGBColor(200, 30, 30),
                _ => RGBColor(120, 120, 120),
            };
            chart
                .draw_series(LineSeries::new(
                    ep.states.iter().map(|s| (s.x, s.y)),
                    color.stroke_width(1),
                ))
                .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}
