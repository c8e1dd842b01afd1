//! Ready models that tests, benches and examples share.

pub mod casino;
pub mod gridworld;
pub mod light_dark;
pub mod rocksample;
pub mod sub_hunt;
pub mod tag;
pub mod tiger;
