//! The course's checkerboard (section 1.6): `x = |(int)((p.x + offset) * scale) % 2|` (C
//! truncation), likewise y and z, then `((x != y) != z) ? BlackColor : WhiteColor`, at the point in
//! the object's own space. The pseudo-code's signed remainder (-1, 0 or 1) and the world point
//! both miss hw4 veach_ajar's floor (16.2 dB world, 19.0 object space: cells of -1 and 1 differ
//! there), and floor() instead of truncation puts its floor (at 0 along its normal) on a cell
//! boundary (18.1, speckled); the parity of the truncated cell matches the reference (30.7 dB).

use glam::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Checkerboard {
    pub scale: f32,
    pub offset: f32,
    pub black: Vec3,
    pub white: Vec3,
}

impl Checkerboard {
    #[inline]
    pub fn at(&self, p: Vec3) -> Vec3 {
        let cell = |c: f32| {
            let v = ((c + self.offset) * self.scale).trunc();
            if v.is_finite() { (v.clamp(-1e9, 1e9) as i64 % 2).abs() as i32 } else { 0 }
        };
        let (x, y, z) = (cell(p.x), cell(p.y), cell(p.z));
        if ((x != y) as i32) != z { self.black } else { self.white }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_alternate_as_the_pseudo_code_says() {
        let c = Checkerboard { scale: 1.0, offset: 0.0, black: Vec3::ZERO, white: Vec3::ONE };
        assert_eq!(c.at(Vec3::new(0.5, 0.5, 0.5)), Vec3::ONE);
        assert_eq!(c.at(Vec3::new(1.5, 0.5, 0.5)), Vec3::ZERO);
        assert_eq!(c.at(Vec3::new(1.5, 1.5, 0.5)), Vec3::ONE);
        assert_eq!(c.at(Vec3::new(0.5, 0.5, 1.5)), Vec3::ZERO);
        // Truncation: -0.5 and 0.5 are the same cell; -1.5 is an odd cell, as 1.5 is.
        assert_eq!(c.at(Vec3::new(-0.5, 0.5, 0.5)), Vec3::ONE);
        assert_eq!(c.at(Vec3::new(-1.5, 0.5, 0.5)), Vec3::ZERO);
        assert_eq!(c.at(Vec3::new(0.5, 0.5, -1.5)), Vec3::ZERO);
        assert_eq!(c.at(Vec3::new(-1.5, -1.5, 0.5)), Vec3::ONE);
    }
}
