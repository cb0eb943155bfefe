//! Recorded and simulated runs: the swimmer-run/1 format.

pub mod run;
