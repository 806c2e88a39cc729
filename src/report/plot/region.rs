//! The feasible-region map of a design slice.
//!
//! One interpolation serves the shading and the contour lines: every grid cell is split into
//! four triangles around its centre (the centre's value is the mean of the corners), and each
//! constraint function `g` is linear on each triangle. The zero contours are the straight
//! pieces where that linear `g` crosses 0 (marching triangles), and the feasible region is each
//! triangle clipped by every half-plane `g <= 0` (Sutherland-Hodgman), so the shading's edge is
//! exactly the drawn boundary. Ticks on the feasible side of each boundary point down its
//! gradient; constraints without a boundary in the slice are named in a note, not in the
//! legend.

use std::ops::Range;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    axis_text, check_axis, draw_err, edges, font, format_tick, line_swatch, palette, wrap,
    PlotError, RegionPlot, LEGEND_SIZE, LEGEND_WIDTH, TITLE_SIZE,
};

/// One straight piece of a zero contour, with the gradient of the (linear) constraint function
/// on the triangle it crosses, in data units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContourSegment {
    pub a: (f64, f64),
    pub b: (f64, f64),
    /// `(dg/dx, dg/dy)`; the feasible side (`g < 0`) lies against it.
    pub grad: (f64, f64),
}

/// A triangle corner: its position and the value of every field there.
#[derive(Debug, Clone)]
struct Vertex {
    p: (f64, f64),
    g: Vec<f64>,
}

/// The four triangles of cell `(i, j)` around its centre, whose values are the corner means;
/// `None` when a corner value of any field is not finite.
fn cell_triangles(
    x: &[f64],
    y: &[f64],
    fields: &[&[Vec<f64>]],
    i: usize,
    j: usize,
) -> Option<[[Vertex; 3]; 4]> {
    let corner = |jj: usize, ii: usize| -> Option<Vertex> {
        let g: Option<Vec<f64>> = fields
            .iter()
            .map(|f| f.get(jj).and_then(|r| r.get(ii)).copied())
            .collect();
        let g = g?;
        g.iter().all(|v| v.is_finite()).then_some(Vertex {
            p: (x[ii], y[jj]),
            g,
        })
    };
    let c = [
        corner(j, i)?,
        corner(j, i + 1)?,
        corner(j + 1, i + 1)?,
        corner(j + 1, i)?,
    ];
    let centre = Vertex {
        p: ((x[i] + x[i + 1]) / 2.0, (y[j] + y[j + 1]) / 2.0),
        g: (0..fields.len())
            .map(|k| c.iter().map(|v| v.g[k]).sum::<f64>() / 4.0)
            .collect(),
    };
    let tri = |a: usize, b: usize| [centre.clone(), c[a].clone(), c[b].clone()];
    Some([tri(0, 1), tri(1, 2), tri(2, 3), tri(3, 0)])
}

/// The point where field `k` is 0 on the edge `p`-`q` (its sign differs at the two ends), with
/// every field linearly interpolated.
fn crossing(p: &Vertex, q: &Vertex, k: usize) -> Vertex {
    let t = p.g[k] / (p.g[k] - q.g[k]);
    Vertex {
        p: (p.p.0 + t * (q.p.0 - p.p.0), p.p.1 + t * (q.p.1 - p.p.1)),
        g: p.g.iter().zip(&q.g).map(|(a, b)| a + t * (b - a)).collect(),
    }
}

/// The gradient of field `k`, linear on the triangle `t`.
fn gradient(t: &[Vertex; 3], k: usize) -> (f64, f64) {
    let (dx1, dy1) = (t[1].p.0 - t[0].p.0, t[1].p.1 - t[0].p.1);
    let (dx2, dy2) = (t[2].p.0 - t[0].p.0, t[2].p.1 - t[0].p.1);
    let (dg1, dg2) = (t[1].g[k] - t[0].g[k], t[2].g[k] - t[0].g[k]);
    let det = dx1 * dy2 - dx2 * dy1;
    ((dg1 * dy2 - dg2 * dy1) / det, (dx1 * dg2 - dx2 * dg1) / det)
}

/// Zero-contour segments of `g` on the grid `(x, y)` (`g[j][i]` at `(x[i], y[j])`): linear
/// interpolation on the four triangles of each cell (see the module doc). Cells with a
/// non-finite corner are skipped.
pub fn zero_contour(x: &[f64], y: &[f64], g: &[Vec<f64>]) -> Vec<ContourSegment> {
    let mut segs = Vec::new();
    for j in 0..y.len().saturating_sub(1) {
        for i in 0..x.len().saturating_sub(1) {
            let Some(tris) = cell_triangles(x, y, &[g], i, j) else {
                continue;
            };
            for t in &tris {
                let pts: Vec<Vertex> = (0..3)
                    .filter(|&e| (t[e].g[0] >= 0.0) != (t[(e + 1) % 3].g[0] >= 0.0))
                    .map(|e| crossing(&t[e], &t[(e + 1) % 3], 0))
                    .collect();
                if let [a, b] = pts.as_slice() {
                    segs.push(ContourSegment {
                        a: a.p,
                        b: b.p,
                        grad: gradient(t, 0),
                    });
                }
            }
        }
    }
    segs
}

/// The part of polygon `poly` where field `k` is <= 0 (one Sutherland-Hodgman pass; exact
/// because the fields are linear on the triangle the polygon lies in).
fn clip(poly: &[Vertex], k: usize) -> Vec<Vertex> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for (n, p) in poly.iter().enumerate() {
        let q = &poly[(n + 1) % poly.len()];
        let (p_in, q_in) = (p.g[k] <= 0.0, q.g[k] <= 0.0);
        if p_in {
            out.push(p.clone());
        }
        if p_in != q_in {
            out.push(crossing(p, q, k));
        }
    }
    out
}

/// Polygons covering where every field in `fields` is <= 0, on the same interpolation as
/// [`zero_contour`]. A cell with a corner marked infeasible in `mask` although every field
/// is <= 0 there (a design that failed for another reason) is left out whole.
pub fn feasible_region(
    x: &[f64],
    y: &[f64],
    fields: &[&[Vec<f64>]],
    mask: &[Vec<bool>],
) -> Vec<Vec<(f64, f64)>> {
    let failed = |j: usize, i: usize| {
        let masked = mask.get(j).and_then(|r| r.get(i)) == Some(&false);
        masked && fields.iter().all(|f| f[j][i] <= 0.0)
    };
    let mut polys = Vec::new();
    for j in 0..y.len().saturating_sub(1) {
        for i in 0..x.len().saturating_sub(1) {
            if failed(j, i) || failed(j, i + 1) || failed(j + 1, i) || failed(j + 1, i + 1) {
                continue;
            }
            let Some(tris) = cell_triangles(x, y, fields, i, j) else {
                continue;
            };
            for t in tris {
                let poly =
                    (0..fields.len()).fold(
                        t.to_vec(),
                        |p, k| {
                            if p.len() < 3 {
                                p
                            } else {
                                clip(&p, k)
                            }
                        },
                    );
                if poly.len() >= 3 {
                    polys.push(poly.into_iter().map(|v| v.p).collect());
                }
            }
        }
    }
    polys
}

/// Polygons covering the feasible grid points when no constraint function is given: for each
/// cell, the marching-squares polygon of the feasible corners (cut at edge midpoints where
/// feasibility changes). A grid with a single row or column gives one rectangle per feasible
/// point.
pub fn feasible_polygons(x: &[f64], y: &[f64], feasible: &[Vec<bool>]) -> Vec<Vec<(f64, f64)>> {
    let at = |j: usize, i: usize| {
        feasible
            .get(j)
            .and_then(|r| r.get(i))
            .copied()
            .unwrap_or(false)
    };
    let mut polys = Vec::new();
    if x.len() < 2 || y.len() < 2 {
        let (xe, ye) = (edges(x), edges(y));
        for j in 0..y.len() {
            for i in 0..x.len() {
                if at(j, i) {
                    polys.push(vec![
                        (xe[i], ye[j]),
                        (xe[i + 1], ye[j]),
                        (xe[i + 1], ye[j + 1]),
                        (xe[i], ye[j + 1]),
                    ]);
                }
            }
        }
        return polys;
    }
    for j in 0..y.len() - 1 {
        for i in 0..x.len() - 1 {
            // Corners counter-clockwise from the lower left.
            let c = [
                ((x[i], y[j]), at(j, i)),
                ((x[i + 1], y[j]), at(j, i + 1)),
                ((x[i + 1], y[j + 1]), at(j + 1, i + 1)),
                ((x[i], y[j + 1]), at(j + 1, i)),
            ];
            if !c.iter().any(|k| k.1) {
                continue;
            }
            let mut poly = Vec::with_capacity(8);
            for k in 0..4 {
                let (p, inside) = c[k];
                let (q, next_inside) = c[(k + 1) % 4];
                if inside {
                    poly.push(p);
                }
                if inside != next_inside {
                    poly.push(((p.0 + q.0) / 2.0, (p.1 + q.1) / 2.0));
                }
            }
            polys.push(poly);
        }
    }
    polys
}

/// Fill colour of the feasible region.
const SHADE: RGBColor = RGBColor(196, 232, 204);
/// Marker colour of the optimum.
const MARKER: RGBColor = RGBColor(200, 0, 0);
/// Spacing of the feasible-side ticks along a boundary, and their length [px].
const TICK_EVERY_PX: f64 = 18.0;
const TICK_LEN_PX: f64 = 9.0;

/// What a constraint without a boundary in the slice does there.
fn no_boundary_status(g: &[Vec<f64>]) -> &'static str {
    let vals = || g.iter().flatten().filter(|v| v.is_finite());
    if vals().all(|v| *v <= 0.0) {
        "met everywhere"
    } else if vals().all(|v| *v > 0.0) {
        "violated everywhere"
    } else {
        "no boundary drawn"
    }
}

/// Pixel geometry of the plotting area: data to pixel, and the box.
struct PixelMap {
    origin: (f64, f64),
    scale: (f64, f64),
    data0: (f64, f64),
    bbox: ((i32, i32), (i32, i32)),
}

impl PixelMap {
    fn of<DB: DrawingBackend<ErrorType: 'static>>(
        chart: &RegionChart<'_, DB>,
        xr: &Range<f64>,
        yr: &Range<f64>,
    ) -> Self {
        let (p0, p1) = (
            chart.backend_coord(&(xr.start, yr.start)),
            chart.backend_coord(&(xr.end, yr.end)),
        );
        PixelMap {
            origin: (p0.0 as f64, p0.1 as f64),
            scale: (
                (p1.0 - p0.0) as f64 / (xr.end - xr.start),
                (p1.1 - p0.1) as f64 / (yr.end - yr.start),
            ),
            data0: (xr.start, yr.start),
            bbox: ((p0.0, p1.1), (p1.0, p0.1)),
        }
    }

    fn px(&self, p: (f64, f64)) -> (f64, f64) {
        (
            self.origin.0 + (p.0 - self.data0.0) * self.scale.0,
            self.origin.1 + (p.1 - self.data0.1) * self.scale.1,
        )
    }

    /// The unit pixel direction towards the feasible side of a segment with gradient `grad`.
    fn feasible_dir(&self, grad: (f64, f64)) -> Option<(f64, f64)> {
        let (gx, gy) = (grad.0 / self.scale.0, grad.1 / self.scale.1);
        let n = gx.hypot(gy);
        (n.is_finite() && n > 0.0).then(|| (-gx / n, -gy / n))
    }

    fn inside(&self, p: (f64, f64), pad: f64) -> bool {
        let ((x0, y0), (x1, y1)) = self.bbox;
        p.0 >= x0 as f64 + pad
            && p.0 <= x1 as f64 - pad
            && p.1 >= y0 as f64 + pad
            && p.1 <= y1 as f64 - pad
    }

    /// Distance of `p` to the nearest edge of the plotting area.
    fn depth(&self, p: (f64, f64)) -> f64 {
        let ((x0, y0), (x1, y1)) = self.bbox;
        (p.0 - x0 as f64)
            .min(x1 as f64 - p.0)
            .min(p.1 - y0 as f64)
            .min(y1 as f64 - p.1)
    }
}

/// Whether the segment `a`-`b` passes through the box of half-sizes `half` centred on `c`
/// (sampled every pixel along the segment).
fn segment_meets_box(a: (f64, f64), b: (f64, f64), c: (f64, f64), half: (f64, f64)) -> bool {
    let n = (b.0 - a.0).hypot(b.1 - a.1).ceil().max(1.0) as usize;
    (0..=n).any(|k| {
        let t = k as f64 / n as f64;
        let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        (p.0 - c.0).abs() <= half.0 && (p.1 - c.1).abs() <= half.1
    })
}

fn ipt(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

/// Ticks every [`TICK_EVERY_PX`] along `segs`, pointing to the feasible side.
fn draw_ticks<DB: DrawingBackend<ErrorType: 'static>>(
    root: &DrawingArea<DB, Shift>,
    map: &PixelMap,
    segs: &[ContourSegment],
    color: RGBColor,
    title: &str,
) -> Result<(), PlotError> {
    let mut run = TICK_EVERY_PX / 2.0;
    for s in segs {
        let (a, b) = (map.px(s.a), map.px(s.b));
        run += (b.0 - a.0).hypot(b.1 - a.1);
        if run < TICK_EVERY_PX {
            continue;
        }
        run %= TICK_EVERY_PX;
        let Some(d) = map.feasible_dir(s.grad) else {
            continue;
        };
        let m = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
        let end = (m.0 + TICK_LEN_PX * d.0, m.1 + TICK_LEN_PX * d.1);
        if map.inside(end, 0.0) {
            root.draw(&PathElement::new(
                vec![ipt(m), ipt(end)],
                color.stroke_width(2),
            ))
            .map_err(|e| draw_err(title, e))?;
        }
    }
    Ok(())
}

/// The name of a boundary on its feasible side, at the segment deepest inside the plot that
/// keeps clear of the `taken` label positions; returns the position used.
fn draw_boundary_label<DB: DrawingBackend<ErrorType: 'static>>(
    root: &DrawingArea<DB, Shift>,
    map: &PixelMap,
    (name, segs, color): (&str, &[ContourSegment], RGBColor),
    (taken, lines): (&[Px], &[(Px, Px)]),
    title: &str,
) -> Result<Option<(f64, f64)>, PlotError> {
    let style = font(LEGEND_SIZE)
        .color(&color)
        .pos(Pos::new(HPos::Center, VPos::Center));
    let (w, h) = root
        .estimate_text_size(name, &style)
        .map_err(|e| draw_err(title, e))?;
    let clear = (w as f64).max(h as f64) + 10.0;
    let at = segs
        .iter()
        .filter_map(|s| {
            let d = map.feasible_dir(s.grad)?;
            let (a, b) = (map.px(s.a), map.px(s.b));
            let off = 14.0 + h as f64 / 2.0 + w as f64 / 2.0 * d.0.abs();
            Some(((a.0 + b.0) / 2.0 + off * d.0, (a.1 + b.1) / 2.0 + off * d.1))
        })
        .filter(|p| map.inside(*p, w.max(h) as f64 / 2.0 + 4.0))
        .filter(|p| taken.iter().all(|q| (p.0 - q.0).hypot(p.1 - q.1) > clear))
        .filter(|p| {
            // The text's box, with a margin, clear of every boundary.
            let (hw, hh) = (w as f64 / 2.0 + 5.0, h as f64 / 2.0 + 5.0);
            lines
                .iter()
                .all(|&(a, b)| !segment_meets_box(a, b, *p, (hw, hh)))
        })
        .max_by(|p, q| map.depth(*p).total_cmp(&map.depth(*q)));
    let Some(p) = at else {
        return Ok(None);
    };
    let (x, y) = ipt(p);
    let (hw, hh) = (w as i32 / 2 + 3, h as i32 / 2 + 2);
    let de = |e| draw_err(title, e);
    root.draw(&Rectangle::new(
        [(x - hw, y - hh), (x + hw, y + hh)],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(de)?;
    root.draw_text(name, &style, (x, y)).map_err(de)?;
    Ok(Some(p))
}

type RegionChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Shades the feasible region (from the constraint functions when given, else from the
/// feasibility flags); whether anything could be shaded.
fn shade_feasible<DB: DrawingBackend<ErrorType: 'static>>(
    chart: &mut RegionChart<'_, DB>,
    s: &RegionPlot,
) -> Result<bool, DrawingAreaErrorKind<DB::ErrorType>> {
    let fields: Vec<&[Vec<f64>]> = s.boundaries.iter().map(|(_, g)| g.as_slice()).collect();
    let polys = if fields.is_empty() {
        feasible_polygons(&s.x, &s.y, &s.feasible)
    } else {
        feasible_region(&s.x, &s.y, &fields, &s.feasible)
    };
    // Each polygon filled and outlined in the same colour: the rasteriser leaves hairline
    // gaps between abutting polygons otherwise.
    chart.draw_series(
        polys
            .iter()
            .map(|p| Polygon::new(p.clone(), SHADE.filled())),
    )?;
    chart.draw_series(polys.into_iter().map(|mut p| {
        p.push(p[0]);
        PathElement::new(p, SHADE.stroke_width(1))
    }))?;
    Ok(!s.feasible.is_empty() || !fields.is_empty())
}

/// A pixel position.
type Px = (f64, f64);

/// A constraint without a boundary in the slice, and what it does there.
type Absent<'a> = (&'a str, &'static str);

/// One drawn boundary: its name, colour and segments.
type Boundary<'a> = (&'a str, RGBColor, Vec<ContourSegment>);

/// Draws each constraint's boundary with its feasible-side ticks, the marker and the
/// boundaries' labels; returns the boundaries drawn and the constraints without one, with what
/// they do in the slice.
fn draw_boundaries<'s, DB: DrawingBackend<ErrorType: 'static>>(
    root: &DrawingArea<DB, Shift>,
    chart: &mut RegionChart<'_, DB>,
    map: &PixelMap,
    s: &'s RegionPlot,
) -> Result<(Vec<Boundary<'s>>, Vec<Absent<'s>>), PlotError> {
    let de = |e| draw_err(&s.title, e);
    let mut drawn: Vec<Boundary> = Vec::new();
    let mut absent: Vec<Absent> = Vec::new();
    for (k, (name, g)) in s.boundaries.iter().enumerate() {
        let segs = zero_contour(&s.x, &s.y, g);
        if segs.is_empty() {
            absent.push((name, no_boundary_status(g)));
        } else {
            drawn.push((name, palette(k), segs));
        }
    }
    for (_, color, segs) in &drawn {
        let color = *color;
        chart
            .draw_series(
                segs.iter()
                    .map(|c| PathElement::new(vec![c.a, c.b], color.stroke_width(3))),
            )
            .map_err(de)?;
        draw_ticks(root, map, segs, color, &s.title)?;
    }
    let mut taken: Vec<(f64, f64)> = Vec::new();
    if let Some((mx, my, _)) = &s.marker {
        let (mx, my) = (*mx, *my);
        chart
            .draw_series([EmptyElement::at((mx, my))
                + Circle::new((0, 0), 9, WHITE.filled())
                + Circle::new((0, 0), 9, BLACK.stroke_width(2))
                + Circle::new((0, 0), 5, MARKER.filled())])
            .map_err(de)?;
        taken.push(map.px((mx, my)));
    }
    let lines: Vec<_> = drawn
        .iter()
        .flat_map(|(_, _, segs)| segs.iter().map(|c| (map.px(c.a), map.px(c.b))))
        .collect();
    for (name, color, segs) in &drawn {
        let avoid = (taken.as_slice(), lines.as_slice());
        if let Some(p) = draw_boundary_label(root, map, (name, segs, *color), avoid, &s.title)? {
            taken.push(p);
        }
    }
    Ok((drawn, absent))
}

pub(super) fn draw_region<DB: DrawingBackend<ErrorType: 'static>>(
    root: &DrawingArea<DB, Shift>,
    s: &RegionPlot,
) -> Result<(), PlotError> {
    let de = |e| draw_err(&s.title, e);
    let xe = edges(&s.x);
    let ye = edges(&s.y);
    // Axis range: the grid itself (cell edges would add half a cell of nothing).
    let range = |c: &[f64], e: &[f64]| {
        if c.len() > 1 {
            c[0]..c[c.len() - 1]
        } else {
            e[0]..e[1]
        }
    };
    let (xr, yr) = (range(&s.x, &xe), range(&s.y, &ye));
    check_axis(&s.title, &xr)?;
    check_axis(&s.title, &yr)?;
    let (xtol, ytol) = ((xr.end - xr.start) * 1e-9, (yr.end - yr.start) * 1e-9);
    let titled = root
        .margin(12, 0, 0, 0)
        .titled(&s.title, font(TITLE_SIZE))
        .map_err(de)?;
    let w = titled.dim_in_pixel().0 as i32;
    let (plot_area, legend_area) = titled.split_horizontally(w - LEGEND_WIDTH);
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(xr.clone(), yr.clone())
        .map_err(de)?;
    let shaded = shade_feasible(&mut chart, s).map_err(de)?;
    axis_text(&mut chart.configure_mesh(), &s.x_label, &s.y_label)
        .x_label_formatter(&|v| format_tick(*v, xtol))
        .y_label_formatter(&|v| format_tick(*v, ytol))
        // Translucent grid lines, so they stay subtle over the shading too.
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .draw()
        .map_err(de)?;
    let map = PixelMap::of(&chart, &xr, &yr);
    let (drawn, absent) = draw_boundaries(root, &mut chart, &map, s)?;
    let failed = s.feasible.iter().enumerate().any(|(j, row)| {
        row.iter().enumerate().any(|(i, ok)| {
            !ok && !s.boundaries.is_empty() && s.boundaries.iter().all(|(_, g)| g[j][i] <= 0.0)
        })
    });
    let legend = RegionLegend {
        shaded,
        failed,
        drawn: drawn.iter().map(|(n, c, _)| (*n, *c)).collect(),
        marker: s.marker.as_ref().map(|m| m.2.as_str()),
        absent,
    };
    draw_region_legend(&legend_area, &legend, &s.title)
}

/// What the legend column of a region map lists.
struct RegionLegend<'a> {
    shaded: bool,
    /// Some design meets every constraint but failed otherwise (a physics check): its cells
    /// are left blank.
    failed: bool,
    drawn: Vec<(&'a str, RGBColor)>,
    marker: Option<&'a str>,
    absent: Vec<Absent<'a>>,
}

/// The legend column: the shading, each drawn boundary (its swatch ticked on the feasible
/// side), the marker, then a note naming the constraints without a boundary in the slice.
fn draw_region_legend<DB: DrawingBackend<ErrorType: 'static>>(
    area: &DrawingArea<DB, Shift>,
    l: &RegionLegend,
    title: &str,
) -> Result<(), PlotError> {
    let de = |e| draw_err(title, e);
    let style = font(LEGEND_SIZE);
    let mut y = 40;
    let entry = |area: &DrawingArea<DB, Shift>, text: &str, y: &mut i32| {
        for line in wrap(text, 24) {
            area.draw_text(&line, &style, (46, *y)).map_err(de)?;
            *y += 22;
        }
        *y += 8;
        Ok::<(), PlotError>(())
    };
    if l.shaded {
        area.draw(&Rectangle::new([(8, y + 2), (32, y + 16)], SHADE.filled()))
            .map_err(de)?;
        entry(area, "Feasible (every constraint met)", &mut y)?;
    }
    for (name, color) in &l.drawn {
        let sw = (8, y + 6);
        area.draw(&line_swatch(sw, *color, 3)).map_err(de)?;
        for dx in [6, 18] {
            let p = (sw.0 + dx, sw.1);
            area.draw(&PathElement::new(
                vec![p, (p.0, p.1 + 7)],
                color.stroke_width(2),
            ))
            .map_err(de)?;
        }
        entry(area, &format!("{name} = limit"), &mut y)?;
    }
    if let Some(label) = l.marker {
        area.draw(
            &(EmptyElement::at((20, y + 9))
                + Circle::new((0, 0), 7, BLACK.stroke_width(2))
                + Circle::new((0, 0), 4, MARKER.filled())),
        )
        .map_err(de)?;
        entry(area, label, &mut y)?;
    }
    if !l.drawn.is_empty() {
        y += 6;
        for line in wrap("Ticks mark each boundary's feasible side.", 30) {
            area.draw_text(&line, &style, (8, y)).map_err(de)?;
            y += 22;
        }
    }
    if l.failed {
        y += 6;
        for line in wrap("Blank cells inside: designs that fail a physics check.", 30) {
            area.draw_text(&line, &style, (8, y)).map_err(de)?;
            y += 22;
        }
    }
    if !l.absent.is_empty() {
        y += 14;
        area.draw_text("No boundary in this slice:", &style, (8, y))
            .map_err(de)?;
        y += 24;
        for (name, status) in &l.absent {
            area.draw_text(&format!("{name}: {status}"), &style, (8, y))
                .map_err(de)?;
            y += 22;
        }
    }
    Ok(())
}
