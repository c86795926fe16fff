//! The planner: no GUI or GPU crate below this line.
//!
//! Data flows one way: a [`Problem`] (usually from a scene file) is transcribed into an NLP
//! ([`problem`]), solved by the SQP ([`sqp`]) and re-verified on a dense grid ([`verify`]).

pub mod active_set;
pub mod ad;
pub mod limits;
pub mod model;
pub mod obstacles;
pub mod problem;
pub mod qp;
pub mod routes;
pub mod rows;
pub mod solve;
pub mod spline;
pub mod sqp;
pub mod trajectory;
pub mod verify;

pub use model::Vehicle;
pub use problem::{Problem, SegmentSpec, Workspace};
pub use solve::{plan, Control, Plan, PlanSettings, PlanStatus, Progress};
pub use trajectory::{Motion, Path, Sample, Segment, Trajectory};
