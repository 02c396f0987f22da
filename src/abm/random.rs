//! CPython-compatible `random` stream (MODEL.md §7).
//!
//! The published runs draw every random number from CPython's `random` module after
//! `random.seed(30)`. This module reproduces that stream bit for bit:
//!
//! - MT19937 (Matsumoto–Nishimura 2002 reference code) seeded by `init_by_array(key)`, where the key
//!   is the absolute value of the integer seed split into 32-bit words, least significant first
//!   (`[seed]` for seeds up to 2³²−1, `[0]` for seed 0), exactly as `random.seed(int)` does;
//! - `getrandbits(k)`, k ≤ 32: the next 32-bit output shifted right by 32 − k (k = 0 draws nothing);
//! - `randbelow(n)`: k = bit_length(n), draw `getrandbits(k)` until the value is < n
//!   (so `randbelow(1)` still consumes at least one output, as in CPython);
//! - `randint(a, b) = a + randbelow(b − a + 1)`, `choice(s) = s[randbelow(len s)]`,
//!   `shuffle`: for i from len−1 down to 1, swap `x[i]` with `x[randbelow(i+1)]`.
//!
//! [`PyRandom`] also implements `rand_core::TryRng` (infallible, hence `rand_core::Rng`; the
//! 0.10 name of `RngCore`), with `next_u32` the raw MT output.

use rand_core::{utils, Infallible, TryRng};

const N: usize = 624;
const M: usize = 397;
const MATRIX_A: u32 = 0x9908_b0df;
const UPPER_MASK: u32 = 0x8000_0000;
const LOWER_MASK: u32 = 0x7fff_ffff;

/// MT19937 with CPython's seeding and sampling helpers.
#[derive(Clone, PartialEq, Eq)]
pub struct PyRandom {
    mt: [u32; N],
    mti: usize,
}

impl std::fmt::Debug for PyRandom {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PyRandom")
            .field("mti", &self.mti)
            .finish_non_exhaustive()
    }
}

impl PyRandom {
    /// The stream of `random.seed(seed)` for a non-negative integer seed.
    pub fn new(seed: u64) -> Self {
        let lo = (seed & 0xffff_ffff) as u32;
        let hi = (seed >> 32) as u32;
        if hi == 0 {
            Self::from_key(&[lo])
        } else {
            Self::from_key(&[lo, hi])
        }
    }

    /// `init_by_array(key)` of the reference MT19937 code (an empty key acts as `[0]`).
    pub fn from_key(key: &[u32]) -> Self {
        let key: &[u32] = if key.is_empty() { &[0] } else { key };
        let mut r = PyRandom { mt: [0; N], mti: N };
        r.init_genrand(19_650_218);
        let mut i = 1usize;
        let mut j = 0usize;
        for _ in 0..N.max(key.len()) {
            let prev = r.mt[i - 1] ^ (r.mt[i - 1] >> 30);
            r.mt[i] = (r.mt[i] ^ prev.wrapping_mul(1_664_525))
                .wrapping_add(key[j])
                .wrapping_add(j as u32);
            i += 1;
            j += 1;
            if i >= N {
                r.mt[0] = r.mt[N - 1];
                i = 1;
            }
            if j >= key.len() {
                j = 0;
            }
        }
        for _ in 0..N - 1 {
            let prev = r.mt[i - 1] ^ (r.mt[i - 1] >> 30);
            r.mt[i] = (r.mt[i] ^ prev.wrapping_mul(1_566_083_941)).wrapping_sub(i as u32);
            i += 1;
            if i >= N {
                r.mt[0] = r.mt[N - 1];
                i = 1;
            }
        }
        r.mt[0] = 0x8000_0000;
        r.mti = N;
        r
    }

    /// The generator state (624 words and the position in them), as `random.getstate()` holds
    /// it; [`PyRandom::from_state`] continues the stream from there (checkpoints).
    pub fn state(&self) -> (Vec<u32>, usize) {
        (self.mt.to_vec(), self.mti)
    }

    /// The stream continued from a [`PyRandom::state`]; `None` unless there are 624 words and
    /// the position is at most 624.
    pub fn from_state(mt: &[u32], mti: usize) -> Option<Self> {
        let mt: [u32; N] = mt.try_into().ok()?;
        (mti <= N).then_some(PyRandom { mt, mti })
    }

    fn init_genrand(&mut self, s: u32) {
        self.mt[0] = s;
        for i in 1..N {
            let prev = self.mt[i - 1] ^ (self.mt[i - 1] >> 30);
            self.mt[i] = 1_812_433_253u32.wrapping_mul(prev).wrapping_add(i as u32);
        }
        self.mti = N;
    }

    fn regenerate(&mut self) {
        let mag = |y: u32| if y & 1 == 1 { MATRIX_A } else { 0 };
        for kk in 0..N {
            let y = (self.mt[kk] & UPPER_MASK) | (self.mt[(kk + 1) % N] & LOWER_MASK);
            self.mt[kk] = self.mt[(kk + M) % N] ^ (y >> 1) ^ mag(y);
        }
        self.mti = 0;
    }

    /// The next raw 32-bit output (`genrand_uint32`).
    pub fn next_u32_raw(&mut self) -> u32 {
        if self.mti >= N {
            self.regenerate();
        }
        let mut y = self.mt[self.mti];
        self.mti += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^= y >> 18;
        y
    }

    /// `random.getrandbits(k)` for 0 ≤ k ≤ 32 (k is clamped to 32).
    pub fn getrandbits(&mut self, k: u32) -> u32 {
        match k {
            0 => 0,
            k if k >= 32 => self.next_u32_raw(),
            k => self.next_u32_raw() >> (32 - k),
        }
    }

    /// `random._randbelow(n)`: uniform in `0..n`. `n = 0` returns 0 without drawing
    /// (CPython raises there; no caller in this crate passes 0).
    pub fn randbelow(&mut self, n: u64) -> u64 {
        if n == 0 {
            return 0;
        }
        let k = 64 - n.leading_zeros();
        if k <= 32 {
            loop {
                let r = u64::from(self.getrandbits(k));
                if r < n {
                    return r;
                }
            }
        }
        // k > 32: CPython fills 32-bit words least significant first, the last word holds the
        // top bits (getrandbits of the remainder).
        loop {
            let lo = u64::from(self.next_u32_raw());
            let hi = u64::from(self.getrandbits(k - 32));
            let r = (hi << 32) | lo;
            if r < n {
                return r;
            }
        }
    }

    /// `random.randint(a, b)`, a ≤ b (for b < a it returns a, CPython raises).
    pub fn randint(&mut self, a: i64, b: i64) -> i64 {
        if b < a {
            return a;
        }
        let width = (b - a) as u64 + 1;
        a + self.randbelow(width) as i64
    }

    /// `random.choice(s)`; `None` for an empty slice (CPython raises IndexError).
    pub fn choice<'a, T>(&mut self, s: &'a [T]) -> Option<&'a T> {
        if s.is_empty() {
            return None;
        }
        let k = self.randbelow(s.len() as u64) as usize;
        s.get(k)
    }

    /// `random.shuffle(x)` in place.
    pub fn shuffle<T>(&mut self, x: &mut [T]) {
        for i in (1..x.len()).rev() {
            let j = self.randbelow(i as u64 + 1) as usize;
            x.swap(i, j);
        }
    }
}

impl TryRng for PyRandom {
    type Error = Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok(self.next_u32_raw())
    }

    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        utils::next_u64_via_u32(self)
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        utils::fill_bytes_via_next_word(dst, || Ok::<u32, Infallible>(self.next_u32_raw()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::Rng;

    /// A stream rebuilt from its saved state continues exactly where the original is, also
    /// across a regeneration of the 624 words; malformed states are refused.
    #[test]
    fn state_round_trip_continues_the_stream() {
        let mut a = PyRandom::new(30);
        for _ in 0..620 {
            a.next_u32_raw();
        }
        let (mt, mti) = a.state();
        let mut b = PyRandom::from_state(&mt, mti).unwrap();
        for _ in 0..1000 {
            assert_eq!(a.next_u32_raw(), b.next_u32_raw());
        }
        assert!(PyRandom::from_state(&mt[1..], mti).is_none());
        assert!(PyRandom::from_state(&mt, 625).is_none());
    }

    /// First outputs of the reference mt19937ar.c `init_by_array({0x123, 0x234, 0x345, 0x456})`
    /// (from mt19937ar.out, the authors' published test vector).
    #[test]
    fn reference_vector() {
        let mut r = PyRandom::from_key(&[0x123, 0x234, 0x345, 0x456]);
        let want = [1067595299u32, 955945823, 477289528, 4107218783, 4228976476];
        for w in want {
            assert_eq!(r.next_u32(), w);
        }
    }

    #[test]
    fn randbelow_in_range() {
        let mut r = PyRandom::new(1);
        for n in 1..50u64 {
            for _ in 0..20 {
                assert!(r.randbelow(n) < n);
            }
        }
        for _ in 0..20 {
            assert!(r.randbelow(u64::MAX / 3) < u64::MAX / 3);
        }
    }
}
