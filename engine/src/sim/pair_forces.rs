//! Stage 3 of a step: every listed pair, in parallel over chunks of rows,
//! into per-pair buffers, then gathered per particle in a fixed order (the
//! result does not depend on the thread count).

use super::*;

/// Scratch buffers of the pair stage, rebuilt every step.
#[derive(Default)]
pub(super) struct PairScratch {
    /// Force on the first particle of each pair, N.
    pub(super) pf: Vec<DVec3>,
    /// Torque on the second particle of each pair (first particle's frame), N m.
    pub(super) ptj: Vec<DVec3>,
    /// Sum of the own row's pair forces per particle, N.
    pub(super) row_f: Vec<DVec3>,
    /// Sum of the own row's pair torques per particle, N m.
    pub(super) row_t: Vec<DVec3>,
    /// Records per chunk of rows.
    pub(super) records: Vec<Vec<ContactRecord>>,
}

pub(super) struct PairCtx<'a> {
    pub(super) pos: &'a [DVec3],
    pub(super) vel: &'a [DVec3],
    pub(super) spin: &'a [DVec3],
    pub(super) radius: &'a [f64],
    pub(super) images: &'a [Transform],
    pub(super) laws: &'a ContactLaws,
    pub(super) bridge: Option<&'a PreparedBridge>,
    /// Easo coefficients per particle (empty for the other laws).
    pub(super) easo: &'a [EasoCoefficients],
    pub(super) dt_hist: f64,
}

/// Pair forces of rows `rows`. `spring`, `flags`, `pf` and `ptj` are the
/// slices of those rows' pairs (`first` is the index of their first pair).
/// Each pair writes the force on its first particle `pf` and the torque on its
/// second particle `ptj` (both in the first particle's frame); the sums over a
/// row go to `row_f`/`row_t` (slices of those rows). Nothing is scattered, so
/// chunks of rows can run on any thread without changing a bit.
#[allow(clippy::too_many_arguments)]
pub(super) fn pair_rows(
    ctx: &PairCtx,
    list_offsets: &[u32],
    list_j: &[u32],
    list_image: &[u8],
    rows: std::ops::Range<usize>,
    spring: &mut [DVec3],
    flags: &mut [u8],
    pf: &mut [DVec3],
    ptj: &mut [DVec3],
    first: usize,
    row_f: &mut [DVec3],
    row_t: &mut [DVec3],
    records: Option<&mut Vec<ContactRecord>>,
) {
    let mut records = records;
    let row0 = rows.start;
    row_f.iter_mut().for_each(|f| *f = DVec3::ZERO);
    row_t.iter_mut().for_each(|t| *t = DVec3::ZERO);
    // Pairs in range are gathered into lanes and processed in short passes
    // over the lanes (independent iterations the processor can overlap);
    // the results are accumulated in pair order, so the sums do not depend
    // on the batching.
    let mut lanes = Lanes::new();
    for i in rows {
        let xi = ctx.pos[i];
        let ri = ctx.radius[i];
        for k in list_offsets[i] as usize..list_offsets[i + 1] as usize {
            let j = list_j[k] as usize;
            let img = list_image[k];
            let kk = k - first;
            let bridged = flags[kk] & BRIDGE != 0;
            let rj = ctx.radius[j];
            let xj = if img == 0 {
                ctx.pos[j]
            } else {
                ctx.images[img as usize].apply(ctx.pos[j])
            };
            let d = xj - xi;
            let dist2 = d.length_squared();
            let rsum = ri + rj;
            if dist2 >= rsum * rsum && !bridged {
                spring[kk] = DVec3::ZERO;
                pf[kk] = DVec3::ZERO;
                ptj[kk] = DVec3::ZERO;
                continue;
            }
            let l = lanes.n;
            lanes.k[l] = kk as u32;
            lanes.i[l] = i as u32;
            lanes.j[l] = j as u32;
            lanes.img[l] = img;
            lanes.d[l] = d;
            lanes.dist2[l] = dist2;
            lanes.ri[l] = ri;
            lanes.rj[l] = rj;
            lanes.n += 1;
            if lanes.n == LANES {
                lanes.process(
                    ctx,
                    spring,
                    flags,
                    pf,
                    ptj,
                    row0,
                    row_f,
                    row_t,
                    records.as_deref_mut(),
                );
            }
        }
    }
    lanes.process(ctx, spring, flags, pf, ptj, row0, row_f, row_t, records);
}

/// Pairs per batch of the pair stage.
const LANES: usize = 64;

/// A batch of interacting pairs, one array per quantity.
pub(super) struct Lanes {
    pub(super) n: usize,
    pub(super) k: [u32; LANES],
    pub(super) i: [u32; LANES],
    pub(super) j: [u32; LANES],
    pub(super) img: [u8; LANES],
    pub(super) d: [DVec3; LANES],
    dist2: [f64; LANES],
    /// Centre distance, m, then its reciprocal, 1/m (whole batch at once).
    pub(super) dist: [f64; LANES],
    pub(super) inv: [f64; LANES],
    pub(super) ri: [f64; LANES],
    pub(super) rj: [f64; LANES],
    pub(super) nrm: [DVec3; LANES],
    pub(super) delta: [f64; LANES],
    pub(super) a_i: [f64; LANES],
    pub(super) a_j: [f64; LANES],
    pub(super) vrel: [DVec3; LANES],
    pub(super) f_n: [f64; LANES],
    /// Tangential velocity, m/s, and the force before the Coulomb limit, N.
    pub(super) vt: [DVec3; LANES],
    pub(super) tf: [DVec3; LANES],
    /// `|f|^2` and `fmax` of the trial, then `fmax / |f|` (whole batch at once).
    f2: [f64; LANES],
    pub(super) fmax: [f64; LANES],
    pub(super) scale: [f64; LANES],
    pub(super) ft: [DVec3; LANES],
    pub(super) f_b: [f64; LANES],
    pub(super) sliding: [bool; LANES],
}

impl Lanes {
    fn new() -> Lanes {
        Lanes {
            n: 0,
            k: [0; LANES],
            i: [0; LANES],
            j: [0; LANES],
            img: [0; LANES],
            d: [DVec3::ZERO; LANES],
            dist2: [0.0; LANES],
            dist: [0.0; LANES],
            inv: [0.0; LANES],
            ri: [0.0; LANES],
            rj: [0.0; LANES],
            nrm: [DVec3::ZERO; LANES],
            delta: [0.0; LANES],
            a_i: [0.0; LANES],
            a_j: [0.0; LANES],
            vrel: [DVec3::ZERO; LANES],
            f_n: [0.0; LANES],
            vt: [DVec3::ZERO; LANES],
            tf: [DVec3::ZERO; LANES],
            f2: [0.0; LANES],
            fmax: [0.0; LANES],
            scale: [0.0; LANES],
            ft: [DVec3::ZERO; LANES],
            f_b: [0.0; LANES],
            sliding: [false; LANES],
        }
    }

    /// The laws on every lane, then the results in pair order; empties the batch.
    ///
    /// The square roots and divisions run over the whole batch in their own
    /// passes (lanes past `n` hold stale values whose results are unused), so
    /// that the compiler issues them two at a time; every lane computes the
    /// same operations in the same order as the laws' scalar functions.
    #[allow(clippy::too_many_arguments)]
    fn process(
        &mut self,
        ctx: &PairCtx,
        spring: &mut [DVec3],
        flags: &mut [u8],
        pf: &mut [DVec3],
        ptj: &mut [DVec3],
        row0: usize,
        row_f: &mut [DVec3],
        row_t: &mut [DVec3],
        mut records: Option<&mut Vec<ContactRecord>>,
    ) {
        let m = self.n;
        // Geometry.
        for l in 0..LANES {
            self.dist[l] = self.dist2[l].sqrt();
        }
        for l in 0..LANES {
            self.inv[l] = 1.0 / self.dist[l];
        }
        for l in 0..m {
            let dist = self.dist[l];
            self.nrm[l] = self.d[l] * self.inv[l];
            let delta = (self.ri[l] + self.rj[l]) - dist;
            self.delta[l] = delta;
            self.a_i[l] = self.ri[l] - 0.5 * delta;
            self.a_j[l] = self.rj[l] - 0.5 * delta;
        }
        // Relative velocity at the contact point (contacts only).
        for l in 0..m {
            self.vrel[l] = if self.delta[l] > 0.0 {
                let (i, j) = (self.i[l] as usize, self.j[l] as usize);
                let (vj, wj) = if self.img[l] == 0 {
                    (ctx.vel[j], ctx.spin[j])
                } else {
                    let t = &ctx.images[self.img[l] as usize];
                    (t.rotate(ctx.vel[j]), t.rotate(ctx.spin[j]))
                };
                let lever = ctx.laws.tangential.velocity_lever;
                let (li, lj) = (
                    lever.arm(self.ri[l], self.a_i[l]),
                    lever.arm(self.rj[l], self.a_j[l]),
                );
                vj - ctx.vel[i] - (li * ctx.spin[i] + lj * wj).cross(self.nrm[l])
            } else {
                DVec3::ZERO
            };
        }
        // Normal spring-dashpot.
        let laws = ctx.laws;
        for l in 0..m {
            let vn = self.vrel[l].dot(self.nrm[l]);
            self.f_n[l] = laws.normal.force(self.delta[l], -vn);
        }
        // Tangential spring with Coulomb limit (contacts), reset otherwise:
        // the trial force, the scales of the whole batch, then the limit.
        let tang = laws.tangential.active();
        if tang {
            for l in 0..m {
                let kk = self.k[l] as usize;
                if self.delta[l] > 0.0 {
                    let n = self.nrm[l];
                    let vt = self.vrel[l] - self.vrel[l].dot(n) * n;
                    self.vt[l] = vt;
                    let t = laws
                        .tangential
                        .trial(&mut spring[kk], n, vt, self.f_n[l], ctx.dt_hist);
                    self.tf[l] = t.f;
                    self.f2[l] = t.f2;
                    self.fmax[l] = t.fmax;
                } else {
                    spring[kk] = DVec3::ZERO;
                    self.f2[l] = 0.0;
                    self.fmax[l] = 0.0;
                }
            }
            for l in 0..LANES {
                self.scale[l] = self.fmax[l] / self.f2[l].sqrt();
            }
            for l in 0..m {
                if self.delta[l] > 0.0 {
                    let kk = self.k[l] as usize;
                    let trial = TangentialTrial {
                        f: self.tf[l],
                        f2: self.f2[l],
                        fmax: self.fmax[l],
                    };
                    let (ft, sl) =
                        laws.tangential
                            .finish(&trial, self.scale[l], &mut spring[kk], self.vt[l]);
                    self.ft[l] = ft;
                    self.sliding[l] = sl;
                } else {
                    self.ft[l] = DVec3::ZERO;
                    self.sliding[l] = false;
                }
            }
        } else {
            for l in 0..m {
                if self.delta[l] <= 0.0 {
                    spring[self.k[l] as usize] = DVec3::ZERO;
                }
                self.ft[l] = DVec3::ZERO;
                self.sliding[l] = false;
            }
        }
        // Liquid bridge.
        match ctx.bridge {
            Some(b) => {
                let none = EasoCoefficients::default();
                for l in 0..m {
                    let kk = self.k[l] as usize;
                    let (ki, kj) = if ctx.easo.is_empty() {
                        (&none, &none)
                    } else {
                        (&ctx.easo[self.i[l] as usize], &ctx.easo[self.j[l] as usize])
                    };
                    self.f_b[l] = if self.delta[l] > 0.0 {
                        flags[kk] |= BRIDGE;
                        b.force(self.ri[l], self.rj[l], 0.0, ki, kj)
                    } else if flags[kk] & BRIDGE != 0 {
                        if -self.delta[l] > b.rupture_gap(self.ri[l], self.rj[l]) {
                            flags[kk] &= !BRIDGE;
                            0.0
                        } else {
                            b.force(self.ri[l], self.rj[l], -self.delta[l], ki, kj)
                        }
                    } else {
                        0.0
                    };
                }
            }
            None => self.f_b[..m].iter_mut().for_each(|f| *f = 0.0),
        }
        // Results, in pair order.
        for l in 0..m {
            let (kk, i) = (self.k[l] as usize, self.i[l] as usize);
            let n = self.nrm[l];
            let force = if self.delta[l] > 0.0 {
                (self.f_b[l] - self.f_n[l]) * n + self.ft[l]
            } else {
                self.f_b[l] * n
            };
            let nft = n.cross(self.ft[l]);
            row_f[i - row0] += force;
            row_t[i - row0] += self.a_i[l] * nft;
            pf[kk] = force;
            ptj[kk] = self.a_j[l] * nft;
            if let Some(rec) = records.as_deref_mut() {
                rec.push(ContactRecord {
                    i: i as u32,
                    partner: Partner::Particle {
                        j: self.j[l],
                        image: self.img[l],
                    },
                    normal: n,
                    overlap: self.delta[l],
                    point: ctx.pos[i] + self.a_i[l] * n,
                    branch: self.d[l],
                    normal_force: self.f_n[l],
                    bridge_force: self.f_b[l],
                    tangential_force: self.ft[l],
                    force,
                    bridge: flags[kk] & BRIDGE != 0,
                    sliding: self.sliding[l],
                });
            }
        }
        self.n = 0;
    }
}

impl Simulation {
    pub(super) fn forces(&mut self, dt_hist: f64) {
        let t0 = Instant::now();
        let bridge_law = self.bridge;
        let bridge = bridge_law.wet().then_some(&bridge_law);
        let record = self.record;
        self.records.clear();
        let p = &mut self.particles;
        let n = p.len();
        let ctx = PairCtx {
            pos: &p.pos,
            vel: &p.vel,
            spin: &p.spin,
            radius: &p.radius,
            images: &self.images,
            laws: &self.cfg.laws,
            bridge,
            easo: &self.easo,
            dt_hist,
        };
        let list = &mut self.list;
        let sc = &mut self.scratch;
        let npairs = list.len();
        sc.pf.resize(npairs, DVec3::ZERO);
        sc.ptj.resize(npairs, DVec3::ZERO);
        sc.row_f.resize(n, DVec3::ZERO);
        sc.row_t.resize(n, DVec3::ZERO);
        let nchunks = self.row_splits.len() - 1;
        sc.records.resize_with(nchunks, Vec::new);
        // Split the per-pair and per-row arrays at the chunk boundaries.
        let mut jobs = Vec::with_capacity(nchunks);
        {
            let mut spring: &mut [DVec3] = &mut list.spring;
            let mut flags: &mut [u8] = &mut list.flags;
            let mut pf: &mut [DVec3] = &mut sc.pf;
            let mut ptj: &mut [DVec3] = &mut sc.ptj;
            let mut row_f: &mut [DVec3] = &mut sc.row_f;
            let mut row_t: &mut [DVec3] = &mut sc.row_t;
            let mut recs: &mut [Vec<ContactRecord>] = &mut sc.records;
            let mut consumed = 0usize;
            for c in 0..nchunks {
                let rows = self.row_splits[c]..self.row_splits[c + 1];
                let len = list.offsets[rows.end] as usize - consumed;
                let nrows = rows.len();
                let (a, b) = std::mem::take(&mut spring).split_at_mut(len);
                spring = b;
                let (fa, fb) = std::mem::take(&mut flags).split_at_mut(len);
                flags = fb;
                let (pa, pb) = std::mem::take(&mut pf).split_at_mut(len);
                pf = pb;
                let (ta, tb) = std::mem::take(&mut ptj).split_at_mut(len);
                ptj = tb;
                let (ra, rb) = std::mem::take(&mut row_f).split_at_mut(nrows);
                row_f = rb;
                let (qa, qb) = std::mem::take(&mut row_t).split_at_mut(nrows);
                row_t = qb;
                let (ca, cb) = std::mem::take(&mut recs).split_at_mut(1);
                recs = cb;
                jobs.push((rows, a, fa, pa, ta, consumed, ra, qa, &mut ca[0]));
                consumed += len;
            }
        }
        let offsets = &list.offsets;
        let lj = &list.j;
        let limg = &list.image;
        jobs.into_par_iter()
            .for_each(|(rows, s, f, pf, ptj, first, rf, rt, rec)| {
                rec.clear();
                pair_rows(
                    &ctx,
                    offsets,
                    lj,
                    limg,
                    rows,
                    s,
                    f,
                    pf,
                    ptj,
                    first,
                    rf,
                    rt,
                    record.then_some(rec),
                );
            });
        // Gather: own row first, then the pairs in which the particle is second,
        // in pair order (a fixed order, whatever the thread count).
        let (tro, trp) = (&list.t_offsets, &list.t_pairs);
        let images = &self.images;
        let sc = &self.scratch;
        p.force
            .par_chunks_mut(BLOCK)
            .zip(p.torque.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, (fs, ts))| {
                for k in 0..fs.len() {
                    let i = b * BLOCK + k;
                    let mut f = sc.row_f[i];
                    let mut t = sc.row_t[i];
                    for &q in &trp[tro[i] as usize..tro[i + 1] as usize] {
                        let q = q as usize;
                        let img = limg[q];
                        if img == 0 {
                            f -= sc.pf[q];
                            t += sc.ptj[q];
                        } else {
                            let tr = &images[img as usize];
                            f -= tr.rotate_back(sc.pf[q]);
                            t += tr.rotate_back(sc.ptj[q]);
                        }
                    }
                    fs[k] = f;
                    ts[k] = t;
                }
            });
        if record {
            for r in &self.scratch.records {
                self.records.extend_from_slice(r);
            }
        }
        let t1 = Instant::now();
        self.timings.pair_forces += t1 - t0;
        self.wall_forces(dt_hist, bridge);
        self.timings.wall_forces += t1.elapsed();
    }
}
