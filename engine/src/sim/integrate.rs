//! Stages 1 and 5 of a step: the two half kicks of velocity Verlet and the
//! drift, prescribed motions, the chunks of the parallel per-particle loops.

use super::*;

impl Simulation {
    pub(super) fn integrate_first(&mut self) {
        let dt = self.cfg.dt;
        let h = 0.5 * dt;
        let g = self.cfg.gravity;
        let p = &mut self.particles;
        let half_skin2 = (0.5 * self.cfg.skin).powi(2);
        let far = p
            .pos
            .par_chunks_mut(BLOCK)
            .zip(p.vel.par_chunks_mut(BLOCK))
            .zip(p.spin.par_chunks_mut(BLOCK))
            .zip(p.motion.par_chunks(BLOCK))
            .enumerate()
            .map(|(b, (((xs, vs), ws), ms))| {
                let mut far = false;
                // The rotation of the last prescribed angular velocity seen
                // (the walls share one: one sine and cosine per block).
                let mut rot = (f64::NAN, Transform::rotation(0.0));
                for k in 0..xs.len() {
                    let i = b * BLOCK + k;
                    let (x, v, w) = (&mut xs[k], &mut vs[k], &mut ws[k]);
                    match ms[k] {
                        Motion::Free => {
                            *v += h * (p.force[i] * p.inv_mass[i] + g);
                            *w += h * p.torque[i] * p.inv_inertia[i];
                            *x += dt * *v;
                        }
                        Motion::Fixed => {}
                        Motion::Prescribed { velocity, omega_z } => {
                            if omega_z != 0.0 {
                                if rot.0 != omega_z {
                                    rot = (omega_z, Transform::rotation(omega_z * dt));
                                }
                                *x = rot.1.rotate(*x);
                            }
                            *x += velocity * dt;
                            *v = velocity + omega_z * DVec3::Z.cross(*x);
                            *w = DVec3::new(0.0, 0.0, omega_z);
                        }
                    }
                    far |= (*x - self.pos_at_build[i]).length_squared() > half_skin2;
                }
                far
            })
            .reduce(|| false, |a, b| a || b);
        self.rebuild_due |= far;
    }

    /// Balance the chunks of rows by pair count (4 per thread; the split
    /// does not change any result, only the load balance).
    pub(super) fn balance_chunks(&mut self) {
        let t = 4 * self.cfg.threads;
        let n = self.particles.len();
        let total = self.list.len().max(1);
        self.row_splits.clear();
        self.row_splits.push(0);
        let mut row = 0;
        for c in 1..t {
            let target = (total * c / t) as u32;
            while row < n && self.list.offsets[row] < target {
                row += 1;
            }
            self.row_splits.push(row);
        }
        self.row_splits.push(n);
    }

    pub(super) fn integrate_second(&mut self) -> Result<(), EngineError> {
        let h = 0.5 * self.cfg.dt;
        let g = self.cfg.gravity;
        let vmax2 = self.cfg.max_speed.powi(2);
        let p = &mut self.particles;
        p.vel
            .par_chunks_mut(BLOCK)
            .zip(p.spin.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, (vs, ws))| {
                for k in 0..vs.len() {
                    let i = b * BLOCK + k;
                    if p.motion[i].is_free() {
                        vs[k] += h * (p.force[i] * p.inv_mass[i] + g);
                        ws[k] += h * p.torque[i] * p.inv_inertia[i];
                    }
                }
            });
        let bad: Vec<usize> = p
            .vel
            .par_chunks(BLOCK)
            .enumerate()
            .flat_map_iter(|(b, vs)| {
                let mut local = Vec::new();
                for (k, v) in vs.iter().enumerate() {
                    let i = b * BLOCK + k;
                    let v2 = v.length_squared();
                    if !(v2 <= vmax2 && p.pos[i].is_finite() && p.spin[i].is_finite()) {
                        local.push(i);
                    }
                }
                local
            })
            .collect();
        if bad.is_empty() {
            return Ok(());
        }
        let nonfinite = bad
            .iter()
            .any(|&i| !(p.pos[i].is_finite() && p.vel[i].is_finite() && p.spin[i].is_finite()));
        Err(EngineError::Unstable {
            step: self.step,
            time: self.time,
            reason: if nonfinite {
                format!(
                    "{} particle(s) with non-finite position, velocity or spin",
                    bad.len()
                )
            } else {
                format!(
                    "{} particle(s) faster than the limit {} m/s",
                    bad.len(),
                    self.cfg.max_speed
                )
            },
            ids: bad.iter().take(16).map(|&i| p.id[i]).collect(),
        })
    }
}
