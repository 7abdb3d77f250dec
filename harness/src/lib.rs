//! hangoff: the harness library behind the `hangoff` command.
//!
//! - `cli`: the command-line groups (one module per group of commands).

pub mod cli;
pub mod fmi;
pub mod interrupt;
pub mod master;
pub mod output;
pub mod package;
pub mod logger;
pub mod signal;
pub mod review;
pub mod seastate;
pub mod models;
pub mod report;
pub mod pipeline;
pub mod analyses;
