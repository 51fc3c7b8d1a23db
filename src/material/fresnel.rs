//! Fresnel reflectance for dielectrics and conductors (unpolarised light: the mean of the s and p
//! terms), as the course defines them.

/// Reflectance at a dielectric boundary for light arriving from a medium of index `n1` into `n2`
/// with `cos_i = cos(theta_i) >= 0`. Returns `(Fr, cos_t)`, or `None` on total internal reflection.
pub fn dielectric(cos_i: f32, n1: f32, n2: f32) -> Option<(f32, f32)> {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (n1 / n2).powi(2) * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let r_par = (n2 * cos_i - n1 * cos_t) / (n2 * cos_i + n1 * cos_t);
    let r_perp = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    Some((0.5 * (r_par * r_par + r_perp * r_perp), cos_t))
}

/// Reflectance of a conductor with complex index `n + ik` seen from air, `cos_i >= 0`.
pub fn conductor(cos_i: f32, n: f32, k: f32) -> f32 {
    let c = cos_i.clamp(0.0, 1.0);
    let c2 = c * c;
    let nk = n * n + k * k;
    let two_nc = 2.0 * n * c;
    let rs = (nk - two_nc + c2) / (nk + two_nc + c2);
    let rp = (nk * c2 - two_nc + 1.0) / (nk * c2 + two_nc + 1.0);
    0.5 * (rs + rp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_normal_incidence_matches_closed_form() {
        let (fr, cos_t) = dielectric(1.0, 1.0, 1.5).unwrap();
        assert!((fr - 0.04).abs() < 1e-6);
        assert!((cos_t - 1.0).abs() < 1e-6);
    }

    #[test]
    fn dielectric_grazing_reflects_everything_and_tir() {
        let (fr, _) = dielectric(1e-4, 1.0, 1.5).unwrap();
        assert!(fr > 0.99);
        // From glass to air beyond the critical angle (41.8 degrees): total internal reflection.
        assert!(dielectric(45f32.to_radians().cos(), 1.5, 1.0).is_none());
        assert!(dielectric(30f32.to_radians().cos(), 1.5, 1.0).is_some());
        // Equal indices: no reflection.
        assert!(dielectric(0.3, 1.33, 1.33).unwrap().0.abs() < 1e-6);
    }

    #[test]
    fn conductor_limits() {
        // Normal incidence: ((n-1)^2 + k^2) / ((n+1)^2 + k^2).
        let (n, k) = (0.37, 2.82);
        let expected = ((n - 1.0f32).powi(2) + k * k) / ((n + 1.0f32).powi(2) + k * k);
        assert!((conductor(1.0, n, k) - expected).abs() < 1e-6);
        assert!(conductor(0.0, n, k) > 0.999);
        // k = 0 reduces to the dielectric value at normal incidence.
        assert!((conductor(1.0, 1.5, 0.0) - 0.04).abs() < 1e-6);
    }
}
