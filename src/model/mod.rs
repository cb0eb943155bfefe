//! The physics of thesis chapter 3, one concept a file. Never imports batch, data, I/O or CLI
//! code.

pub mod added_mass;
pub mod caudal_fin;
pub mod drag;
pub mod effects;
pub mod frames;
pub mod hull;
pub mod hydrostatics;
pub mod lifting_surface;
pub mod num;
pub mod pectoral_fin;
pub mod rigid_body;
pub mod state;
pub mod swimmer;
pub mod tail;
pub use tail::transmission;
