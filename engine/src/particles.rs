//! Sphere storage, one array per field (structure of arrays).

use glam::DVec3;

/// How a particle moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// Integrated from its forces (Newton's equations).
    Free,
    /// Never moves. Forces on it are still recorded.
    Fixed,
    /// Prescribed rigid motion: `v = velocity + omega_z e_z x r`, spin
    /// `omega_z e_z`; positions advance exactly by the rotation `omega_z dt`
    /// about the z axis followed by the translation `velocity dt`. Forces on it
    /// are still recorded.
    Prescribed {
        /// Constant translation velocity, m/s.
        velocity: DVec3,
        /// Angular velocity about the z axis through the origin, rad/s.
        omega_z: f64,
    },
}

impl Motion {
    /// Whether the particle is integrated from its forces.
    #[inline(always)]
    pub fn is_free(&self) -> bool {
        matches!(self, Motion::Free)
    }
}

/// The description of one particle, used to fill [`Particles`].
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleInit {
    /// Stable id, kept through the run and in every output.
    pub id: u64,
    /// Radius, m.
    pub radius: f64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Position, m.
    pub position: DVec3,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Angular velocity, rad/s.
    pub spin: DVec3,
    /// Motion.
    pub motion: Motion,
}

/// All particles, one array per field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Stable ids.
    pub id: Vec<u64>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Densities, kg/m^3.
    pub density: Vec<f64>,
    /// Masses, kg.
    pub mass: Vec<f64>,
    /// 1 / mass for free particles, 0 otherwise, 1/kg.
    pub inv_mass: Vec<f64>,
    /// 1 / moment of inertia (solid sphere, 2/5 m r^2) for free particles,
    /// 0 otherwise, 1/(kg m^2).
    pub inv_inertia: Vec<f64>,
    /// Positions, m.
    pub pos: Vec<DVec3>,
    /// Velocities, m/s.
    pub vel: Vec<DVec3>,
    /// Angular velocities, rad/s.
    pub spin: Vec<DVec3>,
    /// Total force of the last force evaluation, N.
    pub force: Vec<DVec3>,
    /// Total torque about the centre of the last force evaluation, N m.
    pub torque: Vec<DVec3>,
    /// Motion of each particle.
    pub motion: Vec<Motion>,
}

impl Particles {
    /// Build from descriptions.
    pub fn from_inits(inits: &[ParticleInit]) -> Particles {
        let mut p = Particles::default();
        for init in inits {
            p.push(init);
        }
        p
    }

    /// Append one particle.
    pub fn push(&mut self, init: &ParticleInit) {
        let m = init.density * 4.0 / 3.0 * std::f64::consts::PI * init.radius.powi(3);
        let free = init.motion.is_free();
        self.id.push(init.id);
        self.radius.push(init.radius);
        self.density.push(init.density);
        self.mass.push(m);
        self.inv_mass.push(if free { 1.0 / m } else { 0.0 });
        self.inv_inertia.push(if free {
            1.0 / (0.4 * m * init.radius * init.radius)
        } else {
            0.0
        });
        self.pos.push(init.position);
        let (v, w) = match init.motion {
            Motion::Free => (init.velocity, init.spin),
            Motion::Fixed => (DVec3::ZERO, DVec3::ZERO),
            Motion::Prescribed { velocity, omega_z } => (
                velocity + omega_z * DVec3::Z.cross(init.position),
                DVec3::new(0.0, 0.0, omega_z),
            ),
        };
        self.vel.push(v);
        self.spin.push(w);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.motion.push(init.motion);
    }

    /// The description of particle `i` (its current state).
    pub fn init(&self, i: usize) -> ParticleInit {
        ParticleInit {
            id: self.id[i],
            radius: self.radius[i],
            density: self.density[i],
            position: self.pos[i],
            velocity: match self.motion[i] {
                Motion::Prescribed { velocity, .. } => velocity,
                _ => self.vel[i],
            },
            spin: self.spin[i],
            motion: self.motion[i],
        }
    }

    /// Change the motion of particle `i`; velocity and spin follow a fixed or
    /// prescribed motion at once. Only non-free particles may change to or
    /// from free if their inverse mass is set accordingly, which this does.
    pub fn set_motion(&mut self, i: usize, motion: Motion) {
        let m = self.mass[i];
        let free = motion.is_free();
        self.inv_mass[i] = if free { 1.0 / m } else { 0.0 };
        self.inv_inertia[i] = if free {
            1.0 / (0.4 * m * self.radius[i] * self.radius[i])
        } else {
            0.0
        };
        match motion {
            Motion::Free => {}
            Motion::Fixed => {
                self.vel[i] = DVec3::ZERO;
                self.spin[i] = DVec3::ZERO;
            }
            Motion::Prescribed { velocity, omega_z } => {
                self.vel[i] = velocity + omega_z * DVec3::Z.cross(self.pos[i]);
                self.spin[i] = DVec3::new(0.0, 0.0, omega_z);
            }
        }
        self.motion[i] = motion;
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Translational plus rotational kinetic energy of the free particles, J.
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for i in 0..self.len() {
            if self.motion[i].is_free() {
                let m = self.mass[i];
                let inertia = 0.4 * m * self.radius[i] * self.radius[i];
                e += 0.5 * m * self.vel[i].length_squared()
                    + 0.5 * inertia * self.spin[i].length_squared();
            }
        }
        e
    }
}
