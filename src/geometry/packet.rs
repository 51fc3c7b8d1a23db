//! Packets of rays traced together: eight rays in structure-of-arrays form, so that one SIMD
//! operation advances all of them. The camera samples of a pixel (and of its neighbours) are
//! nearly parallel and visit the same BVH nodes, so a packet pays for each node, each
//! triangle and each per-ray setup once instead of eight times.
//!
//! Every lane computes exactly what the single-ray code computes for its ray, operation for
//! operation, so that a packet's hits are bit-for-bit those of the single rays.

use super::Ray;
use crate::accel::lanes::{dot3, splat3, sub3};
use glam::{BVec4A, Vec3, Vec4};
use std::ops::{Add, BitAnd, Div, Mul, Neg, Not, Sub};

/// Rays in a packet.
pub const LANES: usize = 8;

/// Eight `f32` lanes (two SSE registers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F8(pub Vec4, pub Vec4);

/// A lane mask of an [`F8`] comparison.
#[derive(Debug, Clone, Copy)]
pub struct M8(BVec4A, BVec4A);

impl F8 {
    pub const ZERO: F8 = F8(Vec4::ZERO, Vec4::ZERO);

    #[inline(always)]
    pub fn splat(v: f32) -> F8 {
        F8(Vec4::splat(v), Vec4::splat(v))
    }

    #[inline(always)]
    pub fn from_array(a: [f32; LANES]) -> F8 {
        F8(Vec4::new(a[0], a[1], a[2], a[3]), Vec4::new(a[4], a[5], a[6], a[7]))
    }

    #[inline(always)]
    pub fn to_array(self) -> [f32; LANES] {
        let (a, b) = (self.0.to_array(), self.1.to_array());
        [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
    }

    #[inline(always)]
    pub fn min(self, o: F8) -> F8 {
        F8(self.0.min(o.0), self.1.min(o.1))
    }

    #[inline(always)]
    pub fn max(self, o: F8) -> F8 {
        F8(self.0.max(o.0), self.1.max(o.1))
    }

    #[inline(always)]
    pub fn abs(self) -> F8 {
        F8(self.0.abs(), self.1.abs())
    }

    #[inline(always)]
    pub fn sqrt(self) -> F8 {
        F8(self.0.sqrt(), self.1.sqrt())
    }

    #[inline(always)]
    pub fn lt(self, o: F8) -> M8 {
        M8(self.0.cmplt(o.0), self.1.cmplt(o.1))
    }

    #[inline(always)]
    pub fn le(self, o: F8) -> M8 {
        M8(self.0.cmple(o.0), self.1.cmple(o.1))
    }

    #[inline(always)]
    pub fn gt(self, o: F8) -> M8 {
        M8(self.0.cmpgt(o.0), self.1.cmpgt(o.1))
    }

    #[inline(always)]
    pub fn ge(self, o: F8) -> M8 {
        M8(self.0.cmpge(o.0), self.1.cmpge(o.1))
    }

    #[inline(always)]
    pub fn ne(self, o: F8) -> M8 {
        M8(self.0.cmpne(o.0), self.1.cmpne(o.1))
    }

    /// As `f32::signum`: 1 or -1 by the sign bit (so -1 for -0), NaN for NaN.
    #[inline(always)]
    pub fn signum(self) -> F8 {
        F8(self.0.signum(), self.1.signum())
    }

    /// `a` where `m` holds, else `b`.
    #[inline(always)]
    pub fn select(m: M8, a: F8, b: F8) -> F8 {
        F8(Vec4::select(m.0, a.0, b.0), Vec4::select(m.1, a.1, b.1))
    }
}

impl M8 {
    /// Bit `i` set for lane `i`.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        self.0.bitmask() | (self.1.bitmask() << 4)
    }

    /// The lanes whose bit is set in `bits`.
    #[inline(always)]
    pub fn from_bits(bits: u32) -> M8 {
        let lane = |i: u32| bits & (1 << i) != 0;
        M8(BVec4A::new(lane(0), lane(1), lane(2), lane(3)), BVec4A::new(lane(4), lane(5), lane(6), lane(7)))
    }
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, o: F8) -> F8 {
                F8(self.0 $op o.0, self.1 $op o.1)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

/// Negation flips the sign bit, as `-x` does for an `f32` (`0 - x` would turn `-0` into `+0`).
impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        F8(-self.0, -self.1)
    }
}

impl BitAnd for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitand(self, o: M8) -> M8 {
        M8(self.0 & o.0, self.1 & o.1)
    }
}

impl Not for M8 {
    type Output = M8;
    #[inline(always)]
    fn not(self) -> M8 {
        M8(!self.0, !self.1)
    }
}

/// Three [`F8`]s: a point or vector per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V8(pub [F8; 3]);

impl V8 {
    #[inline(always)]
    pub fn splat(v: Vec3) -> V8 {
        V8(splat3(v))
    }

    /// As glam's scalar `Vec3::dot` ([`dot3`]).
    #[inline(always)]
    pub fn dot(&self, b: &V8) -> F8 {
        dot3(&self.0, &b.0)
    }

    #[inline(always)]
    pub fn sub(&self, b: &V8) -> V8 {
        V8(sub3(&self.0, &b.0))
    }

    #[inline(always)]
    pub fn add(&self, b: &V8) -> V8 {
        V8([self.0[0] + b.0[0], self.0[1] + b.0[1], self.0[2] + b.0[2]])
    }

    /// Every component times the lane's `k`.
    #[inline(always)]
    pub fn scale(&self, k: F8) -> V8 {
        V8(self.0.map(|c| c * k))
    }

    /// Every component divided by the lane's `k` (as glam's `Vec3 / f32`).
    #[inline(always)]
    pub fn div(&self, k: F8) -> V8 {
        V8(self.0.map(|c| c / k))
    }

    /// As glam's `Vec3::normalize`: times the reciprocal of the length.
    #[inline(always)]
    pub fn normalize(&self) -> V8 {
        let recip = F8::splat(1.0) / self.dot(self).sqrt();
        self.scale(recip)
    }

    /// The lanes whose three components are finite.
    #[inline(always)]
    pub fn finite(&self) -> M8 {
        let inf = F8::splat(f32::INFINITY);
        self.0[0].abs().lt(inf) & self.0[1].abs().lt(inf) & self.0[2].abs().lt(inf)
    }

    #[inline(always)]
    pub fn from_lanes(v: &[Vec3; LANES]) -> V8 {
        V8([F8::from_array(v.map(|v| v.x)), F8::from_array(v.map(|v| v.y)), F8::from_array(v.map(|v| v.z))])
    }

    #[inline(always)]
    pub fn to_lanes(&self) -> [Vec3; LANES] {
        let [x, y, z] = self.0.map(F8::to_array);
        std::array::from_fn(|i| Vec3::new(x[i], y[i], z[i]))
    }
}

/// Up to eight rays; lanes past `len` (and lanes whose bit is clear in `active`) are not traced.
#[derive(Debug, Clone, Copy)]
pub struct RayPacket {
    pub rays: [Ray; LANES],
    /// Lanes in use (bit `i` for lane `i`).
    pub active: u32,
    /// Origins and directions, lane by lane.
    pub o: V8,
    pub d: V8,
}

impl RayPacket {
    /// A packet of `rays` (at most [`LANES`]) with the lanes in `active` in use.
    pub fn new(rays: &[Ray], active: u32) -> RayPacket {
        assert!(rays.len() <= LANES);
        let mut all = [Ray::new(Vec3::ZERO, Vec3::Z); LANES];
        all[..rays.len()].copy_from_slice(rays);
        RayPacket::of(all, active & ((1 << rays.len()) - 1))
    }

    /// A packet of all eight `rays`, with the lanes in `active` in use: [`RayPacket::new`]
    /// without its copy into a packet of idle rays.
    #[inline(always)]
    pub fn of(rays: [Ray; LANES], active: u32) -> RayPacket {
        let o = V8::from_lanes(&rays.map(|r| r.o));
        let d = V8::from_lanes(&rays.map(|r| r.d));
        RayPacket { rays, active: active & ((1 << LANES) - 1), o, d }
    }

    /// The packet of rays from `o` along `d` (lane by lane) at the moments `time`.
    #[inline]
    pub fn from_soa(o: V8, d: V8, time: &[f32; LANES], active: u32) -> RayPacket {
        let (ol, dl) = (o.to_lanes(), d.to_lanes());
        let rays = std::array::from_fn(|i| Ray { o: ol[i], d: dl[i], time: time[i] });
        RayPacket { rays, active, o, d }
    }

    /// Lanes whose origin and direction are finite: a NaN ray meets nothing, as a single ray's
    /// traversal decides.
    #[inline]
    pub fn finite(&self) -> u32 {
        (self.o.finite() & self.d.finite()).bits() & self.active
    }
}

/// The closest hits of a packet's lanes: lane `i` hit when bit `i` of `mask` is set, at
/// `t[i]`, in `slot[i]` with barycentrics `u[i]`, `v[i]` (what a single ray's hit holds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PacketHits {
    pub mask: u32,
    pub t: [f32; LANES],
    pub slot: [u32; LANES],
    pub u: [f32; LANES],
    pub v: [f32; LANES],
}

impl PacketHits {
    pub const NONE: PacketHits =
        PacketHits { mask: 0, t: [f32::INFINITY; LANES], slot: [0; LANES], u: [0.0; LANES], v: [0.0; LANES] };
}

/// Iterates over the set bits of a lane mask, lowest first.
#[inline(always)]
pub fn lanes(mut mask: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            i
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_round_trip_and_masks_match_bits() {
        let a = F8::from_array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(a.to_array(), [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(a.lt(F8::splat(2.5)).bits(), 0b0000_0111);
        assert_eq!(M8::from_bits(0b1010_0101).bits(), 0b1010_0101);
        assert_eq!(lanes(0b1010_0101).collect::<Vec<_>>(), vec![0, 2, 5, 7]);
        let s = F8::select(M8::from_bits(0b1111_0000), a, F8::ZERO);
        assert_eq!(s.to_array(), [0.0, 0.0, 0.0, 0.0, 4.0, 5.0, 6.0, 7.0]);
    }

    #[test]
    fn non_finite_lanes_are_not_traced() {
        let good = Ray::new(Vec3::ZERO, Vec3::Z);
        let bad = Ray::new(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 1.0));
        let p = RayPacket::new(&[good, bad, good], 0b111);
        assert_eq!(p.finite(), 0b101);
    }
}
