//! Neighbour search: a cell grid with a Verlet skin, written into a flat half
//! list (row offsets plus column indices) that also carries the persistent
//! contact history of every pair (tangential spring, bridge state).
//!
//! Row `i` holds the neighbours `j > i` in increasing order; each entry names
//! the image transform that brings `j` next to `i` (see [`crate::domain`]).

use crate::domain::{Boundary, Transform};
use crate::particles::Motion;
use glam::DVec3;

/// Bit of [`NeighbourList::flags`]: a liquid bridge is formed.
pub const BRIDGE: u8 = 1;

/// Flat half neighbour list with per-pair history.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NeighbourList {
    /// Row offsets, one more than particles: row `i` is `offsets[i]..offsets[i+1]`.
    pub offsets: Vec<u32>,
    /// Second particle of each pair.
    pub j: Vec<u32>,
    /// Image transform index of the second particle of each pair.
    pub image: Vec<u8>,
    /// Tangential spring of each pair, m, in the frame of the first particle.
    pub spring: Vec<DVec3>,
    /// State bits of each pair ([`BRIDGE`]).
    pub flags: Vec<u8>,
    /// Transposed list: offsets per particle into `t_pairs`.
    pub t_offsets: Vec<u32>,
    /// Transposed list: the pairs in which each particle is second, in
    /// increasing pair index.
    pub t_pairs: Vec<u32>,
}

impl NeighbourList {
    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.j.len()
    }

    /// Whether there are no pairs.
    pub fn is_empty(&self) -> bool {
        self.j.is_empty()
    }

    /// Pair range of row `i`.
    #[inline(always)]
    pub fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }

    /// Index of the pair `(i, j)`, if listed.
    pub fn find(&self, i: usize, j: usize) -> Option<usize> {
        let r = self.row(i);
        self.j[r.clone()]
            .binary_search(&(j as u32))
            .ok()
            .map(|k| r.start + k)
    }
}

/// What a neighbour search needs.
pub struct SearchInput<'a> {
    /// Positions, m (already wrapped into the primary domain).
    pub pos: &'a [DVec3],
    /// Radii, m.
    pub radius: &'a [f64],
    /// Motions (pairs of two non-free particles may be excluded).
    pub motion: &'a [Motion],
    /// Periodicity.
    pub boundary: Boundary,
    /// Image transforms of `boundary`.
    pub images: &'a [Transform],
    /// Extra distance beyond contact that a pair is listed at: the largest
    /// interaction range beyond contact plus the skin, m.
    pub extra: f64,
    /// Skip pairs of two non-free particles.
    pub exclude_non_free_pairs: bool,
}

/// A neighbour search failure.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SearchError {
    /// The periodic domain is narrower than the interaction range somewhere,
    /// so that images beyond the nearest ones would be needed.
    #[error("particle {i} at {at} needs periodic images beyond the nearest: the periodic domain is narrower there than the interaction range {range:.3e} m")]
    DomainTooNarrow {
        /// Particle index.
        i: usize,
        /// Its position.
        at: String,
        /// The range, m.
        range: f64,
    },
}

/// Reusable buffers of the cell search.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    points: Vec<(DVec3, u32, u8)>,
    cell_of: Vec<u32>,
    start: Vec<u32>,
    sorted: Vec<u32>,
    ghost_buf: Vec<u8>,
}

impl CellGrid {
    /// Build a new list into `out`, carrying over the history of `old`.
    /// `wrap[i]` is the image transform that was applied to particle `i` since
    /// `old` was built (0 if none); springs owned by a wrapped particle are
    /// rotated with it.
    pub fn build(
        &mut self,
        input: &SearchInput,
        old: &NeighbourList,
        wrap: &[u8],
        out: &mut NeighbourList,
    ) -> Result<(), SearchError> {
        let n = input.pos.len();
        out.offsets.clear();
        out.j.clear();
        out.image.clear();
        out.spring.clear();
        out.flags.clear();
        out.offsets.push(0);
        if n == 0 {
            out.t_offsets.clear();
            out.t_offsets.push(0);
            out.t_pairs.clear();
            return Ok(());
        }
        let r_max = input.radius.iter().cloned().fold(0.0, f64::max);
        let range = 2.0 * r_max + input.extra;
        if let Some(i) = (0..n).find(|&i| input.boundary.too_narrow_at(input.pos[i], range)) {
            return Err(SearchError::DomainTooNarrow {
                i,
                at: format!("{}", input.pos[i]),
                range,
            });
        }
        // Points: real particles, then ghost images near periodic faces.
        self.points.clear();
        for (i, &p) in input.pos.iter().enumerate() {
            self.points.push((p, i as u32, 0));
        }
        for (i, &p) in input.pos.iter().enumerate() {
            input.boundary.ghost_images(p, range, &mut self.ghost_buf);
            for &k in &self.ghost_buf {
                self.points
                    .push((input.images[k as usize].apply(p), i as u32, k));
            }
        }
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for &(p, _, _) in &self.points {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        // Cell size at least the range; the grid is capped at about 4 cells per point.
        let ext = (hi - lo).max(DVec3::splat(range));
        let mut cell = range;
        let cap = (4 * self.points.len()).max(64) as f64;
        while (ext.x / cell).ceil() * (ext.y / cell).ceil() * (ext.z / cell).ceil() > cap {
            cell *= 1.26;
        }
        let dims = [
            ((ext.x / cell).floor() as usize).max(1),
            ((ext.y / cell).floor() as usize).max(1),
            ((ext.z / cell).floor() as usize).max(1),
        ];
        let inv = [
            dims[0] as f64 / ext.x,
            dims[1] as f64 / ext.y,
            dims[2] as f64 / ext.z,
        ];
        let coord = |p: DVec3| -> [usize; 3] {
            let c = (p - lo) * DVec3::new(inv[0], inv[1], inv[2]);
            [
                (c.x as usize).min(dims[0] - 1),
                (c.y as usize).min(dims[1] - 1),
                (c.z as usize).min(dims[2] - 1),
            ]
        };
        let ncell = dims[0] * dims[1] * dims[2];
        self.cell_of.clear();
        self.start.clear();
        self.start.resize(ncell + 1, 0);
        for &(p, _, _) in &self.points {
            let c = coord(p);
            let idx = (c[2] * dims[1] + c[1]) * dims[0] + c[0];
            self.cell_of.push(idx as u32);
            self.start[idx + 1] += 1;
        }
        for c in 0..ncell {
            self.start[c + 1] += self.start[c];
        }
        self.sorted.clear();
        self.sorted.resize(self.points.len(), 0);
        let mut fill = self.start.clone();
        for (k, &c) in self.cell_of.iter().enumerate() {
            self.sorted[fill[c as usize] as usize] = k as u32;
            fill[c as usize] += 1;
        }
        // Rows.
        let mut row: Vec<(u32, u8)> = Vec::with_capacity(32);
        for i in 0..n {
            row.clear();
            let pi = input.pos[i];
            let ri = input.radius[i];
            let fixed_i = !input.motion[i].is_free();
            let c = coord(pi);
            for dz in -1i64..=1 {
                let z = c[2] as i64 + dz;
                if z < 0 || z >= dims[2] as i64 {
                    continue;
                }
                for dy in -1i64..=1 {
                    let y = c[1] as i64 + dy;
                    if y < 0 || y >= dims[1] as i64 {
                        continue;
                    }
                    for dx in -1i64..=1 {
                        let x = c[0] as i64 + dx;
                        if x < 0 || x >= dims[0] as i64 {
                            continue;
                        }
                        let idx = ((z as usize * dims[1] + y as usize) * dims[0]) + x as usize;
                        for &k in
                            &self.sorted[self.start[idx] as usize..self.start[idx + 1] as usize]
                        {
                            let (pj, j, img) = self.points[k as usize];
                            let j = j as usize;
                            if j <= i {
                                continue;
                            }
                            if input.exclude_non_free_pairs && fixed_i && !input.motion[j].is_free()
                            {
                                continue;
                            }
                            let reach = ri + input.radius[j] + input.extra;
                            if (pj - pi).length_squared() < reach * reach {
                                row.push((j as u32, img));
                            }
                        }
                    }
                }
            }
            // Sorted by (j, image): a pair may interact through more than one
            // image where the periodic domain is narrow.
            row.sort_unstable();
            // Carry the history over from the old row (both rows sorted by j):
            // an old entry (j, image) continues as (j, image') where image' is
            // the old image composed with the wraps of i and j since then.
            let old_row = if i + 1 < old.offsets.len() {
                old.row(i)
            } else {
                0..0
            };
            let wrap_i = wrap.get(i).copied().unwrap_or(0);
            let rot = &input.images[wrap_i as usize];
            let mut o = old_row.start;
            for &(j, img) in &row {
                while o < old_row.end && old.j[o] < j {
                    o += 1;
                }
                let wrap_j = wrap.get(j as usize).copied().unwrap_or(0);
                let mut carried = (DVec3::ZERO, 0);
                let mut q = o;
                while q < old_row.end && old.j[q] == j {
                    if input.boundary.compose(old.image[q], wrap_i, wrap_j) == Some(img) {
                        carried = (rot.rotate(old.spring[q]), old.flags[q]);
                        break;
                    }
                    q += 1;
                }
                out.j.push(j);
                out.image.push(img);
                out.spring.push(carried.0);
                out.flags.push(carried.1);
            }
            out.offsets.push(out.j.len() as u32);
        }
        // Transpose (counting sort by second particle; pair order kept).
        out.t_offsets.clear();
        out.t_offsets.resize(n + 1, 0);
        for &j in &out.j {
            out.t_offsets[j as usize + 1] += 1;
        }
        for i in 0..n {
            out.t_offsets[i + 1] += out.t_offsets[i];
        }
        out.t_pairs.clear();
        out.t_pairs.resize(out.j.len(), 0);
        let mut fill: Vec<u32> = out.t_offsets[..n].to_vec();
        for (k, &j) in out.j.iter().enumerate() {
            out.t_pairs[fill[j as usize] as usize] = k as u32;
            fill[j as usize] += 1;
        }
        Ok(())
    }
}

/// All pairs within range by testing every pair and every image: the O(N^2)
/// reference for tests. Returns `(i, j, image)` with `i < j`, sorted.
pub fn brute_force_pairs(input: &SearchInput) -> Vec<(u32, u32, u8)> {
    let n = input.pos.len();
    let mut out = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            if input.exclude_non_free_pairs
                && !input.motion[i].is_free()
                && !input.motion[j].is_free()
            {
                continue;
            }
            let reach = input.radius[i] + input.radius[j] + input.extra;
            for (k, t) in input.images.iter().enumerate() {
                if (t.apply(input.pos[j]) - input.pos[i]).length_squared() < reach * reach {
                    out.push((i as u32, j as u32, k as u8));
                }
            }
        }
    }
    out.sort_unstable();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn listed(list: &NeighbourList) -> Vec<(u32, u32, u8)> {
        let mut v = Vec::new();
        for i in 0..list.offsets.len() - 1 {
            for k in list.row(i) {
                v.push((i as u32, list.j[k], list.image[k]));
            }
        }
        v
    }

    fn check(boundary: Boundary, gen: impl Fn(&mut rand_chacha::ChaCha8Rng) -> DVec3) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 1500;
        let pos: Vec<DVec3> = (0..n).map(|_| gen(&mut rng)).collect();
        let radius: Vec<f64> = (0..n).map(|_| rng.gen_range(0.8e-3..1.6e-3)).collect();
        let motion: Vec<Motion> = (0..n)
            .map(|k| {
                if k % 7 == 0 {
                    Motion::Fixed
                } else {
                    Motion::Free
                }
            })
            .collect();
        let images = boundary.images();
        let input = SearchInput {
            pos: &pos,
            radius: &radius,
            motion: &motion,
            boundary,
            images: &images,
            extra: 0.4e-3,
            exclude_non_free_pairs: true,
        };
        let mut grid = CellGrid::default();
        let mut list = NeighbourList::default();
        grid.build(&input, &NeighbourList::default(), &[], &mut list)
            .unwrap();
        let expect = brute_force_pairs(&input);
        assert!(!expect.is_empty());
        assert_eq!(listed(&list), expect);
    }

    #[test]
    fn cell_search_matches_brute_force_open() {
        check(Boundary::Open, |r| {
            DVec3::new(
                r.gen_range(0.0..0.03),
                r.gen_range(0.0..0.03),
                r.gen_range(0.0..0.02),
            )
        });
    }

    #[test]
    fn cell_search_matches_brute_force_periodic_xy() {
        check(
            Boundary::PeriodicXY {
                lx: 0.03,
                ly: 0.025,
            },
            |r| {
                DVec3::new(
                    r.gen_range(0.0..0.03),
                    r.gen_range(0.0..0.025),
                    r.gen_range(0.0..0.02),
                )
            },
        );
    }

    #[test]
    fn cell_search_matches_brute_force_in_a_narrow_sector() {
        // A 90 degree sector close to the axis: pairs in range through two
        // images at once.
        let b = Boundary::Sector { n: 4 };
        let a = b.sector_angle();
        check(b, move |r| {
            let rho: f64 = r.gen_range(0.004..0.012);
            let psi: f64 = r.gen_range(0.0..a);
            DVec3::new(rho * psi.cos(), rho * psi.sin(), r.gen_range(0.0..0.03))
        });
    }

    #[test]
    fn cell_search_matches_brute_force_sector() {
        let b = Boundary::Sector { n: 12 };
        let a = b.sector_angle();
        check(b, move |r| {
            let rho: f64 = r.gen_range(0.0147..0.05);
            let psi: f64 = r.gen_range(0.0..a);
            DVec3::new(rho * psi.cos(), rho * psi.sin(), r.gen_range(0.0..0.01))
        });
    }
}
