//! CSV export of a run: one row per step, `t = 0` included, SI units, radians, full precision
//! (Rust's shortest round-trip form, in scientific notation for very large or small values so
//! that no number takes more than about 24 characters).

use std::io::{self, Write};

use super::model::{ALPHA, BETA, DALPHA, DBETA, DPHI, DTHETA, PHI, THETA};
use super::record::StepRecord;

/// The header row.
pub const CSV_COLUMNS: &[&str] = &[
    "t",
    "X",
    "Y",
    "Xd",
    "Yd",
    "theta",
    "alpha",
    "phi",
    "beta",
    "dtheta",
    "dalpha",
    "dphi",
    "dbeta",
    "alpha_hat",
    "beta_hat",
    "tau_x",
    "tau_y",
    "tau_x_cmd",
    "tau_y_cmd",
    "S_x",
    "S_y",
    "X_hat",
    "Y_hat",
    "X_path",
    "Y_path",
    "e_x",
    "e_y",
    "delta_x",
    "delta_y",
    "delta_x_hat",
    "delta_y_hat",
    "V2",
    "J11",
    "J22",
    "progress",
    "path_distance",
];

/// `v` in the shortest form that reads back exactly: plain for `1e-5 ≤ |v| < 1e16` (and 0),
/// scientific otherwise (`1e-300`, not 300 zeros).
pub fn csv_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-5..1e16).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Writes the header and one row per record. `tau_*` is the torque held over the step that
/// starts at that row; `Xd, Yd` the reference the controller tracks (soft start included).
pub fn write_csv(records: &[StepRecord], mut out: impl Write) -> io::Result<()> {
    writeln!(out, "{}", CSV_COLUMNS.join(","))?;
    for r in records {
        let (tilt, tilt_hat) = (r.tilt(), r.tilt_hat());
        let row = [
            r.t_secs,
            r.position.x,
            r.position.y,
            r.reference_pos.x,
            r.reference_pos.y,
            r.x[THETA],
            r.x[ALPHA],
            r.x[PHI],
            r.x[BETA],
            r.x[DTHETA],
            r.x[DALPHA],
            r.x[DPHI],
            r.x[DBETA],
            r.x_hat[ALPHA],
            r.x_hat[BETA],
            r.torque.x,
            r.torque.y,
            r.torque_cmd.x,
            r.torque_cmd.y,
            r.surface.x,
            r.surface.y,
            r.position_hat.x,
            r.position_hat.y,
            r.path_pos.x,
            r.path_pos.y,
            r.error.x,
            r.error.y,
            tilt.x,
            tilt.y,
            tilt_hat.x,
            tilt_hat.y,
            r.lyapunov,
            r.j.x,
            r.j.y,
            r.progress_secs,
            r.path_distance_m,
        ];
        let mut first = true;
        for v in row {
            if !first {
                out.write_all(b",")?;
            }
            first = false;
            out.write_all(csv_number(v).as_bytes())?;
        }
        out.write_all(b"\n")?;
    }
    Ok(())
}
