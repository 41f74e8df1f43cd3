//! Peak memory of ingest on a 10^6-row PLX-DAQ-style log (issue: limits):
//! under 3x the file's size. Alone in its own test binary, so that the
//! process's high-water mark (VmHWM, Linux) is ingest's own.

use std::io::Write;

/// The binary's allocator, so that the peak is the binary's (huge pages
/// where the system offers them).
#[global_allocator]
static ALLOC: drumval::alloc::LargePages = drumval::alloc::LargePages;

fn vm_hwm_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
fn a_million_row_log_loads_in_under_three_times_its_size() {
    assert!(
        vm_hwm_bytes().is_some(),
        "no VmHWM in /proc/self/status: this test measures peak memory on Linux"
    );
    let dir = std::env::temp_dir().join(format!("drumval-mem-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("million.csv");
    {
        // Written a line at a time, so the writer adds nothing to the peak.
        let mut w = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        writeln!(w, "Time,Timer,millis,AcX,AcY,AcZ,GyX,GyY,GyZ").unwrap();
        let mut s: u64 = 1;
        for i in 0..1_000_000u64 {
            let ms = i * 5;
            let mut r = || {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 33) % 4001) as i64 - 2000
            };
            writeln!(
                w,
                "12:{:02}:{:02},{:.3},{},{},{},{},{},{},{}",
                (ms / 60_000) % 60,
                (ms / 1000) % 60,
                ms as f64 / 1000.0,
                ms,
                r(),
                r(),
                16384 + r(),
                r() / 7,
                r() / 7,
                r() / 7
            )
            .unwrap();
        }
    }
    let size = std::fs::metadata(&path).unwrap().len();
    let rec = drumval::ingest::load(&path, &Default::default()).unwrap();
    let peak = vm_hwm_bytes().unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(rec.provenance.rows_read, 1_000_000);
    assert_eq!(rec.len(), 1_000_000);
    let ratio = peak as f64 / size as f64;
    println!(
        "peak RSS {:.1} MB for a {:.1} MB log: {ratio:.2}x its size",
        peak as f64 / 1e6,
        size as f64 / 1e6
    );
    assert!(ratio < 3.0, "peak RSS {ratio:.2}x the file's size");
}
