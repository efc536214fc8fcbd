//! Range checks for config validation, shared by every config section
//! ([`crate::sim::WorldConfig`], [`crate::agent::AgentConfig`]); the error
//! names the field by its dotted path and gives the allowed range.

use crate::error::{Error, Result};

/// Fail with [`Error::Config`] unless `lo <= value <= hi`.
pub fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::config(field, value, format!("{lo}..={hi}")))
    }
}

/// Fail with [`Error::Config`] unless `lo <= value <= hi` (integers).
pub fn check_range_u(field: &str, value: u64, lo: u64, hi: u64) -> Result<()> {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::config(field, value, format!("{lo}..={hi}")))
    }
}
