//! Facts about this machine and its processes: the host name and whether a
//! process is alive (the run store's locks and running states name both).

/// This machine's short host name (gethostname(2), up to the first dot).
pub fn hostname() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is writable for its whole length, and the length
    // passed is one less, so the result stays NUL-terminated.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len() - 1) };
    let name = std::ffi::CStr::from_bytes_until_nul(&buf)
        .ok()
        .and_then(|c| c.to_str().ok())
        .filter(|_| rc == 0)
        .and_then(|s| s.split('.').next())
        .unwrap_or("");
    if name.is_empty() {
        "unknown-host".into()
    } else {
        name.to_string()
    }
}

/// Whether process `pid` exists on this host: kill(2) with signal 0
/// succeeds, or fails only for want of permission; a zombie (ended, not yet
/// reaped) counts as gone.
pub fn pid_alive(pid: u32) -> bool {
    let Ok(p) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: signal 0 sends nothing; it only checks that the process exists.
    let exists = unsafe { libc::kill(p, 0) } == 0
        || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM);
    let zombie = std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
        // Field 3, after the parenthesised command name, is the state.
        matches!(
            s.rsplit(')')
                .next()
                .and_then(|r| r.split_whitespace().next()),
            Some("Z" | "X")
        )
    });
    exists && !zombie
}

#[cfg(test)]
mod tests {
    use super::*;

    /// This process is alive; a child that has ended and been reaped is
    /// not; the host name is the kernel's, up to its first dot.
    #[test]
    fn pid_alive_and_hostname_come_from_the_system() {
        assert!(pid_alive(std::process::id()));
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        assert!(!pid_alive(pid));
        assert!(!pid_alive(u32::MAX));
        let kernel = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap();
        assert_eq!(hostname(), kernel.trim().split('.').next().unwrap());
    }
}
