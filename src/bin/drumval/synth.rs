//! `drumval synth`: a realistic PLX-DAQ log with known truth.

use std::process::ExitCode;

use drumval::synth::{generate, write, LogFormat, SynthConfig};

use crate::args::SynthArgs;

/// Generate the run and write the log, its sidecar and its truth.
pub fn run(args: SynthArgs) -> anyhow::Result<ExitCode> {
    let mut cfg = SynthConfig::new();
    cfg.params.apply_overrides(&args.sets)?;
    cfg.params.validate()?;
    cfg.direction = args.direction;
    cfg.seed = args.seed;
    cfg.fs = args.fs;
    cfg.duration_s = args.duration;
    cfg.rest_s = args.rest;
    cfg.sensor.accel_range_g = args.accel_range;
    cfg.sensor.gyro_range_dps = args.gyro_range;
    cfg.sensor.position_m = args.sensor_position;
    let xlsx = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xlsx"));
    cfg.format = args.format.unwrap_or(if xlsx {
        LogFormat::Xlsx
    } else {
        LogFormat::Csv
    });
    cfg.ring_buffer = args.ring_buffer;
    if args.noiseless {
        cfg = cfg.noiseless();
    }
    if let Some(d) = args.drop_rate {
        cfg.drop_rate = d;
    }
    cfg.gyro = !args.no_gyro;
    cfg.layout = args.layout;
    cfg.loop_jitter_ms = args.loop_jitter;
    cfg.run_down_s = args.run_down;
    let run = generate(&cfg)?;
    let files = write(&run, &args.out)?;
    eprintln!(
        "wrote {} ({} rows, {} dropped), {}, {}, {}",
        files.log.display(),
        run.rows.len(),
        run.dropped,
        files.sidecar.display(),
        files.truth_csv.display(),
        files.truth_json.display()
    );
    Ok(ExitCode::SUCCESS)
}
