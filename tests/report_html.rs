//! `report.html` of each example, opened in a real browser (headless Chromium, `--dump-dom`):
//! the page's script ran and caught no error, Chromium logged no console message, every SVG of
//! the folder is a figure of the page with a non-blank box, and every headline number in the
//! DOM carries the exact value of the command's JSON report at its pointer, with a text that
//! shows that value at its precision.
//!
//! Chromium comes from the system packages (`.ci/run` installs it: `apt-get install
//! chromium`). Without it the tests fail, naming the install step; set
//! `WAVEPUMP_NO_BROWSER=1` to skip them on a machine without one (a loud skip, refused when
//! `CI=true`). `WAVEPUMP_CHROMIUM` names another binary. `WAVEPUMP_REPORT_DIR=<dir>` keeps
//! the result folders for a look.

mod common;

use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The browser, or `None` when the run is allowed to skip (it says so on stderr).
fn chromium() -> Option<PathBuf> {
    let name = std::env::var_os("WAVEPUMP_CHROMIUM").unwrap_or_else(|| "chromium".into());
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join(&name))
            .find(|p| p.is_file())
    });
    let found = found.or_else(|| {
        let p = PathBuf::from(&name);
        p.is_file().then_some(p)
    });
    if found.is_some() {
        return found;
    }
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let opt_out = std::env::var("WAVEPUMP_NO_BROWSER").is_ok_and(|v| v == "1");
    if opt_out && !ci {
        eprintln!("SKIPPED: no {name:?} on PATH and WAVEPUMP_NO_BROWSER=1: report.html NOT checked in a browser");
        return None;
    }
    panic!(
        "no {name:?} on PATH: install headless Chromium (apt-get install -y chromium, as .ci/run does), \
         or set WAVEPUMP_NO_BROWSER=1 to skip these tests outside CI"
    );
}

/// A result folder: kept under `WAVEPUMP_REPORT_DIR` if set, else temporary.
fn out_root() -> (Option<tempfile::TempDir>, PathBuf) {
    match std::env::var_os("WAVEPUMP_REPORT_DIR") {
        Some(d) => {
            fs::create_dir_all(&d).unwrap();
            (None, PathBuf::from(d))
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    }
}

fn wavepump(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_wavepump"))
        .args(args)
        .current_dir(common::repo(""))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "wavepump {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The DOM after load, and Chromium's stderr.
fn render(browser: &Path, page: &Path) -> (String, String) {
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1280,2000",
            "--virtual-time-budget=10000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(&url)
        .output()
        .unwrap();
    assert!(out.status.success(), "chromium failed on {url}");
    (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The value of attribute `name` in the start tag `tag` (as Chromium serialises it).
fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = start + tag[start..].find('"')?;
    Some(unescape(&tag[start..end]))
}

fn unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&nbsp;", "\u{a0}")
        .replace("&amp;", "&")
}

/// Every start tag `<name ...>` of `dom` with the text up to its closing tag.
fn elements<'a>(dom: &'a str, name: &str) -> Vec<(&'a str, &'a str)> {
    let open = format!("<{name} ");
    let close = format!("</{name}>");
    let mut out = Vec::new();
    let mut rest = dom;
    while let Some(i) = rest.find(&open) {
        let from = &rest[i..];
        let tag_end = from.find('>').unwrap() + 1;
        let body_end = from[tag_end..]
            .find(&close)
            .map_or(tag_end, |e| tag_end + e);
        out.push((&from[..tag_end], &from[tag_end..body_end]));
        rest = &from[tag_end..];
    }
    out
}

/// What one page showed.
struct Checked {
    figures: usize,
    numbers: usize,
}

/// Opens `dir/report.html` and checks it against `dir/<summary>` and the SVGs of `dir`.
fn check_page(browser: &Path, dir: &Path) -> Checked {
    let (dom, log) = render(browser, &dir.join("report.html"));
    let html_tag = elements(&dom, "html")
        .first()
        .map(|e| e.0.to_string())
        .expect("no <html> in the DOM");
    assert_eq!(
        attr(&html_tag, "data-errors"),
        None,
        "script errors on {}",
        dir.display()
    );
    let console: Vec<&str> = log.lines().filter(|l| l.contains("CONSOLE")).collect();
    assert!(
        console.is_empty(),
        "console messages on {}: {console:#?}",
        dir.display()
    );
    let body = elements(&dom, "body")[0].0;
    let summary_name = attr(body, "data-summary").expect("body names its JSON report");
    let summary: Value =
        serde_json::from_str(&fs::read_to_string(dir.join(&summary_name)).unwrap()).unwrap();
    let figures = check_figures(&dom, &html_tag, dir);
    let numbers = check_numbers(&dom, &summary, dir);
    Checked { figures, numbers }
}

/// Every SVG of the folder is a figure of the page, drawn with a non-blank box.
fn check_figures(dom: &str, html_tag: &str, dir: &Path) -> usize {
    let figs = elements(dom, "figure");
    assert_eq!(
        attr(html_tag, "data-checked"),
        Some(figs.len().to_string()),
        "the page's load script did not measure every figure of {}",
        dir.display()
    );
    let mut svgs: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            n.strip_suffix(".svg").map(str::to_string)
        })
        .collect();
    svgs.sort();
    let mut stems: Vec<String> = figs
        .iter()
        .map(|(tag, _)| attr(tag, "data-stem").unwrap())
        .collect();
    stems.sort();
    assert_eq!(
        stems,
        svgs,
        "figures of {} against its SVG files",
        dir.display()
    );
    for (tag, inner) in &figs {
        let stem = attr(tag, "data-stem").unwrap();
        let bx = attr(tag, "data-box").unwrap_or_default();
        let (w, h) = bx.split_once('x').expect("data-box is WxH");
        let (w, h): (f64, f64) = (w.parse().unwrap(), h.parse().unwrap());
        assert!(w >= 400.0 && h >= 200.0, "{stem}: box {bx} on the page");
        let shapes: usize = attr(tag, "data-shapes").unwrap().parse().unwrap();
        assert!(shapes >= 20, "{stem}: only {shapes} SVG elements drawn");
        assert!(inner.contains("<svg"), "{stem}: no inline SVG");
        assert!(
            !inner.contains("<img"),
            "{stem}: an image reference, not inline"
        );
    }
    figs.len()
}

/// Every number cell's exact JSON equals the report's value at its pointer, and its text
/// shows that value (times its scale) to its decimals.
fn check_numbers(dom: &str, summary: &Value, dir: &Path) -> usize {
    let cells: Vec<_> = elements(dom, "td")
        .into_iter()
        .filter(|(tag, _)| tag.contains(" data-pointer=\""))
        .collect();
    for (tag, text) in &cells {
        let pointer = attr(tag, "data-pointer").unwrap();
        let shown: Value = serde_json::from_str(&attr(tag, "data-json").unwrap()).unwrap();
        let want = summary
            .pointer(&pointer)
            .unwrap_or_else(|| panic!("{}: {pointer} not in the report", dir.display()));
        assert_eq!(&shown, want, "{}: {pointer}", dir.display());
        let text = unescape(text);
        if want.is_null() {
            assert_eq!(text, "n/a", "{pointer}");
            continue;
        }
        let scale: f64 = attr(tag, "data-scale").unwrap().parse().unwrap();
        let decimals: i32 = attr(tag, "data-decimals").unwrap().parse().unwrap();
        let number: String = text
            .split(' ')
            .next()
            .unwrap()
            .chars()
            .filter(|c| *c != '\u{2009}')
            .collect();
        let v: f64 = number
            .parse()
            .unwrap_or_else(|_| panic!("{pointer}: text {text:?} is not a number"));
        let exact = want.as_f64().unwrap() * scale;
        let tol = 0.5 * 10f64.powi(-decimals) * (1.0 + 1e-9) + 1e-12 * exact.abs();
        assert!(
            (v - exact).abs() <= tol,
            "{pointer}: shows {text:?} for {exact}"
        );
    }
    cells.len()
}

/// Runs `args` into `dir` (relative to the repository), then checks its page.
fn example(browser: &Path, root: &Path, name: &str, args: &[&str]) -> Checked {
    let dir = root.join(name);
    let mut full: Vec<&str> = args.to_vec();
    let d = dir.to_str().unwrap();
    full.extend(["--out", d]);
    wavepump(&full);
    let c = check_page(browser, &dir);
    assert!(
        c.numbers >= 5,
        "{name}: only {} headline numbers",
        c.numbers
    );
    c
}

#[test]
fn simulate_reports_open_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let (_t, root) = out_root();
    for case in ["nrc-flow-h3-t5", "nrc-flow-h1-t3", "nrc-force-cosine"] {
        let path = format!("studies/{case}.toml");
        let c = example(&browser, &root, case, &["simulate", &path]);
        assert_eq!(c.figures, 1, "{case}");
    }
}

#[test]
fn study_reports_open_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let (_t, root) = out_root();
    for (study, figures) in [
        ("lords-cove", 4),
        ("ndbc-jan-2018", 4),
        ("lords-cove-bem", 4),
        ("ndbc-jan-2018-records", 5),
    ] {
        let path = format!("studies/{study}.toml");
        let c = example(&browser, &root, study, &["study", &path]);
        assert_eq!(c.figures, figures, "{study}");
        // The studies that name pumps/nrc-prototype.toml show it among their inputs.
        if ["ndbc-jan-2018", "lords-cove-bem"].contains(&study) {
            let html = fs::read_to_string(root.join(study).join("report.html")).unwrap();
            assert!(
                html.contains("Pump file") && html.contains("nrc-prototype.toml"),
                "{study}: the pump file is not among the inputs"
            );
        }
    }
}

#[test]
fn optimise_and_calibrate_reports_open_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let (_t, root) = out_root();
    let c = example(
        &browser,
        &root,
        "optimise-lords-cove",
        &["optimise", "studies/optimise-lords-cove.toml"],
    );
    assert_eq!(c.figures, 3);
    let camp = root.join("campaign");
    wavepump(&["synth-campaign", "--out", camp.to_str().unwrap()]);
    let file = camp.join("campaign.toml");
    let c = example(
        &browser,
        &root,
        "calibrate",
        &["calibrate", file.to_str().unwrap()],
    );
    assert!(c.figures >= 2);
}

#[test]
fn a_page_without_its_json_numbers_fails_the_check() {
    // The check can fail: a page whose number disagrees with its report is caught.
    let Some(browser) = chromium() else { return };
    let (_t, root) = out_root();
    let dir = root.join("tampered");
    wavepump(&[
        "simulate",
        "studies/nrc-flow-h3-t5.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let page = fs::read_to_string(dir.join("report.html")).unwrap();
    let summary: Value =
        serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let q = summary["mean_flow_m3_s"].to_string();
    let tampered = page.replacen(&format!("data-json=\"{q}\""), "data-json=\"0.5\"", 1);
    assert_ne!(
        tampered, page,
        "the mean flow's cell is marked with its exact value"
    );
    fs::write(dir.join("report.html"), tampered).unwrap();
    let r = std::panic::catch_unwind(|| check_page(&browser, &dir));
    assert!(r.is_err(), "a tampered number passed the check");
}
