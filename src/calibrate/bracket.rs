//! Brent's minimisation seeded with a bracket whose three points are already evaluated.
//!
//! The calibrator's one-dimensional searches (the inner parameters in [`super::fit`], the
//! motion's frequency in [`super::kinematics`]) scan a grid, then refine the bracket around
//! its best point. Brent's method (Brent 1973, "Algorithms for minimization
//! without derivatives", ch. 5; the `localmin` procedure) started cold on that bracket spends
//! its first evaluations rediscovering what the grid knows: a golden-section point, then
//! parabolas through points of its own. Seeded with the grid's three points (the best, and
//! its two neighbours as Brent's `w` and `v`), its first step is already the parabola through
//! them, which on the calibrator's chi^2 (quadratic near its optimum) lands within the
//! tolerance in one or two evaluations. Each evaluation is a full linear fit (or a pass over a
//! run's samples), so the evaluations saved are the time saved.

/// A bracket `a < x < b` (or `x` at one end, a grid's edge) with `f(x)` no greater than
/// `f(a)` or `f(b)`: the three points and their values.
#[derive(Debug, Clone, Copy)]
pub struct Bracket {
    pub a: (f64, f64),
    pub x: (f64, f64),
    pub b: (f64, f64),
}

impl Bracket {
    /// The bracket of a grid scan (points `xs`, values `fs`) around its point `k`: `k` and its
    /// neighbours, `k` itself on the side of an end of the grid.
    pub fn around(xs: &[f64], fs: &[f64], k: usize) -> Bracket {
        let (ka, kb) = (k.saturating_sub(1), (k + 1).min(xs.len() - 1));
        Bracket {
            a: (xs[ka], fs[ka]),
            x: (xs[k], fs[k]),
            b: (xs[kb], fs[kb]),
        }
    }
}

/// The index of the smallest of `fs` (the first of equals; 0 when all are NaN).
pub fn best_index(fs: &[f64]) -> usize {
    let mut k = 0;
    for j in 1..fs.len() {
        if fs[j] < fs[k] {
            k = j;
        }
    }
    k
}

/// The golden section's smaller share, (3 - sqrt 5) / 2.
const GOLDEN: f64 = 0.381_966_011_250_105_1;

/// Brent's `localmin` on `bracket`, stopped when the minimum is located to `tol` (absolute,
/// plus `1e-8 |x|`: the bracket shrunk to it, or the parabola through the best three points
/// putting its vertex that close to the best) or after `max_evals` evaluations of `f`: the
/// best point found and its value (the bracket's best when nothing falls below it).
pub fn brent_seeded(
    f: &dyn Fn(f64) -> f64,
    bracket: Bracket,
    tol: f64,
    max_evals: usize,
) -> (f64, f64) {
    let (mut a, mut b) = (bracket.a.0, bracket.b.0);
    let (mut x, mut fx) = bracket.x;
    // w: the second best point, v: the previous w; here the better and worse neighbour.
    let ((mut w, mut fw), (mut v, mut fv)) = if bracket.a.1 <= bracket.b.1 {
        (bracket.a, bracket.b)
    } else {
        (bracket.b, bracket.a)
    };
    // The last step and the one before: as large as the bracket, so that the first two
    // parabolas are tried.
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..max_evals {
        let xm = 0.5 * (a + b);
        let tol1 = 1e-8 * x.abs() + tol;
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            // The parabola through x, w and v: its vertex at x + p / q.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let e_before = e;
            // Accepted when it falls inside the bracket and moves less than half the step
            // before last (the parabolas converge; else golden section takes over).
            if p.abs() < (0.5 * q * e_before).abs() && p > q * (a - x) && p < q * (b - x) {
                // The parabola's vertex within the tolerance of the best point: located.
                // (Brent's own test waits for the bracket to shrink around it, which on a
                // smooth objective costs a golden-section step and a probe per halving of
                // the far side: many evaluations that move the point by less than `tol`.)
                if p.abs() < q * tol1 {
                    break;
                }
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = GOLDEN * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, fx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    fn seeded(f: &dyn Fn(f64) -> f64, xs: [f64; 3], tol: f64) -> (f64, f64) {
        let p = |x: f64| (x, f(x));
        let bracket = Bracket {
            a: p(xs[0]),
            x: p(xs[1]),
            b: p(xs[2]),
        };
        brent_seeded(f, bracket, tol, 30)
    }

    #[test]
    fn a_quadratic_takes_its_vertex_at_the_first_step() {
        // A chi^2 that is a parabola: the parabola through the seed is the function, so its
        // vertex is the first point evaluated, to round-off.
        let n = Cell::new(0);
        let f = |x: f64| {
            n.set(n.get() + 1);
            (x - 0.37).powi(2) / 0.01 + 5.0
        };
        let (x, fx) = seeded(&f, [0.0, 0.5, 1.0], 1e-6);
        assert!((x - 0.37).abs() < 1e-9, "{x}");
        assert!((fx - 5.0).abs() < 1e-12);
        // The 3 seed evaluations and the vertex; the next parabola puts its vertex there.
        assert_eq!(n.get(), 4);
    }

    #[test]
    fn a_non_quadratic_minimum_is_found_to_the_tolerance() {
        // cosh(x - 1.3) + (x - 1.3)^4: minimum 1 at 1.3, not a parabola away from it.
        let f = |x: f64| (x - 1.3).cosh() + (x - 1.3).powi(4);
        let (x, fx) = seeded(&f, [0.0, 1.0, 2.0], 1e-7);
        assert!((x - 1.3).abs() < 1e-5, "{x}");
        assert!((fx - 1.0).abs() < 1e-9);
        // The seed's best at the bracket's end (a grid's edge): the minimum just inside.
        let g = |x: f64| (x - 0.05).powi(2);
        let (x, _) = seeded(&g, [0.0, 0.0, 0.5], 1e-8);
        assert!((x - 0.05).abs() < 1e-6, "{x}");
    }

    #[test]
    fn a_kinked_objective_is_not_left_worse_than_its_seed() {
        // |x - 0.2| + 0.3 |x - 0.6|: the parabolas fail at the kink; golden section finds it.
        let f = |x: f64| (x - 0.2).abs() + 0.3 * (x - 0.6).abs();
        let (x, fx) = seeded(&f, [0.0, 0.25, 0.5], 1e-7);
        assert!((x - 0.2).abs() < 1e-5, "{x}");
        assert!(fx <= f(0.25));
    }
}
