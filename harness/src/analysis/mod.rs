//! The analysis of any code's outputs (the common tables): coarse graining
//! of snapshots onto an axisymmetric (r, z) grid ([`cg`]), the shear band and
//! the `tau = mu P + c` fit ([`band`]), straight-line fits of the paper's
//! laws with confidence intervals ([`fit`]), steady-state detection and
//! block-averaged errors of time series ([`steady`]), the stop rule of runs
//! until steady ([`plateau`]), equivalence verdicts against the paper and
//! between codes ([`verdict`]), and over campaigns: the effects of changed
//! settings ([`effects`]), b from paired differences ([`paired`]), the
//! replicas pooled with the chance that more of them decide ([`pool`]),
//! and what the packings' spread follows ([`moderators`]).

pub mod band;
pub mod cg;
pub mod effects;
pub mod fit;
pub mod moderators;
pub mod one_packing;
pub mod paired;
pub mod plateau;
pub mod pool;
pub mod random_effects;
pub mod steady;
pub mod verdict;

/// A small deterministic random number generator for the tests:
/// splitmix64 (Steele, Lea and Flood 2014) with Box-Muller normals.
#[cfg(test)]
pub(crate) mod testing {
    pub(crate) struct Rng(pub u64);

    impl Rng {
        pub(crate) fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }

        /// Uniform in (0, 1).
        pub(crate) fn uniform(&mut self) -> f64 {
            ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        /// Uniform in (a, b).
        pub(crate) fn range(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.uniform()
        }

        /// Standard normal.
        pub(crate) fn normal(&mut self) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        }
    }

    /// A stationary AR(1) series x_{k+1} = phi x_k + N(0, 1) around
    /// `mean`, started in its stationary distribution.
    pub(crate) fn ar1(n: usize, phi: f64, mean: f64, seed: u64) -> Vec<f64> {
        let mut r = Rng(seed);
        let mut x = r.normal() / (1.0 - phi * phi).sqrt();
        (0..n)
            .map(|_| {
                let v = x;
                x = phi * x + r.normal();
                mean + v
            })
            .collect()
    }
}
