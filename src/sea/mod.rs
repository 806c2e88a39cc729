//! Sea states: wave spectra, spectral metrics, measured-spectrum readers and
//! time-domain synthesis.
//!
//! * [`spectrum`] — the sampled [`Spectrum`] type, its spectral moments (the one moment law)
//!   and the parametric JONSWAP and Pierson-Moskowitz constructors (IEC TS 62600-2,
//!   DNV-RP-C205).
//! * [`metrics`] — spectral moments, Hm0, Te, T02, Tp, spectral width epsilon_0 and wave
//!   power (IEC TS 62600-101, checked against MHKiT).
//! * [`ndbc`] — reader for NDBC `swden` spectral-density text files.
//! * [`csv_spectrum`] — reader for plain `freq_hz,density_m2_hz[,bin_width_hz]` CSV files.
//! * [`records`] — `[[records]]` sources: NDBC files (plain, gzipped, realtime),
//!   [`nc_records`] (WAVEWATCH III, ERA5, NDBC NetCDF, CDIP), [`swan`] `.spec` files and the
//!   [`records_csv`] hindcast, one sea state per record, duration-weighted ([`utc`] time
//!   stamps, jiff). Every reader is handed the table of [`record_table`] and returns the rows
//!   of [`record_rows`]; only [`records`] knows all the readers.
//! * [`hindcast`] — a labelled synthetic multi-year hourly hindcast CSV.
//! * [`sea_state`] — the `sea-states/*.toml` scatter-diagram / sea-state file format; the
//!   spectrum each sea state (and each hindcast row) describes is a [`spectrum_spec`].
//! * [`synthesis`] — surface elevation and linear responses by inverse real FFT.
//!
//! All quantities are SI and every field name carries its unit.

pub mod csv_spectrum;
pub mod hindcast;
pub mod metrics;
pub mod nc_records;
pub mod ndbc;
pub(crate) mod record_rows;
pub(crate) mod record_table;
pub mod records;
pub mod records_csv;
pub mod sea_state;
pub mod spectrum;
pub(crate) mod spectrum_spec;
pub mod swan;
pub mod synthesis;
pub mod utc;

pub use csv_spectrum::read_csv_spectrum;
pub use metrics::SpectralMetrics;
pub use ndbc::{read_swden, NdbcRecord, NdbcSwden, SkippedRecord};
pub use sea_state::{RecordRef, SeaState, SeaStateSet, SpectrumSpec};
pub use spectrum::{dnv_default_gamma, mhkit_bin_widths, uniform_grid, Jonswap, Spectrum};
pub use synthesis::{ramp, stream_index, Amplitudes, Realisation, Synthesiser};
