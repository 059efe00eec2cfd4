//! `mercury plot NAME.stat` and `mercury plot NAME.ene --cg NAME.stat`: a coarse-grained
//! depth profile (density and velocity against the one resolved coordinate of a `.stat`
//! file, its last block), alone or to the right of the energies.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mercury::io::EneRecord;
use mercury::io::cg::{StatFile, read_stat};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{SIZE, draw_energies, padded_range, tick_label};

/// The profile of a `.stat` file: the coordinate's name and, per point of the last block,
/// (coordinate, density, velocity x, y, z).
pub(crate) struct Profile {
    axis: String,
    points: Vec<(f64, f64, [f64; 3])>,
}

/// Reads the last block of a 1D `.stat` file.
pub(crate) fn profile(path: &Path, s: &StatFile) -> anyhow::Result<Profile> {
    let coords: Vec<&String> = s.names.iter().skip(1).take_while(|n| ["x", "y", "z"].contains(&n.as_str())).collect();
    if coords.len() != 1 {
        bail!(
            "{}: a profile needs exactly one resolved coordinate (a grid like 0,0,N), this file has {}",
            path.display(),
            coords.len()
        );
    }
    let col = |n: &str| s.column(n).with_context(|| format!("{}: no column {n}", path.display()));
    let (rho, vx, vy, vz) = (col("Density")?, col("VelocityX")?, col("VelocityY")?, col("VelocityZ")?);
    let Some(last) = s.rows.last() else { bail!("{}: no rows to plot", path.display()) };
    let t = last[0];
    let points = s.rows.iter().filter(|r| r[0] == t).map(|r| (r[1], r[rho], [r[vx], r[vy], r[vz]])).collect();
    Ok(Profile { axis: coords[0].clone(), points })
}

const COLORS: [RGBColor; 3] = [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44)];

/// One panel: `series` (label, colour, values) against the coordinate (vertical axis).
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Profile,
    title: &str,
    xdesc: &str,
    series: &[(&str, RGBColor, Vec<f64>)],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    let x_range = padded_range(series.iter().flat_map(|s| s.2.iter().copied()));
    let y_range = padded_range(p.points.iter().map(|q| q.0));
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
        .map_err(e)?;
    let xf = |v: &f64| tick_label(*v, x_range);
    let yf = |v: &f64| tick_label(*v, y_range);
    chart
        .configure_mesh()
        .x_desc(xdesc)
        .y_desc(&p.axis)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for (label, color, values) in series {
        let pts: Vec<(f64, f64)> = p
            .points
            .iter()
            .zip(values)
            .map(|(q, &v)| (v, q.0))
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .collect();
        let c = *color;
        chart
            .draw_series(pts.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], c.stroke_width(2))))
            .map_err(e)?
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2)));
    }
    if series.len() > 1 {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    ene: Option<(&[EneRecord], &str)>,
    p: &Profile,
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (left, right) = match ene {
        Some(_) => {
            let (w, _) = root.dim_in_pixel();
            let (l, r) = root.split_horizontally(w / 2);
            (Some(l), r)
        }
        None => (None, root.clone()),
    };
    if let (Some(l), Some((records, etitle))) = (left, ene) {
        draw_energies(&l, records, etitle)?;
    }
    let (w, _) = right.dim_in_pixel();
    let (a, b) = right.split_horizontally(w / 2);
    let rho: Vec<f64> = p.points.iter().map(|q| q.1).collect();
    panel(&a, p, &format!("{title}: density"), "density", &[("density", COLORS[0], rho)])?;
    let vel: Vec<(&str, RGBColor, Vec<f64>)> = ["vx", "vy", "vz"]
        .iter()
        .enumerate()
        .map(|(k, l)| (*l, COLORS[k], p.points.iter().map(|q| q.2[k]).collect()))
        .collect();
    panel(&b, p, &format!("{title}: velocity"), "velocity", &vel)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Draws the profile of `stat` (to the right of the energies of `ene`, if given) into `out`.
pub(crate) fn plot_profile(stat: &Path, ene: Option<(&[EneRecord], &str)>, out: &Path) -> anyhow::Result<()> {
    let s = read_stat(stat)?;
    let p = profile(stat, &s)?;
    let name = crate::stem(stat)?;
    mercury::plot::register_fonts().map_err(anyhow::Error::msg)?;
    let png = match out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => true,
        Some("svg") => false,
        _ => bail!("{}: the plot is written as .svg or .png; give one of these extensions", out.display()),
    };
    std::fs::write(out, b"").with_context(|| format!("cannot write {}", out.display()))?;
    let size = if ene.is_some() { (2 * SIZE.0, SIZE.1) } else { SIZE };
    let r = if png {
        draw(&BitMapBackend::new(out, size).into_drawing_area(), ene, &p, &name)
    } else {
        draw(&SVGBackend::new(out, size).into_drawing_area(), ene, &p, &name)
    };
    r.map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", out.display()))?;
    println!("{}: profile along {} ({} points) -> {}", stat.display(), p.axis, p.points.len(), out.display());
    Ok(())
}

/// The default image of a `.stat` plot: NAME.png beside it.
pub(crate) fn default_out(stat: &Path) -> PathBuf {
    stat.with_extension("png")
}
