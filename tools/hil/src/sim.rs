//! The firmware in simavr and the arm on the host, in lockstep on simulated AVR time.
//!
//! Time 0 is the entry of the firmware's first Timer1 interrupt; tick k starts at cycle
//! c0 + k·P (P the period in cycles, 160 000 for 10 ms at 16 MHz; the timer is exact, and
//! every tick interrupt is checked to come within P/4 of this clock). The plant (the double-precision model)
//! is advanced by RK4 to every event the firmware causes, in sub-steps of at most
//! `LoopConfig::step`:
//!
//! - doorbell 1 (sample): the plant's angles at that cycle, quantised when encoders are
//!   modelled, are written into the firmware's `armgen_hil_q` before its next instruction;
//! - doorbell 4 (torques out): `armgen_hil_tau` is read, clamped to the torque limits and
//!   held (zero-order hold) from that cycle on, so the firmware's computing time is a real
//!   delay, as on the board;
//! - doorbells 2 and 3 bracket the control computation (its cycles are recorded).
//!
//! The plant is held at rest until the first torques arrive (the arm released by the
//! controller). A tick whose torques are not out before the next tick starts is a deadline
//! miss.

use std::path::Path;
use std::time::Instant;

use arm_codegen::control::simulate::{quantise, Plant, Trajectory};
use arm_codegen::Analysis;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::firmware::Firmware;
use crate::Error;

/// The ATmega328P's clock on the Uno.
pub const F_CPU: f64 = 16e6;

#[cfg(has_simavr)]
#[allow(unsafe_code)]
mod ffi {
    use std::ffi::{c_char, c_int, c_void};
    extern "C" {
        pub fn hil_open(elf: *const c_char) -> *mut c_void;
        pub fn hil_close(h: *mut c_void);
        pub fn hil_run(h: *mut c_void, until: u64) -> c_int;
        pub fn hil_next_event(
            h: *mut c_void,
            kind: *mut c_int,
            value: *mut u32,
            cycle: *mut u64,
        ) -> c_int;
        pub fn hil_cycle(h: *const c_void) -> u64;
        pub fn hil_pc(h: *const c_void) -> u32;
        pub fn hil_write(h: *mut c_void, addr: u32, bytes: *const u8, n: u32) -> c_int;
        pub fn hil_read(h: *const c_void, addr: u32, bytes: *mut u8, n: u32) -> c_int;
    }
}

/// What the firmware did, as simavr reported it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// A write of this value to the doorbell.
    Doorbell(u8),
    /// The TIMER1_COMPA interrupt service routine was entered.
    Tick,
}

/// One simulated ATmega328P running a firmware.
pub struct Avr {
    #[cfg(has_simavr)]
    handle: *mut std::ffi::c_void,
}

#[cfg(has_simavr)]
#[allow(unsafe_code)]
impl Avr {
    /// Loads the ELF into a fresh ATmega328P at 16 MHz.
    pub fn open(elf: &Path) -> Result<Avr, Error> {
        let path = std::ffi::CString::new(elf.to_string_lossy().as_bytes())
            .map_err(|_| Error::input("armgen-hil: the ELF's path contains a NUL byte"))?;
        // SAFETY: a valid NUL-terminated path; the handle is owned by the Avr (freed in Drop).
        let handle = unsafe { ffi::hil_open(path.as_ptr()) };
        if handle.is_null() {
            return Err(Error::input(format!(
                "armgen-hil: simavr cannot load {}",
                elf.display()
            )));
        }
        Ok(Avr { handle })
    }

    /// Runs until an event is pending or the cycle count reaches `until`.
    pub fn run(&mut self, until: u64) -> Result<(), Error> {
        // SAFETY: the handle is live for the Avr's lifetime.
        let rc = unsafe { ffi::hil_run(self.handle, until) };
        match rc {
            0 => Ok(()),
            1 => Err(Error::divergence(format!(
                "the firmware crashed at pc 0x{:04x}, cycle {}",
                // SAFETY: as above.
                unsafe { ffi::hil_pc(self.handle) },
                self.cycle()
            ))),
            2 => Err(Error::divergence(format!(
                "the firmware stopped (sleep with interrupts off) at cycle {}",
                self.cycle()
            ))),
            _ => Err(Error::internal(
                "armgen-hil: simavr's event queue overflowed",
            )),
        }
    }

    /// The oldest pending event, with its cycle.
    pub fn next_event(&mut self) -> Option<(Event, u64)> {
        let (mut kind, mut value, mut cycle) = (0, 0u32, 0u64);
        // SAFETY: the handle is live; the out-pointers point to locals.
        let got = unsafe { ffi::hil_next_event(self.handle, &mut kind, &mut value, &mut cycle) };
        (got == 1).then(|| {
            let e = if kind == 1 {
                Event::Doorbell(value as u8)
            } else {
                Event::Tick
            };
            (e, cycle)
        })
    }

    /// The current cycle.
    pub fn cycle(&self) -> u64 {
        // SAFETY: the handle is live.
        unsafe { ffi::hil_cycle(self.handle) }
    }

    /// Writes floats (the AVR's float is IEEE 754 binary32, little endian) at `addr`.
    pub fn write_f32(&mut self, addr: u32, values: &[f32]) -> Result<(), Error> {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        // SAFETY: the handle is live; the shim checks the range against the chip's memory.
        let rc = unsafe { ffi::hil_write(self.handle, addr, bytes.as_ptr(), bytes.len() as u32) };
        if rc != 0 {
            return Err(Error::internal(format!(
                "armgen-hil: address 0x{addr:04x} is outside the chip's RAM"
            )));
        }
        Ok(())
    }

    /// Reads `n` bytes at `addr`.
    pub fn read(&self, addr: u32, n: usize) -> Result<Vec<u8>, Error> {
        let mut bytes = vec![0u8; n];
        // SAFETY: the handle is live; the buffer holds n bytes; the shim checks the range.
        let rc = unsafe { ffi::hil_read(self.handle, addr, bytes.as_mut_ptr(), n as u32) };
        if rc != 0 {
            return Err(Error::internal(format!(
                "armgen-hil: address 0x{addr:04x} is outside the chip's RAM"
            )));
        }
        Ok(bytes)
    }
}

#[cfg(has_simavr)]
#[allow(unsafe_code)]
impl Drop for Avr {
    fn drop(&mut self) {
        // SAFETY: the handle was returned by hil_open and is freed once.
        unsafe { ffi::hil_close(self.handle) }
    }
}

#[cfg(not(has_simavr))]
impl Avr {
    /// Without libsimavr at build time there is no simulator.
    pub fn open(_elf: &Path) -> Result<Avr, Error> {
        Err(Error::input(
            "armgen-hil was built without simavr: apt-get install libsimavr-dev libelf-dev pkg-config, then rebuild it",
        ))
    }
    fn run(&mut self, _until: u64) -> Result<(), Error> {
        unreachable!()
    }
    fn next_event(&mut self) -> Option<(Event, u64)> {
        unreachable!()
    }
    fn cycle(&self) -> u64 {
        unreachable!()
    }
    fn write_f32(&mut self, _addr: u32, _values: &[f32]) -> Result<(), Error> {
        unreachable!()
    }
    fn read(&self, _addr: u32, _n: usize) -> Result<Vec<u8>, Error> {
        unreachable!()
    }
}

/// The experiment's loop settings.
#[derive(Clone, Debug)]
pub struct LoopConfig {
    /// The control period the firmware must keep (s).
    pub period: f64,
    /// The largest RK4 step of the plant (s).
    pub step: f64,
    /// Ticks after tick 0 (the run lasts ticks · period).
    pub ticks: usize,
    /// Encoder resolution (bits per revolution), when modelled.
    pub encoder_bits: Option<u32>,
    /// Actuator limits |u_i| ≤ l_i (N·m), when modelled.
    pub torque_limits: Option<Vec<f64>>,
}

/// What the firmware reported at one tick's torques out ([`Extras::report`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The tick: the period it sampled in.
    pub tick: usize,
    /// When its torques came out (s from the first tick's interrupt).
    pub out: f64,
    /// The report's floats.
    pub values: Vec<f32>,
}

/// What a run may add to the mailbox exchange.
#[derive(Clone, Debug, Default)]
pub struct Extras {
    /// A block of floats the firmware leaves in RAM each tick (address, count), read when
    /// the tick's torques are out into [`HilRun::reports`].
    pub report: Option<(u32, usize)>,
    /// Zero-mean Gaussian noise of σ (N·m or N) added to every torque the plant applies, a
    /// fresh draw per joint and tick held through the tick, from a generator seeded with the
    /// second entry (the same seed, the same noise).
    pub torque_noise: Option<(f64, u64)>,
}

/// A run with the firmware in the loop.
#[derive(Clone, Debug)]
pub struct HilRun {
    /// The plant sampled at the start of every tick, and the torques each tick put out.
    pub trajectory: Trajectory,
    /// Cycles of the control computation (doorbell 2 to 3), per tick.
    pub control_cycles: Vec<u64>,
    /// Cycles from the tick's interrupt (the start of the period in which it sampled the
    /// angles) to its torques out, per tick.
    pub tick_cycles: Vec<u64>,
    /// Ticks whose torques were not out before the next tick started.
    pub deadline_misses: usize,
    /// The firmware's own count of overruns (`armgen_overruns`).
    pub firmware_overruns: u16,
    /// Where the plant could not go on (e.g. a singular mass matrix): the run stops there
    /// and its figures cover the ticks before.
    pub diverged: Option<String>,
    /// Simulated time (s).
    pub simulated_seconds: f64,
    /// Wall time of the run (s).
    pub wall_seconds: f64,
    /// With [`Extras::report`]: one per tick that put out torques.
    pub reports: Vec<Report>,
    /// Torques (commanded plus any noise) beyond the torque limits, clamped: a count over
    /// ticks and joints.
    pub clamped: usize,
}

/// Runs the firmware through its setup until its first tick, answering the setup's sample
/// with the arm at rest at `q0`: returns the cycle of the first tick.
fn first_tick(
    avr: &mut Avr,
    firmware: &Firmware,
    q0: &[f64],
    config: &LoopConfig,
) -> Result<u64, Error> {
    let startup_limit = (2.0 * F_CPU) as u64;
    loop {
        avr.run(startup_limit)?;
        let mut first = None;
        while let Some((e, c)) = avr.next_event() {
            match e {
                Event::Doorbell(1) => {
                    avr.write_f32(firmware.q_address, &measured(q0, config.encoder_bits))?
                }
                Event::Tick => {
                    first = Some(c);
                    break;
                }
                _ => {}
            }
        }
        if let Some(c) = first {
            return Ok(c);
        }
        if avr.cycle() >= startup_limit {
            return Err(Error::divergence(
                "the firmware started no tick within 2 s (no TIMER1_COMPA interrupt): does the sketch include armgen_loop.h?",
            ));
        }
    }
}

/// Runs the firmware against the plant from rest at `q0` for `config.ticks` periods.
pub fn run_in_loop(
    firmware: &Firmware,
    plant: &Analysis,
    q0: &[f64],
    config: &LoopConfig,
) -> Result<HilRun, Error> {
    run_in_loop_with(firmware, plant, q0, config, &Extras::default())
}

/// [`run_in_loop`] with a per-tick report read from the firmware and torque noise.
pub fn run_in_loop_with(
    firmware: &Firmware,
    plant: &Analysis,
    q0: &[f64],
    config: &LoopConfig,
    extras: &Extras,
) -> Result<HilRun, Error> {
    let started = Instant::now();
    let n = q0.len();
    let mut avr = Avr::open(&firmware.elf)?;
    let arm = Plant::new(plant, q0, &vec![0.0; n]);
    let period = (config.period * F_CPU).round() as u64;
    let c0 = first_tick(&mut avr, firmware, q0, config)?;

    let out = HilRun {
        trajectory: Trajectory::default(),
        control_cycles: Vec::new(),
        tick_cycles: Vec::new(),
        deadline_misses: 0,
        firmware_overruns: 0,
        diverged: None,
        simulated_seconds: 0.0,
        wall_seconds: 0.0,
        reports: Vec::new(),
        clamped: 0,
    };
    let mut ls = Lockstep {
        config,
        c0,
        period,
        arm,
        plant_cycle: c0,
        held: vec![0.0; n],
        released: false,
        k: 0,
        pending: Some(c0),
        control_start: None,
        sample_period: None,
        extras,
        noise: extras
            .torque_noise
            .map(|(sigma, seed)| (sigma, StdRng::seed_from_u64(seed))),
        out,
    };
    ls.record();
    'run: loop {
        avr.run(ls.next_boundary())?;
        let event = avr.next_event();
        // Every tick boundary up to the event (or, without one, up to the clock) first.
        let upto = event.map_or(avr.cycle(), |(_, c)| c);
        while ls.next_boundary() <= upto {
            if let Err(d) = ls.advance(ls.next_boundary()) {
                ls.out.diverged = Some(d);
                break 'run;
            }
            if ls.cross_boundary() {
                break 'run;
            }
        }
        if let Some((e, c)) = event {
            if let Err(d) = ls.advance(c) {
                ls.out.diverged = Some(d);
                break 'run;
            }
            ls.handle(&mut avr, firmware, e, c)?;
        }
    }
    let mut out = ls.out;
    out.simulated_seconds = ls.k as f64 * config.period;
    let bytes = avr.read(firmware.overruns_address, 2)?;
    out.firmware_overruns = u16::from_le_bytes([bytes[0], bytes[1]]);
    out.wall_seconds = started.elapsed().as_secs_f64();
    Ok(out)
}

/// The state of a run between events.
struct Lockstep<'a> {
    config: &'a LoopConfig,
    /// Cycle of the first tick, and the period in cycles.
    c0: u64,
    period: u64,
    arm: Plant<'a>,
    /// The cycle the plant's state is at.
    plant_cycle: u64,
    /// The torques applied (zero-order hold), and whether any have come yet.
    held: Vec<f64>,
    released: bool,
    /// The current tick.
    k: usize,
    /// The start of the current tick while its torques are not out.
    pending: Option<u64>,
    control_start: Option<u64>,
    /// The tick in which the firmware last sampled, until its torques are out.
    sample_period: Option<usize>,
    extras: &'a Extras,
    /// The torque noise's σ and generator.
    noise: Option<(f64, StdRng)>,
    out: HilRun,
}

impl Lockstep<'_> {
    fn next_boundary(&self) -> u64 {
        self.c0 + (self.k as u64 + 1) * self.period
    }

    fn record(&mut self) {
        let tr = &mut self.out.trajectory;
        tr.t.push(self.k as f64 * self.config.period);
        tr.q.push(self.arm.q.clone());
        tr.qd.push(self.arm.qd.clone());
        tr.u.push(self.held.clone());
        tr.q_ref.push(Vec::new());
    }

    /// Advances the plant to cycle `to` under the held torques; Err says where it failed.
    fn advance(&mut self, to: u64) -> Result<(), String> {
        if to > self.plant_cycle && self.released {
            let dt = (to - self.plant_cycle) as f64 / F_CPU;
            let substeps = ((dt / self.config.step).ceil() as usize).max(1);
            self.arm.advance(&self.held, dt, substeps).map_err(|e| {
                format!(
                    "at t = {:.4} s the plant failed: {e}",
                    (self.plant_cycle - self.c0) as f64 / F_CPU
                )
            })?;
        }
        self.plant_cycle = self.plant_cycle.max(to);
        Ok(())
    }

    /// The next tick starts (the plant is at its boundary): a miss if the last one's torques
    /// are not out; the sample. True when the run is complete.
    fn cross_boundary(&mut self) -> bool {
        let b = self.next_boundary();
        self.k += 1;
        if self.pending.is_some() {
            self.out.deadline_misses += 1;
        }
        self.record();
        if self.k == self.config.ticks {
            return true;
        }
        self.pending = Some(b);
        false
    }

    /// One event of the firmware at cycle `c` (the plant already there).
    fn handle(
        &mut self,
        avr: &mut Avr,
        firmware: &Firmware,
        e: Event,
        c: u64,
    ) -> Result<(), Error> {
        let (c0, period, n) = (self.c0, self.period, self.held.len());
        match e {
            Event::Tick => {
                // The interrupt's latency differs from tick to tick by a few cycles (from
                // sleep or from running code): compare with the nearest tick start.
                let nearest = ((c - c0) as f64 / period as f64).round() as u64;
                if c.abs_diff(c0 + nearest * period) > period / 4 {
                    return Err(Error::divergence(format!(
                        "the firmware's tick came {:.4} ms after the start of period {}: its Timer1 does not run at the model's sample period of {} s",
                        ((c - c0) % period) as f64 / F_CPU * 1e3,
                        (c - c0) / period,
                        self.config.period
                    )));
                }
            }
            Event::Doorbell(1) => {
                // The tick that samples now started at this period's interrupt.
                self.sample_period = Some(self.k);
                let q = measured(&self.arm.q, self.config.encoder_bits);
                avr.write_f32(firmware.q_address, &q)?;
            }
            Event::Doorbell(2) => self.control_start = Some(c),
            Event::Doorbell(3) => {
                if let Some(s) = self.control_start.take() {
                    self.out.control_cycles.push(c - s);
                }
            }
            Event::Doorbell(4) => {
                let bytes = avr.read(firmware.tau_address, 4 * n)?;
                for (i, h) in self.held.iter_mut().enumerate() {
                    let v = f64::from(f32::from_le_bytes(
                        bytes[4 * i..4 * i + 4].try_into().expect("4 bytes"),
                    ));
                    if !v.is_finite() {
                        return Err(Error::divergence(format!(
                            "the firmware put out a non-finite torque {v} for joint {} at t = {:.4} s",
                            i + 1,
                            (c - c0) as f64 / F_CPU
                        )));
                    }
                    let l = self
                        .config
                        .torque_limits
                        .as_ref()
                        .map_or(f64::INFINITY, |l| l[i]);
                    let applied = v + self.noise.as_mut().map_or(0.0, |(s, r)| *s * gaussian(r));
                    self.out.clamped += usize::from(applied.abs() > l);
                    *h = applied.clamp(-l, l);
                }
                if let Some((addr, count)) = self.extras.report {
                    let bytes = avr.read(addr, 4 * count)?;
                    let values = bytes
                        .chunks_exact(4)
                        .map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes")))
                        .collect();
                    self.out.reports.push(Report {
                        tick: self.sample_period.unwrap_or(self.k),
                        out: (c - c0) as f64 / F_CPU,
                        values,
                    });
                }
                self.released = true;
                self.pending = None;
                if let Some(m) = self.sample_period.take() {
                    self.out.tick_cycles.push(c - (c0 + m as u64 * period));
                    self.out.trajectory.u[m] = self.held.clone();
                }
            }
            Event::Doorbell(_) => {}
        }
        Ok(())
    }
}

/// A standard normal draw (Box–Muller).
fn gaussian(rng: &mut StdRng) -> f64 {
    let u1 = 1.0 - rng.gen::<f64>();
    let u2 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The angles the firmware reads: quantised when encoders are modelled.
fn measured(q: &[f64], encoder_bits: Option<u32>) -> Vec<f32> {
    q.iter()
        .map(|&v| match encoder_bits {
            Some(b) => quantise(v, b) as f32,
            None => v as f32,
        })
        .collect()
}
