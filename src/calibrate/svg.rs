//! Minimal SVG plots (private stand-in until the shared `report` plots land).

const W: f64 = 900.0;
const H: f64 = 420.0;
const M: f64 = 60.0;
const COLOURS: [&str; 4] = ["#555555", "#d62728", "#1f77b4", "#2ca02c"];

fn bounds<'a>(series: impl Iterator<Item = (&'a [f64], &'a [f64])>) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in series {
        for (&a, &b) in x.iter().zip(y) {
            if a.is_finite() && b.is_finite() {
                x0 = x0.min(a);
                x1 = x1.max(a);
                y0 = y0.min(b);
                y1 = y1.max(b);
            }
        }
    }
    if !(x1 > x0) {
        x1 = x0 + 1.0;
    }
    if !(y1 > y0) {
        y1 = y0 + 1.0;
    }
    (x0, x1, y0, y1)
}

fn frame(title: &str, xl: &str, yl: &str, b: (f64, f64, f64, f64)) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n<rect x=\"{M}\" y=\"{M}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>\n<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n<text x=\"15\" y=\"{}\" transform=\"rotate(-90 15 {})\" text-anchor=\"middle\">{}</text>\n<text x=\"{M}\" y=\"{}\">{:.3}</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.3}</text>\n<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.3}</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.3}</text>\n",
        W / 2.0, esc(title), W - 2.0 * M, H - 2.0 * M, W / 2.0, H - 15.0, esc(xl), H / 2.0, H / 2.0, esc(yl),
        H - M + 15.0, b.0, W - M, H - M + 15.0, b.1, M - 4.0, H - M, b.2, M - 4.0, M + 10.0, b.3
    )
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn map(b: (f64, f64, f64, f64), x: f64, y: f64) -> (f64, f64) {
    (
        M + (x - b.0) / (b.1 - b.0) * (W - 2.0 * M),
        H - M - (y - b.2) / (b.3 - b.2) * (H - 2.0 * M),
    )
}

/// Lines, one per (label, x, y).
pub fn line_plot(
    title: &str,
    xl: &str,
    yl: &str,
    series: &[(&str, &Vec<f64>, &Vec<f64>)],
) -> String {
    let b = bounds(series.iter().map(|(_, x, y)| (x.as_slice(), y.as_slice())));
    let mut s = frame(title, xl, yl, b);
    for (k, (label, x, y)) in series.iter().enumerate() {
        let pts: Vec<String> = x
            .iter()
            .zip(y.iter())
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(&a, &c)| {
                let (px, py) = map(b, a, c);
                format!("{px:.1},{py:.1}")
            })
            .collect();
        let c = COLOURS[k % COLOURS.len()];
        s.push_str(&format!(
            "<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"1\" points=\"{}\"/>\n",
            pts.join(" ")
        ));
        s.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" fill=\"{c}\">{}</text>\n",
            M + 10.0,
            M + 15.0 + 15.0 * k as f64,
            esc(label)
        ));
    }
    s.push_str("</svg>\n");
    s
}

/// Points, one colour per (label, x, y); at most 4000 points per series.
pub fn scatter_plot(
    title: &str,
    xl: &str,
    yl: &str,
    series: &[(&str, &Vec<f64>, &Vec<f64>)],
) -> String {
    let b = bounds(series.iter().map(|(_, x, y)| (x.as_slice(), y.as_slice())));
    let mut s = frame(title, xl, yl, b);
    for (k, (label, x, y)) in series.iter().enumerate() {
        let c = COLOURS[(k + 1) % COLOURS.len()];
        let stride = (x.len() / 4000).max(1);
        for i in (0..x.len()).step_by(stride) {
            if x[i].is_finite() && y[i].is_finite() {
                let (px, py) = map(b, x[i], y[i]);
                s.push_str(&format!(
                    "<circle cx=\"{px:.1}\" cy=\"{py:.1}\" r=\"1\" fill=\"{c}\"/>\n"
                ));
            }
        }
        s.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" fill=\"{c}\">{}</text>\n",
            M + 10.0,
            M + 15.0 + 15.0 * k as f64,
            esc(label)
        ));
    }
    s.push_str("</svg>\n");
    s
}
