//! quadplan
pub mod planner;
