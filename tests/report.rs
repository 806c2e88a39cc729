//! Tests of `wavepump::report`: atomic outputs, CSV/JSON writers and the four plot kinds.
//!
//! Set `WAVEPUMP_PLOT_DIR=<dir>` to keep the rendered sample plots for inspection.

use std::collections::HashSet;
use std::fs;
use std::path::{Path, PathBuf};

use wavepump::report::output::{
    ensure_dir, format_f64, write_atomic, write_json_atomic, CsvTable, OutputError,
};
use wavepump::report::plot::{
    feasible_region, heatmap, line_plot, region_plot, render_rgb, stacked_time_series, viridis,
    zero_contour, Figure, Heatmap, LinePlot, Panel, PlotError, PlotFiles, RegionPlot, Series,
    SeriesStyle,
};

const PNG_MAGIC: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// Output directory: `WAVEPUMP_PLOT_DIR` if set (files kept), else a fresh temp dir.
fn out_dir() -> (Option<tempfile::TempDir>, PathBuf) {
    match std::env::var_os("WAVEPUMP_PLOT_DIR") {
        Some(d) => {
            let p = PathBuf::from(d);
            fs::create_dir_all(&p).unwrap();
            (None, p)
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    }
}

fn dir_entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Checks the written files and the rendered pixels of a figure.
fn check_plot(files: &PlotFiles, fig: Figure<'_>) {
    let png = fs::read(&files.png).unwrap();
    assert!(png.len() > 1000, "PNG too small: {} bytes", png.len());
    assert_eq!(png[..8], PNG_MAGIC, "not a PNG: {}", files.png.display());
    let svg = fs::read_to_string(&files.svg).unwrap();
    assert!(svg.contains("<svg"), "not an SVG");
    assert!(
        svg.contains(fig.title()),
        "SVG lacks the title {:?}",
        fig.title()
    );
    assert!(svg.trim_end().ends_with("</svg>"));
    // No temporary files of these outputs left beside them (other tests may share the dir).
    let dir = files.png.parent().unwrap();
    let names: Vec<String> = [&files.png, &files.svg]
        .iter()
        .map(|p| format!(".{}.tmp-", p.file_name().unwrap().to_string_lossy()))
        .collect();
    let leftovers: Vec<_> = dir_entries(dir)
        .into_iter()
        .filter(|n| names.iter().any(|p| n.starts_with(p.as_str())))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");

    let (w, h) = fig.default_size();
    let rgb = render_rgb(fig, (w, h)).unwrap();
    assert_eq!(rgb.len(), 3 * (w * h) as usize);
    let px = |x: u32, y: u32| {
        let i = 3 * (y * w + x) as usize;
        (rgb[i], rgb[i + 1], rgb[i + 2])
    };
    // Title text: dark, anti-aliased pixels in the centred band at the top.
    let mut dark = 0;
    let mut grey_levels = HashSet::new();
    for y in 0..45 {
        for x in w / 4..3 * w / 4 {
            let (r, g, b) = px(x, y);
            if r < 128 && g < 128 && b < 128 {
                dark += 1;
            }
            if r == g && g == b && r > 0 && r < 255 {
                grey_levels.insert(r);
            }
        }
    }
    assert!(dark > 200, "title area has only {dark} dark pixels");
    assert!(
        grey_levels.len() > 10,
        "title glyphs are not anti-aliased ({} grey levels)",
        grey_levels.len()
    );
    // The body is drawn: many distinct colours overall.
    let colours: HashSet<_> = rgb.chunks(3).map(|c| (c[0], c[1], c[2])).collect();
    assert!(
        colours.len() > 50,
        "only {} distinct colours",
        colours.len()
    );
}

#[test]
fn line_plot_writes_png_and_svg() {
    let (_keep, dir) = out_dir();
    let n = 200;
    let x: Vec<f64> = (0..n).map(|i| i as f64 * 0.05).collect();
    let y1: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, t)| {
            if (80..90).contains(&i) {
                f64::NAN
            } else {
                t.sin()
            }
        })
        .collect();
    let y2: Vec<f64> = x.iter().map(|t| 0.6 * (1.3 * t).cos()).collect();
    let xs: Vec<f64> = x.iter().step_by(10).copied().collect();
    let ys: Vec<f64> = xs.iter().map(|t| 0.8 * (0.7 * t).sin() - 0.2).collect();
    let spec = LinePlot {
        title: "Heave response of the buoy".into(),
        x_label: "Time [s]".into(),
        y_label: "Displacement [m]".into(),
        series: vec![
            Series::line("model (gap = NaN)", x.clone(), y1),
            Series {
                name: "forcing".into(),
                x: x.clone(),
                y: y2,
                style: SeriesStyle::Line,
            },
            Series {
                name: "measured".into(),
                x: xs.clone(),
                y: ys.clone(),
                style: SeriesStyle::Points,
            },
            Series {
                name: "fit".into(),
                x: xs,
                y: ys.iter().map(|v| v * 0.9).collect(),
                style: SeriesStyle::LinePoints,
            },
        ],
        log_x: false,
        y_from_zero: false,
    };
    let files = line_plot(&dir.join("line"), &spec).unwrap();
    assert_eq!(files.png, dir.join("line.png"));
    assert_eq!(files.svg, dir.join("line.svg"));
    check_plot(&files, Figure::Line(&spec));
}

#[test]
fn log_x_line_plot() {
    let (_keep, dir) = out_dir();
    let f: Vec<f64> = (0..100).map(|i| 0.01 * 1.07f64.powi(i)).collect();
    let s: Vec<f64> = f
        .iter()
        .map(|&f| 1.0 / ((1.0 - (f / 0.2f64).powi(2)).powi(2) + (0.1 * f / 0.2).powi(2)).sqrt())
        .collect();
    let mut x = f.clone();
    x.insert(0, 0.0); // non-positive x is skipped on a log axis
    let mut y = s.clone();
    y.insert(0, 1.0);
    let spec = LinePlot {
        title: "Response amplitude operator".into(),
        x_label: "Frequency [Hz]".into(),
        y_label: "RAO [-]".into(),
        series: vec![Series::line("heave RAO", x, y)],
        log_x: true,
        y_from_zero: false,
    };
    let files = line_plot(&dir.join("line_logx"), &spec).unwrap();
    check_plot(&files, Figure::Line(&spec));
}

#[test]
fn line_plot_constant_data_and_errors() {
    let (_keep, dir) = out_dir();
    let spec = LinePlot {
        title: "Constant flow".into(),
        x_label: "t [s]".into(),
        y_label: "Q [L/s]".into(),
        series: vec![Series::line("Q", vec![0.0, 1.0, 2.0], vec![3.0, 3.0, 3.0])],
        log_x: false,
        y_from_zero: false,
    };
    line_plot(&dir.join("constant"), &spec).unwrap();

    let single = LinePlot {
        title: "One point".into(),
        series: vec![Series {
            name: "p".into(),
            x: vec![1.0],
            y: vec![1.0],
            style: SeriesStyle::Points,
        }],
        ..Default::default()
    };
    line_plot(&dir.join("single"), &single).unwrap();

    let bad = [
        LinePlot {
            title: "empty".into(),
            ..Default::default()
        },
        LinePlot {
            title: "all NaN".into(),
            series: vec![Series::line("a", vec![f64::NAN; 3], vec![1.0; 3])],
            ..Default::default()
        },
        LinePlot {
            title: "lengths".into(),
            series: vec![Series::line("a", vec![1.0, 2.0], vec![1.0])],
            ..Default::default()
        },
        LinePlot {
            title: "log of nothing".into(),
            series: vec![Series::line("a", vec![-1.0, 0.0], vec![1.0, 2.0])],
            log_x: true,
            y_from_zero: false,
            ..Default::default()
        },
    ];
    for spec in &bad {
        let stem = dir.join(format!("bad_{}", spec.title.replace(' ', "_")));
        let err = line_plot(&stem, spec).unwrap_err();
        assert!(matches!(err, PlotError::InvalidData { .. }), "{err}");
        assert!(err.to_string().contains(&spec.title));
        assert!(!Path::new(&format!("{}.png", stem.display())).exists());
        assert!(!Path::new(&format!("{}.svg", stem.display())).exists());
    }
}

#[test]
fn stacked_time_series_writes_png_and_svg() {
    let (_keep, dir) = out_dir();
    let t: Vec<f64> = (0..600).map(|i| i as f64 * 0.05).collect();
    let eta: Vec<f64> = t.iter().map(|t| 0.5 * (0.8 * t).sin()).collect();
    let force: Vec<f64> = t.iter().map(|t| 12_000.0 * (0.8 * t - 0.4).sin()).collect();
    let z: Vec<f64> = t.iter().map(|t| 0.4 * (0.8 * t - 0.9).sin()).collect();
    let v: Vec<f64> = t.iter().map(|t| 0.32 * (0.8 * t - 0.9).cos()).collect();
    let q: Vec<f64> = v.iter().map(|v| v.abs() * 4.0).collect();
    let p_top: Vec<f64> = t
        .iter()
        .map(|t| 101.3 + 80.0 * (0.8 * t - 0.9).cos().max(0.0))
        .collect();
    let p_bot: Vec<f64> = t
        .iter()
        .map(|t| 101.3 + 80.0 * (-(0.8 * t - 0.9).cos()).max(0.0))
        .collect();
    let panels = vec![
        Panel {
            y_label: "Elevation [m]".into(),
            series: vec![("wave η".into(), eta)],
        },
        Panel {
            y_label: "Force [N]".into(),
            series: vec![("PTO force".into(), force)],
        },
        Panel {
            y_label: "Motion".into(),
            series: vec![("z [m]".into(), z), ("v [m/s]".into(), v)],
        },
        Panel {
            y_label: "Flow [L/s]".into(),
            series: vec![("Q".into(), q)],
        },
        Panel {
            y_label: "Pressure [kPa]".into(),
            series: vec![("upper".into(), p_top), ("lower".into(), p_bot)],
        },
    ];
    let title = "Pump time series, Hs = 1 m, Tp = 8 s";
    let files = stacked_time_series(&dir.join("stacked"), title, &t, &panels).unwrap();
    check_plot(
        &files,
        Figure::Stacked {
            title,
            t: &t,
            panels: &panels,
        },
    );

    let err = stacked_time_series(&dir.join("bad"), "bad", &t[..10], &panels).unwrap_err();
    assert!(matches!(err, PlotError::InvalidData { .. }));
    let err = stacked_time_series(&dir.join("bad"), "none", &t, &[]).unwrap_err();
    assert!(matches!(err, PlotError::InvalidData { .. }));
}

#[test]
fn heatmap_writes_png_and_svg() {
    let (_keep, dir) = out_dir();
    let hs: Vec<f64> = (0..8).map(|i| 0.5 + 0.5 * i as f64).collect();
    let tp: Vec<f64> = (0..10).map(|i| 4.0 + 1.0 * i as f64).collect();
    let values: Vec<Vec<Option<f64>>> = hs
        .iter()
        .map(|&h| {
            tp.iter()
                .map(|&t| {
                    // Breaking-limited sea states are empty.
                    if h > 0.9 * t - 2.0 {
                        None
                    } else {
                        Some(h * h * t * 0.49)
                    }
                })
                .collect()
        })
        .collect();
    let spec = Heatmap {
        title: "Mean pumped power by sea state".into(),
        x_label: "Peak period Tp [s]".into(),
        y_label: "Significant wave height Hs [m]".into(),
        x_centres: tp,
        y_centres: hs,
        values,
        colorbar_label: "Power [kW]".into(),
        annotate: true,
    };
    let files = heatmap(&dir.join("heatmap"), &spec).unwrap();
    check_plot(&files, Figure::Heatmap(&spec));
    // Annotations are real text in the SVG (0.5^2 * 6 * 0.49 = 0.735).
    let svg = fs::read_to_string(&files.svg).unwrap();
    assert!(svg.contains("\n0.735\n</text>"), "annotation missing");

    let mut bad = spec.clone();
    bad.values.pop();
    assert!(heatmap(&dir.join("bad"), &bad).is_err());
    let mut blank = spec.clone();
    blank.values = vec![vec![None; 10]; 8];
    assert!(heatmap(&dir.join("bad"), &blank).is_err());
}

#[test]
fn region_plot_writes_png_and_svg() {
    let (_keep, dir) = out_dir();
    let x: Vec<f64> = (0..61).map(|i| 0.05 + 0.25 * i as f64 / 60.0).collect(); // bore [m]
    let y: Vec<f64> = (0..51).map(|i| 0.2 + 1.8 * i as f64 / 50.0).collect(); // stroke [m]
    let g_force: Vec<Vec<f64>> = y
        .iter()
        .map(|&s| x.iter().map(|&d| d * d * s * 40.0 - 1.0).collect())
        .collect();
    let g_flow: Vec<Vec<f64>> = y
        .iter()
        .map(|&s| x.iter().map(|&d| 1.0 - d * s * 12.0).collect())
        .collect();
    let g_stroke: Vec<Vec<f64>> = y
        .iter()
        .map(|&s| x.iter().map(|&d| s - 1.6 + 2.0 * d).collect())
        .collect();
    let feasible: Vec<Vec<bool>> = (0..y.len())
        .map(|j| {
            (0..x.len())
                .map(|i| g_force[j][i] <= 0.0 && g_flow[j][i] <= 0.0 && g_stroke[j][i] <= 0.0)
                .collect()
        })
        .collect();
    let spec = RegionPlot {
        title: "Feasible pump designs".into(),
        x_label: "Piston bore [m]".into(),
        y_label: "Stroke [m]".into(),
        x,
        y,
        feasible,
        boundaries: vec![
            ("rod buckling".into(), g_force),
            ("minimum flow".into(), g_flow),
            ("stroke limit".into(), g_stroke),
        ],
        marker: Some((0.12, 0.9, "optimum".into())),
    };
    let files = region_plot(&dir.join("region"), &spec).unwrap();
    check_plot(&files, Figure::Region(&spec));
    let svg = fs::read_to_string(&files.svg).unwrap();
    for name in [
        "rod buckling",
        "minimum flow",
        "stroke limit",
        "optimum",
        "Feasible",
    ] {
        assert!(svg.contains(name), "legend entry {name:?} missing");
    }
    let mut bad = spec.clone();
    bad.boundaries[1].1.pop();
    assert!(matches!(
        region_plot(&dir.join("bad"), &bad),
        Err(PlotError::InvalidData { .. })
    ));
}

#[test]
fn zero_contour_finds_a_circle() {
    let n = 41;
    let c: Vec<f64> = (0..n)
        .map(|i| -1.0 + 2.0 * i as f64 / (n - 1) as f64)
        .collect();
    let g: Vec<Vec<f64>> = c
        .iter()
        .map(|&y| c.iter().map(|&x| x * x + y * y - 0.5).collect())
        .collect();
    let segs = zero_contour(&c, &c, &g);
    assert!(segs.len() > 50);
    for s in &segs {
        for (x, y) in [s.a, s.b] {
            let r = (x * x + y * y).sqrt();
            assert!(
                (r - 0.5f64.sqrt()).abs() < 0.01,
                "point off the circle: r = {r}"
            );
        }
        // The gradient of x^2 + y^2 points outwards: (x, y) . grad > 0.
        let m = ((s.a.0 + s.b.0) / 2.0, (s.a.1 + s.b.1) / 2.0);
        assert!(
            m.0 * s.grad.0 + m.1 * s.grad.1 > 0.0,
            "gradient inwards at {m:?}"
        );
    }
    // Saddle cell with a zero centre: every piece ends at the centre.
    let segs = zero_contour(
        &[0.0, 1.0],
        &[0.0, 1.0],
        &[vec![1.0, -1.0], vec![-1.0, 1.0]],
    );
    assert!(!segs.is_empty());
    assert!(segs.iter().all(|s| s.a == (0.5, 0.5) || s.b == (0.5, 0.5)));
    // No crossing, and NaN corners are skipped.
    assert!(zero_contour(&[0.0, 1.0], &[0.0, 1.0], &[vec![1.0, 1.0], vec![1.0, 1.0]]).is_empty());
    assert!(zero_contour(
        &[0.0, 1.0],
        &[0.0, 1.0],
        &[vec![f64::NAN, -1.0], vec![1.0, 1.0]]
    )
    .is_empty());
}

/// Shoelace area of a polygon.
fn polygon_area(p: &[(f64, f64)]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|k| p[k].0 * p[(k + 1) % n].1 - p[(k + 1) % n].0 * p[k].1)
        .sum::<f64>()
        .abs()
        / 2.0
}

#[test]
fn feasible_region_is_exact_for_linear_constraints_and_converges_for_a_disk() {
    // Two linear constraints on the unit square: x + y <= 1.2 and y >= 0.3 x. Linear fields
    // are interpolated exactly, so the shaded area is the polygon's closed form.
    let c: Vec<f64> = (0..7).map(|i| i as f64 / 6.0).collect();
    let field = |f: &dyn Fn(f64, f64) -> f64| -> Vec<Vec<f64>> {
        c.iter()
            .map(|&y| c.iter().map(|&x| f(x, y)).collect())
            .collect()
    };
    let g1 = field(&|x, y| x + y - 1.2);
    let g2 = field(&|x, y| 0.3 * x - y);
    let polys = feasible_region(&c, &c, &[&g1, &g2], &[]);
    let area: f64 = polys.iter().map(|p| polygon_area(p)).sum();
    // The square minus {x + y > 1.2} (a triangle of legs 0.8) minus the part of {y < 0.3 x}
    // with x + y <= 1.2, the quadrilateral (0,0), (1,0), (1,0.2), (12/13, 3.6/13).
    let cut = polygon_area(&[
        (0.0, 0.0),
        (1.0, 0.0),
        (1.0, 0.2),
        (12.0 / 13.0, 3.6 / 13.0),
    ]);
    let exact = 1.0 - 0.8 * 0.8 / 2.0 - cut;
    assert!((area - exact).abs() < 1e-12, "area {area} vs {exact}");
    // Every vertex meets both constraints (to rounding).
    for (x, y) in polys.iter().flatten() {
        assert!(
            x + y - 1.2 <= 1e-12 && 0.3 * x - y <= 1e-12,
            "({x}, {y}) infeasible"
        );
    }
    // A disk of radius^2 0.5: the area converges to pi r^2 at second order in the cell size.
    let disk_err = |n: usize| {
        let c: Vec<f64> = (0..n)
            .map(|i| -1.0 + 2.0 * i as f64 / (n - 1) as f64)
            .collect();
        let g: Vec<Vec<f64>> = c
            .iter()
            .map(|&y| c.iter().map(|&x| x * x + y * y - 0.5).collect())
            .collect();
        let a: f64 = feasible_region(&c, &c, &[&g], &[])
            .iter()
            .map(|p| polygon_area(p))
            .sum();
        (a - std::f64::consts::PI * 0.5).abs()
    };
    let (e1, e2) = (disk_err(21), disk_err(41));
    assert!(e1 < 0.02 && e2 < e1 / 3.0, "disk area errors {e1}, {e2}");
    // A corner flagged infeasible for another reason (every g <= 0 there) drops its cell:
    // the corner cell's feasible part is 1/36 less the triangle under y = 0.3 x (1/240).
    let mut mask = vec![vec![true; 7]; 7];
    mask[0][0] = false;
    let masked: f64 = feasible_region(&c, &c, &[&g1, &g2], &mask)
        .iter()
        .map(|p| polygon_area(p))
        .sum();
    assert!(
        (exact - masked - (1.0 / 36.0 - 1.0 / 240.0)).abs() < 1e-12,
        "masked area {masked}"
    );
}

#[test]
fn region_legend_lists_only_drawn_boundaries() {
    let (_keep, dir) = out_dir();
    let c: Vec<f64> = (0..11).map(|i| i as f64 / 10.0).collect();
    let field = |f: &dyn Fn(f64, f64) -> f64| -> Vec<Vec<f64>> {
        c.iter()
            .map(|&y| c.iter().map(|&x| f(x, y)).collect())
            .collect()
    };
    let spec = RegionPlot {
        title: "Legend check".into(),
        x_label: "Piston diameter [m]".into(),
        y_label: "Orifice diameter [m]".into(),
        x: c.clone(),
        y: c.clone(),
        feasible: vec![],
        boundaries: vec![
            ("drawn_one".into(), field(&|x, y| x + y - 1.0)),
            ("always_met".into(), field(&|x, _| x - 5.0)),
            ("never_met".into(), field(&|_, y| 5.0 - y)),
        ],
        marker: Some((0.2, 0.3, "optimum".into())),
    };
    let files = region_plot(&dir.join("legend_check"), &spec).unwrap();
    check_plot(&files, Figure::Region(&spec));
    let svg = fs::read_to_string(&files.svg).unwrap();
    assert!(svg.contains("drawn_one = limit"));
    assert!(!svg.contains("always_met = limit") && !svg.contains("never_met = limit"));
    assert!(svg.contains("always_met: met everywhere"));
    assert!(svg.contains("never_met: violated everywhere"));
    assert!(svg.contains("Ticks mark each boundary"));
    assert!(!svg.contains("fail a physics check"));
    // A design meeting every constraint but flagged infeasible (a failed physics check) is
    // left blank, and the legend says why.
    let mut failed = spec.clone();
    failed.feasible = vec![vec![true; 11]; 11];
    failed.feasible[1][1] = false;
    failed.boundaries.truncate(2); // without the constraint violated everywhere
    let files = region_plot(&dir.join("legend_failed"), &failed).unwrap();
    let svg = fs::read_to_string(&files.svg).unwrap();
    assert!(svg.contains("fail a physics check"));
}

#[test]
fn viridis_endpoints() {
    assert_eq!(viridis(0.0), plotters::style::RGBColor(68, 1, 84));
    assert_eq!(viridis(1.0), plotters::style::RGBColor(253, 231, 37));
    assert_eq!(viridis(-3.0), viridis(0.0));
    assert_eq!(viridis(7.0), viridis(1.0));
}

#[test]
fn write_atomic_replaces_and_leaves_no_temp() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.txt");
    write_atomic(&p, b"first").unwrap();
    write_atomic(&p, b"second").unwrap();
    assert_eq!(fs::read(&p).unwrap(), b"second");
    assert_eq!(dir_entries(dir.path()), vec!["a.txt".to_string()]);
}

#[test]
fn write_atomic_error_creates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // Missing parent directory.
    let p = dir.path().join("missing").join("a.txt");
    let err = write_atomic(&p, b"x").unwrap_err();
    assert!(matches!(err, OutputError::Io { .. }));
    assert!(err.to_string().contains("missing"), "{err}");
    assert!(!p.exists());
    // Target is an existing directory: the rename fails, the temp file is removed.
    let d = dir.path().join("sub");
    fs::create_dir(&d).unwrap();
    fs::write(d.join("keep"), b"k").unwrap();
    let err = write_atomic(&d, b"x").unwrap_err();
    assert!(err.to_string().contains("sub"), "{err}");
    assert!(d.is_dir());
    assert_eq!(dir_entries(dir.path()), vec!["sub".to_string()]);
    // No file name at all.
    assert!(write_atomic(Path::new("/"), b"x").is_err());
}

#[test]
fn json_is_pretty_and_atomic() {
    #[derive(serde::Serialize)]
    struct R {
        name: &'static str,
        values: Vec<f64>,
    }
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("r.json");
    write_json_atomic(
        &p,
        &R {
            name: "pump",
            values: vec![0.1, 1.0 / 3.0],
        },
    )
    .unwrap();
    let s = fs::read_to_string(&p).unwrap();
    assert!(s.contains("\n  \"name\": \"pump\""), "{s}");
    let v: serde_json::Value = serde_json::from_str(&s).unwrap();
    assert_eq!(v["values"][1].as_f64().unwrap(), 1.0 / 3.0);
    assert_eq!(dir_entries(dir.path()), vec!["r.json".to_string()]);
}

#[test]
fn csv_table_width_precision_and_quoting() {
    let mut t = CsvTable::new(vec!["case".into(), "x".into(), "y".into()]);
    let err = t.push_row(&[1.0, 2.0]).unwrap_err();
    assert!(matches!(
        err,
        OutputError::RowWidth {
            row: 0,
            expected: 3,
            got: 2
        }
    ));
    assert!(t.push_record(vec!["a".into()]).is_err());
    assert!(t.is_empty());
    let third = 1.0 / 3.0;
    t.push_row(&[1.0, third, 1e-12]).unwrap();
    t.push_record(vec![
        "sea state, \"A\"".into(),
        format_f64(0.1),
        format_f64(-2.5),
    ])
    .unwrap();
    assert_eq!(t.len(), 2);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.csv");
    t.write_atomic(&p).unwrap();
    let s = fs::read_to_string(&p).unwrap();
    let mut lines = s.lines();
    assert_eq!(lines.next(), Some("case,x,y"));
    assert_eq!(lines.next(), Some("1,0.3333333333333333,0.000000000001"));
    assert_eq!(lines.next(), Some("\"sea state, \"\"A\"\"\",0.1,-2.5"));
    // Round trip: parsed numbers are bit-identical.
    let mut r = csv::Reader::from_path(&p).unwrap();
    let rec = r.records().next().unwrap().unwrap();
    assert_eq!(rec[1].parse::<f64>().unwrap().to_bits(), third.to_bits());
    assert_eq!(dir_entries(dir.path()), vec!["t.csv".to_string()]);
}

#[test]
fn ensure_dir_creates_and_rejects_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("a").join("b");
    ensure_dir(&d).unwrap();
    ensure_dir(&d).unwrap();
    assert!(d.is_dir());
    let f = dir.path().join("file");
    fs::write(&f, b"x").unwrap();
    let err = ensure_dir(&f).unwrap_err();
    assert!(matches!(err, OutputError::InvalidPath { .. }));
    assert!(err.to_string().contains("file"));
}
