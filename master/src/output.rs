//! Results: the CSV time series (written by a background thread, so the step loop neither formats
//! nor allocates) and the run-summary JSON of DESIGN.md.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

/// How a CSV column is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// Shortest round-trip decimal.
    Real,
    /// Integers and Enumerations as integers; Booleans as 0/1.
    Integer,
}

/// Appends `v` as the CSV writes it: [`model_description::number::write_shortest`] with
/// Python's spelling of infinities (`inf`, `-inf`, `NaN`), so fmpy and numpy read it back.
pub fn write_f64(out: &mut String, v: f64) {
    model_description::number::write_shortest(out, v, model_description::number::NonFinite::Python)
}

/// `v` as [`write_f64`] writes it, for messages (`1e-300`, not 300 zeros).
pub fn num(v: f64) -> String {
    model_description::number::shortest(v, model_description::number::NonFinite::Python)
}

/// A CSV header cell: always quoted, inner quotes doubled.
pub fn quoted(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// Rows per block handed to the writer thread.
const BLOCK_ROWS: usize = 256;

/// A CSV file written row by row; values are copied into preallocated blocks that a background
/// thread formats and writes.
pub struct CsvSink {
    columns: Vec<ColumnKind>,
    block: Vec<f64>,
    full: Option<SyncSender<Vec<f64>>>,
    empty: Receiver<Vec<f64>>,
    writer: Option<JoinHandle<io::Result<()>>>,
    path: PathBuf,
    rows: u64,
}

impl CsvSink {
    /// Creates `path` and writes the header `"time"`, then `names`.
    pub fn create(path: &Path, names: &[String], kinds: &[ColumnKind]) -> io::Result<CsvSink> {
        assert_eq!(names.len(), kinds.len());
        let mut file = BufWriter::with_capacity(1 << 16, File::create(path)?);
        let mut header = quoted("time");
        for n in names {
            header.push(',');
            header.push_str(&quoted(n));
        }
        header.push('\n');
        file.write_all(header.as_bytes())?;
        let mut columns = vec![ColumnKind::Real];
        columns.extend_from_slice(kinds);
        let width = columns.len();
        let (full_tx, full_rx) = sync_channel::<Vec<f64>>(2);
        let (empty_tx, empty_rx) = sync_channel::<Vec<f64>>(3);
        for _ in 0..2 {
            empty_tx
                .send(Vec::with_capacity(BLOCK_ROWS * width))
                .expect("fresh channel");
        }
        let cols = columns.clone();
        let writer = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || -> io::Result<()> {
                let mut line = String::with_capacity(32 * width);
                for mut block in full_rx {
                    for row in block.chunks_exact(width) {
                        line.clear();
                        for (i, (&v, kind)) in row.iter().zip(&cols).enumerate() {
                            if i > 0 {
                                line.push(',');
                            }
                            match kind {
                                ColumnKind::Real => write_f64(&mut line, v),
                                ColumnKind::Integer => {
                                    let _ = write!(line, "{}", v as i64);
                                }
                            }
                        }
                        line.push('\n');
                        file.write_all(line.as_bytes())?;
                    }
                    block.clear();
                    // The sink may be gone already (last block): nothing to return then.
                    let _ = empty_tx.send(block);
                }
                file.flush()
            })?;
        let block = empty_rx.recv().expect("two empty blocks were sent");
        Ok(CsvSink {
            columns,
            block,
            full: Some(full_tx),
            empty: empty_rx,
            writer: Some(writer),
            path: path.to_path_buf(),
            rows: 0,
        })
    }

    /// Number of values per row including time.
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    /// Appends one row: `time` (s) then the values in column order (Integers and Booleans as
    /// exact f64). No allocation: the block was allocated with room for `BLOCK_ROWS` rows.
    #[inline]
    pub fn push_row(&mut self, time: f64, values: &[f64]) -> io::Result<()> {
        debug_assert_eq!(values.len() + 1, self.columns.len());
        self.block.push(time);
        self.block.extend_from_slice(values);
        self.rows += 1;
        if self.block.len() >= BLOCK_ROWS * self.columns.len() {
            self.hand_over()?;
        }
        Ok(())
    }

    fn hand_over(&mut self) -> io::Result<()> {
        let next = self.empty.recv().map_err(|_| self.writer_failed())?;
        let full = std::mem::replace(&mut self.block, next);
        self.full
            .as_ref()
            .expect("open sink")
            .send(full)
            .map_err(|_| self.writer_failed())
    }

    fn writer_failed(&mut self) -> io::Error {
        match self.writer.take().map(|h| h.join()) {
            Some(Ok(Err(e))) => io::Error::new(e.kind(), format!("{}: {e}", self.path.display())),
            _ => io::Error::other(format!("{}: the CSV writer stopped", self.path.display())),
        }
    }

    /// Writes the last rows and closes the file; returns the number of rows.
    pub fn finish(mut self) -> io::Result<u64> {
        if !self.block.is_empty() {
            let full = std::mem::take(&mut self.block);
            self.full
                .as_ref()
                .expect("open sink")
                .send(full)
                .map_err(|_| self.writer_failed())?;
        }
        drop(self.full.take());
        match self.writer.take().map(|h| h.join()) {
            Some(Ok(r)) => {
                r.map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", self.path.display())))?
            }
            _ => {
                return Err(io::Error::other(format!(
                    "{}: the CSV writer panicked",
                    self.path.display()
                )))
            }
        }
        Ok(self.rows)
    }
}

/// The run summary (DESIGN.md "Outputs a user looks at"). Absent quantities are `null`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// What ran: the strategy (`a`..`d`), the system name (or the FMU's model name), or a label
    /// given with `--strategy`.
    pub strategy: String,
    /// WagonGroup's `boundary.force_direction` (`tangential`, `coupler_line`), where it applies
    /// (the strategies); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_direction: Option<String>,
    /// The ordering (`gauss-seidel`, `jacobi`) where it applies (coupled FMUs); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order: Option<String>,
    /// Communication step, s.
    pub step: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Loading and initialization (unpacking, library loading, instantiation, Initialization
    /// Mode), wall-clock s.
    pub init_s: f64,
    /// From the first `fmi2DoStep` to the last, wall-clock s.
    pub wall_s: f64,
    /// Process CPU time over the same span, s.
    pub cpu_s: f64,
    /// `wall_s / simulated_s`; `null` when nothing was simulated.
    pub rt_factor: Option<f64>,
    /// Communication steps done.
    pub steps: u64,
    /// Sum of the `bodies` variables of the FMUs; `null` when no FMU has one.
    pub bodies: Option<i64>,
    /// Sum of the `dofs` variables of the FMUs; `null` when no FMU has one.
    pub dofs: Option<i64>,
    /// Filled by an observer (the railway summary, [`crate::railway`]): peak Y/Q per wagon
    /// and curve; `null` for runs without wagons.
    pub peak_yq: Option<BTreeMap<String, BTreeMap<String, f64>>>,
    /// The error-controlled step's counts (`--step auto`); absent for a fixed step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub autostep: Option<AutoStepSummary>,
}

/// What a `--step auto` run did ([`crate::engine::autostep`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AutoStepSummary {
    /// The tolerance on the coupling-error estimate (dimensionless, in nominal units).
    pub tolerance: f64,
    /// The bounds of the step, s (with a quantum, rounded to its multiples).
    pub min_step: f64,
    pub max_step: f64,
    /// Every step a whole multiple of this, s (`--step-quantum`); `null` without.
    pub quantum: Option<f64>,
    /// Steps accepted (including forced ones) and rejected (rolled back and retried).
    pub accepted: u64,
    pub rejected: u64,
    /// Of the rejected, those ended under Gauss-Seidel before every FMU had stepped (the
    /// estimate over the FMUs stepped so far already above the tolerance).
    pub rejected_early: u64,
    /// Steps accepted at the minimum step with the estimate above the tolerance.
    pub forced: u64,
    /// The smallest and largest accepted step, s.
    pub smallest_step: Option<f64>,
    pub largest_step: Option<f64>,
    /// The largest estimate of an accepted step.
    pub error_peak: f64,
    /// The steps were replayed from a history (no error control).
    pub replayed: bool,
}

impl Summary {
    pub fn write(&self, path: &Path) -> io::Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(io::Error::other)?;
        std::fs::write(path, text + "\n")
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(v: f64) -> String {
        let mut s = String::new();
        write_f64(&mut s, v);
        s
    }

    #[test]
    fn numbers_are_shortest_round_trip() {
        for v in [
            0.1,
            1.0 / 3.0,
            1e-7,
            6.02214076e23,
            -2.5e-300,
            1e15,
            123456.789,
            f64::MIN_POSITIVE,
            f64::MAX,
            5e-324,
        ] {
            let s = f(v);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
        assert_eq!(f(0.1), "0.1");
        assert_eq!(f(1.0), "1");
        assert_eq!(f(-0.0), "-0");
        assert_eq!(f(1e-7), "1e-7");
        assert_eq!(f(1e300), "1e300");
        assert_eq!(f(0.000123), "0.000123");
        assert_eq!(f(f64::NAN), "NaN");
    }

    #[test]
    fn csv_has_quoted_header_and_all_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.csv");
        let mut sink = CsvSink::create(
            &path,
            &["a.x".into(), "say \"hi\"".into()],
            &[ColumnKind::Real, ColumnKind::Integer],
        )
        .unwrap();
        let n = 1000; // several blocks
        for i in 0..n {
            sink.push_row(i as f64 * 0.1, &[i as f64 / 3.0, (i % 2) as f64])
                .unwrap();
        }
        assert_eq!(sink.finish().unwrap(), n as u64);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), "\"time\",\"a.x\",\"say \"\"hi\"\"\"");
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), n);
        assert_eq!(rows[3], format!("{},{},1", 3.0 * 0.1, 1.0));
        let cells: Vec<f64> = rows[999].split(',').map(|c| c.parse().unwrap()).collect();
        assert_eq!(cells, vec![999.0 * 0.1, 999.0 / 3.0, 1.0]);
    }
}
