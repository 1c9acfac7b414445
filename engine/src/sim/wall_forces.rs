//! Stage 4 of a step: contacts of free particles with the geometric walls.

use super::*;

impl Simulation {
    pub(super) fn wall_forces(&mut self, dt_hist: f64, bridge: Option<&PreparedBridge>) {
        let np = self.cfg.walls.len();
        if np == 0 {
            return;
        }
        let walls = &self.cfg.walls;
        let laws = &self.cfg.laws;
        let range = laws.bridge.rupture_distance();
        let easo = &self.easo;
        let none = EasoCoefficients::default();
        let p = &mut self.particles;
        let record = self.record;
        let all = std::mem::replace(&mut self.wall_visit_all, false);
        let near = &self.wall_near;
        let blocks: Vec<Vec<ContactRecord>> = p
            .force
            .par_chunks_mut(BLOCK)
            .zip(p.torque.par_chunks_mut(BLOCK))
            .zip(self.wall_spring.par_chunks_mut(BLOCK * np))
            .zip(self.wall_flags.par_chunks_mut(BLOCK * np))
            .enumerate()
            .map(|(b, (((fs, ts), springs), flags))| {
                let mut local = Vec::new();
                // The block's particles, all or the near ones, ascending.
                let (lo, hi) = (b * BLOCK, b * BLOCK + fs.len());
                let visit: Option<&[u32]> = (!all).then(|| {
                    let a = near.partition_point(|&i| (i as usize) < lo);
                    let e = near.partition_point(|&i| (i as usize) < hi);
                    &near[a..e]
                });
                let count = visit.map_or(fs.len(), <[u32]>::len);
                for c in 0..count {
                    let ii = visit.map_or(c, |v| v[c] as usize - lo);
                    let i = lo + ii;
                    if !p.motion[i].is_free() {
                        continue;
                    }
                    let x = p.pos[i];
                    let r = p.radius[i];
                    for (w, wall) in walls.iter().enumerate() {
                        let (h, normal) = wall.distance(x);
                        let delta = r - h;
                        let hw = ii * np + w;
                        if delta <= 0.0 && (flags[hw] & BRIDGE == 0 || -delta > range) {
                            springs[hw] = DVec3::ZERO;
                            flags[hw] &= !BRIDGE;
                            continue;
                        }
                        let n = -normal;
                        let a_i = r - 0.5 * delta;
                        let t = &laws.tangential;
                        let vrel = -p.vel[i] - (t.velocity_lever.arm(r, a_i) * p.spin[i]).cross(n);
                        let g = Geometry {
                            n,
                            delta,
                            vrel,
                            ri: r,
                        };
                        let k = easo.get(i).unwrap_or(&none);
                        let out = interact(
                            laws,
                            bridge,
                            k,
                            &g,
                            &mut springs[hw],
                            &mut flags[hw],
                            dt_hist,
                        );
                        fs[ii] += out.force;
                        ts[ii] += t.wall_torque_lever.arm(r, a_i) * n.cross(out.ft);
                        if record {
                            local.push(ContactRecord {
                                i: i as u32,
                                partner: Partner::Wall(w as u16),
                                normal: n,
                                overlap: delta,
                                point: x + a_i * n,
                                branch: h * n,
                                normal_force: out.f_n,
                                bridge_force: out.f_b,
                                tangential_force: out.ft,
                                force: out.force,
                                bridge: flags[hw] & BRIDGE != 0,
                                sliding: out.sliding,
                            });
                        }
                    }
                }
                local
            })
            .collect();
        if record {
            self.records.extend(blocks.into_iter().flatten());
        }
    }
}

/// Geometry of one interaction, ready for the laws.
pub(super) struct Geometry {
    pub(super) n: DVec3,
    pub(super) delta: f64,
    pub(super) vrel: DVec3,
    /// Radius of the particle, m (the wall counts as flat).
    pub(super) ri: f64,
}

pub(super) struct Outcome {
    pub(super) force: DVec3,
    pub(super) ft: DVec3,
    pub(super) f_n: f64,
    pub(super) f_b: f64,
    pub(super) sliding: bool,
}

/// The laws applied to one particle-wall contact (the pair stage has its
/// own lane-wise kernel of the same laws, `Lanes::process`).
#[inline(always)]
pub(super) fn interact(
    laws: &ContactLaws,
    bridge: Option<&PreparedBridge>,
    k: &EasoCoefficients,
    g: &Geometry,
    spring: &mut DVec3,
    flags: &mut u8,
    dt_hist: f64,
) -> Outcome {
    if g.delta > 0.0 {
        let vn = g.vrel.dot(g.n);
        let f_n = laws.normal.force(g.delta, -vn);
        let (ft, sliding) = if laws.tangential.active() {
            let vt = g.vrel - vn * g.n;
            laws.tangential.force(spring, g.n, vt, f_n, dt_hist)
        } else {
            (DVec3::ZERO, false)
        };
        let f_b = match bridge {
            Some(b) => {
                *flags |= BRIDGE;
                b.force(g.ri, f64::INFINITY, 0.0, k, k)
            }
            None => 0.0,
        };
        Outcome {
            force: (f_b - f_n) * g.n + ft,
            ft,
            f_n,
            f_b,
            sliding,
        }
    } else {
        *spring = DVec3::ZERO;
        let f_b = match bridge {
            Some(b) if *flags & BRIDGE != 0 => {
                if -g.delta > b.rupture_gap(g.ri, f64::INFINITY) {
                    *flags &= !BRIDGE;
                    0.0
                } else {
                    b.force(g.ri, f64::INFINITY, -g.delta, k, k)
                }
            }
            _ => 0.0,
        };
        Outcome {
            force: f_b * g.n,
            ft: DVec3::ZERO,
            f_n: 0.0,
            f_b,
            sliding: false,
        }
    }
}
