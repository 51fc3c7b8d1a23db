//! Integrators: what colour a ray brings back. HW1-HW3 use the course's recursive (Whitted-style)
//! model; path tracing arrives with HW6.

pub mod whitted;

/// Per-thread counters, merged after rendering.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RayStats {
    /// Closest-hit rays (camera, reflection, refraction).
    pub rays: u64,
    /// Any-hit rays towards lights.
    pub shadow_rays: u64,
    /// Samples that came out NaN or infinite (zeroed).
    pub bad_samples: u64,
}

impl RayStats {
    pub fn merge(&mut self, o: &RayStats) {
        self.rays += o.rays;
        self.shadow_rays += o.shadow_rays;
        self.bad_samples += o.bad_samples;
    }
    pub fn total(&self) -> u64 {
        self.rays + self.shadow_rays
    }
}
