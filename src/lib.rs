//! quadplan
pub mod planner;
pub mod render;
