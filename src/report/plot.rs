//! Publication-quality plots that render on a fresh machine.
//!
//! Text is rendered by plotters' pure-Rust `ab_glyph` backend with the DejaVu Sans font that is
//! compiled into the binary (`src/report/fonts/DejaVuSans.ttf`, licence beside it), so no system font libraries
//! (fontconfig, freetype) and no installed fonts are needed.
//!
//! Every plot function writes both `<stem>.png` and `<stem>.svg` atomically (the PNG is encoded
//! to a temporary file beside the target and renamed; the SVG is rendered to memory and written
//! with [`write_atomic`]), and returns their paths. [`render_rgb`] renders any [`Figure`] into an
//! in-memory RGB buffer, which is what the PNG contains.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

use super::output::{commit_temp, create_temp_beside, write_atomic};
pub use crate::error::PlotError;
use plotters::chart::MeshStyle;
use plotters::coord::combinators::IntoLogRange;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

mod region;
pub use region::{feasible_polygons, feasible_region, zero_contour, ContourSegment};

/// Font family name under which the bundled font is registered.
pub(crate) const FONT: &str = "sans-serif";

static FONT_BYTES: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");
static FONT_ONCE: Once = Once::new();
static FONT_OK: AtomicBool = AtomicBool::new(false);

/// Registers the bundled DejaVu Sans as plotters' `"sans-serif"` font (once per process).
/// Called by every plot function; public so callers drawing their own charts can use it too.
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    FONT_ONCE.call_once(|| {
        let ok = plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok();
        FONT_OK.store(ok, Ordering::SeqCst);
    });
    if FONT_OK.load(Ordering::SeqCst) {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

fn invalid(title: &str, reason: impl Into<String>) -> PlotError {
    PlotError::InvalidData {
        title: title.to_string(),
        reason: reason.into(),
    }
}

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SeriesStyle {
    /// A solid line; NaN points break the line.
    #[default]
    Line,
    /// Markers only.
    Points,
    /// A line with markers.
    LinePoints,
    /// A dashed line (a model against measured data drawn solid).
    Dashed,
    /// A reference line (a required value, a limit): dashed, dark grey.
    Reference,
}

/// One named data series of a [`LinePlot`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub style: SeriesStyle,
}

impl Series {
    /// A series drawn as a line.
    pub fn line(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            name: name.into(),
            x,
            y,
            style: SeriesStyle::Line,
        }
    }

    /// This series drawn in `style`.
    pub fn styled(mut self, style: SeriesStyle) -> Self {
        self.style = style;
        self
    }

    /// A horizontal reference line at `y` from `x0` to `x1`.
    pub fn reference(name: impl Into<String>, x0: f64, x1: f64, y: f64) -> Self {
        Series::line(name, vec![x0, x1], vec![y, y]).styled(SeriesStyle::Reference)
    }
}

/// An x-y chart of one or more series with a legend.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinePlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Logarithmic x axis (points with x <= 0 are skipped).
    pub log_x: bool,
    /// The y axis starts at 0 (for quantities that cannot be negative: a level, a count).
    pub y_from_zero: bool,
}

/// A bar per category (months, histogram bins), its value label above it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BarChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub categories: Vec<String>,
    pub values: Vec<f64>,
    /// The text above each bar (empty: none).
    pub labels: Vec<String>,
    /// The y axis ends at least at this value (100 for a percentage).
    pub y_max: Option<f64>,
}

/// One panel of [`stacked_time_series`]: a y-axis label and named series sampled at the shared
/// time vector.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    pub y_label: String,
    pub series: Vec<(String, Vec<f64>)>,
}

/// A colour map of cell values on a (possibly non-uniform) grid of cell centres.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Heatmap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_centres: Vec<f64>,
    pub y_centres: Vec<f64>,
    /// `values[j][i]` is the cell at `(x_centres[i], y_centres[j])`; `None` is left blank.
    pub values: Vec<Vec<Option<f64>>>,
    pub colorbar_label: String,
    /// Write each cell's value into the cell.
    pub annotate: bool,
}

/// A design-space map: shaded feasible region, zero contours of constraint functions and an
/// optional marked point (e.g. the optimum).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RegionPlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// `feasible[j][i]` for the grid point `(x[i], y[j])`; may be empty (no shading).
    pub feasible: Vec<Vec<bool>>,
    /// `(constraint name, g)` with `g[j][i] = g(x[i], y[j])`; the curve `g = 0` is drawn.
    pub boundaries: Vec<(String, Vec<Vec<f64>>)>,
    /// `(x, y, label)` of a point to mark.
    pub marker: Option<(f64, f64, String)>,
}

/// Any of the figures this module draws, for [`render_rgb`].
#[derive(Debug, Clone, Copy)]
pub enum Figure<'a> {
    Line(&'a LinePlot),
    Stacked {
        title: &'a str,
        t: &'a [f64],
        panels: &'a [Panel],
    },
    Heatmap(&'a Heatmap),
    Region(&'a RegionPlot),
    Bar(&'a BarChart),
}

impl Figure<'_> {
    /// The figure's title.
    pub fn title(&self) -> &str {
        match self {
            Figure::Line(s) => &s.title,
            Figure::Stacked { title, .. } => title,
            Figure::Heatmap(s) => &s.title,
            Figure::Region(s) => &s.title,
            Figure::Bar(s) => &s.title,
        }
    }

    /// Default image size in pixels (also the SVG's size).
    pub fn default_size(&self) -> (u32, u32) {
        match self {
            Figure::Line(_) => (1200, 800),
            Figure::Stacked { panels, .. } => (1200, 90 + 240 * panels.len().max(1) as u32),
            Figure::Heatmap(_) => (1200, 900),
            Figure::Region(_) => (1300, 900),
            Figure::Bar(_) => (1200, 800),
        }
    }
}

/// Paths of the two files a plot function wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotFiles {
    pub png: PathBuf,
    pub svg: PathBuf,
}

/// `stem` with `ext` appended (`"out/a.b"` + `"png"` gives `"out/a.b.png"`, unlike
/// `Path::with_extension`).
fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_os_string();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Writes `<stem>.png` and `<stem>.svg` of a line chart.
pub fn line_plot(stem: &Path, spec: &LinePlot) -> Result<PlotFiles, PlotError> {
    save_figure(stem, Figure::Line(spec))
}

/// Writes `<stem>.png` and `<stem>.svg` of vertically stacked panels sharing the time axis
/// `t` (labelled "Time [s]" under the bottom panel). Every series must have `t.len()` samples.
pub fn stacked_time_series(
    stem: &Path,
    title: &str,
    t: &[f64],
    panels: &[Panel],
) -> Result<PlotFiles, PlotError> {
    save_figure(stem, Figure::Stacked { title, t, panels })
}

/// Writes `<stem>.png` and `<stem>.svg` of a heatmap with a viridis colorbar.
pub fn heatmap(stem: &Path, spec: &Heatmap) -> Result<PlotFiles, PlotError> {
    save_figure(stem, Figure::Heatmap(spec))
}

/// Writes `<stem>.png` and `<stem>.svg` of a bar chart.
pub fn bar_chart(stem: &Path, spec: &BarChart) -> Result<PlotFiles, PlotError> {
    save_figure(stem, Figure::Bar(spec))
}

/// Writes `<stem>.png` and `<stem>.svg` of a feasible-region map with constraint boundaries.
pub fn region_plot(stem: &Path, spec: &RegionPlot) -> Result<PlotFiles, PlotError> {
    save_figure(stem, Figure::Region(spec))
}

/// Renders `fig` into a new RGB buffer (`3 * width * height` bytes, row-major), exactly as it
/// is written to the PNG.
pub fn render_rgb(fig: Figure<'_>, (w, h): (u32, u32)) -> Result<Vec<u8>, PlotError> {
    ensure_font()?;
    validate(fig)?;
    let mut buf = vec![255u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw_figure(&root, fig)?;
        root.present().map_err(|e| draw_err(fig.title(), e))?;
    }
    Ok(buf)
}

/// Renders `fig` to SVG text.
pub(crate) fn render_svg(fig: Figure<'_>, (w, h): (u32, u32)) -> Result<String, PlotError> {
    ensure_font()?;
    validate(fig)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw_figure(&root, fig)?;
        root.present().map_err(|e| draw_err(fig.title(), e))?;
    }
    Ok(svg)
}

/// Renders `fig` at its default size and writes `<stem>.png` and `<stem>.svg` atomically.
pub(crate) fn save_figure(stem: &Path, fig: Figure<'_>) -> Result<PlotFiles, PlotError> {
    let size = fig.default_size();
    let rgb = render_rgb(fig, size)?;
    let svg = render_svg(fig, size)?;
    let files = PlotFiles {
        png: with_ext(stem, "png"),
        svg: with_ext(stem, "svg"),
    };
    write_png_atomic(&files.png, &rgb, size, fig.title())?;
    write_atomic(&files.svg, svg.as_bytes())?;
    Ok(files)
}

/// Encodes an RGB buffer as PNG (via plotters' bitmap encoder) into a temporary `.png` file
/// beside `path`, then fsyncs and renames it.
fn write_png_atomic(
    path: &Path,
    rgb: &[u8],
    (w, h): (u32, u32),
    title: &str,
) -> Result<(), PlotError> {
    let (tmp, file) = create_temp_beside(path, ".png")?;
    drop(file);
    let encoded = (|| {
        let backend = BitMapBackend::new(&tmp, (w, h));
        let root = backend.into_drawing_area();
        root.draw(
            &BitMapElement::<(i32, i32)>::with_ref((0, 0), (w, h), rgb)
                .ok_or_else(|| invalid(title, "RGB buffer has the wrong size"))?,
        )
        .map_err(|e| draw_err(title, e))?;
        root.present().map_err(|e| draw_err(title, e))
    })();
    if let Err(e) = encoded {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    commit_temp(&tmp, path)?;
    Ok(())
}

/// The axis titles and the tick and title fonts every full-size chart uses.
fn axis_text<'a, 'b, 'm, X: Ranged, Y: Ranged, DB: DrawingBackend<ErrorType: 'static>>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
    x_label: &str,
    y_label: &str,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB> {
    mesh.x_desc(x_label)
        .y_desc(y_label)
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(DESC_SIZE))
}

/// A legend swatch of a line: 24 px of the series' stroke at the legend entry's point.
fn line_swatch((x, y): (i32, i32), color: RGBColor, width: u32) -> PathElement<(i32, i32)> {
    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(width))
}

fn draw_err<E: std::error::Error + Send + Sync + 'static>(
    title: &str,
    e: plotters::drawing::DrawingAreaErrorKind<E>,
) -> PlotError {
    PlotError::Draw {
        title: title.to_string(),
        source: Box::new(e),
    }
}

// ---------------------------------------------------------------------------------------------
// Styling helpers

const TITLE_SIZE: f64 = 30.0;
const DESC_SIZE: f64 = 22.0;
const TICK_SIZE: f64 = 17.0;
const LEGEND_SIZE: f64 = 17.0;

/// Colour-blind-safe qualitative palette (Okabe & Ito 2008, with black last).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(140, 140, 40),
    RGBColor(0, 0, 0),
];

/// The `i`-th colour of the qualitative palette (cycling).
pub(crate) fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// Viridis colormap samples (matplotlib's `viridis` at 0, 0.1, ..., 1).
const VIRIDIS: [(u8, u8, u8); 11] = [
    (68, 1, 84),
    (72, 36, 117),
    (65, 68, 135),
    (53, 95, 141),
    (42, 120, 142),
    (33, 145, 140),
    (34, 168, 132),
    (68, 191, 112),
    (122, 209, 81),
    (189, 223, 38),
    (253, 231, 37),
];

/// Viridis colour at `t` in `[0, 1]` (clamped; NaN maps to 0), linearly interpolated between
/// tabulated samples.
pub fn viridis(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let lerp = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Compact tick label: up to 4 significant digits, trailing zeros removed, scientific
/// notation for very large or small magnitudes; values within `zero_tol` of 0 print as "0".
pub(crate) fn format_tick(v: f64, zero_tol: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v.abs() <= zero_tol {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = trim_zeros(m);
        return format!("{m}e{e}");
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    trim_zeros(&format!("{v:.digits$}"))
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// Finite min/max of `values`, or `None` if there are none.
fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// An axis range the tick generator can handle: finite ends, a finite span that is not lost
/// in the ends' rounding (plotters steps through ticks and would never finish otherwise).
fn check_axis(title: &str, r: &Range<f64>) -> Result<(), PlotError> {
    let span = r.end - r.start;
    let scale = r.start.abs().max(r.end.abs());
    if r.start.is_finite() && r.end.is_finite() && span.is_finite() && span > scale * 1e-12 {
        Ok(())
    } else {
        Err(invalid(
            title,
            format!(
                "the axis range {} to {} cannot be drawn (values beyond the plottable range)",
                r.start, r.end
            ),
        ))
    }
}

/// Pads a linear range by `frac` of its span on both sides; a constant value `v` is widened
/// to `v +/- 0.1 |v|` (or `+/- 1` when `v == 0`).
fn pad_linear((lo, hi): (f64, f64), frac: f64) -> Range<f64> {
    if hi > lo {
        let d = (hi - lo) * frac;
        (lo - d)..(hi + d)
    } else {
        let half = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - half)..(hi + half)
    }
}

/// Pads a positive range multiplicatively for a log axis.
fn pad_log((lo, hi): (f64, f64), frac: f64) -> Range<f64> {
    if hi > lo {
        let f = (hi / lo).powf(frac);
        (lo / f)..(hi * f)
    } else {
        (lo / 2.0)..(hi * 2.0)
    }
}

/// Splits `(x, y)` points into runs of consecutive finite points (gaps at non-finite values).
fn finite_runs(x: &[f64], y: &[f64], keep_x: impl Fn(f64) -> bool) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for (&a, &b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() && keep_x(a) {
            cur.push((a, b));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

// ---------------------------------------------------------------------------------------------
// Validation (done before any file is written)

/// A bar chart's checks: bars, as many categories (and labels, if any), values finite >= 0.
fn validate_bars(s: &BarChart) -> Result<(), PlotError> {
    let title = &s.title;
    if s.values.is_empty() {
        return Err(invalid(title, "no bars"));
    }
    if s.categories.len() != s.values.len()
        || !(s.labels.is_empty() || s.labels.len() == s.values.len())
    {
        return Err(invalid(
            title,
            format!(
                "{} categories and {} labels for {} bars",
                s.categories.len(),
                s.labels.len(),
                s.values.len()
            ),
        ));
    }
    if let Some(v) = s.values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(invalid(
            title,
            format!("bar value {v} is not finite and >= 0"),
        ));
    }
    Ok(())
}

/// A line chart's checks: series, each with as many x as y values, and finite ranges.
fn validate_line(s: &LinePlot) -> Result<(), PlotError> {
    let title = &s.title;
    if s.series.is_empty() {
        return Err(invalid(title, "no series"));
    }
    for se in &s.series {
        if se.x.len() != se.y.len() {
            return Err(invalid(
                title,
                format!(
                    "series {:?} has {} x values but {} y values",
                    se.name,
                    se.x.len(),
                    se.y.len()
                ),
            ));
        }
    }
    line_ranges(s).map(|_| ())
}

/// Stacked panels' checks: panels, a finite time, and per panel series as long as the time
/// with some finite value.
fn validate_stacked(title: &str, t: &[f64], panels: &[Panel]) -> Result<(), PlotError> {
    if panels.is_empty() {
        return Err(invalid(title, "no panels"));
    }
    finite_range(t.iter().copied())
        .ok_or_else(|| invalid(title, "the time vector has no finite values"))?;
    for (k, p) in panels.iter().enumerate() {
        if p.series.is_empty() {
            return Err(invalid(
                title,
                format!("panel {k} ({:?}) has no series", p.y_label),
            ));
        }
        for (name, y) in &p.series {
            if y.len() != t.len() {
                return Err(invalid(
                    title,
                    format!(
                        "series {name:?} has {} samples but t has {}",
                        y.len(),
                        t.len()
                    ),
                ));
            }
        }
        finite_range(p.series.iter().flat_map(|(_, y)| y.iter().copied())).ok_or_else(|| {
            invalid(
                title,
                format!("panel {k} ({:?}) has no finite values", p.y_label),
            )
        })?;
    }
    Ok(())
}

/// A heat map's checks: a full grid over increasing centres, some cell finite.
fn validate_heatmap(s: &Heatmap) -> Result<(), PlotError> {
    let title = &s.title;
    check_grid(
        title,
        s.x_centres.len(),
        s.y_centres.len(),
        &s.values,
        "values",
    )?;
    check_monotone(title, &s.x_centres, "x_centres")?;
    check_monotone(title, &s.y_centres, "y_centres")?;
    finite_range(s.values.iter().flatten().flatten().copied())
        .ok_or_else(|| invalid(title, "no cell has a finite value"))?;
    Ok(())
}

/// A region plot's checks: increasing axes, every grid (feasible, boundaries) full.
fn validate_region(s: &RegionPlot) -> Result<(), PlotError> {
    let title = &s.title;
    check_monotone(title, &s.x, "x")?;
    check_monotone(title, &s.y, "y")?;
    if !s.feasible.is_empty() {
        check_grid(title, s.x.len(), s.y.len(), &s.feasible, "feasible")?;
    }
    for (name, g) in &s.boundaries {
        check_grid(title, s.x.len(), s.y.len(), g, name)?;
    }
    Ok(())
}

/// A figure's checks, by its kind.
fn validate(fig: Figure<'_>) -> Result<(), PlotError> {
    match fig {
        Figure::Bar(s) => validate_bars(s),
        Figure::Line(s) => validate_line(s),
        Figure::Stacked { title, t, panels } => validate_stacked(title, t, panels),
        Figure::Heatmap(s) => validate_heatmap(s),
        Figure::Region(s) => validate_region(s),
    }
}

fn check_grid<T>(
    title: &str,
    nx: usize,
    ny: usize,
    rows: &[Vec<T>],
    what: &str,
) -> Result<(), PlotError> {
    if nx == 0 || ny == 0 {
        return Err(invalid(title, "the grid is empty"));
    }
    if rows.len() != ny || rows.iter().any(|r| r.len() != nx) {
        return Err(invalid(
            title,
            format!("{what} must have {ny} rows (one per y) of {nx} values (one per x)"),
        ));
    }
    Ok(())
}

fn check_monotone(title: &str, v: &[f64], what: &str) -> Result<(), PlotError> {
    if v.is_empty() {
        return Err(invalid(title, format!("{what} is empty")));
    }
    if v.iter().any(|a| !a.is_finite()) || v.windows(2).any(|w| w[1] <= w[0]) {
        return Err(invalid(
            title,
            format!("{what} must be finite and strictly increasing"),
        ));
    }
    Ok(())
}

/// Padded axis ranges of a line plot.
fn line_ranges(s: &LinePlot) -> Result<(Range<f64>, Range<f64>), PlotError> {
    let keep = |x: f64| !s.log_x || x > 0.0;
    let pts = || {
        s.series.iter().flat_map(|se| {
            se.x.iter()
                .zip(&se.y)
                .filter(move |(x, y)| x.is_finite() && y.is_finite() && keep(**x))
        })
    };
    let xr = finite_range(pts().map(|(x, _)| *x));
    let yr = finite_range(pts().map(|(_, y)| *y));
    match (xr, yr) {
        (Some(xr), Some(yr)) => {
            let x = if s.log_x {
                pad_log(xr, 0.02)
            } else {
                pad_linear(xr, 0.02)
            };
            let y = if s.y_from_zero && yr.0 >= 0.0 {
                let r = pad_linear((0.0, yr.1), 0.06);
                0.0..r.end
            } else {
                pad_linear(yr, 0.06)
            };
            check_axis(&s.title, &x)?;
            check_axis(&s.title, &y)?;
            Ok((x, y))
        }
        _ => Err(invalid(
            &s.title,
            if s.log_x {
                "no point with finite y and finite positive x"
            } else {
                "no point with finite x and y"
            },
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// Drawing

fn draw_figure<DB: DrawingBackend<ErrorType: 'static>>(
    root: &DrawingArea<DB, Shift>,
    fig: Figure<'_>,
) -> Result<(), PlotError> {
    let title = fig.title().to_string();
    let de = |e| draw_err(&title, e);
    root.fill(&WHITE).map_err(de)?;
    match fig {
        Figure::Line(s) => {
            let (xr, yr) = line_ranges(s)?;
            if s.log_x {
                draw_line_chart(root, s, xr.log_scale(), yr)
            } else {
                draw_line_chart(root, s, xr, yr)
            }
        }
        Figure::Stacked { title, t, panels } => draw_stacked(root, title, t, panels),
        Figure::Heatmap(s) => draw_heatmap(root, s),
        Figure::Region(s) => region::draw_region(root, s),
        Figure::Bar(s) => draw_bars(root, s),
    }
}

fn draw_line_chart<DB, XR>(
    root: &DrawingArea<DB, Shift>,
    s: &LinePlot,
    xr: XR,
    yr: Range<f64>,
) -> Result<(), PlotError>
where
    DB: DrawingBackend<ErrorType: 'static>,
    XR: AsRangedCoord<Value = f64>,
    XR::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let de = |e| draw_err(&s.title, e);
    let ytol = (yr.end - yr.start).abs() * 1e-9;
    let titled = root
        .margin(12, 0, 0, 0)
        .titled(&s.title, font(TITLE_SIZE))
        .map_err(de)?;
    let named = s.series.iter().any(|se| !se.name.is_empty());
    let (plot_area, legend_area) = legend_column(&titled, named, LEGEND_WIDTH);
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(xr, yr)
        .map_err(de)?;
    let xspan = {
        let r = chart.x_range();
        (r.end - r.start).abs()
    };
    let log_x = s.log_x;
    axis_text(&mut chart.configure_mesh(), &s.x_label, &s.y_label)
        .x_label_formatter(&|v| format_tick(*v, if log_x { 0.0 } else { xspan * 1e-9 }))
        .y_label_formatter(&|v| format_tick(*v, ytol))
        .bold_line_style(RGBColor(220, 220, 220))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()
        .map_err(de)?;
    let keep = |x: f64| !log_x || x > 0.0;
    for (k, se) in s.series.iter().enumerate() {
        let color = series_color(se, k);
        let runs = finite_runs(&se.x, &se.y, keep);
        match se.style {
            SeriesStyle::Line | SeriesStyle::LinePoints => {
                for run in &runs {
                    chart
                        .draw_series(LineSeries::new(run.clone(), color.stroke_width(2)))
                        .map_err(de)?;
                }
            }
            SeriesStyle::Dashed | SeriesStyle::Reference => {
                for run in &runs {
                    chart
                        .draw_series(DashedLineSeries::new(
                            run.clone(),
                            10,
                            6,
                            color.stroke_width(2),
                        ))
                        .map_err(de)?;
                }
            }
            SeriesStyle::Points => {}
        }
        if matches!(se.style, SeriesStyle::Points | SeriesStyle::LinePoints) {
            let pts = runs.into_iter().flatten();
            chart
                .draw_series(pts.map(|p| Circle::new(p, 4, color.filled())))
                .map_err(de)?;
        }
    }
    if let Some(area) = legend_area {
        draw_side_legend(&area, s, &s.title)?;
    }
    Ok(())
}

/// Width of the legend column right of a line chart [px].
const LEGEND_WIDTH: i32 = 270;

/// A drawing area and its parts.
type Areas<DB> = (DrawingArea<DB, Shift>, Option<DrawingArea<DB, Shift>>);

/// `area` split into the plot and, when there is a `legend`, a legend column `width` px
/// wide at its right: a legend never sits over the data.
fn legend_column<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    legend: bool,
    width: i32,
) -> Areas<DB> {
    if !legend {
        return (area.clone(), None);
    }
    let w = area.dim_in_pixel().0 as i32;
    let (plot, column) = area.split_horizontally(w - width);
    (plot, Some(column))
}

/// `body` split from the top into `n` panels `panel_h` px high, the last taking the rest
/// (it also holds the time-axis labels).
fn panel_areas<DB: DrawingBackend>(
    body: DrawingArea<DB, Shift>,
    n: usize,
    panel_h: u32,
) -> Vec<DrawingArea<DB, Shift>> {
    let mut areas = Vec::with_capacity(n);
    let mut rest = body;
    for _ in 1..n {
        let (top, bottom) = rest.split_vertically(panel_h);
        areas.push(top);
        rest = bottom;
    }
    areas.push(rest);
    areas
}

/// A series' colour: the palette's `k`-th, a reference line dark grey.
fn series_color(se: &Series, k: usize) -> RGBColor {
    match se.style {
        SeriesStyle::Reference => RGBColor(60, 60, 60),
        _ => palette(k),
    }
}

/// The legend of a line chart in its own column: one swatch (as the series is drawn) and
/// its name per named series, wrapped at the column's width.
fn draw_side_legend<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    s: &LinePlot,
    title: &str,
) -> Result<(), PlotError> {
    let de = |e| draw_err(title, e);
    let mut y = 40;
    let style = font(LEGEND_SIZE);
    for (k, se) in s.series.iter().enumerate() {
        if se.name.is_empty() {
            continue;
        }
        let color = series_color(se, k);
        let sw = (8, y + 9);
        match se.style {
            SeriesStyle::Line | SeriesStyle::LinePoints => {
                area.draw(&line_swatch(sw, color, 2)).map_err(de)?
            }
            SeriesStyle::Dashed | SeriesStyle::Reference => area
                .draw(&DashedPathElement::new(
                    vec![sw, (sw.0 + 30, sw.1)],
                    8,
                    4,
                    color.stroke_width(2),
                ))
                .map_err(de)?,
            SeriesStyle::Points => {}
        }
        if matches!(se.style, SeriesStyle::Points | SeriesStyle::LinePoints) {
            area.draw(&Circle::new((sw.0 + 12, sw.1), 4, color.filled()))
                .map_err(de)?;
        }
        for line in wrap(&se.name, 24) {
            area.draw_text(&line, &style, (46, y)).map_err(de)?;
            y += 22;
        }
        y += 8;
    }
    Ok(())
}

/// `text` broken at spaces into lines of at most `width` characters (a longer word alone).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

fn draw_stacked<DB: DrawingBackend<ErrorType: 'static>>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    t: &[f64],
    panels: &[Panel],
) -> Result<(), PlotError> {
    let de = |e| draw_err(title, e);
    let body = root
        .margin(18, 0, 0, 0)
        .titled(
            title,
            font(TITLE_SIZE).pos(Pos::new(HPos::Center, VPos::Top)),
        )
        .map_err(de)?;
    // The bottom panel also holds the time-axis labels, so it is taller.
    let (_, h) = body.dim_in_pixel();
    let n = panels.len() as u32;
    let x_area = 60u32;
    let panel_h = (h.saturating_sub(x_area)) / n;
    let areas = panel_areas(body, panels.len(), panel_h);
    let tr = pad_linear(finite_range(t.iter().copied()).expect("validated"), 0.0);
    let ttol = (tr.end - tr.start) * 1e-9;
    for (k, (p, area)) in panels.iter().zip(&areas).enumerate() {
        let last = k + 1 == panels.len();
        let yr = pad_linear(
            finite_range(p.series.iter().flat_map(|(_, y)| y.iter().copied())).expect("validated"),
            0.08,
        );
        check_axis(title, &tr)?;
        check_axis(title, &yr)?;
        let ytol = (yr.end - yr.start) * 1e-9;
        let named = p.series.iter().any(|(n, _)| !n.is_empty());
        let (plot_area, legend_area) = legend_column(area, named, PANEL_LEGEND_WIDTH);
        let mut chart = ChartBuilder::on(&plot_area)
            .margin_left(20)
            .margin_right(20)
            .margin_top(8)
            .margin_bottom(if last { 10 } else { 4 })
            .x_label_area_size(if last { x_area } else { 0 })
            .y_label_area_size(110)
            .build_cartesian_2d(tr.clone(), yr)
            .map_err(de)?;
        let xfmt = |v: &f64| format_tick(*v, ttol);
        let yfmt = |v: &f64| format_tick(*v, ytol);
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(&p.y_label)
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(DESC_SIZE - 2.0))
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .y_labels(5)
            .bold_line_style(RGBColor(220, 220, 220))
            .light_line_style(RGBColor(242, 242, 242));
        if last {
            mesh.x_desc("Time [s]");
        } else {
            mesh.x_label_style(font(TICK_SIZE).color(&TRANSPARENT));
        }
        mesh.draw().map_err(de)?;
        for (j, (_, y)) in p.series.iter().enumerate() {
            let color = palette(j);
            for run in finite_runs(t, y, |_| true) {
                chart
                    .draw_series(LineSeries::new(run, color.stroke_width(2)))
                    .map_err(de)?;
            }
        }
        if let Some(legend) = legend_area {
            draw_panel_legend(&legend, p, title)?;
        }
    }
    Ok(())
}

/// Width of the legend column right of each stacked panel [px].
const PANEL_LEGEND_WIDTH: i32 = 250;

/// A stacked panel's legend in its own column: a line swatch and the wrapped name of each
/// named series.
fn draw_panel_legend<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    title: &str,
) -> Result<(), PlotError> {
    let de = |e| draw_err(title, e);
    let style = font(LEGEND_SIZE - 1.0);
    let mut y = 14;
    for (j, (name, _)) in p.series.iter().enumerate() {
        if name.is_empty() {
            continue;
        }
        area.draw(&line_swatch((4, y + 9), palette(j), 2))
            .map_err(de)?;
        for line in wrap(name, 22) {
            area.draw_text(&line, &style, (38, y)).map_err(de)?;
            y += 20;
        }
        y += 6;
    }
    Ok(())
}

/// Cell edges from centres: midpoints between neighbours, the outer edges mirrored.
fn edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    if n == 1 {
        let h = if c[0] == 0.0 { 0.5 } else { c[0].abs() * 0.05 };
        return vec![c[0] - h, c[0] + h];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - (c[1] - c[0]) / 2.0);
    for w in c.windows(2) {
        e.push((w[0] + w[1]) / 2.0);
    }
    e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
    e
}

/// Text colour that contrasts with `bg` (black on light, white on dark).
fn contrast_text(bg: RGBColor) -> RGBColor {
    let l = 0.2126 * bg.0 as f64 + 0.7152 * bg.1 as f64 + 0.0722 * bg.2 as f64;
    if l > 140.0 {
        BLACK
    } else {
        WHITE
    }
}

fn format_value(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        return format!("{}e{e}", trim_zeros(m));
    }
    let digits = if a == 0.0 {
        0
    } else {
        (2 - a.log10().floor() as i32).max(0) as usize
    };
    trim_zeros(&format!("{v:.digits$}"))
}

fn draw_heatmap<DB: DrawingBackend<ErrorType: 'static>>(
    root: &DrawingArea<DB, Shift>,
    s: &Heatmap,
) -> Result<(), PlotError> {
    let de = |e| draw_err(&s.title, e);
    let (vmin, vmax) =
        finite_range(s.values.iter().flatten().flatten().copied()).expect("validated");
    let (vlo, vhi) = if vmax > vmin {
        (vmin, vmax)
    } else {
        let r = pad_linear((vmin, vmax), 0.0);
        (r.start, r.end)
    };
    let xe = edges(&s.x_centres);
    let ye = edges(&s.y_centres);
    let body = root
        .margin(18, 0, 0, 0)
        .titled(
            &s.title,
            font(TITLE_SIZE).pos(Pos::new(HPos::Center, VPos::Top)),
        )
        .map_err(de)?;
    let (w, _) = body.dim_in_pixel();
    let (main, bar) = body.split_horizontally(w.saturating_sub(190));
    let xr = xe[0]..xe[xe.len() - 1];
    let yr = ye[0]..ye[ye.len() - 1];
    check_axis(&s.title, &xr)?;
    check_axis(&s.title, &yr)?;
    let xtol = (xr.end - xr.start) * 1e-9;
    let ytol = (yr.end - yr.start) * 1e-9;
    let mut chart = ChartBuilder::on(&main)
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(xr, yr)
        .map_err(de)?;
    axis_text(&mut chart.configure_mesh(), &s.x_label, &s.y_label)
        .disable_mesh()
        .x_label_formatter(&|v| format_tick(*v, xtol))
        .y_label_formatter(&|v| format_tick(*v, ytol))
        .draw()
        .map_err(de)?;
    let norm = |v: f64| (v - vlo) / (vhi - vlo);
    let mut cells = Vec::new();
    for (j, row) in s.values.iter().enumerate() {
        for (i, v) in row.iter().enumerate() {
            if let Some(v) = v.filter(|v| v.is_finite()) {
                cells.push(((xe[i], ye[j]), (xe[i + 1], ye[j + 1]), v));
            }
        }
    }
    chart
        .draw_series(
            cells
                .iter()
                .map(|&(a, b, v)| Rectangle::new([a, b], viridis(norm(v)).filled())),
        )
        .map_err(de)?;
    // Thin white separators keep neighbouring cells distinguishable.
    chart
        .draw_series(
            cells
                .iter()
                .map(|&(a, b, _)| Rectangle::new([a, b], WHITE.mix(0.6).stroke_width(1))),
        )
        .map_err(de)?;
    if s.annotate {
        let colour = |v: f64| viridis(norm(v));
        annotate_cells(&mut chart, &cells, (&xe[..], &ye[..]), &colour, &s.title)?;
    }
    draw_colorbar(&bar, &s.title, &s.colorbar_label, vlo, vhi)
}

/// One heatmap cell: its corners and value.
type Cell = ((f64, f64), (f64, f64), f64);

/// Write each cell's value in it, the text sized to the smallest cell (no text below 8 px),
/// in black or white against the cell's `colour`.
fn annotate_cells<'a, DB: DrawingBackend<ErrorType: 'static> + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    cells: &[Cell],
    (xe, ye): (&[f64], &[f64]),
    colour: &dyn Fn(f64) -> RGBColor,
    title: &str,
) -> Result<(), PlotError> {
    // Size the text to the smallest cell.
    let plot = chart.plotting_area();
    let min_px = |e: &[f64], horizontal: bool| {
        e.windows(2)
            .map(|w| {
                let (p0, p1) = if horizontal {
                    (
                        plot.map_coordinate(&(w[0], ye[0])).0,
                        plot.map_coordinate(&(w[1], ye[0])).0,
                    )
                } else {
                    (
                        plot.map_coordinate(&(xe[0], w[0])).1,
                        plot.map_coordinate(&(xe[0], w[1])).1,
                    )
                };
                (p1 - p0).abs()
            })
            .min()
            .unwrap_or(0) as f64
    };
    let (cw, ch) = (min_px(xe, true), min_px(ye, false));
    let labels: Vec<String> = cells.iter().map(|c| format_value(c.2)).collect();
    let max_chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(1) as f64;
    let size = (ch * 0.45).min(cw * 0.9 / (0.62 * max_chars)).min(18.0);
    if size >= 8.0 {
        let centre = Pos::new(HPos::Center, VPos::Center);
        for (c, label) in cells.iter().zip(labels) {
            let at = ((c.0 .0 + c.1 .0) / 2.0, (c.0 .1 + c.1 .1) / 2.0);
            let text_color = contrast_text(colour(c.2));
            let style = font(size).color(&text_color).pos(centre);
            chart
                .draw_series(std::iter::once(Text::new(label, at, style)))
                .map_err(|e| draw_err(title, e))?;
        }
    }
    Ok(())
}

/// A vertical viridis colorbar for values `lo..hi` with ticks and a label on its right.
fn draw_colorbar<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    label: &str,
    lo: f64,
    hi: f64,
) -> Result<(), PlotError> {
    let de = |e| draw_err(title, e);
    check_axis(title, &(lo..hi))?;
    let tol = (hi - lo) * 1e-9;
    let mut bar = ChartBuilder::on(area)
        .margin_top(20)
        .margin_bottom(80)
        .margin_left(10)
        .margin_right(10)
        .set_label_area_size(LabelAreaPosition::Right, 95)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(de)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(7)
        .y_desc(label)
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(DESC_SIZE - 2.0))
        .y_label_formatter(&|v| format_tick(*v, tol))
        .draw()
        .map_err(de)?;
    let n = 128;
    let step = (hi - lo) / n as f64;
    bar.draw_series((0..n).map(|k| {
        let a = lo + k as f64 * step;
        let b = if k + 1 == n { hi } else { a + step * 1.02 };
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis((k as f64 + 0.5) / n as f64).filled(),
        )
    }))
    .map_err(de)?;
    bar.draw_series(std::iter::once(Rectangle::new(
        [(0.0, lo), (1.0, hi)],
        BLACK.stroke_width(1),
    )))
    .map_err(de)?;
    Ok(())
}

/// Bars from 0 at the categories' centres (x = 0, 1, ...), each labelled with its text above
/// it and its category under the axis.
fn draw_bars<DB: DrawingBackend<ErrorType: 'static>>(
    root: &DrawingArea<DB, Shift>,
    s: &BarChart,
) -> Result<(), PlotError> {
    let de = |e| draw_err(&s.title, e);
    let n = s.values.len() as f64;
    let top = s
        .values
        .iter()
        .copied()
        .fold(s.y_max.unwrap_or(0.0), f64::max);
    let top = if top > 0.0 { top * 1.1 } else { 1.0 };
    let mut chart = ChartBuilder::on(root)
        .caption(&s.title, font(TITLE_SIZE))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(-0.5..n - 0.5, 0.0..top)
        .map_err(de)?;
    axis_text(&mut chart.configure_mesh(), &s.x_label, &s.y_label)
        .disable_x_mesh()
        .x_labels(0)
        .y_label_formatter(&|v| format_tick(*v, top * 1e-9))
        .bold_line_style(RGBColor(220, 220, 220))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()
        .map_err(de)?;
    let color = palette(0);
    chart
        .draw_series(s.values.iter().enumerate().map(|(i, v)| {
            let x = i as f64;
            Rectangle::new([(x - 0.4, 0.0), (x + 0.4, *v)], color.filled())
        }))
        .map_err(de)?;
    let above = font(LEGEND_SIZE).pos(Pos::new(HPos::Center, VPos::Bottom));
    let below = font(TICK_SIZE).pos(Pos::new(HPos::Center, VPos::Top));
    for (i, cat) in s.categories.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(i as f64, 0.0));
        root.draw_text(cat, &below, (x, y + 8)).map_err(de)?;
        if let Some(text) = s.labels.get(i) {
            let (x, y) = chart.backend_coord(&(i as f64, s.values[i]));
            root.draw_text(text, &above, (x, y - 4)).map_err(de)?;
        }
    }
    Ok(())
}
