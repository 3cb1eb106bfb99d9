//! Learning-curve figures with plotters: evaluation success against env
//! steps, the mean over seeds with a ±1 std band, one line per series (the
//! reproduction: per algorithm and variant, one figure per task and env
//! physics; `piper plot`: per labelled group of `metrics.csv` files), as
//! SVG and PNG. The PNG's
//! text is drawn with the committed DejaVu Sans (`deploy/assets/fonts`,
//! rendered by ab_glyph: no system font libraries).

use super::aggregate::CurvePoint;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// `"<name> (<n> seed[s])"`, the legend text of a series over `n` seeds.
pub fn seeds_label(name: &str, n: usize) -> String {
    format!("{name} ({n} seed{})", if n == 1 { "" } else { "s" })
}

const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Line colours, in series order.
const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
];

/// One line of a figure, with its band.
pub struct Series<'a> {
    /// The legend's text.
    pub label: String,
    /// Mean and std over the seeds per evaluation.
    pub curve: &'a [CurvePoint],
}

/// One figure.
pub struct Figure<'a> {
    /// First title line.
    pub title: String,
    /// Second line (budget, demonstrations).
    pub subtitle: String,
    /// The lines drawn.
    pub series: Vec<Series<'a>>,
}

fn register_font() -> Result<()> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        result = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| anyhow!("the embedded DejaVuSans.ttf is not a valid font"));
    });
    result
}

/// Writes `<stem>.svg` and `<stem>.png`.
pub fn write(fig: &Figure<'_>, stem: &Path) -> Result<()> {
    register_font()?;
    let size = (960, 600);
    let svg = stem.with_extension("svg");
    draw(SVGBackend::new(&svg, size).into_drawing_area(), fig)
        .map_err(|e| anyhow!("draw {}: {e}", svg.display()))?;
    let png = stem.with_extension("png");
    draw(BitMapBackend::new(&png, size).into_drawing_area(), fig)
        .map_err(|e| anyhow!("draw {}: {e}", png.display()))?;
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure<'_>) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root
        .titled(&fig.title, ("sans-serif", 22).into_font().color(&BLACK))
        .map_err(e)?;
    let x_max = fig
        .series
        .iter()
        .flat_map(|c| c.curve.last().map(|p| p.env_steps))
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.subtitle, ("sans-serif", 15).into_font().color(&BLACK))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..x_max, 0f64..100f64)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("env steps")
        .y_desc("evaluation success (%)")
        .x_label_formatter(&|x| {
            if x_max >= 10_000.0 {
                format!("{:.0}k", x / 1000.0)
            } else {
                format!("{x:.0}")
            }
        })
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    for (i, series) in fig.series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let pts: Vec<(f64, f64, f64)> = series
            .curve
            .iter()
            .map(|p| (p.env_steps as f64, p.mean_pct, p.std_pp))
            .collect();
        let band: Vec<(f64, f64)> = pts
            .iter()
            .map(|&(x, m, s)| (x, (m + s).min(100.0)))
            .chain(pts.iter().rev().map(|&(x, m, s)| (x, (m - s).max(0.0))))
            .collect();
        if pts.iter().any(|p| p.2 > 0.0) {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    color.mix(0.18).filled(),
                )))
                .map_err(e)?;
        }
        let label = series.label.clone();
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|&(x, m, _)| (x, m)),
                color.stroke_width(2),
            ))
            .map_err(e)?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}
