//! Stage 2 of a step: lost particles, wrapping through the periodic
//! boundaries with the contact history, the neighbour list rebuild and the
//! list of particles near a geometric wall.

use super::*;

impl Simulation {
    pub(super) fn neighbours(&mut self) -> Result<(), EngineError> {
        if let Some((lo, hi)) = self.cfg.bounds {
            let p = &mut self.particles;
            for i in 0..p.len() {
                let x = p.pos[i];
                if p.motion[i].is_free() && (x.cmplt(lo).any() || x.cmpgt(hi).any()) {
                    p.set_motion(i, Motion::Fixed);
                    self.lost += 1;
                }
            }
        }
        // Wrap particles that left the periodic domain, with their spring.
        let b = self.cfg.boundary;
        let np = self.cfg.walls.len();
        let p = &mut self.particles;
        for i in 0..p.len() {
            let k = b.wrap_image(p.pos[i]);
            self.wrap[i] = k as u8;
            if k != 0 {
                let t = self.images[k];
                p.pos[i] = t.apply(p.pos[i]);
                p.vel[i] = t.rotate(p.vel[i]);
                p.spin[i] = t.rotate(p.spin[i]);
                if let Motion::Prescribed { velocity, omega_z } = p.motion[i] {
                    p.motion[i] = Motion::Prescribed {
                        velocity: t.rotate(velocity),
                        omega_z,
                    };
                }
                for s in &mut self.wall_spring[i * np..(i + 1) * np] {
                    *s = t.rotate(*s);
                }
            }
        }
        let extra = self.cfg.laws.bridge.rupture_distance() + self.cfg.skin;
        let input = SearchInput {
            pos: &p.pos,
            radius: &p.radius,
            motion: &p.motion,
            boundary: b,
            images: &self.images,
            extra,
            exclude_non_free_pairs: self.cfg.exclude_non_free_pairs,
        };
        self.grid
            .build(&input, &self.list, &self.wrap, &mut self.spare)?;
        std::mem::swap(&mut self.list, &mut self.spare);
        self.pos_at_build.copy_from_slice(&p.pos);
        self.rebuild_due = false;
        self.list_extra = extra;
        self.timings.rebuilds += 1;
        self.balance_chunks();
        self.find_wall_near();
        Ok(())
    }

    /// The particles that can reach a wall before the next list build (see
    /// `wall_near`), from the positions at the last build; the next wall
    /// stage visits every particle.
    pub(super) fn find_wall_near(&mut self) {
        let walls = &self.cfg.walls;
        let reach = self.cfg.laws.bridge.rupture_distance() + self.cfg.skin;
        let p = &self.particles;
        self.wall_near.clear();
        for (i, x) in self.pos_at_build.iter().enumerate() {
            let r = p.radius[i];
            if walls.iter().any(|w| w.distance(*x).0 < r + reach) {
                self.wall_near.push(i as u32);
            }
        }
        self.wall_visit_all = true;
    }
}
