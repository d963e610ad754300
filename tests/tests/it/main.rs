//! arm-tests' integration tests, one binary (each file a module): linking the library and
//! its dependencies once instead of once per file is most of the suite's build time.

mod arduino_artifacts;
mod avr;
mod avr_cycles;
mod c_header;
mod c_names;
mod c_trig;
mod control;
mod coulomb;
mod diagnostics;
mod emitted_rust;
mod emitted_snapshots;
mod experiments;
mod finite_differences;
mod float_controller;
mod header_hygiene;
mod identification;
mod identities;
mod inverse_kinematics;
mod mimic;
mod paper;
mod properties;
mod readme;
mod recursive;
mod regressor;
mod regressor_pinocchio;
mod textbook;
mod urdf;
mod urdf_c;
mod urdf_corpus;
mod urdf_select;
mod urdf_warnings;
