//! armgen-hil: firmware in the loop. Builds armgen's Arduino sketch (the same source the Uno
//! gets, with the simulator's I/O in place of the board's) for the ATmega328P at 16 MHz, runs
//! it in simavr, and closes the loop on the simulated arm (the double-precision model) on the
//! host, synchronised on simulated AVR time; then compares the run with the host simulation
//! of the same experiment.
//!
//! - [`firmware`]: the build (Debian's Arduino core, the flags of tools/arduino-build);
//! - [`sim`]: simavr and the lockstep loop;
//! - [`experiment`]: the step and waypoint experiments, the host comparison, the figures.

pub mod experiment;
pub mod firmware;
pub mod sim;

/// An error with the exit status it maps to: 2 for bad input or a missing tool, 3 for a
/// firmware that crashed, stalled or drove the arm into a state the model cannot integrate,
/// 1 for an internal error.
#[derive(Debug, Clone)]
pub struct Error {
    /// The message (one or more lines).
    pub message: String,
    /// The exit status.
    pub status: i32,
}

impl Error {
    /// Bad input or a missing tool (exit 2).
    pub fn input(message: impl Into<String>) -> Self {
        Error {
            message: message.into(),
            status: 2,
        }
    }
    /// The firmware failed in the loop (exit 3).
    pub fn divergence(message: impl Into<String>) -> Self {
        Error {
            message: format!("armgen-hil: {}", message.into()),
            status: 3,
        }
    }
    /// An internal error (exit 1).
    pub fn internal(message: impl Into<String>) -> Self {
        Error {
            message: message.into(),
            status: 1,
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}
