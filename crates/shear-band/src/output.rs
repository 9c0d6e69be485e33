//! CSV output, written as the run goes: every row of a time series is flushed when written,
//! and every snapshot file when whole, so a run that is stopped or fails leaves everything up
//! to its last output time on disk.

use super::measure::Snapshot;
use super::ShearBandError;
use crate::units::Scales;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// A CSV file with a header, flushed after every row.
#[derive(Debug)]
pub struct CsvWriter {
    out: BufWriter<File>,
    columns: usize,
    path: PathBuf,
    bytes: u64,
    /// The row being formatted, reused from row to row.
    line: String,
}

impl CsvWriter {
    /// Creates (truncates) `path` and writes the header.
    ///
    /// # Errors
    /// [`ShearBandError::Io`] naming the path if the file cannot be created or written.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self, ShearBandError> {
        Self::open(path, header, None)
    }

    /// With `keep = None` as [`Self::create`]; with `keep = Some(n)`, continues the file at
    /// `path` after its first `n` bytes (a resumed run: rows written after the checkpoint by
    /// the interrupted run are dropped, and the run writes them again).
    ///
    /// # Errors
    /// [`ShearBandError::Io`] naming the path: the file cannot be opened or written, or it
    /// holds fewer than `n` bytes (it is not the file the checkpoint was written with).
    pub fn open(path: &Path, header: &[&str], keep: Option<u64>) -> Result<Self, ShearBandError> {
        let io = |e: std::io::Error| ShearBandError::Io(format!("{}: {e}", path.display()));
        let (file, bytes) = match keep {
            None => {
                let mut f = File::create(path).map_err(io)?;
                let head = format!("{}\n", header.join(","));
                f.write_all(head.as_bytes()).map_err(io)?;
                (f, head.len() as u64)
            }
            Some(n) => {
                let mut f = std::fs::OpenOptions::new()
                    .read(true)
                    .write(true)
                    .open(path)
                    .map_err(io)?;
                let len = f.metadata().map_err(io)?.len();
                if len < n {
                    return Err(ShearBandError::Io(format!(
                        "{}: {len} bytes, the checkpoint was written after {n}: not the file of the checkpointed run",
                        path.display()
                    )));
                }
                f.set_len(n).map_err(io)?;
                f.seek(SeekFrom::End(0)).map_err(io)?;
                (f, n)
            }
        };
        Ok(Self {
            out: BufWriter::new(file),
            columns: header.len(),
            path: path.to_path_buf(),
            bytes,
            line: String::new(),
        })
    }

    /// Writes one row (as many values as header columns) and flushes it.
    ///
    /// # Errors
    /// [`ShearBandError::Io`] on a write failure or a row of the wrong length.
    pub fn row(&mut self, values: &[f64]) -> Result<(), ShearBandError> {
        self.row_buffered(values)?;
        self.flush()
    }

    /// Writes one row into the buffer without flushing it (a file written whole, such as a
    /// snapshot, flushes once at its end with [`Self::flush`]).
    ///
    /// # Errors
    /// [`ShearBandError::Io`] on a write failure or a row of the wrong length.
    pub fn row_buffered(&mut self, values: &[f64]) -> Result<(), ShearBandError> {
        if values.len() != self.columns {
            return Err(ShearBandError::Io(format!(
                "{}: row of {} values for {} columns",
                self.path.display(),
                values.len(),
                self.columns
            )));
        }
        self.line.clear();
        for (k, v) in values.iter().enumerate() {
            let sep = if k == 0 { "" } else { "," };
            // Writing into a String cannot fail.
            let _ = write!(self.line, "{sep}{v:.10e}");
        }
        self.line.push('\n');
        let io = |e: std::io::Error| ShearBandError::Io(format!("{}: {e}", self.path.display()));
        self.out.write_all(self.line.as_bytes()).map_err(io)?;
        self.bytes += self.line.len() as u64;
        Ok(())
    }

    /// Flushes the rows written so far to the file.
    ///
    /// # Errors
    /// [`ShearBandError::Io`] on a write failure.
    pub fn flush(&mut self) -> Result<(), ShearBandError> {
        self.out
            .flush()
            .map_err(|e| ShearBandError::Io(format!("{}: {e}", self.path.display())))
    }

    /// Bytes in the file so far (header included).
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The columns of the time history at `y = 0`.
pub const HISTORY_HEADER: [&str; 7] = [
    "t_us",
    "s",
    "theta",
    "gamma_p",
    "plastic_strain_rate",
    "psi",
    "theta_c",
];

/// The columns of a spatial snapshot: row `i` is particle `i` (`y`, `y_um`) with its fields,
/// and its velocity `v`, which sits at `y_v` (`y_v_um`): the particle itself, except with the
/// staggered scheme, where it is the velocity point `i` (between particles `i` and `i + 1`;
/// the last at `y = 1`). The two position columns of `v` come last so that the older
/// columns keep their places.
pub const SNAPSHOT_HEADER: [&str; 11] = [
    "y",
    "y_um",
    "v",
    "s",
    "theta",
    "psi",
    "gamma_p",
    "plastic_strain_rate",
    "theta_c",
    "y_v",
    "y_v_um",
];

/// The history row at `y = 0` of a snapshot (columns [`HISTORY_HEADER`]; `theta_c` by
/// `scales`).
pub fn history_row(s: &Snapshot, scales: &Scales) -> [f64; 7] {
    [
        s.t_us(),
        s.s[0],
        s.theta[0],
        s.gamma_p[0],
        s.plastic_rate[0],
        s.psi[0],
        s.theta[0] * scales.k_per_theta(),
    ]
}

/// The file name of the snapshot at `t_us`: `snapshot_060.80us.csv`.
pub fn snapshot_file_name(t_us: f64) -> String {
    format!("snapshot_{t_us:06.2}us.csv")
}

/// Writes a snapshot to `dir/`[`snapshot_file_name`] (columns [`SNAPSHOT_HEADER`]; `y_um`
/// and `theta_c` by `scales`).
///
/// # Errors
/// [`ShearBandError::Io`].
pub fn write_snapshot(
    dir: &Path,
    s: &Snapshot,
    scales: &Scales,
) -> Result<PathBuf, ShearBandError> {
    let path = dir.join(snapshot_file_name(s.t_us()));
    let mut w = CsvWriter::create(&path, &SNAPSHOT_HEADER)?;
    for i in 0..s.y.len() {
        w.row_buffered(&[
            s.y[i],
            s.y[i] * scales.um_per_y(),
            s.v[i],
            s.s[i],
            s.theta[i],
            s.psi[i],
            s.gamma_p[i],
            s.plastic_rate[i],
            s.theta[i] * scales.k_per_theta(),
            s.y_v[i],
            s.y_v[i] * scales.um_per_y(),
        ])?;
    }
    w.flush()?;
    Ok(path)
}
