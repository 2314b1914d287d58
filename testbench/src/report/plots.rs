//! The report's plots as SVG (plotters' SVG backend: text needs no font files): Figure 5 (the CDF of
//! delete-vertex latency), Figure 6 (batching) and Figure 7 (memory per editor process).

use anyhow::{anyhow, Result};
use std::path::Path;

use crate::files::write_file;
use crate::report::editing::{Row, BATCHES};
use crate::report::figure7::Fig7;

/// Figure 5: per mesh, 201 points of the CDF of CDE delete-vertex latency (µs, % of ops within).
pub fn fig5_series(rows: &[Row]) -> Vec<(String, Vec<(f64, f64)>)> {
    rows.iter()
        .map(|r| {
            let mut l = r.cde[1].lat.clone();
            l.sort_by(f64::total_cmp);
            let n = l.len().max(1);
            let pts = (0..=200).map(|i| {
                let k = ((n - 1) * i / 200).min(n - 1);
                (l.get(k).copied().unwrap_or(0.0).max(0.05), 100.0 * (k + 1) as f64 / n as f64)
            });
            (r.name.clone(), pts.collect())
        })
        .collect()
}

/// Figure 6: µs per delete-vertex against the batch size, for bun_zipper and dragon_vrip with each
/// locate method.
pub fn fig6_series(jumps: &[Row], paper: &[Row]) -> Vec<(String, Vec<(f64, f64)>)> {
    let ks: Vec<f64> = BATCHES.iter().map(|&k| k as f64).collect();
    let mut series = Vec::new();
    for (rows, tag) in [(jumps, "jumps"), (paper, "paper's method")] {
        for r in rows.iter().filter(|r| r.name == "bun_zipper" || r.name == "dragon_vrip") {
            series.push((format!("{} ({tag})", r.name), ks.iter().zip(&r.batch).map(|(&k, b)| (k, b.0)).collect()));
        }
    }
    series
}

/// Figure 7: peak resident MiB against triangles, per editor (the runs that fit).
pub fn fig7_series(rows: &[Fig7]) -> Vec<(String, Vec<(f64, f64)>)> {
    ["cde", "adjacency", "halfedge"]
        .iter()
        .map(|e| {
            let pts = rows
                .iter()
                .filter(|r| r.editor == *e && r.failure.is_none())
                .filter_map(|r| Some((r.triangles? as f64, r.peak? as f64 / 1048576.0)))
                .collect();
            (e.to_string(), pts)
        })
        .collect()
}

/// An axis label: 1.5M, 20k, 250, 2.5.
fn human(v: f64) -> String {
    let a = v.abs();
    if a >= 1e6 {
        format!("{:.1}M", v / 1e6)
    } else if a >= 1e4 {
        format!("{:.0}k", v / 1e3)
    } else if a >= 10.0 || a == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

/// A plot's labels and axes.
pub struct Plot<'a> {
    pub title: &'a str,
    pub xlabel: &'a str,
    pub ylabel: &'a str,
    pub logx: bool,
    pub logy: bool,
}

/// A line plot (log-log or lin) of `series` written as SVG to `path` (nothing without points).
pub fn plot_lines(path: &Path, plot: &Plot, series: &[(String, Vec<(f64, f64)>)]) -> Result<()> {
    let Plot { title, xlabel, ylabel, logx, logy } = *plot;
    use plotters::prelude::*;
    let pts: Vec<(f64, f64)> =
        series.iter().flat_map(|s| s.1.iter().copied()).filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
    if pts.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.0), a.1.max(p.0)));
    let (mut y0, mut y1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| (a.0.min(p.1), a.1.max(p.1)));
    if logx {
        x0 = x0.max(1e-9) / 1.5;
        x1 *= 1.5;
    } else {
        x1 += (x1 - x0).max(1e-9) * 0.05;
    }
    if logy {
        y0 = y0.max(1e-9) / 1.5;
        y1 *= 1.5;
    } else {
        y0 = y0.min(0.0);
        y1 += (y1 - y0).max(1e-9) * 0.08;
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
        let mut b = ChartBuilder::on(&root);
        b.caption(title, ("sans-serif", 18)).margin(12).x_label_area_size(42).y_label_area_size(64);
        let colours = [
            RGBColor(31, 119, 180),
            RGBColor(214, 39, 40),
            RGBColor(44, 160, 44),
            RGBColor(148, 103, 189),
            RGBColor(255, 127, 14),
            RGBColor(140, 86, 75),
        ];
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .max_light_lines(1)
                    .x_desc(xlabel)
                    .y_desc(ylabel)
                    .x_label_formatter(&|v| human(*v))
                    .y_label_formatter(&|v| human(*v))
                    .draw()
                    .map_err(|e| anyhow!("plot: {e}"))?;
                for (i, (name, s)) in series.iter().enumerate() {
                    let c = colours[i % colours.len()];
                    chart
                        .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))
                        .map_err(|e| anyhow!("plot: {e}"))?
                        .label(name.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
                    chart
                        .draw_series(s.iter().map(|&p| Circle::new(p, 3, c.filled())))
                        .map_err(|e| anyhow!("plot: {e}"))?;
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperLeft)
                    .draw()
                    .map_err(|e| anyhow!("plot: {e}"))?;
            }};
        }
        match (logx, logy) {
            (true, true) => draw!(b
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(|e| anyhow!("plot: {e}"))?),
            (true, false) => {
                draw!(b.build_cartesian_2d((x0..x1).log_scale(), y0..y1).map_err(|e| anyhow!("plot: {e}"))?)
            }
            (false, true) => {
                draw!(b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(|e| anyhow!("plot: {e}"))?)
            }
            (false, false) => draw!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| anyhow!("plot: {e}"))?),
        }
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    write_file(path, svg.as_bytes())
}
