//! The convergence plot of a bench: relMSE against samples per pixel and against seconds,
//! log-log, one line per technique (strategy, sampler, guiding), drawn with
//! plotters into an RGB buffer and written as PNG.

use std::ops::Range;
use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;
use skyport::experiment::{compares_samplers_or_guiding, StrategyRun, Technique};
use skyport::integrator::DomeStrategy;

use crate::font::{self, FAMILY};

/// Default size of the plot in pixels (two panels side by side).
pub const DEFAULT_SIZE: (u32, u32) = (1400, 560);

/// Colours of the strategies in [`DomeStrategy::ALL`]'s order, the same in every plot
/// (a strategy past the palette's end reuses it from the start).
const PALETTE: [RGBColor; 8] = [
    RGBColor(90, 90, 90),
    RGBColor(230, 120, 20),
    RGBColor(30, 120, 200),
    RGBColor(40, 160, 70),
    RGBColor(170, 40, 150),
    RGBColor(200, 30, 40),
    RGBColor(140, 100, 40),
    RGBColor(20, 160, 160),
];

/// A fixed colour per strategy, the same in every plot.
fn strategy_color(s: DomeStrategy) -> RGBColor {
    let index = DomeStrategy::ALL.iter().position(|&t| t == s).unwrap_or(0);
    PALETTE[index % PALETTE.len()]
}

/// Writes the convergence plot of `runs` to `path` (PNG of `size` pixels) under `title`.
pub fn convergence_plot(path: &Path, runs: &[StrategyRun], title: &str, size: (u32, u32)) -> Result<()> {
    font::register()?;
    let (width, height) = size;
    let mut buffer = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, size).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, (FAMILY, 24))?;
        let panels = root.split_evenly((1, 2));
        panel(&panels[0], runs, "samples per pixel", LogAxis::Two, |r| r.spp as f64)?;
        panel(&panels[1], runs, "render seconds", LogAxis::Ten, |r| r.stats.time.as_secs_f64())?;
        root.present()?;
    }
    image::save_buffer(path, &buffer, width, height, image::ExtendedColorType::Rgb8).with_context(|| format!("cannot write {}", path.display()))
}

/// A logarithmic axis, drawn as a linear axis over `log_base(value)` so that the ticks fall
/// on whole powers (1, 2, 4, 8 ... for samples, decades for seconds and errors).
#[derive(Clone, Copy)]
enum LogAxis {
    Two,
    Ten,
}

impl LogAxis {
    fn to_axis(self, v: f64) -> f64 {
        match self {
            LogAxis::Two => v.log2(),
            LogAxis::Ten => v.log10(),
        }
    }

    fn label(self, t: f64) -> String {
        let v = match self {
            LogAxis::Two => t.exp2(),
            LogAxis::Ten => 10f64.powf(t),
        };
        if (t - t.round()).abs() < 1e-6 && matches!(self, LogAxis::Ten) && !(0.01..=1000.0).contains(&v) {
            format!("1e{}", t.round())
        } else if (0.01..100_000.0).contains(&v) {
            let s = format!("{v:.2}");
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            format!("{v:.1e}")
        }
    }

    /// The axis range (in log units) around `values` (positive, finite): at least one whole
    /// power wide, with a margin.
    fn range(self, values: impl Iterator<Item = f64>) -> Range<f64> {
        let (lo, hi) = values.map(|v| self.to_axis(v)).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        if !(lo.is_finite() && hi.is_finite()) {
            return -1.0..1.0;
        }
        let pad = ((1.0 - (hi - lo)) / 2.0).max(0.0) + 0.1;
        lo - pad..hi + pad
    }
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    runs: &[StrategyRun],
    x_desc: &str,
    x_axis: LogAxis,
    x_of: fn(&StrategyRun) -> f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let valid = |v: f64| v.is_finite() && v > 0.0;
    let points: Vec<&StrategyRun> = runs.iter().filter(|r| valid(x_of(r)) && valid(r.metrics.rel_mse)).collect();
    let y_axis = LogAxis::Ten;
    let x_range = x_axis.range(points.iter().map(|r| x_of(r)));
    let y_range = y_axis.range(points.iter().map(|r| r.metrics.rel_mse));
    // One label per whole power when that is few enough, else plotters' choice.
    let labels = |r: &Range<f64>| ((r.end.floor() - r.start.ceil()) as usize + 1).clamp(2, 12);
    let (x_labels, y_labels) = (labels(&x_range), labels(&y_range));
    let mut chart = ChartBuilder::on(area)
        .margin(20)
        .caption(format!("relMSE vs {x_desc} (log-log)"), (FAMILY, 22))
        .x_label_area_size(56)
        .y_label_area_size(90)
        .build_cartesian_2d(x_range, y_range)
        .map_err(|e| anyhow::anyhow!("cannot lay out the plot: {e}"))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("relMSE")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .x_labels(x_labels)
        .y_labels(y_labels)
        .x_label_formatter(&|v| x_axis.label(*v))
        .y_label_formatter(&|v| y_axis.label(*v))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| anyhow::anyhow!("cannot draw the axes: {e}"))?;
    let mut techniques: Vec<Technique> = Vec::new();
    for r in &points {
        if !techniques.contains(&r.technique) {
            techniques.push(r.technique);
        }
    }
    // A fixed colour per strategy, unless the plot compares samplers or guiding: then one
    // per technique, in order.
    let full = compares_samplers_or_guiding(techniques.iter().copied());
    for (k, &t) in techniques.iter().enumerate() {
        let color = if full { PALETTE[k % PALETTE.len()] } else { strategy_color(t.strategy) };
        // Joined in order of samples in both panels: timings on a shared machine are noisy,
        // and a line through the runs as they gain samples shows that honestly.
        let mut own: Vec<&StrategyRun> = points.iter().copied().filter(|r| r.technique == t).collect();
        own.sort_by_key(|a| (a.spp, a.stats.time));
        let line: Vec<(f64, f64)> = own.iter().map(|r| (x_axis.to_axis(x_of(r)), y_axis.to_axis(r.metrics.rel_mse))).collect();
        chart
            .draw_series(LineSeries::new(line.clone(), color.stroke_width(3)))
            .map_err(|e| anyhow::anyhow!("cannot draw a line: {e}"))?
            .label(t.label(full))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3)));
        chart
            .draw_series(line.iter().map(|&p| Circle::new(p, 5, color.filled())))
            .map_err(|e| anyhow::anyhow!("cannot draw points: {e}"))?;
    }
    chart
        .configure_series_labels()
        .label_font((FAMILY, 18))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerLeft)
        .draw()
        .map_err(|e| anyhow::anyhow!("cannot draw the legend: {e}"))?;
    Ok(())
}
