//! The nondimensional heave coefficients of a vertical cylinder in deep water, computed once
//! with Capytaine 3.0.0 (`src/drive/data/make_cylinder_table.py`, committed as
//! `src/drive/data/cylinder_heave.csv` and built into the binary): the defaults of the plain
//! float drive. Bilinear interpolation in (T/r, omega sqrt(r/g)); outside the table: `None`
//! (the caller refuses rather than extrapolates).

use std::sync::OnceLock;

const CSV: &str = include_str!("data/cylinder_heave.csv");

/// The table: draft ratios, nondimensional frequencies, and the two coefficients on the grid.
#[derive(Debug)]
pub(crate) struct CylinderTable {
    pub(crate) draft_over_radius: Vec<f64>,
    pub(crate) omega_nondim: Vec<f64>,
    /// A / (rho r^3), `[draft][omega]`.
    added_mass: Vec<Vec<f64>>,
    /// B / B_FK (Haskind damping of the Froude-Krylov force), `[draft][omega]`.
    damping_ratio: Vec<Vec<f64>>,
}

fn parse() -> CylinderTable {
    let mut rows: Vec<[f64; 4]> = Vec::new();
    for line in CSV.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse().expect("the built-in table is numeric"))
            .collect();
        rows.push([v[0], v[1], v[2], v[3]]);
    }
    let mut drafts: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    drafts.dedup();
    let omegas: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] == drafts[0])
        .map(|r| r[1])
        .collect();
    let grid = |col: usize| -> Vec<Vec<f64>> {
        rows.chunks(omegas.len())
            .map(|c| c.iter().map(|r| r[col]).collect())
            .collect()
    };
    assert_eq!(
        rows.len(),
        drafts.len() * omegas.len(),
        "the built-in table is a full grid"
    );
    CylinderTable {
        added_mass: grid(2),
        damping_ratio: grid(3),
        draft_over_radius: drafts,
        omega_nondim: omegas,
    }
}

/// The built-in table.
pub(crate) fn table() -> &'static CylinderTable {
    static TABLE: OnceLock<CylinderTable> = OnceLock::new();
    TABLE.get_or_init(parse)
}

/// Index and weight of `x` in the increasing `xs` (`None` outside).
fn locate(xs: &[f64], x: f64) -> Option<(usize, f64)> {
    if !(x >= xs[0] && x <= xs[xs.len() - 1]) {
        return None;
    }
    let i = xs.partition_point(|&v| v <= x).clamp(1, xs.len() - 1);
    Some((i - 1, (x - xs[i - 1]) / (xs[i] - xs[i - 1])))
}

impl CylinderTable {
    /// (A / (rho r^3), B / B_FK) at draft ratio `t_r` and `omega sqrt(r/g)`, or `None`
    /// outside the table.
    pub(crate) fn at(&self, t_r: f64, omega_nd: f64) -> Option<(f64, f64)> {
        let (i, u) = locate(&self.draft_over_radius, t_r)?;
        let (j, v) = locate(&self.omega_nondim, omega_nd)?;
        let bil = |g: &Vec<Vec<f64>>| {
            (1.0 - u) * ((1.0 - v) * g[i][j] + v * g[i][j + 1])
                + u * ((1.0 - v) * g[i + 1][j] + v * g[i + 1][j + 1])
        };
        Some((bil(&self.added_mass), bil(&self.damping_ratio)))
    }
}
