//! One timed run in a child process, with its peak memory.
//!
//! The parent starts the child, reaps it with `wait4(2)` and takes
//! `ru_maxrss` from the returned resource usage: on Linux the largest
//! resident set (KiB) of the child and of its descendants that were waited
//! for (the external code under a `wetcell bench-run` worker; for `mpirun`
//! the largest single rank, not the sum of the ranks).

use anyhow::{bail, Context, Result};
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::Instant;

/// What a child run gave.
#[derive(Clone, Debug)]
pub struct ChildRun {
    /// Wall time from start to exit, s (start-up and input included).
    pub wall_s: f64,
    /// User CPU time, s.
    pub user_s: f64,
    /// System CPU time, s.
    pub system_s: f64,
    /// Peak resident set of the largest process of the run, bytes.
    pub max_rss_bytes: u64,
    /// Exit code.
    pub exit_code: i32,
    /// Its standard output.
    pub stdout: String,
}

/// Run `cmd` (stdout captured, stderr inherited) and reap it with `wait4`.
pub fn run(mut cmd: Command) -> Result<ChildRun> {
    let t0 = Instant::now();
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .with_context(|| format!("cannot start {cmd:?}"))?;
    let mut stdout = String::new();
    if let Some(mut out) = child.stdout.take() {
        out.read_to_string(&mut stdout)
            .context("reading the child's output")?;
    }
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain data; wait4 fills it for our own child, which
    // is reaped here (std's Child is not waited on afterwards).
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
    let wall_s = t0.elapsed().as_secs_f64();
    if r != pid {
        bail!(
            "wait4 on child {pid} failed: {}",
            std::io::Error::last_os_error()
        );
    }
    let exit_code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        128 + libc::WTERMSIG(status)
    };
    let tv = |t: libc::timeval| t.tv_sec as f64 + 1e-6 * t.tv_usec as f64;
    Ok(ChildRun {
        wall_s,
        user_s: tv(ru.ru_utime),
        system_s: tv(ru.ru_stime),
        max_rss_bytes: (ru.ru_maxrss as u64) * 1024,
        exit_code,
        stdout,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_code_output_and_memory() {
        let mut c = Command::new("sh");
        c.args(["-c", "echo hello; exit 3"]);
        let r = run(c).unwrap();
        assert_eq!(r.exit_code, 3);
        assert_eq!(r.stdout, "hello\n");
        assert!(r.max_rss_bytes > 0);
        assert!(r.wall_s > 0.0);
    }
}
