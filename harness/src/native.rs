//! The native engine behind the external-code trait, so that the harness
//! runs every code alike on the same [`Job`].

use std::io::Write;
use std::path::Path;
use wetcell_adapters::{AdapterError, Code, Job, Outputs, TorqueTable, Trajectory};
use wetcell_engine::{Boundary, Particles, Simulation};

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
        Ok(format!(
            "wetcell native engine {}",
            env!("CARGO_PKG_VERSION")
        ))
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
        let names: Vec<&str> = job.torque_groups.iter().map(|g| g.0.as_str()).collect();
        writeln!(f, "step,{}", names.join(",")).map_err(|e| AdapterError::io(&p, e))?;
        let every = job.every.max(1);
        let mut done = 0;
        while done < job.steps {
            let n = every.min(job.steps - done);
            sim.run(n).map_err(fail)?;
            done += n;
            let parts = &sim.particles;
            let row: Vec<String> = job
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
            t.t.push(v[0] * job.config.dt);
            t.values.push(v[1..].to_vec());
        }
        Ok(Outputs {
            trajectory: None::<Trajectory>,
            torques: (!job.torque_groups.is_empty()).then_some(t),
        })
    }
}
