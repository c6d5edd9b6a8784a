//! Grid models: what the unit is connected to.

pub mod infinite;
