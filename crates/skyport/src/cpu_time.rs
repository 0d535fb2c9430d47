//! The process's CPU time, the fairer cost measure than wall time on a shared machine.

use std::time::Duration;

/// User plus system CPU time of this process so far (`getrusage`, POSIX); `None` elsewhere.
#[cfg(unix)]
pub fn process_cpu_time() -> Option<Duration> {
    // SAFETY: getrusage only writes the struct it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } != 0 {
        return None;
    }
    let tv = |t: libc::timeval| Duration::from_secs(t.tv_sec as u64) + Duration::from_micros(t.tv_usec as u64);
    Some(tv(usage.ru_utime) + tv(usage.ru_stime))
}

/// CPU time of this process since [`process_cpu_time`] returned `start` (`None` where
/// either reading is unknown).
pub fn cpu_time_since(start: Option<Duration>) -> Option<Duration> {
    start.zip(process_cpu_time()).map(|(a, b)| b.saturating_sub(a))
}

/// User plus system CPU time of this process so far; unknown on this platform.
#[cfg(not(unix))]
pub fn process_cpu_time() -> Option<Duration> {
    None
}
