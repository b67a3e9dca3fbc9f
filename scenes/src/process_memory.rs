//! This process's memory as the kernel counts it, for the soak and the stress table.

/// A memory figure of this process (MiB) from `/proc/self/status` (Linux): `VmRSS:` the
/// resident set now, `VmHWM:` its peak. `None` where the file or the field is missing.
pub fn memory_mib(field: &str) -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(field))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_resident_set_is_within_the_peak() {
        let now = super::memory_mib("VmRSS:").unwrap();
        let peak = super::memory_mib("VmHWM:").unwrap();
        assert!(now > 1.0 && now <= peak, "{now} MiB of {peak} MiB");
        assert_eq!(super::memory_mib("NoSuchField:"), None);
    }
}
