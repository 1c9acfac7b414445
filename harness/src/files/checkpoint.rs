//! Checkpoint files: the complete engine state at a step boundary, exactly
//! (little-endian binary), so that a run continued from one is bit-identical
//! to the uninterrupted run.
//!
//! Layout: the magic `WETCELL-CHECKPOINT-2\n`, the owner (`u64` length
//! and UTF-8 bytes of the run's identity, then of the SHA-256 of the run's
//! time series up to the checkpoint's step; see [`Owner`]), then `u64` step, `f64`
//! list_extra, `u8` rebuild_due, `u64` particle count N, the particle arrays
//! (id u64; radius, density, mass, inverse mass, inverse inertia f64;
//! position, velocity, spin, force, torque 3 x f64; motion: u8 tag 0 free,
//! 1 fixed, 2 prescribed, then 3 x f64 velocity and f64 omega_z), the
//! neighbour list (N+1 u32 offsets, u64 pair count P, P u32 j, P u8 image,
//! P x 3 f64 spring, P u8 flags, N+1 u32 transposed offsets, P u32 transposed
//! pairs), N x 3 f64 positions at the last build, u64 wall-history length W,
//! W x 3 f64 wall springs, W u8 wall flags, and a trailing `u64` FNV-1a hash of
//! everything before it. Version 1 (magic `WETCELL-CHECKPOINT-1\n`) has no
//! owner and is still read (its owner is then unknown).

use anyhow::{bail, Context, Result};
use std::path::Path;
use wetcell_engine::neighbour::NeighbourList;
use wetcell_engine::{Checkpoint, DVec3, Motion, Particles};

const MAGIC: &[u8] = b"WETCELL-CHECKPOINT-2\n";
const MAGIC_V1: &[u8] = b"WETCELL-CHECKPOINT-1\n";

/// Whose checkpoint it is: a resume refuses a checkpoint of another run, and
/// a time series that is not the one the run had written when the
/// checkpoint was taken.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Owner {
    /// The run's identity (`run.json`'s `run_id`: the hash of its starting
    /// state, with the embedded case and laws, its volume and its parent).
    pub run_id: String,
    /// SHA-256 (hex) of the run's `timeseries.csv` cut at the checkpoint's
    /// time (the text a resume keeps).
    pub series_sha256: String,
}

struct W(Vec<u8>);

impl W {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn v3(&mut self, v: DVec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
    file: &'a Path,
}

impl R<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        if self.at + n > self.b.len() {
            bail!(
                "{}: truncated checkpoint (byte {} of {})",
                self.file.display(),
                self.at,
                self.b.len()
            );
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn v3(&mut self) -> Result<DVec3> {
        Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    fn len(&mut self, what: &str) -> Result<usize> {
        let n = self.u64()? as usize;
        if n > self.b.len() {
            bail!("{}: implausible {what} count {n}", self.file.display());
        }
        Ok(n)
    }
}

fn fnv1a(b: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &x in b {
        h ^= x as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// Encode a checkpoint of `owner`'s run.
pub fn encode(cp: &Checkpoint, owner: &Owner) -> Vec<u8> {
    encode_with(cp, Some(owner))
}

/// The engine state alone, in the version-1 layout (no owner): equal for
/// two runs exactly when their engine states are, whoever they belong to
/// (the bit-identity tests compare these).
pub fn encode_state(cp: &Checkpoint) -> Vec<u8> {
    encode_with(cp, None)
}

fn encode_with(cp: &Checkpoint, owner: Option<&Owner>) -> Vec<u8> {
    let mut w = W(Vec::new());
    match owner {
        Some(o) => {
            w.0.extend_from_slice(MAGIC);
            for text in [&o.run_id, &o.series_sha256] {
                w.u64(text.len() as u64);
                w.0.extend_from_slice(text.as_bytes());
            }
        }
        None => w.0.extend_from_slice(MAGIC_V1),
    }
    w.u64(cp.step);
    w.f64(cp.list_extra);
    w.u8(cp.rebuild_due as u8);
    let p = &cp.particles;
    let n = p.len();
    w.u64(n as u64);
    for i in 0..n {
        w.u64(p.id[i]);
        for v in [
            p.radius[i],
            p.density[i],
            p.mass[i],
            p.inv_mass[i],
            p.inv_inertia[i],
        ] {
            w.f64(v);
        }
        for v in [p.pos[i], p.vel[i], p.spin[i], p.force[i], p.torque[i]] {
            w.v3(v);
        }
        match p.motion[i] {
            Motion::Free => w.u8(0),
            Motion::Fixed => w.u8(1),
            Motion::Prescribed { velocity, omega_z } => {
                w.u8(2);
                w.v3(velocity);
                w.f64(omega_z);
            }
        }
    }
    let l = &cp.list;
    for &o in &l.offsets {
        w.u32(o);
    }
    w.u64(l.j.len() as u64);
    for &j in &l.j {
        w.u32(j);
    }
    for &m in &l.image {
        w.u8(m);
    }
    for &s in &l.spring {
        w.v3(s);
    }
    for &f in &l.flags {
        w.u8(f);
    }
    for &o in &l.t_offsets {
        w.u32(o);
    }
    for &q in &l.t_pairs {
        w.u32(q);
    }
    for &x in &cp.pos_at_build {
        w.v3(x);
    }
    w.u64(cp.wall_spring.len() as u64);
    for &s in &cp.wall_spring {
        w.v3(s);
    }
    for &f in &cp.wall_flags {
        w.u8(f);
    }
    let h = fnv1a(&w.0);
    w.u64(h);
    w.0
}

/// Decode a checkpoint; `file` names it in errors.
pub fn decode(b: &[u8], file: &Path) -> Result<(Checkpoint, Option<Owner>)> {
    let v2 = b.starts_with(MAGIC);
    if !v2 && !b.starts_with(MAGIC_V1) {
        bail!("{}: not a wetcell checkpoint", file.display());
    }
    if b.len() < MAGIC.len() + 8 {
        bail!("{}: truncated checkpoint", file.display());
    }
    let (body, tail) = b.split_at(b.len() - 8);
    if fnv1a(body) != u64::from_le_bytes(tail.try_into().unwrap()) {
        bail!(
            "{}: checkpoint hash mismatch (truncated or damaged)",
            file.display()
        );
    }
    let mut r = R {
        b: body,
        at: MAGIC.len(),
        file,
    };
    let owner = if v2 {
        let mut text = || -> Result<String> {
            let n = r.len("owner byte")?;
            String::from_utf8(r.take(n)?.to_vec())
                .with_context(|| format!("{}: owner is not UTF-8", file.display()))
        };
        Some(Owner {
            run_id: text()?,
            series_sha256: text()?,
        })
    } else {
        None
    };
    let step = r.u64()?;
    let list_extra = r.f64()?;
    let rebuild_due = r.u8()? != 0;
    let n = r.len("particle")?;
    let mut p = Particles::default();
    for _ in 0..n {
        p.id.push(r.u64()?);
        p.radius.push(r.f64()?);
        p.density.push(r.f64()?);
        p.mass.push(r.f64()?);
        p.inv_mass.push(r.f64()?);
        p.inv_inertia.push(r.f64()?);
        p.pos.push(r.v3()?);
        p.vel.push(r.v3()?);
        p.spin.push(r.v3()?);
        p.force.push(r.v3()?);
        p.torque.push(r.v3()?);
        p.motion.push(match r.u8()? {
            0 => Motion::Free,
            1 => Motion::Fixed,
            2 => Motion::Prescribed {
                velocity: r.v3()?,
                omega_z: r.f64()?,
            },
            t => bail!("{}: unknown motion tag {t}", file.display()),
        });
    }
    let mut l = NeighbourList::default();
    for _ in 0..=n {
        l.offsets.push(r.u32()?);
    }
    let np = r.len("pair")?;
    for _ in 0..np {
        l.j.push(r.u32()?);
    }
    for _ in 0..np {
        l.image.push(r.u8()?);
    }
    for _ in 0..np {
        l.spring.push(r.v3()?);
    }
    for _ in 0..np {
        l.flags.push(r.u8()?);
    }
    for _ in 0..=n {
        l.t_offsets.push(r.u32()?);
    }
    for _ in 0..np {
        l.t_pairs.push(r.u32()?);
    }
    let mut pos_at_build = Vec::with_capacity(n);
    for _ in 0..n {
        pos_at_build.push(r.v3()?);
    }
    let nw = r.len("wall history")?;
    let mut wall_spring = Vec::with_capacity(nw);
    for _ in 0..nw {
        wall_spring.push(r.v3()?);
    }
    let mut wall_flags = Vec::with_capacity(nw);
    for _ in 0..nw {
        wall_flags.push(r.u8()?);
    }
    if r.at != body.len() {
        bail!(
            "{}: {} unexpected bytes at the end",
            file.display(),
            body.len() - r.at
        );
    }
    Ok((
        Checkpoint {
            step,
            particles: p,
            list: l,
            pos_at_build,
            wall_spring,
            wall_flags,
            rebuild_due,
            list_extra,
        },
        owner,
    ))
}

/// Write a checkpoint file of `owner`'s run (temporary name, then renamed).
pub fn write(path: &Path, cp: &Checkpoint, owner: &Owner) -> Result<()> {
    crate::files::output::write_atomic(path, &encode(cp, owner))
}

/// Read a checkpoint file, with its owner (None: a version 1 file).
pub fn read_owned(path: &Path) -> Result<(Checkpoint, Option<Owner>)> {
    let b = std::fs::read(path)
        .with_context(|| format!("cannot read checkpoint {}", path.display()))?;
    decode(&b, path)
}

/// Read a checkpoint file, whoever's it is.
pub fn read(path: &Path) -> Result<Checkpoint> {
    Ok(read_owned(path)?.0)
}
