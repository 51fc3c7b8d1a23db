//! Integer hashing, the source of every random number in glint: a value is a pure function of
//! (pixel, sample index, dimension, seed), never of the thread or the clock.

/// A 32-bit integer finaliser with good avalanche (the "lowbias32" construction: xor-shift and
/// multiply rounds).
#[inline]
pub fn mix32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x21f0_aaad);
    x ^= x >> 15;
    x = x.wrapping_mul(0x735a_2d97);
    x ^= x >> 15;
    x
}

/// Hashes several words into one.
#[inline]
pub fn hash(words: &[u32]) -> u32 {
    words.iter().fold(0x9e37_79b9u32, |h, &w| mix32(h ^ w.wrapping_add(0x7f4a_7c15).wrapping_add(h << 6)))
}

/// A float in [0, 1) from the top 24 bits of a hash.
#[inline]
pub fn unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// The image of `i` under a pseudo-random permutation of `0..n` chosen by `seed`, computed
/// without storing the permutation: a hashed bijection on the next power of two, cycle-walked
/// until it lands below `n` (Kensler's "correlated multi-jittered sampling" construction).
pub fn permute(i: u32, n: u32, seed: u32) -> u32 {
    if n <= 1 {
        return 0;
    }
    let mask = u32::MAX >> (n - 1).leading_zeros();
    let mut i = i;
    loop {
        // Each step is invertible on the masked bits, so the whole map is a bijection.
        i ^= seed;
        i = i.wrapping_mul(0xe170_893d) & mask;
        i ^= seed >> 16;
        i ^= (i & mask) >> 4;
        i ^= seed >> 8;
        i = i.wrapping_mul(0x0929_eb3f) & mask;
        i ^= seed >> 23;
        i ^= (i & mask) >> 1;
        i = i.wrapping_mul(1 | (seed >> 27)) & mask;
        i = i.wrapping_mul(0x6935_fa69) & mask;
        i ^= (i & mask) >> 11;
        i = i.wrapping_mul(0x74dc_b303) & mask;
        i ^= (i & mask) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3) & mask;
        i ^= (i & mask) >> 2;
        i = i.wrapping_mul(0xc860_a3df) & mask;
        i &= mask;
        i ^= i >> 5;
        if i < n {
            return (i.wrapping_add(seed)) % n;
        }
    }
}

/// Owen scrambling of a 32-bit fixed-point value in base 2 (the hash-based nested uniform
/// scramble of Laine and Karras, in the form Burley 2020 describes): each bit is flipped
/// depending on the bits above it, so stratification in every power-of-two interval survives.
#[inline]
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    owen_scramble_reversed(x.reverse_bits(), seed).reverse_bits()
}

/// [`owen_scramble`] on a bit-reversed value, giving a bit-reversed result: in reversed order,
/// "depending on the bits above" becomes "on the bits below", which multiplication by an even
/// constant provides (each bit of the product depends only on lower bits).
#[inline]
pub fn owen_scramble_reversed(mut v: u32, seed: u32) -> u32 {
    v = v.wrapping_add(seed);
    v ^= v.wrapping_mul(0x6c50_b47c);
    v ^= v.wrapping_mul(0xb82f_1e52);
    v ^= v.wrapping_mul(0xc7af_e638);
    v ^= v.wrapping_mul(0x8d22_f6e6);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_is_a_permutation() {
        for n in [1, 2, 3, 7, 16, 100, 257] {
            for seed in [0, 1, 0xdead_beef] {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let p = permute(i, n, seed);
                    assert!(p < n && !seen[p as usize], "n {n} seed {seed}");
                    seen[p as usize] = true;
                }
            }
        }
        // Different seeds give different orders.
        let a: Vec<u32> = (0..16).map(|i| permute(i, 16, 1)).collect();
        let b: Vec<u32> = (0..16).map(|i| permute(i, 16, 2)).collect();
        assert_ne!(a, b);
    }

    #[test]
    fn owen_scrambling_keeps_strata() {
        // The first 2^k points of the van der Corput sequence fill the 2^k strata of [0, 1)
        // exactly once; scrambling must keep that.
        for seed in [3u32, 77, 0x1234_5678] {
            for k in [2u32, 4, 6] {
                let n = 1u32 << k;
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let x = owen_scramble(i.reverse_bits(), seed);
                    let stratum = (x >> (32 - k)) as usize;
                    assert!(!seen[stratum]);
                    seen[stratum] = true;
                }
            }
        }
    }

    #[test]
    fn unit_is_in_range_and_hash_spreads() {
        assert_eq!(unit(0), 0.0);
        assert!(unit(u32::MAX) < 1.0);
        let mean: f64 = (0..10_000u32).map(|i| unit(hash(&[i, 5])) as f64).sum::<f64>() / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02, "{mean}");
    }
}
