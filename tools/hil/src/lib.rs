//! armgen-hil: firmware in the loop. Builds armgen's Arduino sketch (the same source the Uno
//! gets, with the simulator's I/O in place of the board's) for the ATmega328P at 16 MHz, runs
//! it in simavr, and closes the loop on the simulated arm (the double-precision model) on the
//! host, synchronised on simulated AVR time; then compares the run with the host simulation
//! of the same experiment.
//!
//! - [`budget`]: whether the firmware fits the chip (flash, RAM, cycles per tick);
//! - [`firmware`]: the build (Debian's Arduino core, the flags of tools/arduino-build);
//! - [`sim`]: simavr and the lockstep loop;
//! - [`experiment`]: the step and waypoint experiments, the host comparison, the figures;
//! - [`excite`]: the excitation trajectory followed by the firmware, logged for identification.

pub mod budget;
pub mod excite;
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
    /// The firmware does not fit the ATmega328P (flash, RAM or cycles per tick): the figures
    /// are in the message (exit 2).
    pub over_budget: bool,
}

impl Error {
    /// Bad input or a missing tool (exit 2).
    pub fn input(message: impl Into<String>) -> Self {
        Error {
            message: message.into(),
            status: 2,
            over_budget: false,
        }
    }
    /// The firmware does not fit the chip (exit 2).
    pub fn over_budget(message: impl Into<String>) -> Self {
        Error {
            over_budget: true,
            ..Error::input(message)
        }
    }
    /// The firmware failed in the loop (exit 3).
    pub fn divergence(message: impl Into<String>) -> Self {
        Error {
            message: format!("armgen-hil: {}", message.into()),
            status: 3,
            over_budget: false,
        }
    }
    /// An internal error (exit 1).
    pub fn internal(message: impl Into<String>) -> Self {
        Error {
            message: message.into(),
            status: 1,
            over_budget: false,
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}
