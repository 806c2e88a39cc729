//! wavepump: design tool for wave-driven double-acting reciprocating water pumps.
//!
//! Grown from the model of Boileau and Raman-Nair, *NRC wave pump tests for numerical model
//! development*, NRC OCRE-TR-2013-030 (2013), doi 10.4224/21270175.
//!
//! The flow of data: files ([`config`]) -> pump model ([`pump`]) -> drive and solver
//! ([`solve`], [`simulate`]) -> statistics and reports ([`series`], [`report`]).

pub mod calibrate;
pub mod config;
pub mod drive;
pub mod error;
pub mod optimise;
pub mod pump;
pub mod report;
pub mod sea;
pub mod series;
pub mod simulate;
pub mod solve;
pub mod study;

pub use error::{Error, Result};
