//! What the ATmega328P of the Uno can hold and keep up with: the firmware's flash and static
//! RAM against the chip's, and its measured cycles per tick against the control period's.
//! A model whose controller does not fit is told so with the figures (exit 2), before the
//! experiment's long runs, instead of a failed link, a stack crash or thousands of deadline
//! misses.

use std::path::Path;

use crate::sim::{HilRun, F_CPU};
use crate::Error;

/// Flash for the sketch: the ATmega328P's 32 KB less the Uno's 512 B bootloader (B).
pub const FLASH_BYTES: u64 = 32_256;
/// The ATmega328P's SRAM (B): static data and the stack share it.
pub const RAM_BYTES: u64 = 2048;
/// Ticks of the short run that measures a tick's cycles before the experiment (the first
/// ticks, from rest, are the shortest: float operations on zeros are quick).
pub const CALIBRATION_TICKS: usize = 20;
/// Headroom the suggested period leaves over the measured tick: float operations take a
/// data-dependent number of cycles (the paper arm's control tick spans 3 409..3 556 cycles
/// over ten inputs), so a tick measured at the start may run longer later.
pub const HEADROOM: f64 = 1.2;
/// The sketch's Timer1 keeps periods up to 4 s (prescaler 1024, 16-bit count).
pub const LONGEST_TIMER_PERIOD: f64 = 4.0;

/// Flash and static RAM within the chip's; else the input error naming both figures.
pub fn check_memory(model: &Path, flash: u64, ram: u64) -> Result<(), Error> {
    let mut over = Vec::new();
    if flash > FLASH_BYTES {
        over.push(format!(
            "its flash is {flash} B of the {FLASH_BYTES} B the Uno leaves for a sketch (32 KB less the bootloader), {} B over",
            flash - FLASH_BYTES
        ));
    }
    if ram > RAM_BYTES {
        over.push(format!(
            "its static RAM is {ram} B of the chip's {RAM_BYTES} B, {} B over (before any stack)",
            ram - RAM_BYTES
        ));
    }
    if over.is_empty() {
        return Ok(());
    }
    Err(Error::over_budget(format!(
        "error: {}: the firmware does not fit the ATmega328P: {}",
        model.display(),
        over.join("; ")
    )))
}

/// The cycles a tick takes in the short run: the longest tick, from its interrupt to its
/// torques out, when every tick kept its deadline; else (a tick after an overrun starts
/// late, so its count from the interrupt is no tick's length) the longest control
/// computation plus the I/O and wake-up of the first tick, which starts on its interrupt.
pub fn measured_tick(run: &HilRun) -> u64 {
    let longest = |v: &[u64]| v.iter().copied().max().unwrap_or(0);
    if run.deadline_misses == 0 {
        return longest(&run.tick_cycles);
    }
    let io = match (run.tick_cycles.first(), run.control_cycles.first()) {
        (Some(t), Some(c)) => t.saturating_sub(*c),
        _ => 0,
    };
    io + longest(&run.control_cycles)
}

/// The shortest period (s) that leaves [`HEADROOM`] over a tick of `cycles`, rounded up to
/// 0.1 ms.
pub fn shortest_period(cycles: u64) -> f64 {
    let needed = cycles as f64 * HEADROOM / F_CPU;
    // (Less a hair, so a period of exactly whole 0.1 ms is not pushed up by rounding.)
    ((needed * 1e4 - 1e-9).ceil() / 1e4).max(1e-4)
}

/// Whether a tick of `cycles` fits the period `period` (s); else the input error with the
/// budget, the measured cycles and the shortest period that fits.
pub fn check_tick(model: &Path, period: f64, cycles: u64, control: u64) -> Result<(), Error> {
    let budget = (period * F_CPU).round() as u64;
    if cycles <= budget {
        return Ok(());
    }
    let fits = shortest_period(cycles);
    let advice = if fits <= LONGEST_TIMER_PERIOD {
        format!(
            "it would fit at a period of {fits} s ({:.1} Hz) or longer (the measured tick with {:.0} % headroom for float timing that varies with the data): set controller.sample_period to at least {fits}, or run a smaller controller",
            1.0 / fits,
            (HEADROOM - 1.0) * 100.0
        )
    } else {
        format!("no period the sketch's Timer1 keeps (up to {LONGEST_TIMER_PERIOD} s) fits it")
    };
    Err(Error::over_budget(format!(
        "error: {}: the controller does not fit the ATmega328P's tick budget: at controller.sample_period = {period} s ({:.1} Hz) a tick has {budget} cycles at 16 MHz, and the firmware's tick takes {cycles} cycles ({:.3} ms, of which {control} in the control computation); {advice}",
        model.display(),
        1.0 / period,
        cycles as f64 / F_CPU * 1e3,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_over_the_chip_names_both_figures() {
        let m = Path::new("arm.ron");
        assert!(check_memory(m, FLASH_BYTES, RAM_BYTES).is_ok());
        let e = check_memory(m, 40_000, 2100).unwrap_err();
        assert_eq!((e.status, e.over_budget), (2, true));
        assert!(e.message.contains("arm.ron"), "{}", e.message);
        assert!(
            e.message.contains("40000 B of the 32256 B") && e.message.contains("7744 B over"),
            "{}",
            e.message
        );
        assert!(e.message.contains("2100 B of the chip's 2048 B, 52 B over"));
    }

    #[test]
    fn a_tick_over_its_period_gives_the_period_that_fits() {
        let m = Path::new("arm.ron");
        // 10 ms at 16 MHz: 160 000 cycles.
        assert!(check_tick(m, 0.01, 160_000, 150_000).is_ok());
        let e = check_tick(m, 0.01, 320_000, 300_000).unwrap_err();
        assert_eq!(e.status, 2);
        // 20 ms measured, 24 ms with the headroom.
        assert!(
            e.message.contains("a tick has 160000 cycles")
                && e.message.contains("takes 320000 cycles (20.000 ms")
                && e.message.contains("at least 0.024"),
            "{}",
            e.message
        );
        // Beyond Timer1's 4 s.
        let e = check_tick(m, 0.01, 70_000_000, 0).unwrap_err();
        assert!(e.message.contains("no period"), "{}", e.message);
    }

    #[test]
    fn the_period_that_fits_is_rounded_up() {
        // 1 000 cycles = 62.5 µs, ×1.2 = 75 µs → 0.1 ms.
        assert_eq!(shortest_period(1000), 1e-4);
        assert_eq!(shortest_period(160_000), 0.012);
    }
}
