//! Files: the swimmer-run/1 format (run, camera, markers), Volterra series files, and output
//! directories written atomically. Reads and writes; no physics beyond the model's types.

pub mod camera;
pub mod markers;
pub mod nullable;
pub mod output;
pub mod rng;
pub mod run;
pub mod table;
pub mod volterra;
