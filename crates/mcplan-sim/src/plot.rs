//! The SVG plot of a run: pelvis height, CoM margin in the detected support polygon, and
//! each contact's touching intervals over the planned phases.

use plotters::prelude::*;

use crate::{SimError, SimulationReport};

fn plot_err(e: impl std::fmt::Display) -> SimError {
    SimError::Plot(e.to_string().replace('\n', " "))
}

/// Lower and upper bounds of `values` with a margin, never an empty range.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.1).max(0.01);
    (lo - pad, hi + pad)
}

/// The plot of `report` as an SVG document (three stacked panels over time).
pub fn plot_svg(report: &SimulationReport) -> Result<String, SimError> {
    let s = &report.series;
    let t_end = report
        .simulated_time
        .max(s.time.last().copied().unwrap_or(0.0))
        .max(1e-3);
    // One row per (contact, surface) detected or planned.
    let mut rows: Vec<(String, String)> = report
        .contacts
        .iter()
        .map(|c| (c.contact.clone(), c.surface.clone()))
        .collect();
    for p in &report.planned_phases {
        if !rows.iter().any(|(c, s)| *c == p.contact && *s == p.surface) {
            rows.push((p.contact.clone(), p.surface.clone()));
        }
    }
    let contact_height = 60 + 22 * rows.len().max(1) as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 520 + contact_height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let (top, bottom) = root.split_vertically(520);
        let panels = top.split_evenly((2, 1));

        let (lo, hi) = range(s.base_height.iter().copied());
        let mut chart = ChartBuilder::on(&panels[0])
            .caption(
                format!("{}: pelvis height (m) — {}", report.robot, report.outcome),
                ("sans-serif", 15),
            )
            .margin(8)
            .x_label_area_size(25)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(plot_err)?;
        chart.configure_mesh().draw().map_err(plot_err)?;
        chart
            .draw_series(LineSeries::new(
                s.time.iter().copied().zip(s.base_height.iter().copied()),
                &BLUE,
            ))
            .map_err(plot_err)?;
        if let Some(f) = &report.fell {
            chart
                .draw_series(LineSeries::new([(f.time, lo), (f.time, hi)], &RED))
                .map_err(plot_err)?;
        }

        let (lo, hi) = range(s.com_margin.iter().flatten().copied().chain([0.0]));
        let mut chart = ChartBuilder::on(&panels[1])
            .caption(
                "CoM margin in the support polygon of the detected contacts (m, > 0 inside)",
                ("sans-serif", 15),
            )
            .margin(8)
            .x_label_area_size(25)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..t_end, lo..hi)
            .map_err(plot_err)?;
        chart.configure_mesh().draw().map_err(plot_err)?;
        chart
            .draw_series(LineSeries::new([(0.0, 0.0), (t_end, 0.0)], &BLACK.mix(0.4)))
            .map_err(plot_err)?;
        // One line per run of samples with a polygon; gaps where there is none.
        let mut run: Vec<(f64, f64)> = Vec::new();
        for (t, m) in s.time.iter().zip(&s.com_margin) {
            match m {
                Some(m) => run.push((*t, *m)),
                None if !run.is_empty() => {
                    chart
                        .draw_series(LineSeries::new(run.drain(..), &GREEN))
                        .map_err(plot_err)?;
                }
                None => {}
            }
        }
        if !run.is_empty() {
            chart.draw_series(LineSeries::new(run, &GREEN)).map_err(plot_err)?;
        }

        let n = rows.len().max(1) as f64;
        let labels = rows.clone();
        let mut chart = ChartBuilder::on(&bottom)
            .caption("contacts: detected (dark) over planned (light)", ("sans-serif", 15))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(170)
            .build_cartesian_2d(0.0..t_end, -0.5..n - 0.5)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_labels(rows.len().max(1))
            .y_label_formatter(&move |y: &f64| {
                let k = y.round();
                if (y - k).abs() > 1e-6 || k < 0.0 {
                    return String::new();
                }
                labels
                    .get(k as usize)
                    .map(|(c, s)| format!("{c} / {s}"))
                    .unwrap_or_default()
            })
            .disable_y_mesh()
            .draw()
            .map_err(plot_err)?;
        let planned = report.planned_phases.iter().filter_map(|p| {
            let k = rows.iter().position(|(c, s)| *c == p.contact && *s == p.surface)? as f64;
            Some(Rectangle::new(
                [(p.start, k - 0.4), (p.end.min(t_end), k + 0.4)],
                BLUE.mix(0.2).filled(),
            ))
        });
        chart.draw_series(planned).map_err(plot_err)?;
        let detected = report.contacts.iter().enumerate().flat_map(|(k, c)| {
            c.intervals
                .iter()
                .map(move |i| Rectangle::new([(i[0], k as f64 - 0.2), (i[1], k as f64 + 0.2)], BLUE.filled()))
        });
        chart.draw_series(detected).map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}
