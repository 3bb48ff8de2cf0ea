//! Counter-based random numbers: a hash of (seed, stream, counter...), never a shared generator,
//! so results do not depend on the order or thread in which they are drawn.

/// SplitMix64 finaliser.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Hash of a seed and three counters.
#[inline]
pub fn hash4(seed: u64, a: u64, b: u64, c: u64) -> u64 {
    let mut h = mix64(seed ^ 0x9e37_79b9_7f4a_7c15);
    h = mix64(h ^ a.wrapping_mul(0xd6e8_feb8_6659_fd93));
    h = mix64(h ^ b.wrapping_mul(0xa076_1d64_78bd_642f));
    mix64(h ^ c.wrapping_mul(0xe703_7ed1_a0b4_28db))
}

/// Uniform in [0, 1) from 24 bits of a hash.
#[inline]
pub fn unit(h: u64) -> f32 {
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// Three uniforms in [0, 1) from one hash (21 bits each).
#[inline]
pub fn unit3(h: u64) -> [f32; 3] {
    let s = 1.0 / (1u64 << 21) as f32;
    [
        (h & 0x1f_ffff) as f32 * s,
        ((h >> 21) & 0x1f_ffff) as f32 * s,
        ((h >> 42) & 0x1f_ffff) as f32 * s,
    ]
}

/// Stream tags, so different uses of the same counters draw different numbers.
pub(crate) mod stream {
    pub const FLUID_BOX: u64 = 1;
    pub const RESEED: u64 = 2;
    pub const EMIT: u64 = 3;
    pub const THIN: u64 = 4;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_mean_and_range() {
        // 1e5 samples: the mean of U[0,1) has std 0.29/sqrt(1e5) = 9e-4; 5e-3 is > 5 sigma.
        let n = 100_000u64;
        let mut sum = 0.0f64;
        for i in 0..n {
            let u = unit(hash4(7, 1, i, 0));
            assert!((0.0..1.0).contains(&u));
            sum += u as f64;
        }
        assert!((sum / n as f64 - 0.5).abs() < 5e-3);
        assert_ne!(hash4(1, 2, 3, 4), hash4(1, 2, 3, 5));
    }
}
