//! Control design on the derived model: LQR (continuous and discrete), operating points,
//! inverse kinematics, closed-loop simulation and metrics.
//!
//! Control reads the lowered programs through the interpreter, so the matrices it designs
//! with are the ones the emitted `linearize` computes.

pub mod design;
pub mod emitted;
pub mod experiments;
pub mod ik;
pub mod lqr;
pub mod modes;
pub mod scaffold;
pub mod simulate;
pub mod tune;
