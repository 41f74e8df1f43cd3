//! Synthetic PLX-DAQ runs with known truth (`drumval synth`).
//!
//! No public log of this drum exists, so drumval makes realistic ones: the
//! model (docs/model.md §3–§5) is simulated at the true sample instants, the
//! MPU6050 forward model ([`crate::model::sensor`]) gives raw counts, and a
//! PLX-DAQ export is written with what real logging adds: the Arduino's
//! clock rate error (its `millis` runs fast by `clock_ppm`), PC-side TIMER
//! stamps with latency jitter, a 1 s time-of-day column, dropped rows, and
//! optionally the `ROW,SET` ring-buffer order, a semicolon/decimal-comma
//! export or an .xlsx workbook. Beside the log go the sidecar
//! `<stem>.toml` (the lab notebook of the run) and the truth
//! (`<stem>.truth.csv`: `t,y,z,alpha` at every sample instant;
//! `<stem>.truth.json`: the steady-state alpha bias and RMS values).
//! Everything is deterministic for a seed.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result, Shown};
use crate::model::sensor::{read, Biases, Rng, SensorModel};
use crate::model::simulate::{sample_periods, simulate};
use crate::model::{Direction, Params, SolverOptions};
use crate::output::write_atomic;

crate::error::choice! {
    /// Output format of the log.
    pub enum LogFormat("log format") {
        /// Comma-separated, decimal point.
        Csv = "csv",
        /// Semicolon-separated, decimal comma (a European Excel export).
        CsvSemicolon = "csv-semicolon",
        /// An Excel workbook.
        Xlsx = "xlsx",
    }
}

crate::error::choice! {
    /// How the rows of a log are laid out.
    pub enum Layout("log layout") {
        /// PLX-DAQ's: one row a sample, `Time,Timer,millis,AcX..GyZ` in raw
        /// counts.
        Plxdaq = "plxdaq",
        /// One row a sensor's sample, `Millis,Sensor,X,Y,Z`, tagged `A`
        /// (accelerometer, g), `G` (gyro, °/s) and `M` (magnetometer, µT,
        /// every fourth loop), as serial loggers of several sensors write.
        Tagged = "tagged",
    }
}

/// Everything that defines a synthetic run.
#[derive(Debug, Clone)]
pub struct SynthConfig {
    /// Model parameters (docs/model.md §2–§5); their `t0` is replaced by
    /// `rest_s`.
    pub params: Params,
    /// Tub direction.
    pub direction: Direction,
    /// Seed of the generator behind the noise, the biases, the TIMER
    /// latency and the dropped rows.
    pub seed: u64,
    /// Nominal sample rate (by the device's clock), Hz.
    pub fs: f64,
    /// Length of the log, s, rest included.
    pub duration_s: f64,
    /// Rest before the tub starts, s (the model's `t0`).
    pub rest_s: f64,
    /// The MPU6050's mounting, ranges and error model (docs/model.md §6).
    pub sensor: SensorModel,
    /// Output format of the log.
    pub format: LogFormat,
    /// Write the rows in PLX-DAQ's `ROW,SET` ring-buffer order: the oldest
    /// rows (2 s, at most a quarter of the log) overwritten, the newest rows
    /// first, then the older ones.
    pub ring_buffer: bool,
    /// The Arduino clock's rate error, ppm (positive: its millis runs fast).
    pub clock_ppm: f64,
    /// Largest PC-side latency of a TIMER stamp, s (uniform 0..jitter).
    pub timer_jitter_s: f64,
    /// Probability that a row is lost on the serial link.
    pub drop_rate: f64,
    /// Whether the log has the gyro's columns (or rows).
    pub gyro: bool,
    /// How the rows are laid out.
    pub layout: Layout,
    /// The device loop's wandering period, ms: the period drifts within
    /// ±half of this about `1/fs`, and the rows are stamped by the device's
    /// own `millis`. `None`: a steady sample clock.
    pub loop_jitter_ms: Option<f64>,
    /// The drive coasts down over the log's last seconds (`t_down` there,
    /// `tau_down` a quarter of it). `None`: the log ends at full speed.
    pub run_down_s: Option<f64>,
}

impl SynthConfig {
    /// The defaults `drumval synth` starts from: Table I with a realistic
    /// motor reaction torque (`T_bias = −1 N·m`, `T_amp = 0.05 N·m`), 200 Hz,
    /// 10 s rest then 50 s of spin, ±8 g, ±250 °/s.
    pub fn new() -> Self {
        let mut params = Params::paper();
        params.T_amp = 0.05;
        params.T_bias = -1.0;
        Self {
            params,
            direction: Direction::Ccw,
            seed: 1,
            fs: 200.0,
            duration_s: 60.0,
            rest_s: 10.0,
            sensor: SensorModel::default(),
            format: LogFormat::Csv,
            ring_buffer: false,
            clock_ppm: 300.0,
            timer_jitter_s: 0.004,
            drop_rate: 0.002,
            gyro: true,
            layout: Layout::Plxdaq,
            loop_jitter_ms: None,
            run_down_s: None,
        }
    }

    /// Every error source off: exact clock, no jitter, no drops, ideal sensor.
    pub fn noiseless(mut self) -> Self {
        self.sensor = self.sensor.ideal();
        self.clock_ppm = 0.0;
        self.timer_jitter_s = 0.0;
        self.drop_rate = 0.0;
        self
    }
}

impl Default for SynthConfig {
    fn default() -> Self {
        Self::new()
    }
}

/// One row of the log as PLX-DAQ writes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// True sample index (0-based).
    pub k: usize,
    /// PC time of day, whole seconds since midnight.
    pub time_of_day: u32,
    /// PLX-DAQ TIMER, whole ms on the PC's clock, latency included
    /// (written as seconds with 3 decimals).
    pub timer_ms: u64,
    /// The Arduino's `millis()` at the sample, ms since boot, on the
    /// device's clock.
    pub millis: u64,
    /// Raw counts `AcX, AcY, AcZ, GyX, GyY, GyZ` (a
    /// [`RawSample`](crate::model::sensor::RawSample)).
    pub raw: [i16; 6],
}

/// The truth of a run, for checking reconstruction (`<stem>.truth.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Truth {
    /// Mean of α over the steady window minus its mean at rest, rad.
    pub alpha_bias_rad: f64,
    /// RMS of y about its steady-window mean, m.
    pub y_rms_m: f64,
    /// RMS of z about its steady-window mean, m.
    pub z_rms_m: f64,
    /// RMS of α about its steady-window mean, rad.
    pub alpha_rms_rad: f64,
    /// The steady window `[t0 + τ·ln 50, end of log]`, s: from the time the
    /// tub speed is within 2 % of its final value.
    pub steady_window_s: [f64; 2],
    /// The rest window `[0, t0]`, s.
    pub rest_window_s: [f64; 2],
    /// These definitions in words, for the JSON file.
    pub definition: &'static str,
}

/// A generated run.
pub struct Run {
    /// The configuration the run was made from.
    pub config: SynthConfig,
    /// True sample instants, s (on the PC's clock, which is taken as true).
    pub t: Vec<f64>,
    /// True horizontal displacement of the drum centre at `t`, m.
    pub y: Vec<f64>,
    /// True vertical displacement of the drum centre at `t`, m.
    pub z: Vec<f64>,
    /// True drum rotation at `t`, rad.
    pub alpha: Vec<f64>,
    /// Rows in file order.
    pub rows: Vec<Row>,
    /// Rows lost on the serial link (not counting those a ring buffer
    /// overwrote).
    pub dropped: usize,
    /// The run's steady-state truth.
    pub truth: Truth,
}

const START_TOD: u32 = 10 * 3600 + 15 * 60; // 10:15:00
const BOOT_MS: f64 = 1234.0;

/// Check a configuration's numbers.
fn check(cfg: &SynthConfig) -> Result<()> {
    let bad = |m: String| Err(Error::Synth(m));
    if !(cfg.fs.is_finite() && cfg.fs > 0.0 && cfg.duration_s > cfg.rest_s && cfg.rest_s >= 0.0) {
        return bad(format!(
            "fs {} Hz, duration {} s, rest {} s: expected fs > 0 and duration > rest ≥ 0",
            Shown(cfg.fs),
            Shown(cfg.duration_s),
            Shown(cfg.rest_s)
        ));
    }
    match sample_periods(cfg.duration_s, cfg.fs) {
        Err(m) => return bad(m),
        // A log needs two rows to be read at all.
        Ok(0) => {
            return bad(format!(
                "duration {} s at {} Hz is 1 sample: expected at least 2 (a longer duration or a higher rate)",
                Shown(cfg.duration_s),
                Shown(cfg.fs)
            ))
        }
        Ok(_) => {}
    }
    if !(0.0..0.5).contains(&cfg.drop_rate) {
        return bad(format!(
            "drop rate {}: expected 0 ≤ rate < 0.5",
            Shown(cfg.drop_rate)
        ));
    }
    if let Some(j) = cfg.loop_jitter_ms {
        if !(j >= 0.0 && j < 1000.0 / cfg.fs) {
            return bad(format!(
                "loop jitter {} ms: expected 0 ≤ jitter < the period {} ms",
                Shown(j),
                Shown(1000.0 / cfg.fs)
            ));
        }
    }
    if let Some(r) = cfg.run_down_s {
        if !(r > 0.0 && r < cfg.duration_s - cfg.rest_s) {
            return bad(format!(
                "run-down {} s: expected 0 < run-down < the spin ({} s)",
                Shown(r),
                Shown(cfg.duration_s - cfg.rest_s)
            ));
        }
    }
    Ok(())
}

/// The true sample instants (on the PC's clock, which is taken as true),
/// s, and the device's own time of each, ms: every `1/fs` by the device's
/// clock (which runs fast by `clock_ppm`), or, with a wandering loop, every
/// loop period, which drifts within its jitter.
fn sample_times(cfg: &SynthConfig, rng: &mut Rng) -> (Vec<f64>, Vec<f64>) {
    let rate = 1.0 + cfg.clock_ppm * 1e-6;
    let Some(j) = cfg.loop_jitter_ms else {
        let n = (cfg.duration_s * cfg.fs).round() as usize + 1;
        let t = (0..n).map(|k| k as f64 / (cfg.fs * rate)).collect();
        let ms = (0..n).map(|k| k as f64 * 1000.0 / cfg.fs).collect();
        return (t, ms);
    };
    let (period, half) = (1000.0 / cfg.fs, 0.5 * j);
    let (mut d, mut off, mut ms) = (0.0, 0.0f64, Vec::new());
    while d <= cfg.duration_s * 1000.0 * rate {
        ms.push(d);
        off = (off + 0.2 * half * (2.0 * rng.uniform() - 1.0)).clamp(-half, half);
        d += period + off;
    }
    (ms.iter().map(|d| d / 1000.0 / rate).collect(), ms)
}

/// The run's parameters: the spin starts after the rest, and a run-down
/// takes the log's last seconds.
fn run_params(cfg: &SynthConfig) -> Params {
    let mut params = cfg.params;
    params.t0 = cfg.rest_s;
    if let Some(r) = cfg.run_down_s {
        params.t_down = cfg.duration_s - r;
        params.tau_down = r / 4.0;
    }
    params
}

/// Generate a run in memory: the simulated truth and the rows of its log.
pub fn generate(cfg: &SynthConfig) -> Result<Run> {
    check(cfg)?;
    let params = run_params(cfg);
    let mut rng = Rng::new(cfg.seed);
    let (t, device) = if cfg.loop_jitter_ms.is_some() {
        sample_times(cfg, &mut Rng::new(cfg.seed ^ 0x5eed))
    } else {
        sample_times(cfg, &mut rng)
    };
    // The truth is made with Dormand-Prince 5(4) at 1e-10, the method the
    // shipped data/ was made with, whatever the solvers' default.
    let opts = SolverOptions {
        method: crate::model::Method::Dp54,
        rtol: 1e-10,
        atol: 1e-13,
        ..Default::default()
    };
    let tr = simulate(&params, cfg.direction, &t, &opts)?;
    let biases = Biases::draw(&cfg.sensor, &mut rng);
    let (mut rows, dropped) = log_rows(cfg, &t, &device, &tr, &biases, &mut rng);
    if cfg.ring_buffer {
        rows = ring_buffer_order(rows, cfg.fs);
    }
    let (y, z, alpha) = (tr.y(), tr.z(), tr.alpha());
    let truth = truth_of(&t, &y, &z, &alpha, &params);
    Ok(Run {
        config: cfg.clone(),
        t,
        y,
        z,
        alpha,
        rows,
        dropped,
        truth,
    })
}

/// The log's rows in time order, with the dropped ones left out.
fn log_rows(
    cfg: &SynthConfig,
    t: &[f64],
    device: &[f64],
    tr: &crate::model::Trajectory,
    biases: &Biases,
    rng: &mut Rng,
) -> (Vec<Row>, usize) {
    let mut rows = Vec::with_capacity(t.len());
    let mut dropped = 0;
    let mut last_pc = 0.0f64;
    for (k, &tk) in t.iter().enumerate() {
        let raw = read(
            &cfg.sensor,
            biases,
            &tr.states[k],
            &tr.accel[k],
            cfg.fs,
            rng,
        );
        let latency = cfg.timer_jitter_s * rng.uniform();
        let lost = k > 0 && rng.uniform() < cfg.drop_rate;
        if lost {
            dropped += 1;
            continue;
        }
        // Lines reach the PC in order: a line that is late holds up the next.
        let pc = (tk + latency).max(last_pc);
        last_pc = pc;
        rows.push(Row {
            k,
            time_of_day: START_TOD + pc.floor() as u32,
            timer_ms: (pc * 1000.0).round() as u64,
            millis: (BOOT_MS + device[k]).floor() as u64,
            raw,
        });
    }
    (rows, dropped)
}

/// PLX-DAQ's `ROW,SET,2` sends the write position back to the top after
/// `cap` rows: the oldest 2 s are overwritten, and the sheet holds the
/// newest rows first, then the older ones.
fn ring_buffer_order(rows: Vec<Row>, fs: f64) -> Vec<Row> {
    let lost = ((2.0 * fs).round() as usize).min(rows.len() / 4);
    let cap = rows.len() - lost;
    let newest = rows[cap..].to_vec();
    let older = rows[lost..cap].to_vec();
    newest.into_iter().chain(older).collect()
}

/// The truth's steady-state numbers: over the window from the time the tub
/// speed is within 2 % of its final value (`t0 + τ·ln 50`) to the end, the
/// mean of alpha minus its rest mean (the bias), and the RMS of each signal
/// about its window mean (the oscillation, as a high-passed measurement
/// shows it).
fn truth_of(t: &[f64], y: &[f64], z: &[f64], a: &[f64], p: &Params) -> Truth {
    let t_end = t.last().copied().unwrap_or(0.0).min(p.t_down);
    let w0 = p.t0 + p.tau * 50f64.ln();
    let idx: Vec<usize> = (0..t.len())
        .filter(|&i| t[i] >= w0 && t[i] <= t_end)
        .collect();
    let rest: Vec<usize> = (0..t.len()).filter(|&i| t[i] < p.t0).collect();
    let mean = |v: &[f64], ix: &[usize]| {
        if ix.is_empty() {
            0.0
        } else {
            ix.iter().map(|&i| v[i]).sum::<f64>() / ix.len() as f64
        }
    };
    let rms = |v: &[f64]| {
        let m = mean(v, &idx);
        (idx.iter().map(|&i| (v[i] - m).powi(2)).sum::<f64>() / idx.len().max(1) as f64).sqrt()
    };
    Truth {
        alpha_bias_rad: mean(a, &idx) - mean(a, &rest),
        y_rms_m: rms(y),
        z_rms_m: rms(z),
        alpha_rms_rad: rms(a),
        steady_window_s: [w0, t_end],
        rest_window_s: [0.0, p.t0],
        definition: "steady window from t0 + tau*ln(50) (tub speed within 2 % of final) to the end or the run-down's start; bias = mean(alpha) there minus at rest; RMS about the window mean",
    }
}

const HEADER: [&str; 9] = [
    "Time", "Timer", "millis", "AcX", "AcY", "AcZ", "GyX", "GyY", "GyZ",
];

fn tod(s: u32) -> String {
    format!("{:02}:{:02}:{:02}", (s / 3600) % 24, (s / 60) % 60, s % 60)
}

fn timer_text(ms: u64, comma: bool) -> String {
    let s = format!("{}.{:03}", ms / 1000, ms % 1000);
    if comma {
        s.replace('.', ",")
    } else {
        s
    }
}

/// The files a run is written to.
pub struct RunFiles {
    /// The log itself.
    pub log: PathBuf,
    /// The sidecar `<stem>.toml`.
    pub sidecar: PathBuf,
    /// The truth series `<stem>.truth.csv` (`t,y,z,alpha`).
    pub truth_csv: PathBuf,
    /// The truth's steady-state numbers `<stem>.truth.json`.
    pub truth_json: PathBuf,
}

impl RunFiles {
    /// The files of a run whose log is `log`: the others beside it, named
    /// by its stem (`run` where it has none).
    pub fn for_log(log: &Path) -> Self {
        let stem = log
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into());
        let dir = log.parent().unwrap_or(Path::new(""));
        Self {
            log: log.to_path_buf(),
            sidecar: dir.join(format!("{stem}.toml")),
            truth_csv: dir.join(format!("{stem}.truth.csv")),
            truth_json: dir.join(format!("{stem}.truth.json")),
        }
    }
}

/// The spin start on the log's own clock, s: the PC's TIMER for a PLX-DAQ
/// export (the truth's clock), the device's millis for a tagged capture
/// (its boot offset and rate error included).
fn spin_start_on_log_clock(cfg: &SynthConfig) -> f64 {
    match cfg.layout {
        Layout::Plxdaq => cfg.rest_s,
        Layout::Tagged => (BOOT_MS + cfg.rest_s * 1000.0 * (1.0 + cfg.clock_ppm * 1e-6)) / 1000.0,
    }
}

/// Write the log, sidecar and truth of a run (each file atomically).
pub fn write(run: &Run, log: &Path) -> Result<RunFiles> {
    let files = RunFiles::for_log(log);
    let others = [&files.sidecar, &files.truth_csv, &files.truth_json];
    if others.iter().any(|o| o.as_path() == log) {
        return Err(Error::Refused {
            path: log.to_path_buf(),
            reason: "it is the name of one of the run's other files (its sidecar `.toml` or \
                     its `.truth` files), which would be written over it: name the log \
                     `.csv`, `.txt` or `.xlsx`"
                .into(),
        });
    }
    if let Some(dir) = log.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::output(dir, e))?;
    }
    let cfg = &run.config;
    match (cfg.layout, cfg.format) {
        (Layout::Tagged, _) => write_atomic(&files.log, |w| write_tagged(run, w))?,
        (Layout::Plxdaq, LogFormat::Csv | LogFormat::CsvSemicolon) => {
            write_atomic(&files.log, |w| write_plxdaq(run, w))?
        }
        (Layout::Plxdaq, LogFormat::Xlsx) => {
            let bytes = xlsx_bytes(run)
                .map_err(|e| Error::Internal(format!("writing {}: {e}", files.log.display())))?;
            write_atomic(&files.log, |w| w.write_all(&bytes))?;
        }
    }
    let p = &cfg.params;
    let sidecar = format!(
        "# Lab notebook of a synthetic run, written by drumval synth (seed {seed}).\n\
         # spin_start_s is on the {clock} column's clock.\n\
         direction = \"{dir}\"\n\
         rpm = {rpm}\n\
         unbalance_mass_kg = {mu}\n\
         spin_start_s = {t0}\n\
         accel_range_g = {ar}\n\
         gyro_range_dps = {gr}\n\
         sensor_position_m = [{sy}, {sz}]\n\
         # The excitation torque (Eq. 47) this run was made with; a real lab log\n\
         # usually lacks these. torque_bias_nm is B for ccw: the run's bias is s*B.\n\
         torque_amp_nm = {ta}\n\
         torque_omega_rad_s = {tw}\n\
         torque_bias_nm = {tb}\n",
        seed = cfg.seed,
        clock = match cfg.layout {
            Layout::Plxdaq => "TIMER",
            Layout::Tagged => "Millis",
        },
        dir = cfg.direction.name(),
        rpm = p.N_rpm,
        mu = p.m_u,
        t0 = spin_start_on_log_clock(cfg),
        ar = cfg.sensor.accel_range_g,
        gr = cfg.sensor.gyro_range_dps,
        sy = cfg.sensor.position_m[0],
        sz = cfg.sensor.position_m[1],
        ta = p.T_amp,
        tw = p.T_omega,
        tb = p.T_bias,
    );
    write_atomic(&files.sidecar, |w| w.write_all(sidecar.as_bytes()))?;
    crate::output::write_csv(
        &files.truth_csv,
        &["t", "y", "z", "alpha"],
        &[&run.t, &run.y, &run.z, &run.alpha],
    )?;
    let json =
        serde_json::to_string_pretty(&run.truth).map_err(|e| Error::Internal(e.to_string()))?;
    write_atomic(&files.truth_json, |w| writeln!(w, "{json}"))?;
    Ok(files)
}

/// The columns a PLX-DAQ row holds: the nine of [`HEADER`], or six without
/// the gyro.
fn columns(cfg: &SynthConfig) -> usize {
    if cfg.gyro {
        HEADER.len()
    } else {
        HEADER.len() - 3
    }
}

/// The PLX-DAQ CSV export (comma, or semicolon with decimal comma).
fn write_plxdaq(run: &Run, w: &mut dyn std::io::Write) -> std::io::Result<()> {
    let cfg = &run.config;
    let semi = cfg.format == LogFormat::CsvSemicolon;
    let sep = if semi { ";" } else { "," };
    let raw = columns(cfg) - 3;
    writeln!(w, "{}", HEADER[..columns(cfg)].join(sep))?;
    for r in &run.rows {
        write!(
            w,
            "{}{sep}{}{sep}{}",
            tod(r.time_of_day),
            timer_text(r.timer_ms, semi),
            r.millis
        )?;
        for v in &r.raw[..raw] {
            write!(w, "{sep}{v}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// A serial logger's capture of several sensors, one row a sensor's
/// sample: `Millis,Sensor,X,Y,Z`, the accelerometer (`A`) in g, the gyro
/// (`G`) in °/s, and every fourth loop a magnetometer (`M`) in µT: the
/// Earth's field, (20, −40, 30) µT in the world's (y, z, x), turned with
/// the drum.
fn write_tagged(run: &Run, w: &mut dyn std::io::Write) -> std::io::Result<()> {
    let cfg = &run.config;
    let la = crate::ingest::units::accel_lsb_per_g(cfg.sensor.accel_range_g);
    let lg = crate::ingest::units::gyro_lsb_per_dps(cfg.sensor.gyro_range_dps);
    writeln!(w, "Millis,Sensor,X,Y,Z")?;
    for (i, r) in run.rows.iter().enumerate() {
        let a = r.raw.map(f64::from);
        writeln!(
            w,
            "{},A,{:.4},{:.4},{:.4}",
            r.millis,
            a[0] / la,
            a[1] / la,
            a[2] / la
        )?;
        if cfg.gyro {
            writeln!(
                w,
                "{},G,{:.3},{:.3},{:.3}",
                r.millis,
                a[3] / lg,
                a[4] / lg,
                a[5] / lg
            )?;
        }
        if i % 4 == 0 {
            let (s, c) = run.alpha[r.k].sin_cos();
            let (by, bz) = (20.0, -40.0);
            writeln!(
                w,
                "{},M,{:.2},{:.2},30.00",
                r.millis,
                c * by + s * bz,
                -s * by + c * bz
            )?;
        }
    }
    Ok(())
}

fn xlsx_bytes(run: &Run) -> std::result::Result<Vec<u8>, rust_xlsxwriter::XlsxError> {
    use rust_xlsxwriter::{DocProperties, ExcelDateTime, Workbook};
    let mut wb = Workbook::new();
    // A fixed creation time keeps the file byte-for-byte reproducible.
    let created = ExcelDateTime::from_ymd(2024, 1, 1)?;
    wb.set_properties(
        &DocProperties::new()
            .set_creation_datetime(&created)
            .set_author("drumval synth"),
    );
    let ws = wb.add_worksheet().set_name("Simple Data")?;
    let ncol = columns(&run.config);
    for (j, h) in HEADER[..ncol].iter().enumerate() {
        ws.write_string(0, j as u16, *h)?;
    }
    for (i, r) in run.rows.iter().enumerate() {
        let row = (i + 1) as u32;
        ws.write_string(row, 0, tod(r.time_of_day))?;
        ws.write_number(row, 1, r.timer_ms as f64 / 1000.0)?;
        ws.write_number(row, 2, r.millis as f64)?;
        for (j, v) in r.raw[..ncol - 3].iter().enumerate() {
            ws.write_number(row, 3 + j as u16, *v as f64)?;
        }
    }
    let st = wb.add_worksheet().set_name("PLXDAQ_Settings")?;
    st.write_string(0, 0, "Previous Port:")?;
    st.write_number(0, 1, 5.0)?;
    st.write_string(1, 0, "Previous Baud:")?;
    st.write_number(1, 1, 115200.0)?;
    wb.save_to_buffer()
}
