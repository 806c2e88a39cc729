//! Report output: atomic files ([`output`]), plots that render without system fonts
//! ([`plot`]) and the `report.html` page of every result folder ([`page`]).

pub(crate) mod failpoint;
pub mod output;
pub mod page;
pub mod plot;
pub mod rows;
pub mod serde_inf;
pub mod serde_nan;
#[cfg(all(test, target_os = "linux"))]
mod write_phase_kills;

pub use output::{
    ensure_dir, write_atomic, write_json_atomic, CsvFile, CsvTable, OutputError, OutputFolder,
};
pub use plot::{
    bar_chart, heatmap, line_plot, region_plot, stacked_time_series, BarChart, Figure, Heatmap,
    LinePlot, Panel, PlotError, PlotFiles, RegionPlot, Series, SeriesStyle,
};
