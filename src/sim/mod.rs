//! The simulation core: model, references, noise, observers, controllers, scenarios, metrics,
//! and batch runs (sweeps, tuning, Monte Carlo). Nothing here knows about the screen.

#![warn(missing_docs)]

pub mod batch;
pub mod capacity;
pub mod challenge;
pub mod control;
pub mod csv;
pub(crate) mod document;
pub mod error;
pub mod export;
pub mod feasibility;
pub mod hardware;
pub(crate) mod lanes;
pub mod limitations;
pub(crate) mod math;
pub mod metrics;
pub mod model;
pub mod noise;
pub mod observer;
pub mod params;
pub(crate) mod path_distance;
pub mod presets;
pub mod record;
pub mod reference;
pub mod scenario;
pub mod simulation;
pub mod world;

pub use error::SimError;
pub use metrics::Metrics;
pub use scenario::Scenario;
pub use simulation::Simulation;
