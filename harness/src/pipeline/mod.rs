//! The thesis's data path as one pipeline (chapters 5, 6 and 7.8-7.12): logger export ->
//! [`preprocess`] -> [`record::MotionRecord`] -> FL prediction through the FMU and RL
//! prediction -> review against the measured load cells ([`run`]) -> report.

pub mod preprocess;
pub mod record;
pub mod report;
pub mod run;

pub use preprocess::{preprocess, PreprocessOptions};
pub use record::MotionRecord;
pub use run::{run, run_with_progress, InputSource, RunOptions, RunResult};
