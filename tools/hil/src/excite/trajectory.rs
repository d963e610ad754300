//! The excitation trajectory as armgen-hil reads it: the Fourier coefficients that the
//! comment lines of `armgen excite`'s TRAJ.csv state (read by
//! [`Fourier::from_csv_comments`], the format's one reader), and the series evaluated in
//! double precision (the host's truth for the firmware's float evaluation).

use std::path::Path;

use arm_codegen::identify::Fourier;

use crate::Error;

/// Reads the Fourier coefficients from the comment lines of the file at `path`; an error
/// names the file, the line and the key.
pub fn read_fourier(path: &Path) -> Result<Fourier, Error> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::input(format!("error: {}: {e}", path.display())))?;
    Fourier::from_csv_comments(&text)
        .map_err(|e| Error::input(format!("error: {}: {e}", path.display())))
}

/// q, q̇, q̈ of the series `f` at time `t` (s), in double precision ([`Fourier::state`]).
pub fn reference(f: &Fourier, t: f64) -> [Vec<f64>; 3] {
    let p = f.state(t);
    [p.q, p.qd, p.qdd]
}
