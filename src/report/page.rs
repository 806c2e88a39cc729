//! `report.html`: one self-contained page per result folder, for a person to open from a file
//! manager (no network access: inline CSS, inline SVG plots, a content security policy that
//! forbids every fetch).
//!
//! Each command builds a [`Page`] (a serde context: key tables first, then the figures, the
//! inputs with their provenance, the files of the folder) and [`write_page`] renders it with
//! the one template `templates/report.html` (minijinja, HTML auto-escaping). Headline numbers
//! are [`Cell`]s read from the command's JSON report by JSON pointer: each carries the exact
//! JSON value and its display scale in data attributes beside the formatted text, so a test
//! in a browser can check that the page shows what the JSON says.

use crate::pump::PumpParams;
use crate::report::output::{write_atomic, OutputError};
use serde::Serialize;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

/// The file name of the page in every result folder.
pub const REPORT_NAME: &str = "report.html";

/// The template (HTML, auto-escaped).
const TEMPLATE: &str = include_str!("templates/report.html");

/// Largest SVG inlined (plotters' SVGs are a few hundred kB at most).
const MAX_SVG_BYTES: u64 = 64 << 20;

/// How a number is shown: multiplied by `scale`, `decimals` after the point, then `unit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub scale: f64,
    pub decimals: usize,
    pub unit: &'static str,
}

impl Unit {
    pub const fn new(scale: f64, decimals: usize, unit: &'static str) -> Unit {
        Unit {
            scale,
            decimals,
            unit,
        }
    }
}

/// Flows in L/s (from m^3/s).
pub const L_S: Unit = Unit::new(1e3, 3, "L/s");
/// A share as a percentage.
pub const PERCENT: Unit = Unit::new(100.0, 1, "%");
/// Power in W.
pub const WATT: Unit = Unit::new(1.0, 1, "W");
/// Forces in N.
pub const NEWTON: Unit = Unit::new(1.0, 0, "N");
/// Pressures in kPa (from Pa).
pub const KPA: Unit = Unit::new(1e-3, 1, "kPa");
/// Volumes in m^3.
pub const M3: Unit = Unit::new(1.0, 1, "m³");
/// Hours.
pub const HOURS: Unit = Unit::new(1.0, 1, "h");
/// Lengths in mm (from m).
pub const MM: Unit = Unit::new(1e3, 2, "mm");
/// Heights in m.
pub const METRE: Unit = Unit::new(1.0, 2, "m");
/// Periods in s.
pub const SECOND: Unit = Unit::new(1.0, 1, "s");
/// A count.
pub const COUNT: Unit = Unit::new(1.0, 0, "");
/// A plain number at three decimals.
pub const PLAIN: Unit = Unit::new(1.0, 3, "");

/// A table cell: its text and, for a number read from the JSON report, where it came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    pub text: String,
    /// JSON pointer into the page's JSON report (`summary_file`).
    pub pointer: Option<String>,
    /// The value there, as JSON text (exact).
    pub json: Option<String>,
    pub scale: Option<f64>,
    pub decimals: Option<usize>,
}

impl Cell {
    /// A text cell.
    pub fn text(text: impl Into<String>) -> Cell {
        Cell {
            text: text.into(),
            pointer: None,
            json: None,
            scale: None,
            decimals: None,
        }
    }

    /// A number shown in `unit` (no source in the JSON report).
    pub fn num(v: f64, unit: Unit) -> Cell {
        Cell::text(format_number(v, unit))
    }

    /// The number at `pointer` of the JSON report `doc`, shown in `unit`; `null` (a
    /// non-finite value) shows as "n/a". An absent pointer is an error naming it.
    pub fn at(doc: &Value, pointer: &str, unit: Unit) -> Result<Cell, OutputError> {
        let v = doc.pointer(pointer).ok_or_else(|| missing(pointer))?;
        let text = match v {
            Value::Null => "n/a".to_string(),
            _ => format_number(v.as_f64().ok_or_else(|| missing(pointer))?, unit),
        };
        Ok(Cell {
            text,
            pointer: Some(pointer.to_string()),
            json: Some(v.to_string()),
            scale: Some(unit.scale),
            decimals: Some(unit.decimals),
        })
    }
}

fn missing(pointer: &str) -> OutputError {
    OutputError::InvalidPath {
        path: PathBuf::from(REPORT_NAME),
        reason: format!("the JSON report has no number at {pointer}"),
    }
}

/// `v` in `unit` with thousands separated by a thin space (1 234.5 L/s).
pub(crate) fn format_number(v: f64, unit: Unit) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    let s = format!("{:.*}", unit.decimals, v * unit.scale);
    let (sign, body) = s.strip_prefix('-').map_or(("", s.as_str()), |b| ("-", b));
    let (int, frac) = body
        .split_once('.')
        .map_or((body, None), |(i, f)| (i, Some(f)));
    let mut grouped = String::new();
    for (i, ch) in int.chars().enumerate() {
        if i > 0 && (int.len() - i) % 3 == 0 {
            grouped.push('\u{2009}');
        }
        grouped.push(ch);
    }
    let num = match frac {
        Some(f) => format!("{sign}{grouped}.{f}"),
        None => format!("{sign}{grouped}"),
    };
    // "-0.0" reads as a sign error: a value that rounds to zero shows without one.
    let num = if num
        .trim_start_matches('-')
        .chars()
        .all(|c| "0.\u{2009}".contains(c))
    {
        num.trim_start_matches('-').to_string()
    } else {
        num
    };
    if unit.unit.is_empty() {
        num
    } else {
        format!("{num} {}", unit.unit)
    }
}

/// A table: a caption, column heads and rows of cells.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table {
    pub caption: String,
    /// Optional lines under the caption (what the table means, how it was made).
    pub notes: Vec<String>,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// An empty table with these column heads.
    pub fn new(caption: impl Into<String>, columns: &[&str]) -> Table {
        Table {
            caption: caption.into(),
            notes: Vec::new(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// A two-column table of named figures.
    pub fn figures(caption: impl Into<String>, rows: Vec<(&str, Cell)>) -> Table {
        let mut t = Table::new(caption, &["", "value"]);
        t.rows = rows
            .into_iter()
            .map(|(name, c)| vec![Cell::text(name), c])
            .collect();
        t
    }

    /// A two-column table of the numbers at `rows`' pointers (label, pointer, unit) of `doc`.
    pub fn of_pointers(
        caption: impl Into<String>,
        doc: &Value,
        rows: &[(&str, &str, Unit)],
    ) -> Result<Table, OutputError> {
        let cells = rows
            .iter()
            .map(|(label, pointer, unit)| Ok((*label, Cell::at(doc, pointer, *unit)?)))
            .collect::<Result<Vec<_>, OutputError>>()?;
        Ok(Table::figures(caption, cells))
    }

    /// With a note under the caption.
    pub fn note(mut self, text: impl Into<String>) -> Table {
        self.notes.push(text.into());
        self
    }
}

/// A figure of the folder: `<stem>.svg` inlined, with a caption.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureRef {
    pub stem: String,
    pub caption: String,
}

impl FigureRef {
    pub fn new(stem: impl Into<String>, caption: impl Into<String>) -> FigureRef {
        FigureRef {
            stem: stem.into(),
            caption: caption.into(),
        }
    }
}

/// An input file: what it is, its path as given, and what it says of itself.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Input {
    pub role: String,
    pub path: String,
    pub description: Option<String>,
    /// Where its data came from.
    pub source: Option<String>,
    /// Its leading comment block (honesty notes, provenance), as written.
    pub header: Vec<String>,
}

impl Input {
    /// The input `path` in its `role`, with its leading `#` comment block read from the file
    /// (bounded: at most 200 lines of a file that was already read and checked).
    pub fn file(role: impl Into<String>, path: &Path) -> Input {
        Input {
            role: role.into(),
            path: path.display().to_string(),
            description: None,
            source: None,
            header: leading_comments(path),
        }
    }

    pub fn described(mut self, description: Option<&str>, source: Option<&str>) -> Input {
        self.description = description.map(str::to_string);
        self.source = source.map(str::to_string);
        self
    }
}

/// The leading `#` comment lines of a text file (empty if it has none or cannot be read).
fn leading_comments(path: &Path) -> Vec<String> {
    let Ok(text) = fs::read_to_string(path) else {
        return Vec::new();
    };
    text.lines()
        .take(200)
        .map_while(|l| l.strip_prefix('#'))
        .map(|l| l.strip_prefix(' ').unwrap_or(l).to_string())
        .collect()
}

/// The pump as simulated.
pub(crate) fn pump_table(params: &PumpParams, effects: &[&str]) -> Table {
    let p = params;
    let mut rows = vec![
        ("Piston diameter D", Cell::num(p.piston_diameter_m, MM)),
        ("Rod diameter d", Cell::num(p.rod_diameter_m, MM)),
        ("Orifice diameter", Cell::num(p.orifice_diameter_m, MM)),
        ("Cylinder length", Cell::num(p.cylinder_length_m, MM)),
        ("Piston length", Cell::num(p.piston_length_m, MM)),
        (
            "Piston mass",
            Cell::num(p.piston_mass_kg, Unit::new(1.0, 2, "kg")),
        ),
        (
            "Orifice coefficient C_orifice",
            Cell::num(p.orifice_coefficient, Unit::new(1.0, 4, "")),
        ),
        (
            "Viscous damping c_visc",
            Cell::num(p.viscous_damping_n_s_m, Unit::new(1.0, 1, "N s/m")),
        ),
    ];
    // A rings or clearance seal (docs/seals.md) adds its damping and friction at this
    // geometry; the fixed seal's page is unchanged.
    if !p.seal.is_fixed() {
        let (d, d_rod) = (p.piston_diameter_m, p.rod_diameter_m);
        rows.push((
            "Seal damping (added to c_visc)",
            Cell::num(p.seal.damping_n_s_m(d, d_rod), Unit::new(1.0, 1, "N s/m")),
        ));
        rows.push((
            "Seal friction",
            Cell::num(p.seal.friction_n(d, d_rod), Unit::new(1.0, 1, "N")),
        ));
    }
    if let crate::pump::Seal::Clearance(c) = p.seal {
        rows.push((
            "Seal clearance h",
            Cell::num(c.clearance_m, Unit::new(1e6, 1, "um")),
        ));
        rows.push(("Seal gap length L", Cell::num(c.length_m, MM)));
    }
    let effects = if effects.is_empty() {
        "none (the NRC model)".to_string()
    } else {
        effects.join(", ")
    };
    Table::figures("The pump", rows).note(format!("Effects: {effects}."))
}

/// The serde context of `report.html`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Page {
    /// The page's heading.
    pub title: String,
    /// The command that wrote the folder (`study`, `optimise`, ...).
    pub command: String,
    /// One paragraph under the heading.
    pub lede: Option<String>,
    /// The JSON report the headline cells point into (`summary.json`, ...).
    pub summary_file: String,
    /// Warnings a reader must see before the numbers.
    pub warnings: Vec<String>,
    /// Key tables first.
    pub tables: Vec<Table>,
    pub figures: Vec<FigureRef>,
    /// Tables of detail after the figures.
    pub details: Vec<Table>,
    pub inputs: Vec<Input>,
}

impl Page {
    pub fn new(command: &str, title: impl Into<String>, summary_file: &str) -> Page {
        Page {
            title: title.into(),
            command: command.to_string(),
            lede: None,
            summary_file: summary_file.to_string(),
            warnings: Vec::new(),
            tables: Vec::new(),
            figures: Vec::new(),
            details: Vec::new(),
            inputs: Vec::new(),
        }
    }
}

/// A figure with its SVG text, as the template sees it.
#[derive(Serialize)]
struct RenderedFigure<'a> {
    stem: &'a str,
    caption: &'a str,
    svg: String,
}

/// A file of the folder, linked from the page (no size: a JSON report's timing fields vary
/// in length between runs, and the page is the same for the same seed).
#[derive(Serialize)]
struct Listed {
    name: String,
}

/// The whole template context.
#[derive(Serialize)]
struct Context<'a> {
    page: &'a Page,
    figures: Vec<RenderedFigure<'a>>,
    files: Vec<Listed>,
    version: &'static str,
}

/// Renders `page` with the SVGs and the file list of `dir` to HTML text.
pub(crate) fn render_page(page: &Page, dir: &Path) -> Result<String, OutputError> {
    let figures = page
        .figures
        .iter()
        .map(|f| {
            Ok(RenderedFigure {
                stem: &f.stem,
                caption: &f.caption,
                svg: read_svg(&dir.join(format!("{}.svg", f.stem)))?,
            })
        })
        .collect::<Result<Vec<_>, OutputError>>()?;
    let ctx = Context {
        page,
        figures,
        files: list_files(dir)?,
        version: env!("CARGO_PKG_VERSION"),
    };
    let mut env = minijinja::Environment::new();
    env.set_auto_escape_callback(|_| minijinja::AutoEscape::Html);
    let out = dir.join(REPORT_NAME);
    let template_error = |source| OutputError::Template {
        path: out.clone(),
        source,
    };
    env.add_template("report.html", TEMPLATE)
        .map_err(template_error)?;
    env.get_template("report.html")
        .and_then(|t| t.render(&ctx))
        .map_err(template_error)
}

/// Renders `page` and writes `dir/report.html` atomically (after every other file of the
/// folder, which it lists and whose SVGs it inlines).
pub fn write_page(page: &Page, dir: &Path) -> Result<PathBuf, OutputError> {
    let html = render_page(page, dir)?;
    let path = dir.join(REPORT_NAME);
    write_atomic(&path, html.as_bytes())?;
    Ok(path)
}

/// An SVG written by [`crate::report::plot`], without its XML declaration.
fn read_svg(path: &Path) -> Result<String, OutputError> {
    let io = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let len = fs::metadata(path).map_err(io)?.len();
    if len > MAX_SVG_BYTES {
        return Err(OutputError::InvalidPath {
            path: path.to_path_buf(),
            reason: format!("{len} bytes: larger than the {MAX_SVG_BYTES} bytes inlined"),
        });
    }
    let text = fs::read_to_string(path).map_err(io)?;
    let start = text.find("<svg").ok_or_else(|| OutputError::InvalidPath {
        path: path.to_path_buf(),
        reason: "no <svg> element".into(),
    })?;
    Ok(text[start..].to_string())
}

/// The regular files of `dir` (not hidden, not the page itself), sorted by name.
fn list_files(dir: &Path) -> Result<Vec<Listed>, OutputError> {
    let io = |source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut files = Vec::new();
    for entry in fs::read_dir(dir).map_err(io)? {
        let entry = entry.map_err(io)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let meta = entry.metadata().map_err(io)?;
        if meta.is_file() && !name.starts_with('.') && name != REPORT_NAME {
            files.push(Listed { name });
        }
    }
    files.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_group_thousands_and_drop_negative_zero() {
        assert_eq!(format_number(1234.56, WATT), "1\u{2009}234.6 W");
        assert_eq!(format_number(-4e-7, L_S), "0.000 L/s");
        assert_eq!(format_number(-0.0004, L_S), "-0.400 L/s");
        assert_eq!(format_number(-0.0123, L_S), "-12.300 L/s");
        assert_eq!(format_number(0.957, PERCENT), "95.7 %");
        assert_eq!(format_number(123456.0, COUNT), "123\u{2009}456");
        assert_eq!(format_number(f64::NAN, COUNT), "n/a");
    }

    #[test]
    fn cells_read_their_pointer_or_fail_by_name() {
        let doc: Value = serde_json::json!({"year": {"q": 0.001_234_5, "n": null}});
        let c = Cell::at(&doc, "/year/q", L_S).unwrap();
        assert_eq!(c.text, "1.234 L/s");
        assert_eq!(c.json.as_deref(), Some("0.0012345"));
        assert_eq!(Cell::at(&doc, "/year/n", L_S).unwrap().text, "n/a");
        let e = Cell::at(&doc, "/year/x", L_S).unwrap_err().to_string();
        assert!(e.contains("/year/x"), "{e}");
    }
}
