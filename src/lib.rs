//! quadplan
pub mod app;
pub mod atomic;
pub mod cli;
pub mod draw;
pub mod export;
pub mod memory;
pub mod planner;
pub mod render;
pub mod scene;
