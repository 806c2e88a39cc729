//! The table's tensor grid over (Hm0, Te / sqrt(Hm0), epsilon_0): knots per axis (first at quantiles of
//! the records, so that knots are dense where records are), refined by inserting knots, and
//! multilinear weights. A cell (a box between neighbouring knots) is built only when a
//! record lies in it: nodes are the corners of those cells, never of empty ones outside the
//! records' hull.

use std::collections::BTreeSet;

/// Dimensions of the grid: Hm0, Te / sqrt(Hm0), epsilon_0.
pub(crate) const DIMS: usize = 3;

/// A point of the grid's space: (Hm0 m, Te / sqrt(Hm0) s/m^0.5, epsilon_0).
pub(crate) type Point = [f64; DIMS];

/// A node's key: the bits of its coordinates (knots are never moved, only inserted).
pub(crate) type NodeKey = [u64; DIMS];

/// The key of point `x`.
pub(crate) fn key_of(x: &Point) -> NodeKey {
    x.map(f64::to_bits)
}

/// Knots of one axis, strictly increasing (one knot: a degenerate axis, every point on it).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    pub knots: Vec<f64>,
}

impl Axis {
    /// `k` knots at the quantiles 0, 1/(k-1), ..., 1 of `values` (sorted), duplicates
    /// dropped; one knot at the median when `k` is 1.
    pub(crate) fn quantiles(sorted: &[f64], k: usize) -> Axis {
        let n = sorted.len();
        let at = |q: f64| sorted[((q * (n - 1) as f64).round() as usize).min(n - 1)];
        let mut knots: Vec<f64> = if k <= 1 {
            vec![at(0.5)]
        } else {
            (0..k).map(|i| at(i as f64 / (k - 1) as f64)).collect()
        };
        knots.dedup_by(|a, b| *a <= *b);
        Axis { knots }
    }

    /// Cells of the axis (0 for a degenerate one).
    pub(crate) fn cells(&self) -> usize {
        self.knots.len().saturating_sub(1)
    }

    /// The cell holding `x` and its local coordinate in [0, 1] (`x` is inside the knots:
    /// the knots span the records).
    pub(crate) fn locate(&self, x: f64) -> (usize, f64) {
        let n = self.cells();
        if n == 0 {
            return (0, 0.0);
        }
        let k = self.knots.partition_point(|&v| v <= x).clamp(1, n) - 1;
        let (a, b) = (self.knots[k], self.knots[k + 1]);
        (k, ((x - a) / (b - a)).clamp(0.0, 1.0))
    }

    /// Insert the midpoint of cell `k`; `false` when it is narrower than `min_width`.
    pub(crate) fn split(&mut self, k: usize, min_width: f64) -> bool {
        let (a, b) = (self.knots[k], self.knots[k + 1]);
        if b - a < 2.0 * min_width {
            return false;
        }
        self.knots.insert(k + 1, 0.5 * (a + b));
        true
    }
}

/// The grid: one axis per dimension.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Grid {
    pub axes: [Axis; DIMS],
}

/// A cell: its index on each axis.
pub(crate) type Cell = [usize; DIMS];

/// The corners of a cell holding a point and their multilinear weights (at most 8).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Stencil {
    pub cell: Cell,
    pub corners: Vec<(Point, f64)>,
}

impl Grid {
    /// The cell holding `x` and its corners with their weights (products of 1 - t and t;
    /// they sum to 1 and are non-negative, so an interpolated value lies between the corner
    /// values and is monotone along an axis where they are).
    pub(crate) fn stencil(&self, x: &Point) -> Stencil {
        let loc: [(usize, f64); DIMS] = std::array::from_fn(|d| self.axes[d].locate(x[d]));
        let mut corners = vec![([0.0; DIMS], 1.0)];
        for d in 0..DIMS {
            let (k, t) = loc[d];
            let knots = &self.axes[d].knots;
            let mut next = Vec::with_capacity(2 * corners.len());
            for (p, w) in &corners {
                let mut lo = *p;
                lo[d] = knots[k];
                if knots.len() == 1 {
                    next.push((lo, *w));
                    continue;
                }
                let mut hi = *p;
                hi[d] = knots[k + 1];
                next.push((lo, w * (1.0 - t)));
                next.push((hi, w * t));
            }
            corners = next;
        }
        Stencil {
            cell: loc.map(|l| l.0),
            corners,
        }
    }

    /// The cells holding at least one of `points`, in order.
    pub(crate) fn active_cells<'a>(
        &self,
        points: impl Iterator<Item = &'a Point>,
    ) -> BTreeSet<Cell> {
        points.map(|x| self.stencil(x).cell).collect()
    }

    /// The corners of cell `c` (one per distinct knot combination; 8 unless an axis is
    /// degenerate).
    pub(crate) fn corners_of(&self, c: &Cell) -> Vec<Point> {
        let mid: Point = std::array::from_fn(|d| {
            let kn = &self.axes[d].knots;
            if kn.len() == 1 {
                kn[0]
            } else {
                0.5 * (kn[c[d]] + kn[c[d] + 1])
            }
        });
        self.stencil(&mid)
            .corners
            .into_iter()
            .map(|(p, _)| p)
            .collect()
    }

    /// The corners of `cells`, each once, in key order.
    pub(crate) fn nodes_of(&self, cells: &BTreeSet<Cell>) -> Vec<Point> {
        let mut keys = BTreeSet::new();
        let mut out = Vec::new();
        for c in cells {
            for p in self.corners_of(c) {
                if keys.insert(key_of(&p)) {
                    out.push(p);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Multilinear interpolation reproduces a function linear in each coordinate exactly
    /// (f = 1 + 2a + 3b - c + ab c is multilinear), and the weights sum to 1.
    #[test]
    fn multilinear_is_exact_for_multilinear_functions() {
        let f = |p: &Point| 1.0 + 2.0 * p[0] + 3.0 * p[1] - p[2] + p[0] * p[1] * p[2];
        let grid = Grid {
            axes: [
                Axis {
                    knots: vec![0.0, 0.5, 2.0],
                },
                Axis {
                    knots: vec![1.0, 4.0],
                },
                Axis {
                    knots: vec![-1.0, 0.0, 0.3, 1.0],
                },
            ],
        };
        for x in [[0.2, 1.5, -0.4], [1.9, 3.99, 0.31], [0.5, 1.0, 1.0]] {
            let s = grid.stencil(&x);
            let v: f64 = s.corners.iter().map(|(p, w)| w * f(p)).sum();
            let w: f64 = s.corners.iter().map(|(_, w)| w).sum();
            assert!((v - f(&x)).abs() < 1e-12, "{x:?}: {v} vs {}", f(&x));
            assert!((w - 1.0).abs() < 1e-15);
        }
    }

    /// Only the cells holding points give nodes; a degenerate axis keeps one knot.
    #[test]
    fn empty_cells_are_not_built() {
        let grid = Grid {
            axes: [
                Axis {
                    knots: vec![0.0, 1.0, 2.0],
                },
                Axis {
                    knots: vec![0.0, 1.0, 2.0],
                },
                Axis { knots: vec![0.5] },
            ],
        };
        let pts = [[0.5, 0.5, 0.5], [1.5, 0.2, 0.5]];
        let cells = grid.active_cells(pts.iter());
        assert_eq!(cells.len(), 2);
        // Two cells side by side share an edge: 6 corners, not the 9 of the full grid.
        assert_eq!(grid.nodes_of(&cells).len(), 6);
    }
}
