//! Discrete events of a run (a crack, a domain merge), sent by stages to a sink the driver
//! chooses: the run's recording (`hfdem-record` implements [`EventSink`] for its `Recorder`), a
//! log, a test's vector. A physics crate that emits events depends on this trait only, not on the
//! recorder.

use std::sync::{Arc, Mutex};

/// Where a stage sends its events.
pub trait EventSink: Send {
    /// Takes `event` (a JSON object whose `"event"` field names its kind, SI units in the other
    /// field names) that happened at simulated time `time_s`. An error says why it could not be
    /// kept (the stage reports it as a `StageError::Output`).
    fn event(&mut self, time_s: f64, event: &serde_json::Value) -> Result<(), String>;
}

/// A sink shared with the driver (the recorder a case also writes frames to).
impl<T: EventSink> EventSink for Arc<Mutex<T>> {
    fn event(&mut self, time_s: f64, event: &serde_json::Value) -> Result<(), String> {
        self.lock()
            .unwrap_or_else(|e| e.into_inner())
            .event(time_s, event)
    }
}

/// Events kept in memory, in the order they came: `(time_s, event)`.
impl EventSink for Vec<(f64, serde_json::Value)> {
    fn event(&mut self, time_s: f64, event: &serde_json::Value) -> Result<(), String> {
        self.push((time_s, event.clone()));
        Ok(())
    }
}
