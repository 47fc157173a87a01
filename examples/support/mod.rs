//! What the examples share. Each example loads it whole as `support` and uses a part of it.
#![allow(dead_code)]

pub mod closed_end_run;
pub mod plot;
pub mod sampling;
pub mod summary;
