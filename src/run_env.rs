//! The environment of a run, for provenance: the program version, the command line,
//! the date (UTC), the host name and the worker thread count. Read once per invocation by `stages` into the checkpoint's
//! provenance (docs/CHECKPOINT.md); never used by the simulation itself. Also the
//! memory this machine has free ([`available_memory_bytes`]), against which a stage
//! checks its estimate before allocating ([`check_memory`]).

use std::time::{SystemTime, UNIX_EPOCH};

/// The program version recorded in checkpoints and analyses, with the git commit it
/// was built from (see `build.rs`).
pub const PROGRAM_VERSION: &str = concat!(
    "sparge-pipe ",
    env!("CARGO_PKG_VERSION"),
    " (",
    env!("SPARGE_PIPE_COMMIT"),
    ")"
);

/// The command line of this process, for provenance.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// `time` as UTC ISO 8601 to the second, e.g. `2026-12-15T17:20:11Z`.
pub fn utc_iso8601(time: SystemTime) -> String {
    let secs = time.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rest) = ((secs / 86_400) as i64, secs % 86_400);
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest / 60 % 60,
        rest % 60
    )
}

/// Now, as [`utc_iso8601`].
pub fn utc_now() -> String {
    utc_iso8601(SystemTime::now())
}

/// Gregorian (year, month, day) of a day count since 1970-01-01 (H. Hinnant's
/// `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// This machine's host name (the kernel's, else `/etc/hostname`, else `$HOSTNAME`),
/// or `unknown`.
pub fn host_name() -> String {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .filter_map(|p| std::fs::read_to_string(p).ok())
        .map(|s| s.trim().to_string())
        .chain(std::env::var("HOSTNAME").ok())
        .find(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".to_string())
}

/// Worker threads of the current thread pool (`--threads`; default all cores).
pub fn threads() -> u64 {
    rayon::current_num_threads() as u64
}

/// Environment variable that replaces the machine's free memory in
/// [`available_memory_bytes`] (bytes; tests, or to leave room for other jobs).
pub const MEMORY_LIMIT_ENV: &str = "SPARGE_MEMORY_LIMIT_BYTES";

/// Memory this process may still use, bytes: `SPARGE_MEMORY_LIMIT_BYTES` when set,
/// else the smaller of `MemAvailable` (`/proc/meminfo`) and the cgroup's
/// `memory.max`; `None` where neither can be read (no check is then made).
pub fn available_memory_bytes() -> Option<f64> {
    if let Some(v) = std::env::var_os(MEMORY_LIMIT_ENV) {
        return v.to_str().and_then(|v| v.trim().parse::<f64>().ok());
    }
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok().and_then(|text| {
        text.lines()
            .find_map(|l| l.strip_prefix("MemAvailable:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
            .map(|kib| kib * 1024.0)
    });
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok());
    match (meminfo, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// Bytes as a short human figure (`21.6 GB`).
pub fn human_bytes(bytes: f64) -> String {
    const UNITS: [&str; 7] = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes;
    let mut unit = 0;
    while v >= 1000.0 && unit + 1 < UNITS.len() {
        v /= 1000.0;
        unit += 1;
    }
    if v >= 1000.0 {
        return format!("{bytes:.3e} B");
    }
    format!("{v:.1} {}", UNITS[unit])
}

/// Refuses, before allocating, work whose memory estimate exceeds what this
/// machine has free: the message gives `what`, the estimate, the free memory and
/// `remedy` (what would make it smaller).
pub fn check_memory(what: &str, estimate_bytes: f64, remedy: &str) -> Result<(), String> {
    let Some(available) = available_memory_bytes() else {
        return Ok(());
    };
    if estimate_bytes.is_nan() || estimate_bytes > available {
        return Err(format!(
            "{what} needs about {} of memory, but this machine has {} free; refusing before allocating \
             ({remedy}, or a larger machine)",
            human_bytes(estimate_bytes),
            human_bytes(available)
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn dates_in_utc() {
        let at = |s: u64| utc_iso8601(UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 (a leap day of a century leap year) 12:34:56.
        assert_eq!(at(951_827_696), "2000-02-29T12:34:56Z");
        assert_eq!(at(1_781_544_011), "2026-06-15T17:20:11Z");
        assert_eq!(at(4_107_542_399), "2100-02-28T23:59:59Z");
    }

    #[test]
    fn a_host_name_is_never_empty() {
        assert!(!host_name().is_empty());
    }
}
