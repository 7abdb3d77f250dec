//! Cable-force prediction models that need no FMU.
//!
//! - [`rigid_links`]: the thesis's rigid-links (RL) model (6.1), as the quasi-static moment
//!   balance of the rigid stinger moving with the ship (`docs/rigid-links.md`).
//! - [`switching`]: the flexible-links model with slack ropes and bearing friction over a
//!   record, with its slack events and snap-load peaks (`docs/hybrid.md`).

pub mod rigid_links;
pub mod switching;

pub use rigid_links::{PointMotion, RigidLinks, RigidLinksOutput};
pub use switching::{OutputMap, SlackEvent, SwitchingModel, SwitchingOptions, SwitchingRun};
