//! The processing log: every repair, filter and estimate that drumval applies
//! to the data is recorded as a [`Step`], in order, in the spirit of ObsPy's
//! `Trace.stats.processing`. Reports print it verbatim, so a reader can see
//! exactly what was done between the raw log and each number.

use serde::Serialize;

/// What kind of thing a step did to the data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// Rows or cells were changed, dropped, reordered or filled.
    Repair,
    /// A filter or transform was applied.
    Filter,
    /// A quantity was estimated from the data (not configured).
    Estimate,
    /// A quantity was detected (format, unit, column role).
    Detect,
    /// Something the user should know about; nothing was changed.
    Warning,
}

/// One recorded processing step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    /// Pipeline stage that took the step: `ingest`, `signal`, `reconstruct`, ...
    pub stage: &'static str,
    /// What the step did.
    pub kind: StepKind,
    /// A one-line human description with the numbers that matter.
    pub message: String,
}

/// An ordered list of processing steps.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
#[serde(transparent)]
pub struct ProcessingLog {
    steps: Vec<Step>,
}

impl ProcessingLog {
    /// An empty log.
    pub fn new() -> Self {
        Self::default()
    }
    /// Record a step of `kind` by `stage`.
    pub fn push(&mut self, stage: &'static str, kind: StepKind, message: impl Into<String>) {
        self.steps.push(Step {
            stage,
            kind,
            message: message.into(),
        });
    }
    /// Record a [`StepKind::Repair`].
    pub fn repair(&mut self, stage: &'static str, message: impl Into<String>) {
        self.push(stage, StepKind::Repair, message)
    }
    /// Record a [`StepKind::Detect`].
    pub fn detect(&mut self, stage: &'static str, message: impl Into<String>) {
        self.push(stage, StepKind::Detect, message)
    }
    /// Record a [`StepKind::Estimate`].
    pub fn estimate(&mut self, stage: &'static str, message: impl Into<String>) {
        self.push(stage, StepKind::Estimate, message)
    }
    /// Record a [`StepKind::Filter`].
    pub fn filter(&mut self, stage: &'static str, message: impl Into<String>) {
        self.push(stage, StepKind::Filter, message)
    }
    /// Record a [`StepKind::Warning`].
    pub fn warn(&mut self, stage: &'static str, message: impl Into<String>) {
        self.push(stage, StepKind::Warning, message)
    }
    /// The steps, in the order they were taken.
    pub fn steps(&self) -> &[Step] {
        &self.steps
    }
    /// The warnings only, as plain messages.
    pub fn warnings(&self) -> Vec<String> {
        self.steps
            .iter()
            .filter(|s| s.kind == StepKind::Warning)
            .map(|s| s.message.clone())
            .collect()
    }
    /// Append a copy of `other`'s steps, in order.
    pub fn extend(&mut self, other: &ProcessingLog) {
        self.steps.extend(other.steps.iter().cloned());
    }
}
