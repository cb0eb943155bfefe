//! Recorded and simulated runs: the swimmer-run/1 format.

pub mod camera;
pub mod fit;
pub mod markers;
pub mod replay;
pub mod run;
pub mod savgol;
pub mod spline;
pub mod track;
pub mod vision;
pub mod volterra;
