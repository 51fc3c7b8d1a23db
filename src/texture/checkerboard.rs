//! The course's checkerboard (section 1.6), taken literally from its pseudo-code:
//! `x = (int)((p.x + offset) * scale) % 2` (C truncation and remainder, so -1, 0 or 1), likewise
//! y and z, then `((x != y) != z) ? BlackColor : WhiteColor`.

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
            if v.is_finite() { (v.clamp(-1e9, 1e9) as i64 % 2) as i32 } else { 0 }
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
        // C truncation: (-0.5) and (0.5) are the same cell; -1.5 gives -1, unlike 1.
        assert_eq!(c.at(Vec3::new(-0.5, 0.5, 0.5)), Vec3::ONE);
        assert_eq!(c.at(Vec3::new(-1.5, 0.5, 0.5)), Vec3::ZERO);
        assert_eq!(c.at(Vec3::new(0.5, 0.5, -1.5)), Vec3::ZERO);
    }
}
