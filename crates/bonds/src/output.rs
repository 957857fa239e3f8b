//! Crack output: the crack-event CSV, the crack-count series CSV, `/events` messages for the
//! run's recording, and the [`CrackMonitor`] stage that streams new cracks to both.

use hfdem_core::{
    Access, Crack, CrackCountPoint, CrackCounts, CrackCursor, EventSink, Field, Phase, Stage,
    StageError, State,
};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Header of the crack-event CSV (one row per crack, in the order they formed).
pub const CRACK_CSV_HEADER: &str =
    "time_s,step,x_m,y_m,orientation_rad,length_m,kind,i,j,sigma_max_pa,tau_max_pa";

/// Header of the crack-count series CSV.
pub const COUNT_CSV_HEADER: &str = "time_s,step,tensile,shear,total";

/// Writes one crack as a CSV row (floats in the shortest form that reads back to the same bits).
pub fn write_crack_row(w: &mut impl Write, c: &Crack) -> std::io::Result<()> {
    writeln!(
        w,
        "{},{},{},{},{},{},{},{},{},{},{}",
        c.time_s,
        c.step,
        c.location_m.x,
        c.location_m.y,
        c.orientation_rad,
        c.length_m,
        c.kind.as_str(),
        c.particles[0],
        c.particles[1],
        c.sigma_max_pa,
        c.tau_max_pa
    )
}

/// Writes the crack-event CSV: [`CRACK_CSV_HEADER`] and one row per crack.
pub fn write_crack_csv(w: &mut impl Write, cracks: &[Crack]) -> std::io::Result<()> {
    writeln!(w, "{CRACK_CSV_HEADER}")?;
    for c in cracks {
        write_crack_row(w, c)?;
    }
    Ok(())
}

/// Writes the crack-count time series ([`hfdem_core::CrackLog::count_series`]) as CSV.
pub fn write_count_csv(w: &mut impl Write, series: &[CrackCountPoint]) -> std::io::Result<()> {
    writeln!(w, "{COUNT_CSV_HEADER}")?;
    for p in series {
        writeln!(
            w,
            "{},{},{},{},{}",
            p.time_s,
            p.step,
            p.counts.tensile,
            p.counts.shear,
            p.counts.total()
        )?;
    }
    Ok(())
}

/// The `/events` message of one crack: `{"event": "crack", ...}` with the crack's fields by name
/// (SI units in the names) and the cumulative counts by kind including it (`tensile_total`,
/// `shear_total`), so that Foxglove can plot the counts from the events alone.
pub fn crack_event(c: &Crack, counts: CrackCounts) -> serde_json::Value {
    serde_json::json!({
        "event": "crack",
        "time_s": c.time_s,
        "step": c.step,
        "x_m": c.location_m.x,
        "y_m": c.location_m.y,
        "orientation_rad": c.orientation_rad,
        "length_m": c.length_m,
        "kind": c.kind.as_str(),
        "i": c.particles[0],
        "j": c.particles[1],
        "bond": c.bond,
        "sigma_max_pa": c.sigma_max_pa,
        "tau_max_pa": c.tau_max_pa,
        "tensile_total": counts.tensile,
        "shear_total": counts.shear,
    })
}

/// Streams the cracks that form while it is in the pipeline to an event sink such as the run's
/// recording (one event per crack, [`crack_event`], at the crack's time; a
/// `hfdem_record::SharedRecorder` puts them on `/events`) and/or to a crack-event CSV
/// file ([`CRACK_CSV_HEADER`], flushed after every step with new cracks, so an interrupted run
/// keeps its cracks). Phase `Monitor`: it runs after the step, when the bond stage has appended
/// the step's cracks; it reads `state.cracks` only.
///
/// Cracks already in the log when the pipeline is built belong to an earlier sub-run and are not
/// repeated.
///
/// This is the hook the cases use: a case lists `ParallelBonds` with the physics and a
/// `CrackMonitor` with the recorder of its `CaseContext` and `<run dir>/cracks.csv`; the final
/// count series can be written with [`write_count_csv`] from `state.cracks.count_series()`.
#[derive(Default)]
pub struct CrackMonitor {
    events: Option<Box<dyn EventSink>>,
    csv_path: Option<PathBuf>,
    csv: Option<BufWriter<File>>,
    cursor: CrackCursor,
    counts: CrackCounts,
}

impl CrackMonitor {
    /// A monitor with no output yet (add one with [`CrackMonitor::events`] or
    /// [`CrackMonitor::csv`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Sends every new crack to `sink` as one event (a `SharedRecorder`: an `/events` message).
    pub fn events(mut self, sink: impl EventSink + 'static) -> Self {
        self.events = Some(Box::new(sink));
        self
    }

    /// Writes every new crack to the CSV file `path` (created, or truncated, when the pipeline is
    /// built).
    pub fn csv(mut self, path: impl AsRef<Path>) -> Self {
        self.csv_path = Some(path.as_ref().to_path_buf());
        self
    }

    fn output_error(&self, message: String) -> StageError {
        StageError::Output {
            stage: self.name().into(),
            message,
        }
    }
}

impl std::fmt::Debug for CrackMonitor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CrackMonitor")
            .field("events", &self.events.is_some())
            .field("csv_path", &self.csv_path)
            .field("cursor", &self.cursor)
            .field("counts", &self.counts)
            .finish()
    }
}

impl Stage for CrackMonitor {
    fn name(&self) -> &str {
        "crack-monitor"
    }

    fn phase(&self) -> Phase {
        Phase::Monitor
    }

    fn access(&self) -> Vec<Access> {
        vec![Access::Read(Field::Cracks)]
    }

    fn setup(&mut self, state: &mut State) -> Result<(), StageError> {
        // Skip what earlier sub-runs already reported.
        let _ = self.cursor.next(&state.cracks);
        self.counts = state.cracks.counts();
        if let Some(path) = &self.csv_path {
            let shown = path.display().to_string();
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .map_err(|e| self.output_error(format!("{shown}: {e}")))?;
            }
            let mut w = BufWriter::new(
                File::create(path).map_err(|e| self.output_error(format!("{shown}: {e}")))?,
            );
            writeln!(w, "{CRACK_CSV_HEADER}")
                .and_then(|_| w.flush())
                .map_err(|e| self.output_error(format!("{shown}: {e}")))?;
            self.csv = Some(w);
        }
        Ok(())
    }

    fn run(&mut self, state: &mut State) -> Result<(), StageError> {
        let new = self.cursor.next(&state.cracks);
        if new.is_empty() {
            return Ok(());
        }
        if let Some(sink) = self.events.as_mut() {
            let mut counts = self.counts;
            for c in new {
                match c.kind {
                    hfdem_core::CrackKind::Tensile => counts.tensile += 1,
                    hfdem_core::CrackKind::Shear => counts.shear += 1,
                }
                sink.event(c.time_s, &crack_event(c, counts))
                    .map_err(|message| StageError::Output {
                        stage: "crack-monitor".into(),
                        message,
                    })?;
            }
        }
        if let Some(w) = self.csv.as_mut() {
            let shown = self
                .csv_path
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default();
            new.iter()
                .try_for_each(|c| write_crack_row(w, c))
                .and_then(|_| w.flush())
                .map_err(|e| StageError::Output {
                    stage: "crack-monitor".into(),
                    message: format!("{shown}: {e}"),
                })?;
        }
        self.counts = state.cracks.counts();
        Ok(())
    }
}
