//! `mercury plot FILE`: any file mercury writes, as SVG or PNG (plotters).
//!
//! Every file is a table of named columns; `--x` and `--y` pick them (`--y a,b` draws several
//! curves). Defaults per kind:
//!
//! - `NAME.ene`: the five energies (gravitational, kinetic, rotational, elastic, total)
//!   against time;
//! - `NAME.profile`: the flow velocity `vx` against the depth `z` (z up, as a chute's profile
//!   is drawn); any of `z solidFraction density vx vy vz sxx ... kxz`;
//! - `NAME.discharge`: the mass through the outlet against time (`time mass count`);
//! - `NAME.data`: one record (`--record N`, from 0, negative from the end; `--time T`, the
//!   nearest; default the last) as points: `z` against `x` (3D; `y` against `x` in 2D), or any
//!   two columns of a particle line (`x y z vx vy vz r alpha beta gamma wx wy wz info`, 2D
//!   `x y vx vy r theta neg_wz info`) or `index`;
//! - `NAME.track`: `z` against time, one curve per particle (`--id` to choose);
//! - `NAME.stat` (a 1D coarse-grained profile): density and velocity against the resolved
//!   coordinate; `NAME.ene --cg NAME.stat` draws the energies beside it (`cg_plot`).

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mercury::fmt::{count, num};
use mercury::io::flows::{PROFILE_HEADER, read_discharge, read_profile};
use mercury::io::{EneRecord, read_data, read_ene, read_track};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::stem;

/// Options of `mercury plot`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct PlotArgs {
    /// The file: .ene, .profile, .discharge, .data, .track or a 1D .stat
    pub file: PathBuf,
    /// Output image (.svg or .png) [default: NAME.png beside the file]
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Column on the horizontal axis [default: per kind of file, see `mercury plot --help`]
    #[arg(long, value_name = "COLUMN")]
    pub x: Option<String>,
    /// Column(s) on the vertical axis, comma-separated [default: per kind of file]
    #[arg(long, value_name = "COLUMNS", value_delimiter = ',')]
    pub y: Option<Vec<String>>,
    /// .data: the record to draw, from 0 (negative: from the end) [default: the last]
    #[arg(long, value_name = "N", allow_negative_numbers = true, conflicts_with = "time")]
    pub record: Option<i64>,
    /// .data: the record nearest to this time
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub time: Option<f64>,
    /// .track: only these particle ids, comma-separated [default: all]
    #[arg(long, value_name = "IDS", value_delimiter = ',')]
    pub id: Option<Vec<u64>>,
    /// .ene: also draw this coarse-grained profile (a 1D .stat file) beside the energies
    #[arg(long, value_name = "NAME.stat")]
    pub cg: Option<PathBuf>,
}

/// Registers the facade's embedded font (`mercury::plot::FONT`) once.
fn register_fonts() -> anyhow::Result<()> {
    mercury::plot::register_fonts().map_err(anyhow::Error::msg)
}

/// Image size in pixels (SVG user units).
pub(crate) const SIZE: (u32, u32) = (1000, 600);

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Style {
    /// Segments between consecutive points.
    Line,
    /// A marker per point (particles of a record).
    Points,
    /// Both (profile bins).
    LinePoints,
}

/// One curve.
struct Curve {
    label: String,
    color: RGBColor,
    width: u32,
    style: Style,
    points: Vec<(f64, f64)>,
}

/// What is drawn: title, axis labels, curves.
struct Figure {
    title: String,
    x_label: String,
    y_label: String,
    curves: Vec<Curve>,
    /// What the summary line says about the data (`12 records, t = 0 .. 1`).
    summary: String,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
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

/// The energies of `records` as `mercury plot NAME.ene` draws them, on `root` (the left panel
/// of `mercury plot NAME.ene --cg NAME.stat`).
pub(crate) fn draw_energies<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    records: &[EneRecord],
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let t = ene_table(records);
    let ys: Vec<String> =
        ["gravitational", "kinetic", "rotational", "elastic", "total"].iter().map(|s| s.to_string()).collect();
    let curves = curves(Path::new(title), &t, "time", &ys, Style::Line).map_err(|e| e.to_string())?;
    let fig = Figure {
        title: title.to_string(),
        curves,
        y_label: "energy".into(),
        x_label: "time".into(),
        summary: String::new(),
    };
    draw(root, &fig)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    root.fill(&WHITE).map_err(e)?;
    let x_range = padded_range(fig.curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)));
    // A time axis starts and ends at the data.
    let x_range = if fig.x_label == "time" {
        let (a, b) = fig
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .filter(|t| t.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| (a.min(t), b.max(t)));
        if b > a { (a, b) } else { x_range }
    } else {
        x_range
    };
    let y_range = padded_range(fig.curves.iter().flat_map(|c| c.points.iter().map(|p| p.1)));
    // Headroom for the legend in the upper right corner.
    let legend = fig.curves.len() > 1;
    let y_range = if legend { (y_range.0, y_range.1 + 0.3 * (y_range.1 - y_range.0)) } else { y_range };
    let mut chart = ChartBuilder::on(root)
        .caption(&fig.title, ("sans-serif", 28))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
        .map_err(e)?;
    let x_fmt = |v: &f64| tick_label(*v, x_range);
    let y_fmt = |v: &f64| tick_label(*v, y_range);
    chart
        .configure_mesh()
        .x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 20))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for c in &fig.curves {
        let points: Vec<(f64, f64)> =
            c.points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
        let style = c.color.stroke_width(c.width);
        let (color, width) = (c.color, c.width);
        let series = match c.style {
            // One path per segment: plotters strokes a wide polyline with miter joins, which
            // on the bitmap backend draw spikes far beyond the data at sharp turns (the kinks
            // of a bouncing ball's energies; plotters-rs/plotters#549). Separate segments have
            // no joins.
            Style::Line | Style::LinePoints => {
                if c.style == Style::LinePoints {
                    chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled()))).map_err(e)?;
                }
                chart.draw_series(points.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], style))).map_err(e)?
            }
            Style::Points => chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled()))).map_err(e)?,
        };
        if legend {
            series
                .label(c.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(width)));
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(e)?;
    }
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

/// Draws `fig` into `out` (SVG or PNG by its extension).
fn render(fig: &Figure, out: &Path) -> anyhow::Result<()> {
    let kind = image_kind(out)?;
    register_fonts()?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot write {}: cannot create its folder {}", out.display(), dir.display()))?;
    }
    // Backends report a file they cannot create only when they present; try it first.
    std::fs::write(out, b"").with_context(|| format!("cannot write {}", out.display()))?;
    let result = match kind {
        ImageKind::Svg => draw(&SVGBackend::new(out, SIZE).into_drawing_area(), fig),
        ImageKind::Png => draw(&BitMapBackend::new(out, SIZE).into_drawing_area(), fig),
    };
    result.map_err(|e| anyhow::anyhow!("cannot draw {}: {e}", out.display()))
}

/// A table of named columns, one row per point.
struct Table {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn index(&self, path: &Path, name: &str) -> anyhow::Result<usize> {
        match self.columns.iter().position(|c| c == name) {
            Some(i) => Ok(i),
            None => bail!("{}: no column `{name}`; its columns are {}", path.display(), self.columns.join(", ")),
        }
    }

    /// The points `(x, y)` of two columns.
    fn points(&self, path: &Path, x: &str, y: &str) -> anyhow::Result<Vec<(f64, f64)>> {
        let (i, j) = (self.index(path, x)?, self.index(path, y)?);
        Ok(self.rows.iter().map(|r| (r[i], r[j])).collect())
    }
}

fn ene_table(records: &[EneRecord]) -> Table {
    let columns = ["time", "gravitational", "kinetic", "rotational", "elastic", "total", "comx", "comy", "comz"];
    let rows = records
        .iter()
        .map(|r| {
            let c = r.center_of_mass;
            vec![r.time, r.gravitational, r.kinetic, r.rotational, r.elastic, r.total(), c.x, c.y, c.z]
        })
        .collect();
    Table { columns: columns.iter().map(|s| s.to_string()).collect(), rows }
}

/// The energies' colours (the total black and wider).
fn energy_color(name: &str) -> Option<(RGBColor, u32)> {
    Some(match name {
        "gravitational" => (PALETTE[0], 2),
        "kinetic" => (PALETTE[1], 2),
        "rotational" => (PALETTE[2], 2),
        "elastic" => (PALETTE[3], 2),
        "total" => (RGBColor(0, 0, 0), 3),
        _ => return None,
    })
}

/// Curves of columns `ys` against `x` of `table`.
fn curves(path: &Path, table: &Table, x: &str, ys: &[String], style: Style) -> anyhow::Result<Vec<Curve>> {
    let mut out = Vec::new();
    for (k, y) in ys.iter().enumerate() {
        let (color, width) = energy_color(y).unwrap_or((PALETTE[k % PALETTE.len()], 2));
        out.push(Curve { label: y.clone(), color, width, style, points: table.points(path, x, y)? });
    }
    Ok(out)
}

fn figure(args: &PlotArgs) -> anyhow::Result<Figure> {
    let path = &args.file;
    let name = stem(path)?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let ys = |default: &[&str]| -> Vec<String> {
        args.y.clone().unwrap_or_else(|| default.iter().map(|s| s.to_string()).collect())
    };
    let x_of = |default: &str| args.x.clone().unwrap_or_else(|| default.to_string());
    let y_label = |ys: &[String], default: &str| if args.y.is_some() { ys.join(", ") } else { default.to_string() };
    if !path.exists() {
        bail!("{}: no such file", path.display());
    }
    if ext != "data" && (args.record.is_some() || args.time.is_some()) {
        bail!("{}: --record and --time choose a record of a .data file", path.display());
    }
    if ext != "track" && args.id.is_some() {
        bail!("{}: --id chooses particles of a .track file", path.display());
    }
    let fig = match ext {
        "ene" => {
            let records = read_ene(path)?;
            if records.is_empty() {
                bail!("{}: no energy records to plot", path.display());
            }
            let t = ene_table(&records);
            let (x, ys) = (x_of("time"), ys(&["gravitational", "kinetic", "rotational", "elastic", "total"]));
            Figure {
                title: format!("{name}: energies"),
                curves: curves(path, &t, &x, &ys, Style::Line)?,
                y_label: y_label(&ys, "energy"),
                x_label: x,
                summary: time_summary(records.len(), records[0].time, records[records.len() - 1].time),
            }
        }
        "profile" => {
            let rows = read_profile(path)?;
            if rows.is_empty() {
                bail!("{}: no profile bins to plot", path.display());
            }
            // Depth up: the quantity against z.
            let (x, ys) = (x_of("vx"), ys(&["z"]));
            // A bin no particle reached has no velocity or stress (the file writes 0 there):
            // drawn at 0 it would look like a flow at rest above the surface. Empty bins stay
            // where a zero is a measurement (solid fraction, density against depth).
            let mass_only =
                std::iter::once(&x).chain(&ys).all(|c| ["z", "solidFraction", "density"].contains(&c.as_str()));
            let shown: Vec<_> = rows.iter().filter(|r| mass_only || r.solid_fraction > 0.0).collect();
            if shown.is_empty() {
                bail!("{}: every profile bin is empty (no particle reached them)", path.display());
            }
            let empty = rows.len() - shown.len();
            let t = Table {
                columns: PROFILE_HEADER.split(' ').map(str::to_string).collect(),
                rows: shown
                    .iter()
                    .map(|r| {
                        let mut v = vec![r.z, r.solid_fraction, r.density];
                        v.extend(r.velocity);
                        v.extend(r.stress);
                        v.extend(r.kinetic);
                        v
                    })
                    .collect(),
            };
            let summary = if empty > 0 {
                format!("{} ({empty} empty, not drawn)", count(rows.len(), "bin"))
            } else {
                count(rows.len(), "bin")
            };
            Figure {
                title: format!("{name}: depth profile"),
                curves: curves(path, &t, &x, &ys, Style::LinePoints)?,
                y_label: y_label(&ys, "z"),
                x_label: x,
                summary,
            }
        }
        "discharge" => {
            let d = read_discharge(path)?;
            if d.records.is_empty() {
                bail!("{}: no discharge records to plot (no particle left through the outlet)", path.display());
            }
            let t = Table {
                columns: ["time", "mass", "count"].iter().map(|s| s.to_string()).collect(),
                rows: d.records.iter().map(|r| vec![r.time, r.mass, r.count as f64]).collect(),
            };
            let (x, ys) = (x_of("time"), ys(&["mass"]));
            let (first, last) = (&d.records[0], &d.records[d.records.len() - 1]);
            Figure {
                title: format!("{name}: discharge"),
                curves: curves(path, &t, &x, &ys, Style::Line)?,
                y_label: y_label(&ys, "mass discharged"),
                x_label: x,
                summary: time_summary(d.records.len(), first.time, last.time),
            }
        }
        "data" => {
            let records = read_data(path)?;
            let n = records.len() as i64;
            let k = match (args.record, args.time) {
                (Some(r), _) => {
                    let k = if r < 0 { n + r } else { r };
                    if !(0..n).contains(&k) {
                        bail!("{}: --record {r}: the file has {} (0 .. {})", path.display(), count(n, "record"), n - 1);
                    }
                    k as usize
                }
                (None, Some(t)) => records
                    .iter()
                    .enumerate()
                    .min_by(|a, b| (a.1.time - t).abs().total_cmp(&(b.1.time - t).abs()))
                    .map_or(0, |(i, _)| i),
                (None, None) => records.len() - 1,
            };
            let rec = &records[k];
            let mut columns: Vec<String> = rec.columns().iter().map(|s| s.to_string()).collect();
            columns.push("index".into());
            let rows = rec
                .rows
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let mut v = r.clone();
                    v.push(i as f64);
                    v
                })
                .collect();
            let t = Table { columns, rows };
            let two_d = rec.columns().len() == 8;
            let (x, ys) = (x_of("x"), ys(&[if two_d { "y" } else { "z" }]));
            Figure {
                title: format!("{name}: record {k} of {n}, t = {}", num(rec.time)),
                curves: curves(path, &t, &x, &ys, Style::Points)?,
                y_label: ys.join(", "),
                x_label: x,
                summary: format!("record {k} (t = {}), {}", num(rec.time), count(rec.rows.len(), "particle")),
            }
        }
        "track" => {
            let rows = read_track(path)?;
            let mut ids: Vec<u64> = rows.iter().map(|r| r.id).collect();
            ids.sort_unstable();
            ids.dedup();
            if let Some(want) = &args.id {
                if let Some(missing) = want.iter().find(|i| !ids.contains(i)) {
                    bail!("{}: no particle id {missing} in the file (ids {:?})", path.display(), ids);
                }
                ids.retain(|i| want.contains(i));
            }
            if ids.is_empty() {
                bail!("{}: no track records to plot", path.display());
            }
            let (x, ys) = (x_of("time"), ys(&["z"]));
            let mut out = Vec::new();
            for (k, id) in ids.iter().enumerate() {
                for (m, y) in ys.iter().enumerate() {
                    let mut pts = Vec::new();
                    for r in rows.iter().filter(|r| r.id == *id) {
                        let col = |c: &str| {
                            r.column(c).with_context(|| {
                                format!(
                                    "{}: no column `{c}`; its columns are {}",
                                    path.display(),
                                    mercury::io::track::TRACK_HEADER.replace(' ', ", ")
                                )
                            })
                        };
                        pts.push((col(&x)?, col(y)?));
                    }
                    let label = if ys.len() > 1 { format!("id {id}: {y}") } else { format!("id {id}") };
                    let color = PALETTE[(k * ys.len() + m) % PALETTE.len()];
                    out.push(Curve { label, color, width: 2, style: Style::Line, points: pts });
                }
            }
            let (t0, t1) =
                rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r.time), b.max(r.time)));
            Figure {
                title: format!("{name}: particle track"),
                curves: out,
                y_label: ys.join(", "),
                x_label: x,
                summary: format!("{}, t = {} .. {}", count(ids.len(), "particle"), num(t0), num(t1)),
            }
        }
        other => bail!(
            "{}: cannot plot {}; expected .ene, .profile, .discharge, .data or .track",
            path.display(),
            if other.is_empty() { "a file without extension".to_string() } else { format!("a .{other} file") }
        ),
    };
    Ok(fig)
}

fn time_summary(n: usize, t0: f64, t1: f64) -> String {
    format!("{}, t = {} .. {}", count(n, "record"), num(t0), num(t1))
}

/// `mercury plot FILE [--x COLUMN] [--y COLUMNS] [--record N | --time T] [--id IDS] [--out FILE]`.
pub(crate) fn plot_command(args: &PlotArgs) -> anyhow::Result<()> {
    let path = &args.file;
    let ext = path.extension().and_then(|e| e.to_str());
    if ext == Some("stat") {
        let out = args.out.clone().unwrap_or_else(|| crate::cg_plot::default_out(path));
        return crate::cg_plot::plot_profile(path, None, &out);
    }
    if let Some(stat) = &args.cg {
        if ext != Some("ene") {
            bail!("{}: --cg draws a .stat profile beside the energies of a .ene file", path.display());
        }
        let records = read_ene(path)?;
        if records.is_empty() {
            bail!("{}: no energy records to plot", path.display());
        }
        let out = args.out.clone().unwrap_or_else(|| path.with_extension("png"));
        let title = format!("{}: energies", stem(path)?);
        return crate::cg_plot::plot_profile(stat, Some((&records, &title)), &out);
    }
    let fig = figure(args)?;
    let out = args.out.clone().unwrap_or_else(|| args.file.with_extension("png"));
    render(&fig, &out)?;
    println!("{}: {} -> {}", args.file.display(), fig.summary, out.display());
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
