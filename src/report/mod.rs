//! Report output: atomic files ([`output`]) and plots that render without system fonts
//! ([`plot`]).

pub mod output;
pub mod plot;
pub mod serde_inf;
pub mod serde_nan;

pub use output::{
    ensure_dir, write_atomic, write_json_atomic, CsvFile, CsvTable, OutputError, OutputFolder,
};
pub use plot::{
    heatmap, line_plot, region_plot, stacked_time_series, Figure, Heatmap, LinePlot, Panel,
    PlotError, PlotFiles, RegionPlot, Series, SeriesStyle,
};
