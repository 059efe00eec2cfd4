//! `mercury plot NAME.ene`: energies against time, as SVG or PNG (plotters).

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mercury::io::{EneRecord, read_ene};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{expect_extension, stem};

/// Registers the facade's embedded font (`mercury::plot::FONT`) once.
fn register_fonts() -> anyhow::Result<()> {
    mercury::plot::register_fonts().map_err(anyhow::Error::msg)
}

/// Image size in pixels (SVG user units).
pub(crate) const SIZE: (u32, u32) = (1000, 600);

/// One curve of the plot.
struct Series {
    label: &'static str,
    color: RGBColor,
    width: u32,
    value: fn(&EneRecord) -> f64,
}

const SERIES: [Series; 5] = [
    Series { label: "gravitational", color: RGBColor(31, 119, 180), width: 2, value: |r| r.gravitational },
    Series { label: "kinetic", color: RGBColor(255, 127, 14), width: 2, value: |r| r.kinetic },
    Series { label: "rotational", color: RGBColor(44, 160, 44), width: 2, value: |r| r.rotational },
    Series { label: "elastic", color: RGBColor(214, 39, 40), width: 2, value: |r| r.elastic },
    Series { label: "total", color: RGBColor(0, 0, 0), width: 3, value: |r| r.total() },
];

/// A range that contains every finite value of `values`, padded by 5 % (or by 1 unit of
/// the magnitude when all values are equal).
pub(crate) fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()) || span == 0.0 {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Axis labels: plain numbers for moderate ranges, scientific notation otherwise.
pub(crate) fn tick_label(v: f64, range: (f64, f64)) -> String {
    let m = range.0.abs().max(range.1.abs());
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e4).contains(&m) {
        format!("{v:.2e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" { "0".into() } else { s.to_string() }
    }
}

pub(crate) fn draw_energies<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    records: &[EneRecord],
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    root.fill(&WHITE).map_err(e)?;
    let x_range = padded_range(records.iter().map(|r| r.time));
    let x_range = if records.len() > 1 {
        let (a, b) = (records[0].time, records[records.len() - 1].time);
        if b > a { (a, b) } else { x_range }
    } else {
        x_range
    };
    let y_range = padded_range(records.iter().flat_map(|r| SERIES.iter().map(move |s| (s.value)(r))));
    // Headroom for the legend in the upper right corner: the total is usually the top curve.
    let y_range = (y_range.0, y_range.1 + 0.3 * (y_range.1 - y_range.0));
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 28))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
        .map_err(e)?;
    let x_fmt = |v: &f64| tick_label(*v, x_range);
    let y_fmt = |v: &f64| tick_label(*v, y_range);
    chart
        .configure_mesh()
        .x_desc("time")
        .y_desc("energy")
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 20))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for s in &SERIES {
        let points: Vec<(f64, f64)> =
            records.iter().map(|r| (r.time, (s.value)(r))).filter(|(t, v)| t.is_finite() && v.is_finite()).collect();
        let style = s.color.stroke_width(s.width);
        // One path per segment: plotters strokes a wide polyline with miter joins, which
        // on the bitmap backend draw spikes far beyond the data at sharp turns (the kinks of
        // a bouncing ball's energies; plotters-rs/plotters#549). Separate segments have no
        // joins.
        chart
            .draw_series(points.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], style)))
            .map_err(e)?
            .label(s.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], s.color.stroke_width(s.width)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Image formats `plot` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ImageKind {
    Svg,
    Png,
}

fn image_kind(path: &Path) -> anyhow::Result<ImageKind> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("svg") => Ok(ImageKind::Svg),
        Some("png") => Ok(ImageKind::Png),
        _ => bail!("{}: the plot is written as .svg or .png; give one of these extensions", path.display()),
    }
}

/// Draws the energies of `records` into `out` (SVG or PNG by its extension).
pub(crate) fn plot_energies(records: &[EneRecord], title: &str, out: &Path) -> anyhow::Result<()> {
    let kind = image_kind(out)?;
    register_fonts()?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot write {}: cannot create its folder {}", out.display(), dir.display()))?;
    }
    // Backends report a file they cannot create only when they present; try it first.
    std::fs::write(out, b"").with_context(|| format!("cannot write {}", out.display()))?;
    let result = match kind {
        ImageKind::Svg => draw_energies(&SVGBackend::new(out, SIZE).into_drawing_area(), records, title),
        ImageKind::Png => draw_energies(&BitMapBackend::new(out, SIZE).into_drawing_area(), records, title),
    };
    result.map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", out.display()))
}

/// `mercury plot NAME.ene [--out FILE] [--cg NAME.stat]` or `mercury plot NAME.stat`.
pub(crate) fn plot_command(ene: &Path, out: Option<PathBuf>, cg: Option<&Path>) -> anyhow::Result<()> {
    if ene.extension().and_then(|e| e.to_str()) == Some("stat") {
        let out = out.unwrap_or_else(|| crate::cg_plot::default_out(ene));
        return crate::cg_plot::plot_profile(ene, None, &out);
    }
    expect_extension(ene, "ene", "an energy file")?;
    if let Some(stat) = cg {
        let records = read_ene(ene)?;
        let out = out.unwrap_or_else(|| ene.with_extension("png"));
        let title = format!("{}: energies", stem(ene)?);
        return crate::cg_plot::plot_profile(stat, Some((&records, &title)), &out);
    }
    let name = stem(ene)?;
    let records = read_ene(ene)?;
    if records.is_empty() {
        bail!("{}: no energy records to plot", ene.display());
    }
    let out = out.unwrap_or_else(|| ene.with_extension("png"));
    plot_energies(&records, &format!("{name}: energies"), &out)?;
    println!(
        "{}: {} records, t = {} .. {} -> {}",
        ene.display(),
        records.len(),
        records[0].time,
        records[records.len() - 1].time,
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_contain_the_values_and_are_never_empty() {
        assert_eq!(padded_range([0.0, 10.0].into_iter()), (-0.5, 10.5));
        assert_eq!(padded_range([2.0, 2.0].into_iter()), (1.8, 2.2));
        assert_eq!(padded_range([0.0].into_iter()), (-1.0, 1.0));
        assert_eq!(padded_range([f64::NAN].into_iter()), (0.0, 1.0));
        let (a, b) = padded_range([1e-9, 3e-9, f64::INFINITY].into_iter());
        assert!(a < 1e-9 && b > 3e-9 && b < 1e-8);
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.25, (0.0, 1.0)), "0.25");
        assert_eq!(tick_label(2.0, (0.0, 10.0)), "2");
        assert_eq!(tick_label(2.5e-6, (0.0, 4e-6)), "2.50e-6");
        assert_eq!(tick_label(0.0, (0.0, 4e-6)), "0");
    }
}
