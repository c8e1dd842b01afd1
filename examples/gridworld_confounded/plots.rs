//! The example's two figures: transition heatmaps (the paper's Fig. 3) and return histograms
//! (Fig. 4), drawn with plotters into PNG files.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn font() {
    // Registering twice is harmless; plotters needs a font for any text on a bitmap.
    let _ = register_font("sans-serif", FontStyle::Normal, FONT);
}

fn err(e: impl std::fmt::Display) -> cardespot::Error {
    cardespot::Error::InvalidQuery(format!("cannot draw the figure: {e}"))
}

/// One heatmap per table: rows are actions, columns are ΔS outcomes.
pub(crate) fn heatmaps(
    path: &Path,
    tables: &[(String, [[f64; 4]; 4])],
    actions: &[&str; 4],
    shifts: &[&str; 4],
) -> cardespot::Result<()> {
    font();
    let cols = 2;
    let rows = tables.len().div_ceil(cols);
    let root = BitMapBackend::new(path, (520 * cols as u32, 440 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let panels = root.split_evenly((rows, cols));
    for ((title, t), area) in tables.iter().zip(panels.iter()) {
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .build_cartesian_2d(-1.3f64..4.0, 0.0f64..4.7)
            .map_err(err)?;
        let label = ("sans-serif", 16).into_font().color(&BLACK);
        for (d, name) in shifts.iter().enumerate() {
            chart
                .draw_series(std::iter::once(Text::new(
                    name.to_string(),
                    (d as f64 + 0.2, 4.5),
                    label.clone(),
                )))
                .map_err(err)?;
        }
        for (a, row) in t.iter().enumerate() {
            let y = 3.0 - a as f64;
            chart
                .draw_series(std::iter::once(Text::new(
                    actions[a].to_string(),
                    (-1.25, y + 0.6),
                    label.clone(),
                )))
                .map_err(err)?;
            for (d, p) in row.iter().enumerate() {
                let x = d as f64;
                let shade = (255.0 * (1.0 - p)).round() as u8;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x, y), (x + 0.97, y + 0.97)],
                        RGBColor(255, shade, shade / 2 + 64).filled(),
                    )))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{p:.4}"),
                        (x + 0.2, y + 0.6),
                        label.clone(),
                    )))
                    .map_err(err)?;
            }
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// One histogram of discounted returns per planner.
pub(crate) fn histograms(path: &Path, runs: &[(String, Vec<f64>)]) -> cardespot::Result<()> {
    font();
    let rows = runs.len();
    let root = BitMapBackend::new(path, (900, 260 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let panels = root.split_evenly((rows, 1));
    let (lo, hi) = (-60i32, 100i32);
    let bin = 5;
    for ((title, returns), area) in runs.iter().zip(panels.iter()) {
        let mut counts = vec![0u32; ((hi - lo) / bin) as usize];
        for r in returns {
            let i = (((r.round() as i32).clamp(lo, hi - 1) - lo) / bin) as usize;
            counts[i] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(1).max(1);
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(lo..hi, 0u32..top + top / 10 + 1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("total discounted reward")
            .y_desc("episodes")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(counts.iter().enumerate().map(|(i, c)| {
                let x0 = lo + i as i32 * bin;
                Rectangle::new([(x0, 0), (x0 + bin, *c)], BLUE.mix(0.6).filled())
            }))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}
