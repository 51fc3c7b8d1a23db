//! Pinhole cameras of the course format.
//!
//! Default type: `Position`, `Gaze`, `Up`, `NearPlane` "l r b t", `NearDistance`,
//! `ImageResolution` "w h", `ImageName`. `_type: lookAt`: `GazePoint` and `FovY` (vertical, degrees)
//! instead of `Gaze` and `NearPlane`, symmetric near plane with aspect w/h. Basis: w = -gaze,
//! u = up x w, v = w x u; `_handedness: left` flips u. Pixel (i, j) has its centre at image
//! coordinates (i + 0.5, j + 0.5), row 0 at the top.
//!
//! Depth of field: `ApertureSize` (edge of a square lens centred on `Position`; a disk of that
//! diameter with [`Aperture::Disk`]) and `FocusDistance` (distance of the plane in focus along the
//! gaze). Each ray leaves a point sampled on the lens towards where the pinhole ray through the
//! same film point meets the plane in focus.

use crate::geometry::Ray;
use crate::geometry::packet::{F8, LANES, RayPacket, V8};
use crate::integrator::Integrator;
use crate::sampling::disk::concentric_disk;
use glam::{Vec2, Vec3};

#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub image_name: String,
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub position: Vec3,
    pub u: Vec3,
    pub v: Vec3,
    pub w: Vec3,
    /// Near plane extents `[left, right, bottom, top]` at `near_distance`.
    pub near_plane: [f32; 4],
    pub near_distance: f32,
    /// Lens size (0: a pinhole camera).
    pub aperture_size: f32,
    pub aperture: Aperture,
    pub focus_distance: f32,
    /// How this camera's image is computed (the course's `Renderer`; Whitted until HW6).
    pub integrator: Integrator,
    /// The camera's `Tonemap` entries: how its image is developed into PNGs
    /// ([`crate::develop::tonemapped_outputs`]); empty for the HW1-HW3 path.
    pub tonemaps: Vec<crate::develop::CameraTonemap>,
}

/// The shape of the lens of a thin-lens camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Aperture {
    /// A square of edge `aperture_size`, as the course describes.
    #[default]
    Square,
    /// A disk of diameter `aperture_size`.
    Disk,
}

impl Camera {
    /// Builds the camera basis; `None` when gaze is zero or parallel to up.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        image_name: String,
        (width, height): (u32, u32),
        position: Vec3,
        gaze: Vec3,
        up: Vec3,
        near_plane: [f32; 4],
        near_distance: f32,
        left_handed: bool,
    ) -> Option<Camera> {
        let w = (-gaze).try_normalize()?;
        let mut u = up.cross(w).try_normalize()?;
        // Up stays up: v from the right-handed u, then u mirrored (FORMAT-HW4-6 2.7: S25a
        // negates the right vector only; flipping u before v turned the image upside down too).
        let v = w.cross(u);
        if left_handed {
            u = -u;
        }
        Some(Camera {
            image_name,
            width,
            height,
            samples: 1,
            position,
            u,
            v,
            w,
            near_plane,
            near_distance,
            aperture_size: 0.0,
            aperture: Aperture::Square,
            focus_distance: 1.0,
            integrator: Integrator::Whitted,
            tonemaps: Vec::new(),
        })
    }

    /// The near plane of a `lookAt` camera: symmetric, vertical field of view `fovy_degrees`.
    pub fn look_at_near_plane(fovy_degrees: f32, near_distance: f32, (width, height): (u32, u32)) -> [f32; 4] {
        let top = near_distance * (fovy_degrees.to_radians() * 0.5).tan();
        let right = top * width as f32 / height.max(1) as f32;
        [-right, right, -top, top]
    }

    /// The angle one pixel spans (radians): its size on the near plane over the near distance,
    /// the geometric mean of its width and height (the spread of a camera ray's cone:
    /// [`crate::texture::footprint`]).
    pub fn pixel_spread(&self) -> f32 {
        let [l, r, b, t] = self.near_plane;
        let (pw, ph) = ((r - l) / self.width.max(1) as f32, (t - b) / self.height.max(1) as f32);
        let s = (pw * ph).abs().sqrt() / self.near_distance.abs();
        if s.is_finite() { s } else { 0.0 }
    }

    /// The pinhole ray through image position `(x, y)` (pixel units, origin at the top-left corner).
    #[inline]
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        let [l, r, b, t] = self.near_plane;
        let su = l + (r - l) * x / self.width as f32;
        let sv = t - (t - b) * y / self.height as f32;
        let dir = -self.w * self.near_distance + self.u * su + self.v * sv;
        Ray::new(self.position, dir.normalize())
    }

    /// The ray through image position `film` from lens sample `lens` in `[0, 1)^2`, at `time`.
    #[inline]
    pub fn ray_sample(&self, film: Vec2, lens: Vec2, time: f32) -> Ray {
        let pinhole = self.ray(film.x, film.y);
        let mut ray = if self.aperture_size > 0.0 {
            let offset = self.lens_offset(lens);
            let origin = self.position + self.u * offset.x + self.v * offset.y;
            // Where the pinhole ray meets the plane in focus.
            let along = pinhole.d.dot(-self.w).max(1e-6);
            let focus = self.position + pinhole.d * (self.focus_distance / along);
            Ray::new(origin, (focus - origin).normalize())
        } else {
            pinhole
        };
        ray.time = time;
        ray
    }

    /// Where on the lens (along u and v from its centre) lens sample `lens` in `[0, 1)^2` lies.
    #[inline]
    fn lens_offset(&self, lens: Vec2) -> Vec2 {
        match self.aperture {
            Aperture::Square => (lens - Vec2::splat(0.5)) * self.aperture_size,
            Aperture::Disk => concentric_disk(lens) * (0.5 * self.aperture_size),
        }
    }

    /// [`Camera::ray_sample`] for the lanes `active` of up to eight samples at once, with the
    /// same arithmetic lane by lane.
    #[inline(always)]
    pub fn ray_packet(
        &self,
        film: &[Vec2; LANES],
        lens: &[Vec2; LANES],
        time: &[f32; LANES],
        active: u32,
    ) -> RayPacket {
        let [l, r, b, t] = self.near_plane;
        let (x, y) = (F8::from_array(film.map(|f| f.x)), F8::from_array(film.map(|f| f.y)));
        let su = F8::splat(l) + F8::splat(r - l) * x / F8::splat(self.width as f32);
        let sv = F8::splat(t) - F8::splat(t - b) * y / F8::splat(self.height as f32);
        let base = -self.w * self.near_distance;
        let axis = |k: usize| F8::splat(base[k]) + F8::splat(self.u[k]) * su + F8::splat(self.v[k]) * sv;
        let d = V8([axis(0), axis(1), axis(2)]).normalize();
        if self.aperture_size <= 0.0 {
            return RayPacket::from_soa(V8::splat(self.position), d, time, active);
        }
        let offset = lens.map(|lens| self.lens_offset(lens));
        let (ox, oy) = (F8::from_array(offset.map(|o| o.x)), F8::from_array(offset.map(|o| o.y)));
        let origin = V8(std::array::from_fn(|k| {
            F8::splat(self.position[k]) + F8::splat(self.u[k]) * ox + F8::splat(self.v[k]) * oy
        }));
        let along = d.dot(&V8::splat(-self.w)).max(F8::splat(1e-6));
        let focus = V8::splat(self.position).add(&d.scale(F8::splat(self.focus_distance) / along));
        RayPacket::from_soa(origin, focus.sub(&origin).normalize(), time, active)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(left: bool) -> Camera {
        Camera::new("a.png".into(), (100, 50), Vec3::ZERO, -Vec3::Z, Vec3::Y, [-2.0, 2.0, -1.0, 1.0], 1.0, left)
            .unwrap()
    }

    #[test]
    fn centre_and_corner_rays() {
        let c = cam(false);
        let centre = c.ray(50.0, 25.0);
        assert!((centre.d - -Vec3::Z).length() < 1e-6);
        // Top-left corner of the image is at (l, t) on the near plane.
        let corner = c.ray(0.0, 0.0);
        assert!((corner.d - Vec3::new(-2.0, 1.0, -1.0).normalize()).length() < 1e-6);
        // First pixel centre.
        let p = c.ray(0.5, 0.5);
        assert!((p.d - Vec3::new(-2.0 + 0.02, 1.0 - 0.02, -1.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn left_handed_flips_u_and_up_is_reorthogonalised() {
        let c = cam(true);
        assert!(c.ray(0.0, 25.0).d.x > 0.0);
        // A mirror image, not a rotation: the top row still looks up.
        let (right, top) = (cam(false), c.ray(50.0, 0.0).d);
        assert!(top.y > 0.0 && (top - right.ray(50.0, 0.0).d).length() < 1e-6, "{top}");
        assert_eq!(c.v, right.v);
        let tilted = Camera::new(
            "a".into(),
            (10, 10),
            Vec3::ZERO,
            -Vec3::Z,
            Vec3::new(0.0, 1.0, 0.5),
            [-1.0, 1.0, -1.0, 1.0],
            1.0,
            false,
        )
        .unwrap();
        assert!(tilted.v.dot(tilted.w).abs() < 1e-6);
        assert!((tilted.v - Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn thin_lens_rays_converge_on_the_plane_in_focus() {
        let mut c = cam(false);
        c.aperture_size = 0.5;
        c.focus_distance = 7.0;
        for aperture in [Aperture::Square, Aperture::Disk] {
            c.aperture = aperture;
            for film in [Vec2::new(50.0, 25.0), Vec2::new(10.5, 3.5), Vec2::new(90.0, 40.0)] {
                let pinhole = c.ray(film.x, film.y);
                let target = pinhole.o + pinhole.d * (7.0 / pinhole.d.dot(-c.w));
                for lens in [Vec2::new(0.1, 0.9), Vec2::new(0.5, 0.5), Vec2::new(0.99, 0.01)] {
                    let r = c.ray_sample(film, lens, 0.25);
                    assert_eq!(r.time, 0.25);
                    // Starts on the lens (within the aperture, in the lens plane)...
                    let off = r.o - c.position;
                    assert!(off.dot(c.w).abs() < 1e-6 && off.length() <= 0.5 * 0.5 * 2f32.sqrt() + 1e-6);
                    // ... and passes through the in-focus point of the pinhole ray.
                    let t = (target - r.o).dot(r.d);
                    assert!((r.o + r.d * t - target).length() < 1e-4, "{aperture:?}");
                }
            }
        }
        // Disk samples stay within the disk.
        for (a, b) in [(0.0, 0.0), (0.99, 0.5), (0.3, 0.999)] {
            assert!(concentric_disk(Vec2::new(a, b)).length() <= 1.0 + 1e-6);
        }
    }

    #[test]
    fn packets_of_camera_rays_are_the_single_rays_bit_for_bit() {
        let mut c = cam(false);
        let film: [Vec2; LANES] = std::array::from_fn(|i| Vec2::new(3.7 * i as f32 + 0.25, 49.9 - 6.1 * i as f32));
        let lens: [Vec2; LANES] = std::array::from_fn(|i| Vec2::new(i as f32 / 8.0, 0.99 - i as f32 / 9.0));
        let time: [f32; LANES] = std::array::from_fn(|i| i as f32 / 10.0);
        for (size, aperture) in [(0.0, Aperture::Square), (0.5, Aperture::Square), (0.5, Aperture::Disk)] {
            (c.aperture_size, c.aperture, c.focus_distance) = (size, aperture, 7.0);
            let p = c.ray_packet(&film, &lens, &time, 0xff);
            for i in 0..LANES {
                assert_eq!(p.rays[i], c.ray_sample(film[i], lens[i], time[i]), "{size} {aperture:?} lane {i}");
            }
        }
    }

    #[test]
    fn degenerate_gaze_is_refused_and_look_at_plane() {
        assert!(Camera::new("a".into(), (1, 1), Vec3::ZERO, Vec3::ZERO, Vec3::Y, [0.0; 4], 1.0, false).is_none());
        assert!(Camera::new("a".into(), (1, 1), Vec3::ZERO, Vec3::Y, Vec3::Y, [0.0; 4], 1.0, false).is_none());
        let p = Camera::look_at_near_plane(90.0, 1.0, (200, 100));
        assert!((p[3] - 1.0).abs() < 1e-6 && (p[1] - 2.0).abs() < 1e-6);
    }
}
