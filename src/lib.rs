//! wavepump: design tool for wave-driven double-acting reciprocating water pumps.
//!
//! Grown from the model of Boileau and Raman-Nair, *NRC wave pump tests for numerical model
//! development*, NRC OCRE-TR-2013-030 (2013), doi 10.4224/21270175.

pub mod calibrate;
pub mod config;
pub mod error;
pub mod pump;
pub mod series;

pub use error::{Error, Result};
