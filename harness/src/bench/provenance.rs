//! Where the machine stood during a benchmark: host, kernel, CPU, memory,
//! the measured core clock and the load, for every export.

use serde::Serialize;

/// Where the machine stood: for the provenance of every export.
#[derive(Clone, Debug, Serialize)]
pub struct Provenance {
    /// UTC time of the start, RFC 3339 (from `date -u`).
    pub started_utc: String,
    /// `uname -srm`.
    pub kernel: String,
    /// CPU model (from /proc/cpuinfo).
    pub cpu: String,
    /// Logical cores.
    pub cores: usize,
    /// Memory, bytes (from /proc/meminfo).
    pub memory_bytes: u64,
    /// The clock the cores run at, GHz, measured at the start
    /// ([`core_clock_ghz`]; `None` where it cannot be measured). Under boost
    /// or in a VM it is not the nominal frequency of /proc/cpuinfo.
    pub clock_ghz: Option<f64>,
    /// Load averages (1, 5, 15 min) at the start and at the end.
    pub load_start: [f64; 3],
    /// Load averages at the end.
    pub load_end: [f64; 3],
    /// wetcell version and git commit (when built in a checkout).
    pub wetcell: String,
    /// The version line of each code measured.
    pub codes: Vec<(String, String)>,
    /// The command line.
    pub command: String,
}

fn sh(cmd: &str, args: &[&str]) -> String {
    std::process::Command::new(cmd)
        .args(args)
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default()
}

/// The clock the current core runs at, GHz: a chain of dependent 64-bit
/// register multiplications, `imul r64, r64`, each 3 cycles of latency on
/// every x86-64 core since Intel's Core 2 and AMD's K10 (A. Fog,
/// Instruction tables, "IMUL r64,r64" latency 3), so 10^8 of them (about
/// 0.1 s) give the cycles per second. A chain of `add reg, 1` was used
/// until session 23: an Intel Xeon there retired four of them a cycle
/// (immediate adds folded at rename), and the probe read 10.6 to 13.8 GHz.
/// x86_64 only (`None` elsewhere). `scripts/probes/clock.c` is the same
/// measurement in C.
///
/// The chain runs as 50 windows of about 2 ms and the fastest counts: a
/// window in which the scheduler gave the core to another thread only runs
/// slower, never faster. One window of 0.1 s read half the clock (1.70 GHz
/// against 3.47 GHz by the add chain) while other tests' threads and two
/// campaigns shared the 2 cores (session 27).
pub fn core_clock_ghz() -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        fastest_rate(Chain::Multiply).map(|per_s| 3.0 * per_s / 1e9)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        None
    }
}

/// A dependent instruction chain for [`core_clock_ghz`].
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
enum Chain {
    /// `imul x, y` (3 cycles each).
    Multiply,
    /// `add x, y` of two registers (1 cycle each).
    #[cfg_attr(not(test), allow(dead_code))]
    AddRegisters,
}

/// The fastest rate of `chain`, instructions per second, over 50 windows of
/// 125 000 iterations (500 000 instructions, 1.5 million cycles of `imul`:
/// about 0.5 ms at 3 GHz, shorter than a scheduler's time slice).
#[cfg(target_arch = "x86_64")]
fn fastest_rate(chain: Chain) -> Option<f64> {
    (0..50)
        .map(|_| chain_seconds(chain, 125_000))
        .filter(|&(_, s)| s > 0.0)
        .map(|(n, s)| n as f64 / s)
        .reduce(f64::max)
}

/// Seconds for `n` iterations of four dependent instructions of `chain`:
/// the instructions run and the seconds they took.
#[cfg(target_arch = "x86_64")]
fn chain_seconds(chain: Chain, n: u64) -> (u64, f64) {
    let mut x: u64 = 1;
    let y: u64 = std::hint::black_box(1);
    let t = std::time::Instant::now();
    for _ in 0..n {
        // SAFETY: four register operations; no memory, no stack.
        unsafe {
            match chain {
                Chain::Multiply => std::arch::asm!(
                    "imul {0}, {1}",
                    "imul {0}, {1}",
                    "imul {0}, {1}",
                    "imul {0}, {1}",
                    inout(reg) x,
                    in(reg) y,
                    options(nomem, nostack)
                ),
                Chain::AddRegisters => std::arch::asm!(
                    "add {0}, {1}",
                    "add {0}, {1}",
                    "add {0}, {1}",
                    "add {0}, {1}",
                    inout(reg) x,
                    in(reg) y,
                    options(nomem, nostack)
                ),
            }
        }
    }
    let s = t.elapsed().as_secs_f64();
    std::hint::black_box(x);
    (4 * n, s)
}

#[cfg(all(test, target_arch = "x86_64"))]
mod clock_tests {
    use super::*;

    /// The Xeon of session 23 retired four `add reg, 1` a cycle and the
    /// probe read 10.6 GHz: the multiply chain's clock must agree with one
    /// from a chain of register adds (1 cycle each, which no core folds),
    /// within 40 %. A core that shortened either chain would be off by a
    /// factor of 2 or more; 40 % leaves room for another process taking the
    /// core during one of the two 0.1 s measurements (22 % seen under a
    /// build).
    #[test]
    fn the_clock_probe_is_not_fooled_by_a_core_that_folds_adds() {
        let ghz = core_clock_ghz().unwrap();
        let by_add = fastest_rate(Chain::AddRegisters).unwrap() / 1e9;
        assert!((0.3..10.0).contains(&ghz), "{ghz} GHz");
        assert!(
            (ghz / by_add - 1.0).abs() < 0.4,
            "multiply chain {ghz:.3} GHz, add chain {by_add:.3} GHz"
        );
    }

    /// Session 27: with other tests' threads and two campaigns on the 2
    /// cores, one 0.1 s window of the multiply chain read 1.70 GHz where
    /// the add chain read 3.47 GHz. Here two spinning threads per core
    /// compete with the probe for its whole measurement, and the add chain
    /// runs after they stopped: the fastest of the short windows must still
    /// give the add chain's clock within the same 40 % (the one long window
    /// got about 2/5 of a core here and read 60 % low).
    #[test]
    fn the_clock_probe_is_not_fooled_by_threads_that_share_its_core() {
        use std::sync::atomic::{AtomicBool, Ordering};
        use std::sync::Arc;
        let stop = Arc::new(AtomicBool::new(false));
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let spinners: Vec<_> = (0..2 * cores)
            .map(|_| {
                let stop = Arc::clone(&stop);
                std::thread::spawn(move || {
                    let mut x = 0u64;
                    while !stop.load(Ordering::Relaxed) {
                        x = std::hint::black_box(x.wrapping_add(1));
                    }
                })
            })
            .collect();
        let ghz = core_clock_ghz().unwrap();
        stop.store(true, Ordering::Relaxed);
        for s in spinners {
            s.join().unwrap();
        }
        let by_add = fastest_rate(Chain::AddRegisters).unwrap() / 1e9;
        assert!(
            (ghz / by_add - 1.0).abs() < 0.4,
            "multiply chain {ghz:.3} GHz, add chain {by_add:.3} GHz, {} spinning threads",
            2 * cores
        );
    }
}

/// The load averages (1, 5, 15 min) from /proc/loadavg.
pub fn load_average() -> [f64; 3] {
    let t = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let v: Vec<f64> = t
        .split_whitespace()
        .take(3)
        .filter_map(|x| x.parse().ok())
        .collect();
    [0, 1, 2].map(|k| v.get(k).copied().unwrap_or(f64::NAN))
}

impl Provenance {
    /// The provenance now (codes and load at the end filled in later).
    pub fn now() -> Provenance {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let cpu = cpuinfo
            .lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split(':').nth(1))
            .unwrap_or("unknown")
            .trim()
            .to_string();
        let mem = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
        let memory_bytes = mem
            .lines()
            .find(|l| l.starts_with("MemTotal:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|k| k.parse::<u64>().ok())
            .unwrap_or(0)
            * 1024;
        Provenance {
            started_utc: sh("date", &["-u", "+%Y-%m-%dT%H:%M:%SZ"]),
            kernel: sh("uname", &["-srm"]),
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            memory_bytes,
            clock_ghz: core_clock_ghz(),
            load_start: load_average(),
            load_end: [f64::NAN; 3],
            wetcell: format!("{} ({})", env!("CARGO_PKG_VERSION"), crate::COMMIT),
            codes: vec![],
            command: std::env::args().collect::<Vec<_>>().join(" "),
        }
    }
}
