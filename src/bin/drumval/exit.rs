//! Errors to exit codes, and the flag that would fix a library error: the
//! library names files, keys and values, the binary adds its flags.

use std::process::ExitCode;

use drumval::error::{
    AnalysisError, ConfigError, Error, IngestError, ModelError, SignalError, EXIT_BAD_INPUT,
    EXIT_INTERNAL,
};

/// A usage error of the command line: exit code 2.
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// The documented exit code of an error from any subcommand.
pub fn code(err: &anyhow::Error) -> i32 {
    if err.downcast_ref::<Usage>().is_some() {
        return EXIT_BAD_INPUT;
    }
    if let Some(e) = err.downcast_ref::<Error>() {
        return e.exit_code();
    }
    let bad_input = err.downcast_ref::<IngestError>().is_some()
        || err.downcast_ref::<SignalError>().is_some()
        || err.downcast_ref::<ConfigError>().is_some()
        || err.downcast_ref::<ModelError>().is_some()
        || err.downcast_ref::<AnalysisError>().is_some()
        || err.downcast_ref::<drumval::error::ChoiceError>().is_some();
    if bad_input {
        EXIT_BAD_INPUT
    } else {
        EXIT_INTERNAL
    }
}

/// The flag that supplies what an error says is missing, if one does.
fn hint(err: &anyhow::Error) -> Option<&'static str> {
    let ingest = err
        .downcast_ref::<IngestError>()
        .or_else(|| match err.downcast_ref::<Error>() {
            Some(Error::Ingest(e)) => Some(e.as_ref()),
            _ => None,
        });
    let analysis =
        err.downcast_ref::<AnalysisError>()
            .or_else(|| match err.downcast_ref::<Error>() {
                Some(Error::Analysis(e)) => Some(e),
                _ => None,
            });
    match (ingest, analysis) {
        (Some(IngestError::NoTimeBase { .. }), _) => Some("give the sample rate with --rate HZ"),
        (Some(IngestError::ColumnsSpec { .. }), _) => Some("see --columns in --help"),
        (Some(IngestError::Column { detail, .. }), _) if detail.contains("no header") => {
            Some("name the columns with --columns, e.g. --columns ax=col2,ay=col3,az=col4,gz=col7")
        }
        (Some(IngestError::HeaderShort { .. }), _) => Some(
            "add the missing names to the header line, or name the roles with --columns \
             role=name (the columns take the header's names from the left, then col<N>)",
        ),
        (Some(IngestError::TagsSpec { .. }), _) => Some("see --tags in --help"),
        (Some(IngestError::Tags { .. }), _) => {
            Some("name what each tag holds with --tags, e.g. --tags A=accel,G=gyro,M=magnetometer (or --tags none)")
        }
        (_, Some(AnalysisError::NoSpin { .. })) => {
            Some("give the spin start with --spin-start S, or as spin_start_s in the log's sidecar")
        }
        (_, Some(AnalysisError::MissingAxis { .. })) => {
            Some("name the columns with --columns, or set [sensor] axis_map in the config")
        }
        _ => None,
    }
}

/// The error and its causes, each cause left out where the message before
/// it already says it (the library's messages quote their I/O causes).
fn message(err: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in err.chain() {
        let c = cause.to_string();
        if text.is_empty() {
            text = c;
        } else if !text.contains(&c) {
            text = format!("{text}: {c}");
        }
    }
    text
}

/// Print the error (with the flag that would fix it) and give its code.
pub fn report(err: &anyhow::Error) -> ExitCode {
    eprintln!("drumval: error: {}", message(err));
    if let Some(h) = hint(err) {
        eprintln!("drumval: hint: {h}");
    }
    ExitCode::from(code(err) as u8)
}
