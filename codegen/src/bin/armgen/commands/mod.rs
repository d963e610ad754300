//! One module per subcommand, each its clap `Args` and an `exec` that turns them into library
//! calls and returns the text for stdout (or a `Failure`).

pub mod check;
pub mod derive;
pub mod emit;
pub mod eval;
pub mod excitation;
pub mod excite;
pub mod fk;
pub mod identify;
pub mod ik;
pub mod import;
pub mod lqr;
mod lqr_text;
pub mod report;
pub mod simulate;
pub mod stats;
pub mod tune;
