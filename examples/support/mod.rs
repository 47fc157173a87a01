//! What the examples share. Each example loads it whole as `support` and uses a part of it.
#![allow(dead_code)]

pub mod closed_end_run;
pub mod plot;
pub mod sampling;
pub mod summary;

/// The examples' `depth=half-row|spacing`: the free-surface particles' depth below the surface,
/// half a row (the default until the twentieth session) or V/(2s) from their spacing s along it
/// (`Method::surface_depth_from_spacing`, the default).
pub fn depth_from_spacing(value: &str) -> Result<bool, String> {
    match value {
        "half-row" => Ok(false),
        "spacing" => Ok(true),
        _ => Err(format!("depth={value}: half-row or spacing")),
    }
}
