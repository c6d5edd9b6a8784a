//! Grid models: what the unit is connected to.

pub mod infinite;
pub mod island;
