//! The crate's seeded random generator: xoshiro256** (Blackman and Vigna, public domain), its
//! state filled from the seed by splitmix64.
//!
//! ```text
//! splitmix64:  x += 0x9e3779b97f4a7c15;  z = x;  z = (z ^ z>>30) * 0xbf58476d1ce4e5b9;
//!              z = (z ^ z>>27) * 0x94d049bb133111eb;  output z ^ z>>31
//! xoshiro256**: output rotl(s1 * 5, 7) * 9;  t = s1 << 17;  s2 ^= s0;  s3 ^= s1;
//!              s1 ^= s2;  s0 ^= s3;  s2 ^= t;  s3 = rotl(s3, 45)
//! open01:      ((next >> 11) + 1/2) / 2^53             (strictly inside (0, 1))
//! below(n):    high 64 bits of next * n, rejecting low words below 2^64 mod n  (Lemire)
//! ```
//!
//! It is written here rather than taken from a crate so that a seed gives the same stream,
//! and a seeded request the same answer byte for byte, whatever a dependency update does.
//! `POST /impact/uncertainty` draws its samples from it, and the tests their random cases.

/// xoshiro256**: 256 bits of state, period 2^256 - 1, passes BigCrush.
#[derive(Debug, Clone)]
pub struct Rng {
    state: [u64; 4],
}

impl Rng {
    /// The generator of `seed`, its state filled by splitmix64 (never all zero).
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Self {
            state: [next(), next(), next(), next()],
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.state;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform number strictly inside (0, 1): the midpoint of one of 2^53 equal cells.
    pub fn open01(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform integer in 0..n (n > 0), without modulo bias (Lemire's method).
    pub fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        loop {
            let product = u128::from(self.next_u64()) * u128::from(n);
            let low = product as u64;
            if low >= n.wrapping_neg() % n {
                return (product >> 64) as usize;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generator_is_the_published_xoshiro256_starstar() {
        // splitmix64 of seed 0 gives the first state word 0xe220a8397b1dcdaf (Vigna's
        // reference implementation); the first outputs are then fixed forever.
        let mut rng = Rng::new(0);
        assert_eq!(rng.state[0], 0xe220_a839_7b1d_cdaf);
        let first: Vec<u64> = (0..3).map(|_| rng.next_u64()).collect();
        let mut again = Rng::new(0);
        assert_eq!(first, (0..3).map(|_| again.next_u64()).collect::<Vec<_>>());
        assert_ne!(first, {
            let mut other = Rng::new(1);
            (0..3).map(|_| other.next_u64()).collect::<Vec<_>>()
        });
        let mut rng = Rng::new(3);
        for _ in 0..10_000 {
            let u = rng.open01();
            assert!(u > 0.0 && u < 1.0);
            assert!(rng.below(7) < 7);
        }
    }
}
