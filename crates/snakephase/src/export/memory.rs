//! Memory estimates checked before work: a run whose arrays would not fit
//! in the memory available now is refused with a clear message instead of
//! being killed by the kernel half way.

use thiserror::Error;

/// A run that needs more memory than is available.
#[derive(Debug, Error)]
#[error("{what} needs about {} MiB, but only {} MiB of memory is available", .needed >> 20, .available >> 20)]
pub struct MemoryError {
    /// What was estimated (e.g. `a 32768 x 32768 field`).
    pub what: String,
    /// Bytes needed.
    pub needed: u64,
    /// Bytes available (`MemAvailable` of `/proc/meminfo`).
    pub available: u64,
}

/// The memory available for new allocations, bytes: `MemAvailable` of
/// `/proc/meminfo`; `None` where that cannot be read (not Linux).
#[must_use]
pub(crate) fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse_mem_available(&text)
}

fn parse_mem_available(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut words = line.split_whitespace().skip(1);
    let n: u64 = words.next()?.parse().ok()?;
    let unit = match words.next() {
        Some("kB") | None => 1024,
        Some(_) => return None,
    };
    n.checked_mul(unit)
}

/// `Ok` when `needed` bytes (an estimate of what `what` allocates) fit in
/// the memory available now. Where the available memory is unknown, only
/// estimates over the address space an allocation can have (2^47 bytes)
/// are refused.
///
/// # Errors
/// [`MemoryError`] with both sizes.
pub fn check_memory(what: &str, needed: u64) -> Result<(), MemoryError> {
    let available = available_memory_bytes().unwrap_or(1 << 47);
    if needed <= available {
        Ok(())
    } else {
        Err(MemoryError {
            what: what.to_string(),
            needed,
            available,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_mem_available() {
        let text = "MemTotal:  16 kB\nMemFree: 1 kB\nMemAvailable:   2048 kB\n";
        assert_eq!(parse_mem_available(text), Some(2048 * 1024));
        assert_eq!(parse_mem_available("MemTotal: 1 kB\n"), None);
        assert!(check_memory("a huge array", u64::MAX).is_err());
        assert!(check_memory("a small array", 1).is_ok());
        let msg = check_memory("a huge array", u64::MAX)
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("a huge array needs about"), "{msg}");
    }
}
