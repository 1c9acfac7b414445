//! The native engine behind the external-code trait, so that the harness
//! runs every code alike on the same [`Job`].

use crate::files::snapshot;
use std::io::Write;
use std::path::Path;
use wetcell_adapters::{
    AdapterError, Code, Job, Outputs, SnapContact, SnapParticle, Snapshot, TorqueTable, Trajectory,
};
use wetcell_engine::{Boundary, Particles, Partner, Simulation};

/// The native engine's version line, with the physics version that names
/// its results ([`crate::PHYSICS_VERSION`]): the one every run summary,
/// store key and bench table of native runs records.
pub fn version_line() -> String {
    format!(
        "wetcell native engine {} (physics {})",
        env!("CARGO_PKG_VERSION"),
        crate::PHYSICS_VERSION
    )
}

/// The native engine as a [`Code`].
#[derive(Clone, Debug, Default)]
pub struct Native {
    /// Worker threads (at least 1; results do not depend on it).
    pub threads: usize,
}

const TORQUE: &str = "torque.csv";

impl Code for Native {
    fn name(&self) -> &'static str {
        "native"
    }

    fn version(&self) -> Result<String, AdapterError> {
        Ok(version_line())
    }

    fn write_input(&self, job: &Job, dir: &Path) -> Result<(), AdapterError> {
        let p = dir.join("job.txt");
        let text = format!(
            "wetcell native job `{}`: {} particles, {} steps of {:e} s, output every {} steps\n",
            job.name,
            job.particles.len(),
            job.steps,
            job.config.dt,
            job.every
        );
        std::fs::write(&p, text).map_err(|e| AdapterError::io(&p, e))
    }

    fn run(&self, job: &Job, dir: &Path) -> Result<(), AdapterError> {
        let mut cfg = job.config.clone();
        cfg.threads = self.threads.max(1);
        if cfg.boundary == (Boundary::Sector { n: 1 }) {
            cfg.boundary = Boundary::Open;
        }
        let fail = |e: wetcell_engine::EngineError| AdapterError::Failed {
            code: "native".into(),
            status: "engine error".into(),
            dir: dir.to_path_buf(),
            tail: e.to_string(),
        };
        let mut sim = Simulation::new(cfg, Particles::from_inits(&job.particles)).map_err(fail)?;
        let p = dir.join(TORQUE);
        let mut f = std::io::BufWriter::new(
            std::fs::File::create(&p).map_err(|e| AdapterError::io(&p, e))?,
        );
        let mut names: Vec<&str> = job.torque_groups.iter().map(|g| g.0.as_str()).collect();
        if !job.momentum_group.is_empty() {
            names.push("L_z");
        }
        writeln!(f, "step,{}", names.join(",")).map_err(|e| AdapterError::io(&p, e))?;
        let every = job.every.max(1);
        let snap_every = job.snapshot_every;
        let mut done = 0;
        let mut snaps = 0;
        while done < job.steps {
            let next_out = (done / every + 1) * every;
            let next_snap = done
                .checked_div(snap_every)
                .map_or(u64::MAX, |k| (k + 1) * snap_every);
            let next = next_out.min(next_snap).min(job.steps);
            let is_snap = next == next_snap;
            if is_snap {
                sim.run(next - done - 1).map_err(fail)?;
                sim.set_recording(true);
                sim.step().map_err(fail)?;
            } else {
                sim.run(next - done).map_err(fail)?;
            }
            done = next;
            if is_snap {
                snaps += 1;
                let snap = snapshot_of(&sim, done as f64 * job.config.dt);
                let (pr, cr) = snapshot::rows_of_snapshot(&snap, None);
                snapshot::write(dir, snaps, &pr, &cr)
                    .map_err(|e| AdapterError::io(dir, std::io::Error::other(format!("{e:#}"))))?;
                sim.set_recording(false);
            }
            if !done.is_multiple_of(every) {
                continue;
            }
            let parts = &sim.particles;
            let mut row: Vec<String> = job
                .torque_groups
                .iter()
                .map(|(_, members)| {
                    let t: f64 = members
                        .iter()
                        .map(|&i| parts.pos[i].cross(parts.force[i]).z + parts.torque[i].z)
                        .sum();
                    format!("{t:?}")
                })
                .collect();
            if !job.momentum_group.is_empty() {
                let l: f64 = job
                    .momentum_group
                    .iter()
                    .map(|&i| {
                        let m = parts.mass[i];
                        m * parts.pos[i].cross(parts.vel[i]).z
                            + 0.4 * m * parts.radius[i] * parts.radius[i] * parts.spin[i].z
                    })
                    .sum();
                row.push(format!("{l:?}"));
            }
            writeln!(f, "{done},{}", row.join(",")).map_err(|e| AdapterError::io(&p, e))?;
        }
        f.flush().map_err(|e| AdapterError::io(&p, e))?;
        let log = dir.join("job.txt");
        let mut j = std::fs::OpenOptions::new()
            .append(true)
            .open(&log)
            .map_err(|e| AdapterError::io(&log, e))?;
        writeln!(j, "lost particles (left the box): {}", sim.lost())
            .map_err(|e| AdapterError::io(&log, e))
    }

    fn parse(&self, job: &Job, dir: &Path) -> Result<Outputs, AdapterError> {
        let p = dir.join(TORQUE);
        let text = std::fs::read_to_string(&p).map_err(|e| AdapterError::io(&p, e))?;
        let mut t = TorqueTable {
            groups: job.torque_groups.iter().map(|g| g.0.clone()).collect(),
            ..Default::default()
        };
        for (k, line) in text.lines().enumerate().skip(1) {
            let v: Vec<f64> = line
                .split(',')
                .map(|x| x.parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| AdapterError::Parse {
                    file: p.clone(),
                    line: k + 1,
                    message: format!("`{line}` is not a row of numbers"),
                })?;
            let ng = job.torque_groups.len();
            if v.len() != ng + 1 + usize::from(!job.momentum_group.is_empty()) {
                return Err(AdapterError::Parse {
                    file: p.clone(),
                    line: k + 1,
                    message: format!("{} values, expected the step and {ng} torques", v.len()),
                });
            }
            t.t.push(v[0] * job.config.dt);
            t.values.push(v[1..=ng].to_vec());
            if !job.momentum_group.is_empty() {
                t.angular_momentum.push(v[ng + 1]);
            }
        }
        let mut snapshots = Vec::new();
        if let Some(n) = job.steps.checked_div(job.snapshot_every) {
            for k in 1..=n {
                let read = snapshot::read(dir, k).and_then(|(pr, cr)| {
                    snapshot::to_snapshot(&pr, &cr, job.particles.len(), &format!("snapshot {k}"))
                });
                snapshots.push(read.map_err(|e| AdapterError::Parse {
                    file: dir.to_path_buf(),
                    line: 0,
                    message: format!("{e:#}"),
                })?);
            }
        }
        Ok(Outputs {
            trajectory: None::<Trajectory>,
            torques: (!job.torque_groups.is_empty()).then_some(t),
            snapshots,
        })
    }
}

/// The common snapshot of a simulation whose last step recorded its
/// interactions: every particle, and every particle pair (wall contacts of
/// geometric walls are left out; the external codes have none).
pub fn snapshot_of(sim: &Simulation, t: f64) -> Snapshot {
    let p = &sim.particles;
    let particles = (0..p.len())
        .map(|i| SnapParticle {
            index: i,
            radius: p.radius[i],
            pos: p.pos[i],
            vel: p.vel[i],
            spin: p.spin[i],
        })
        .collect();
    let contacts = sim
        .contact_records()
        .iter()
        .filter_map(|r| match r.partner {
            Partner::Particle { j, .. } => Some(SnapContact {
                i: r.i as usize,
                j: j as usize,
                branch: r.branch,
                force: r.force,
                overlap: r.overlap,
            }),
            Partner::Wall(_) => None,
        })
        .collect();
    Snapshot {
        t,
        particles,
        contacts,
    }
}
