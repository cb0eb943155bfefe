//! From a recording to kinematics (thesis chapters 4-5): blobs in frames, Savitzky-Golay
//! filters, cubic splines, and the tracking of the body markers.

pub mod savgol;
pub mod spline;
mod tracking;
pub mod vision;

pub use tracking::*;
