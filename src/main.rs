//! The drumval command line: a thin clap layer over the library. Parse,
//! call the library, print, and exit with the documented code (README):
//! 0 success, 1 internal failure, 2 bad input or usage, 3 some batch runs
//! failed.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use drumval::ingest::{IngestOptions, Role, Unit};
use drumval::signal::{Band, ChainConfig};

#[derive(Parser)]
#[command(
    name = "drumval",
    version,
    about = "Validate a 3-DOF suspended-drum vibration model against MPU6050 / PLX-DAQ logs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job: reconstruct y, z, alpha from a log, simulate the matching run, compare, report.
    Analyze {
        file: PathBuf,
        #[command(flatten)]
        model: ModelArgs,
        #[command(flatten)]
        ingest: IngestArgs,
        /// Report directory (default: reports/<stem>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Tub direction (default: the sidecar's, else the orbit's sense).
        #[arg(long)]
        direction: Option<String>,
        /// Tub speed in rpm (default: the sidecar's, else tracked).
        #[arg(long)]
        rpm: Option<f64>,
        /// Spin start in s on the log's clock (default: the sidecar's, else the onset of vibration).
        #[arg(long)]
        spin_start: Option<f64>,
        /// Unbalance mass in kg (default: the sidecar's, else the config's m_u).
        #[arg(long)]
        unbalance: Option<f64>,
        /// Eq. 47 torque amplitude A, N m.
        #[arg(long, allow_hyphen_values = true)]
        torque_amp: Option<f64>,
        /// Eq. 47 torque frequency Omega, rad/s.
        #[arg(long)]
        torque_omega: Option<f64>,
        /// Eq. 47 bias B for ccw, N m (the run's bias is s*B).
        #[arg(long, allow_hyphen_values = true)]
        torque_bias: Option<f64>,
        /// Estimate A, Omega and B from the log (the bias comparison is then not independent).
        #[arg(long)]
        fit_torque: bool,
        /// Correct the trapezoid's gain loss per frequency bin (the default).
        #[arg(long, overrides_with = "no_correct_gain")]
        correct_gain: bool,
        /// The paper's uncorrected chain.
        #[arg(long)]
        no_correct_gain: bool,
        /// trapezoid (the paper's chain) or spectral.
        #[arg(long)]
        method: Option<String>,
        /// gyro, tilt or complementary (default).
        #[arg(long)]
        alpha_method: Option<String>,
        /// High-pass cutoff, Hz (default 1.0).
        #[arg(long)]
        highpass: Option<f64>,
        /// High-pass order (default 4).
        #[arg(long)]
        order: Option<usize>,
        /// Causal filters instead of zero-phase.
        #[arg(long)]
        causal: bool,
        /// Sensor position on the drum `Y,Z`, m (default: the config's, else the sidecar's, else 0,0).
        #[arg(long, allow_hyphen_values = true)]
        sensor_position: Option<String>,
    },
    /// Analyze many runs in parallel, summarise them, and test the claim that the alpha bias follows the tub direction.
    Batch {
        /// Log files, directories (every log inside) or globs.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        #[command(flatten)]
        model: ModelArgs,
        #[arg(long)]
        out: PathBuf,
        /// Parallel runs (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Configuration helpers.
    Config {
        /// Print the commented default drumval.toml.
        #[arg(long)]
        print_default: bool,
    },
    /// Read a log and describe what was found: format, columns, units, time base, repairs.
    Inspect {
        file: PathBuf,
        #[command(flatten)]
        ingest: IngestArgs,
        /// Print JSON instead of the human summary.
        #[arg(long)]
        json: bool,
    },
    /// Butterworth-filter one column (zero-phase by default) and write `t,filtered`.
    Filter {
        file: PathBuf,
        /// Column to filter (as named in the file).
        #[arg(long)]
        column: String,
        /// Sample rate in Hz (default: from a `t` column or the log's clock).
        #[arg(long)]
        fs: Option<f64>,
        #[arg(long, group = "band")]
        highpass: Option<f64>,
        #[arg(long, group = "band")]
        lowpass: Option<f64>,
        /// Band edges `LO,HI` in Hz.
        #[arg(long, group = "band")]
        bandpass: Option<String>,
        /// Filter order, 1 to 10.
        #[arg(long)]
        order: usize,
        /// Causal (`sosfilt` from rest) instead of zero-phase (`sosfiltfilt`).
        #[arg(long)]
        causal: bool,
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        ingest: IngestArgs,
    },
    /// Integrate one column by the paper's chain (high-pass, trapezoid, high-pass, trapezoid, high-pass).
    Integrate {
        file: PathBuf,
        #[arg(long)]
        column: String,
        #[arg(long)]
        fs: Option<f64>,
        /// High-pass cutoff in Hz, before each integration and after the last.
        #[arg(long)]
        highpass: f64,
        #[arg(long)]
        order: usize,
        #[arg(long)]
        causal: bool,
        /// trapezoid (the paper's) or spectral (FFT, divide by jω).
        #[arg(long, default_value = "trapezoid")]
        method: String,
        /// 1: velocity; 2: velocity and displacement.
        #[arg(long, default_value_t = 2)]
        times: u32,
        /// Tukey taper fraction for the spectral method.
        #[arg(long, default_value_t = 0.0)]
        taper: f64,
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        ingest: IngestArgs,
    },
    /// Simulate a run of the 3-DOF model from rest and write the trajectory.
    Simulate {
        #[command(flatten)]
        model: ModelArgs,
        /// Tub direction seen from the front.
        #[arg(long, default_value = "ccw")]
        direction: String,
        /// Seconds to simulate.
        #[arg(long)]
        duration: f64,
        /// Output sample rate in Hz.
        #[arg(long)]
        fs: f64,
        /// Relative tolerance of the solver (absolute: rtol x 1e-3).
        #[arg(long, default_value_t = 1e-9)]
        rtol: f64,
        /// Solver: dp54 (Dormand-Prince 5(4)), dop853 (order 8, fewer steps
        /// at tight tolerances) or adams (Adams-Bashforth-Moulton PECE to
        /// order 12, two evaluations a step: the fastest at tight tolerances).
        #[arg(long, default_value = "dp54")]
        method: String,
        #[arg(long)]
        out: PathBuf,
        /// Also write PNG and SVG plots (Figs. 20-23, 27) into this directory.
        #[arg(long)]
        plots: Option<PathBuf>,
    },
    /// Make a realistic PLX-DAQ log of a run from the model, with its sidecar and truth.
    Synth {
        /// The log to write (`.csv` or `.xlsx`); the sidecar `<stem>.toml` and
        /// the truth `<stem>.truth.csv`/`.truth.json` go beside it.
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value = "ccw")]
        direction: String,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Nominal sample rate, Hz.
        #[arg(long, default_value_t = 200.0)]
        fs: f64,
        /// Length of the log, s, rest included.
        #[arg(long, default_value_t = 60.0)]
        duration: f64,
        /// Rest before the tub starts, s.
        #[arg(long, default_value_t = 10.0)]
        rest: f64,
        #[arg(long, default_value_t = 8.0)]
        accel_range: f64,
        #[arg(long, default_value_t = 250.0)]
        gyro_range: f64,
        /// Sensor mount position on the drum `Y,Z` in m.
        #[arg(long, default_value = "0,0", allow_hyphen_values = true)]
        sensor_position: String,
        /// Override a model parameter (Table I symbols); synth starts from
        /// Table I with T_amp = 0.05 N m and T_bias = -1 N m.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// csv, csv-semicolon (decimal comma) or xlsx (default: from the extension).
        #[arg(long)]
        format: Option<String>,
        /// Write the rows in PLX-DAQ's ROW,SET ring-buffer order.
        #[arg(long)]
        ring_buffer: bool,
        /// Turn every error source off (noise, biases, clock error, jitter, drops).
        #[arg(long)]
        noiseless: bool,
        /// Probability of a dropped row.
        #[arg(long)]
        drop_rate: Option<f64>,
    },
    /// Linear modes about the static state: natural frequencies, damping, shapes.
    Modes {
        #[command(flatten)]
        model: ModelArgs,
        #[arg(long)]
        json: bool,
    },
}

/// Model parameters: a preset, a config's [model] table, then overrides.
#[derive(Args, Clone)]
struct ModelArgs {
    /// TOML config (default: ./drumval.toml if present).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Parameter preset.
    #[arg(long, default_value = "paper")]
    preset: String,
    /// Override a parameter, e.g. `--set T_amp=0 --set gravity=false` (Table I symbols).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

impl ModelArgs {
    fn params(&self) -> anyhow::Result<drumval::model::Params> {
        let cfg = drumval::config::Config::discover(self.config.as_deref())?;
        Ok(drumval::config::resolve_params(
            &self.preset,
            &cfg,
            &self.sets,
        )?)
    }
}

/// How to read a log; every option overrides detection.
#[derive(Args, Clone, Default)]
struct IngestArgs {
    /// Workbook sheet to read (default: the one that holds the data).
    #[arg(long)]
    sheet: Option<String>,
    /// Column roles, e.g. `ax=AcX,gz=GyZ,millis=ms` (roles: ax ay az gx gy gz millis micros timer time iso).
    #[arg(long)]
    columns: Option<String>,
    /// Sample rate in Hz for logs without a clock column.
    #[arg(long)]
    rate: Option<f64>,
    /// Accelerometer range in g for raw counts (2, 4, 8, 16).
    #[arg(long)]
    accel_range: Option<f64>,
    /// Gyro range in deg/s for raw counts (250, 500, 1000, 2000).
    #[arg(long)]
    gyro_range: Option<f64>,
    /// Accelerometer unit: counts, g or m/s^2 (default: detected from gravity).
    #[arg(long)]
    accel_unit: Option<String>,
    /// Gyro unit: counts, deg/s or rad/s (default: detected).
    #[arg(long)]
    gyro_unit: Option<String>,
}

/// A usage error: exit code 2.
#[derive(Debug)]
struct Usage(String);
impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Usage {}

/// Some batch runs failed: exit code 3.
#[derive(Debug)]
struct SomeFailed(usize);
impl std::fmt::Display for SomeFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} run(s) failed; see summary.csv", self.0)
    }
}
impl std::error::Error for SomeFailed {}

fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(Usage(msg.into()))
}

impl IngestArgs {
    fn options(&self) -> anyhow::Result<IngestOptions> {
        let mut o = IngestOptions {
            sheet: self.sheet.clone(),
            rate_hz: self.rate,
            accel_range_g: self.accel_range,
            gyro_range_dps: self.gyro_range,
            ..Default::default()
        };
        if let Some(r) = self.rate {
            if !(r > 0.0 && r.is_finite()) {
                return Err(usage(format!(
                    "--rate {r}: expected a positive sample rate in Hz"
                )));
            }
        }
        if let Some(r) = self.accel_range {
            if ![2.0, 4.0, 8.0, 16.0].contains(&r) {
                return Err(usage(format!(
                    "--accel-range {r}: expected 2, 4, 8 or 16 (g)"
                )));
            }
        }
        if let Some(r) = self.gyro_range {
            if ![250.0, 500.0, 1000.0, 2000.0].contains(&r) {
                return Err(usage(format!(
                    "--gyro-range {r}: expected 250, 500, 1000 or 2000 (deg/s)"
                )));
            }
        }
        if let Some(u) = &self.accel_unit {
            o.accel_unit = Some(
                Unit::parse_accel(u, self.accel_range.unwrap_or(2.0)).ok_or_else(|| {
                    usage(format!("--accel-unit '{u}': expected counts, g or m/s^2"))
                })?,
            );
        }
        if let Some(u) = &self.gyro_unit {
            o.gyro_unit = Some(
                Unit::parse_gyro(u, self.gyro_range.unwrap_or(250.0)).ok_or_else(|| {
                    usage(format!(
                        "--gyro-unit '{u}': expected counts, deg/s or rad/s"
                    ))
                })?,
            );
        }
        if let Some(spec) = &self.columns {
            for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
                let (role, name) = part.split_once('=').ok_or_else(|| {
                    usage(format!("--columns '{spec}': '{part}' is not role=name"))
                })?;
                let role = Role::parse(role).ok_or_else(|| {
                    usage(format!(
                        "--columns '{spec}': unknown role '{role}'; expected ax, ay, az, gx, gy, gz, millis, micros, timer, time or iso"
                    ))
                })?;
                o.columns.push((role, name.trim().to_string()));
            }
        }
        Ok(o)
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Batch {
            inputs,
            model,
            out,
            jobs,
            quiet,
        } => {
            use std::io::IsTerminal;
            let cfg = drumval::config::Config::discover(model.config.as_deref())?;
            let settings = cfg.analysis()?;
            let params = drumval::config::resolve_params(&model.preset, &cfg, &model.sets)?;
            let files = drumval::batch::expand_inputs(&inputs).map_err(|e| usage(e.to_string()))?;
            if files.is_empty() {
                return Err(usage("batch: no log files in the inputs"));
            }
            let opts = drumval::analyze::AnalyzeOptions::from_settings(&settings, params)
                .map_err(usage)?;
            let bar = indicatif::ProgressBar::new(files.len() as u64);
            if quiet || !std::io::stderr().is_terminal() {
                bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
            }
            let jobs =
                jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let rows = drumval::batch::run_all(&files, &opts, &out, jobs, &|| bar.inc(1))?;
            bar.finish_and_clear();
            let claim = drumval::batch::claim(&rows);
            drumval::batch::write_summary(&rows, &out.join("summary.csv"))?;
            let text = serde_json::to_string_pretty(&claim).context("serialising the claim")?;
            drumval::report::write_atomic(&out.join("claim.json"), |w| writeln!(w, "{text}"))?;
            drumval::report::batch::write_index(&out, &rows, &claim)?;
            let failed = rows.iter().filter(|r| r.status != "ok").count();
            println!(
                "{} runs, {} ok, {} failed; {}",
                rows.len(),
                rows.len() - failed,
                failed,
                drumval::batch::verdict(&claim)
            );
            for r in rows.iter().filter(|r| r.status != "ok") {
                eprintln!("drumval: {}: {}", r.run, r.error);
            }
            if failed == rows.len() {
                return Err(usage("batch: every run failed"));
            }
            if failed > 0 {
                return Err(anyhow::Error::new(SomeFailed(failed)));
            }
            Ok(())
        }
        Command::Config { print_default } => {
            if !print_default {
                return Err(usage("config: give --print-default"));
            }
            print!("{}", drumval::config::default_toml());
            Ok(())
        }
        Command::Analyze {
            file,
            model,
            ingest,
            out,
            direction,
            rpm,
            spin_start,
            unbalance,
            torque_amp,
            torque_omega,
            torque_bias,
            fit_torque,
            correct_gain,
            no_correct_gain,
            method,
            alpha_method,
            highpass,
            order,
            causal,
            sensor_position,
        } => {
            use drumval::analyze::{AnalyzeOptions, Overrides};
            use drumval::reconstruct::AlphaMethod;
            let cfg = drumval::config::Config::discover(model.config.as_deref())?;
            let settings = cfg.analysis()?;
            let params = drumval::config::resolve_params(&model.preset, &cfg, &model.sets)?;
            let mut opts = AnalyzeOptions::from_settings(&settings, params).map_err(usage)?;
            // Flags win over the config.
            let flags = ingest.options()?;
            opts.ingest = IngestOptions {
                accel_range_g: flags.accel_range_g.or(opts.ingest.accel_range_g),
                gyro_range_dps: flags.gyro_range_dps.or(opts.ingest.gyro_range_dps),
                rate_hz: flags.rate_hz.or(opts.ingest.rate_hz),
                ..flags
            };
            let r = &mut opts.recon;
            r.chain.order = order.unwrap_or(r.chain.order);
            r.chain.cutoff_hz = highpass.unwrap_or(r.chain.cutoff_hz);
            r.chain.zero_phase = r.chain.zero_phase && !causal;
            if let Some(m) = &method {
                r.chain.method = drumval::commands::parse_method(m).map_err(usage)?;
            }
            r.correct_gain = !no_correct_gain && (correct_gain || r.correct_gain);
            if let Some(am) = &alpha_method {
                r.alpha_method = AlphaMethod::parse(am).ok_or_else(|| {
                    usage(format!(
                        "--alpha-method '{am}': expected gyro, tilt or complementary"
                    ))
                })?;
            }
            if let Some(sp) = &sensor_position {
                let v: Vec<f64> = sp
                    .split(',')
                    .filter_map(|x| x.trim().parse().ok())
                    .collect();
                match v[..] {
                    [y, z] => r.sensor_position_m = [y, z],
                    _ => {
                        return Err(usage(format!(
                            "--sensor-position '{sp}': expected Y,Z in m"
                        )))
                    }
                }
                opts.sensor_position_given = true;
            }
            if order.is_some_and(|o| !(1..=10).contains(&o)) {
                return Err(usage("--order: expected 1 to 10"));
            }
            let direction = match direction {
                Some(d) => Some(
                    drumval::model::Direction::parse(&d)
                        .ok_or_else(|| usage(format!("--direction '{d}': expected ccw or cw")))?,
                ),
                None => None,
            };
            opts.overrides = Overrides {
                direction,
                speed_rpm: rpm,
                spin_start_s: spin_start,
                unbalance_kg: unbalance,
                torque_amp_nm: torque_amp,
                torque_omega_rad_s: torque_omega,
                torque_bias_nm: torque_bias,
            };
            opts.fit_torque = fit_torque || opts.fit_torque;
            let out = out.unwrap_or_else(|| drumval::commands::default_report_dir(&file));
            let (a, files) = drumval::commands::analyze_to_dir(&file, &opts, &out)?;
            print!("{}", drumval::commands::analysis_summary(&a));
            eprintln!("wrote {} ({} files)", out.display(), files.len());
            Ok(())
        }
        Command::Inspect { file, ingest, json } => {
            let opts = ingest.options()?;
            let rec = drumval::ingest::load(&file, &opts)?;
            if json {
                let s = serde_json::to_string_pretty(&rec.summary_json())
                    .context("serialising the summary")?;
                println!("{s}");
            } else {
                print!("{}", rec.summary_text());
            }
            Ok(())
        }
        Command::Filter {
            file,
            column,
            fs,
            highpass,
            lowpass,
            bandpass,
            order,
            causal,
            out,
            ingest,
        } => {
            let band = match (highpass, lowpass, bandpass) {
                (Some(f), None, None) => Band::Highpass(f),
                (None, Some(f), None) => Band::Lowpass(f),
                (None, None, Some(b)) => {
                    let parts: Vec<f64> =
                        b.split(',').filter_map(|p| p.trim().parse().ok()).collect();
                    match parts[..] {
                        [lo, hi] => Band::Bandpass(lo, hi),
                        _ => return Err(usage(format!("--bandpass '{b}': expected LO,HI in Hz"))),
                    }
                }
                _ => {
                    return Err(usage(
                        "give one of --highpass HZ, --lowpass HZ or --bandpass LO,HI",
                    ))
                }
            };
            let job = drumval::commands::FilterJob {
                input: file,
                column,
                fs,
                band,
                order,
                causal,
                out: out.clone(),
            };
            let col = drumval::commands::filter(&job, &ingest.options()?)?;
            report_column_written(&out, &col);
            Ok(())
        }
        Command::Simulate {
            model,
            direction,
            duration,
            fs,
            rtol,
            method,
            out,
            plots,
        } => {
            let params = model.params()?;
            let direction = drumval::model::Direction::parse(&direction)
                .ok_or_else(|| usage(format!("--direction '{direction}': expected ccw or cw")))?;
            let method = drumval::model::Method::parse(&method).ok_or_else(|| {
                usage(format!(
                    "--method '{method}': expected dp54, dop853 or adams"
                ))
            })?;
            let job = drumval::commands::SimulateJob {
                params,
                direction,
                duration_s: duration,
                fs,
                rtol,
                method,
                out: out.clone(),
                plots,
            };
            let tr = drumval::commands::simulate(&job)?;
            eprintln!(
                "wrote {} ({} samples; {} steps, {} rejected)",
                out.display(),
                tr.t.len(),
                tr.stats.steps,
                tr.stats.rejected
            );
            Ok(())
        }
        Command::Synth {
            out,
            direction,
            seed,
            fs,
            duration,
            rest,
            accel_range,
            gyro_range,
            sensor_position,
            sets,
            format,
            ring_buffer,
            noiseless,
            drop_rate,
        } => {
            use drumval::synth::{generate, write, LogFormat, SynthConfig};
            let mut cfg = SynthConfig::new();
            cfg.params.apply_overrides(&sets)?;
            cfg.params.validate()?;
            cfg.direction = drumval::model::Direction::parse(&direction)
                .ok_or_else(|| usage(format!("--direction '{direction}': expected ccw or cw")))?;
            cfg.seed = seed;
            cfg.fs = fs;
            cfg.duration_s = duration;
            cfg.rest_s = rest;
            if ![2.0, 4.0, 8.0, 16.0].contains(&accel_range) {
                return Err(usage(format!(
                    "--accel-range {accel_range}: expected 2, 4, 8 or 16 (g)"
                )));
            }
            if ![250.0, 500.0, 1000.0, 2000.0].contains(&gyro_range) {
                return Err(usage(format!(
                    "--gyro-range {gyro_range}: expected 250, 500, 1000 or 2000 (deg/s)"
                )));
            }
            cfg.sensor.accel_range_g = accel_range;
            cfg.sensor.gyro_range_dps = gyro_range;
            let pos: Vec<f64> = sensor_position
                .split(',')
                .filter_map(|v| v.trim().parse().ok())
                .collect();
            match pos[..] {
                [y, z] if y.is_finite() && z.is_finite() => cfg.sensor.position_m = [y, z],
                _ => {
                    return Err(usage(format!(
                        "--sensor-position '{sensor_position}': expected Y,Z in m"
                    )))
                }
            }
            let ext_xlsx = out
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("xlsx"));
            cfg.format = match format.as_deref() {
                Some(f) => LogFormat::parse(f).ok_or_else(|| {
                    usage(format!(
                        "--format '{f}': expected csv, csv-semicolon or xlsx"
                    ))
                })?,
                None if ext_xlsx => LogFormat::Xlsx,
                None => LogFormat::Csv,
            };
            cfg.ring_buffer = ring_buffer;
            if noiseless {
                cfg = cfg.noiseless();
            }
            if let Some(d) = drop_rate {
                cfg.drop_rate = d;
            }
            let run = generate(&cfg)?;
            let files = write(&run, &out)?;
            eprintln!(
                "wrote {} ({} rows, {} dropped), {}, {}, {}",
                files.log.display(),
                run.rows.len(),
                run.dropped,
                files.sidecar.display(),
                files.truth_csv.display(),
                files.truth_json.display()
            );
            Ok(())
        }
        Command::Modes { model, json } => {
            let params = model.params()?;
            let r = drumval::commands::modes_report(&params);
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&r).context("serialising")?
                );
            } else {
                print_modes(&r);
            }
            Ok(())
        }
        Command::Integrate {
            file,
            column,
            fs,
            highpass,
            order,
            causal,
            method,
            times,
            taper,
            out,
            ingest,
        } => {
            let method = drumval::commands::parse_method(&method).map_err(usage)?;
            let chain = ChainConfig {
                order,
                cutoff_hz: highpass,
                zero_phase: !causal,
                method,
                taper,
                padlen: None,
            };
            let job = drumval::commands::IntegrateJob {
                input: file,
                column,
                fs,
                chain,
                times,
                out: out.clone(),
            };
            let col = drumval::commands::integrate(&job, &ingest.options()?)?;
            report_column_written(&out, &col);
            Ok(())
        }
    }
}

fn print_modes(r: &serde_json::Value) {
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    println!(
        "linear modes about the static state (gravity {})",
        r["gravity"]
    );
    println!(
        "  {:>4} {:>12} {:>10}   shape (y, z, alpha)",
        "mode", "f [Hz]", "zeta"
    );
    for (i, fr) in r["natural_frequencies_hz"]
        .as_array()
        .into_iter()
        .flatten()
        .enumerate()
    {
        let z = &r["damping_ratios"][i];
        let zs = if z.is_null() {
            "-".to_string()
        } else {
            format!("{:.4}", f(z))
        };
        let sh = &r["mode_shapes_y_z_alpha"][i];
        println!(
            "  {:>4} {:>12.4} {:>10}   ({:+.3}, {:+.3}, {:+.3})",
            i + 1,
            f(fr),
            zs,
            f(&sh[0]),
            f(&sh[1]),
            f(&sh[2])
        );
    }
    let g = &r["geometry"];
    println!(
        "geometry: |r_i| = {} m against a = {} m; closure {} m",
        g["attachment_radii_m"], g["radius_a_m"], g["closure_m"]
    );
    let p = &r["paper_form"];
    println!(
        "paper's trigonometric form: frequencies {} Hz; max relative force difference from the exact form {:.3e}",
        p["natural_frequencies_hz"],
        f(&p["max_relative_force_difference"])
    );
}

fn report_column_written(out: &std::path::Path, col: &drumval::commands::Column) {
    eprintln!(
        "wrote {} ({} samples at {} Hz)",
        out.display(),
        col.data.len(),
        col.fs
    );
}

/// Map an error to the documented exit code.
fn exit_code(err: &anyhow::Error) -> i32 {
    if err.downcast_ref::<Usage>().is_some() {
        return drumval::error::EXIT_BAD_INPUT;
    }
    if err.downcast_ref::<SomeFailed>().is_some() {
        return drumval::error::EXIT_SOME_FAILED;
    }
    if let Some(e) = err.downcast_ref::<drumval::Error>() {
        return e.exit_code();
    }
    if err.downcast_ref::<drumval::ingest::IngestError>().is_some()
        || err.downcast_ref::<drumval::signal::SignalError>().is_some()
        || err.downcast_ref::<drumval::config::ConfigError>().is_some()
        || err.downcast_ref::<drumval::model::ModelError>().is_some()
    {
        return drumval::error::EXIT_BAD_INPUT;
    }
    drumval::error::EXIT_INTERNAL
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drumval: error: {e:#}");
            ExitCode::from(exit_code(&e) as u8)
        }
    }
}
