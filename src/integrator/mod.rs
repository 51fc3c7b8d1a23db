//! Integrators: what colour a camera ray brings back. A closed set ([`Integrator`]), chosen per
//! camera (or for every camera with `--integrator`), each in its own file and all reading the
//! same surfaces ([`surface::Surface`]), reflection models ([`crate::material`]) and lights
//! ([`crate::light`]).
//!
//! - [`whitted`]: the course's recursive model of HW1-HW3 (the default);
//! - [`path`]: the path tracer of HW6 (`Renderer` `PathTracing`);
//! - [`debug`]: views for finding what is wrong with a scene: shading normals, depth, albedo,
//!   uv, object ids, ambient occlusion (the views of the auxiliary outputs, [`crate::aov`]).
//!
//! Every integrator traces camera rays in packets of eight ([`Integrator::camera_packet`]);
//! packets are how rays are traced, not a second copy of the shading.

pub mod ctx;
pub mod debug;
pub mod path;
pub mod surface;
pub mod whitted;

pub use ctx::{LaneCtx, SampleCtx};
pub use path::PathParams;

use crate::geometry::packet::{LANES, RayPacket};
use crate::scene::Scene;
use crate::texture::RayCone;
use glam::Vec3;

/// Options of every integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Options {
    /// Ignore back faces for camera rays (never for shadow rays or rays inside dielectrics).
    pub cull_backfaces: bool,
    /// The firefly clamp (`--clamp`): a camera sample whose radiance exceeds this in some channel
    /// is scaled down until its largest channel is this (its hue kept). Biased: it trades the
    /// rare very bright samples of a path tracer for a darker, less noisy image. `None`: off.
    pub clamp: Option<f32>,
    /// The spread angle (radians) of a camera ray's cone, which trilinear textures take their
    /// footprint from ([`crate::texture::footprint`]); set per camera by the renderer. 0 reads
    /// them at their finest level.
    pub cone_spread: f32,
}

impl Options {
    /// The cone a camera ray starts with.
    #[inline(always)]
    pub fn camera_cone(&self) -> RayCone {
        RayCone::camera(self.cone_spread)
    }
}

impl Options {
    /// `l` under the firefly clamp.
    #[inline]
    pub fn clamped(&self, l: Vec3) -> Vec3 {
        match self.clamp {
            Some(max) if l.max_element() > max => l * (max / l.max_element()),
            _ => l,
        }
    }
}

/// The integrators glint has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// The course's recursive ray tracing model (HW1-HW3).
    #[default]
    Whitted,
    /// The shading normal on the viewer's side, `(n + 1) / 2` as RGB; background black.
    Normal,
    /// The material's diffuse reflectance where a camera ray first lands.
    Albedo,
    /// The distance to the first hit, from white (near) to black (a scene diagonal away).
    Depth,
    /// The first hit's texture coordinates, `(u, v, 0)` of their fractional parts as RGB.
    Uv,
    /// A colour per object of the scene file (per material where the scene was built without
    /// object ids: the pipeline gives them to scenes rendered with this view).
    Objects,
    /// The share of a cosine-weighted hemisphere above each first hit that is open within a
    /// tenth of the scene's size (one direction per camera sample).
    AmbientOcclusion,
    /// The path tracer, with its options.
    Path(PathParams),
}

impl Integrator {
    /// Every integrator, the path tracer with glint's recommended options.
    pub const ALL: [Integrator; 8] = [
        Integrator::Whitted,
        Integrator::Normal,
        Integrator::Albedo,
        Integrator::Depth,
        Integrator::Uv,
        Integrator::Objects,
        Integrator::AmbientOcclusion,
        Integrator::Path(PathParams::RECOMMENDED),
    ];

    /// The name `--integrator` takes.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Whitted => "whitted",
            Integrator::Normal => "normal",
            Integrator::Albedo => "albedo",
            Integrator::Depth => "depth",
            Integrator::Uv => "uv",
            Integrator::Objects => "objects",
            Integrator::AmbientOcclusion => "ao",
            Integrator::Path(_) => "path",
        }
    }

    pub fn by_name(name: &str) -> Option<Integrator> {
        Integrator::ALL.into_iter().find(|i| i.name() == name)
    }

    /// Radiance (in the course's 0-255 units) arriving along each active ray of a packet of
    /// camera rays.
    #[inline(always)]
    pub fn camera_packet(
        self,
        scene: &Scene,
        p: &RayPacket,
        opts: &Options,
        ctx: &LaneCtx,
        stats: &mut RayStats,
    ) -> [Vec3; LANES] {
        let mut out = match self {
            Integrator::Whitted => whitted::camera_packet(scene, p, opts, ctx, stats),
            Integrator::Normal => debug::normal_packet(scene, p, opts, stats),
            Integrator::Albedo => debug::albedo_packet(scene, p, opts, stats),
            Integrator::Depth => debug::depth_packet(scene, p, opts, stats),
            Integrator::Uv => debug::uv_packet(scene, p, opts, stats),
            Integrator::Objects => debug::objects_packet(scene, p, opts, stats),
            Integrator::AmbientOcclusion => debug::ao_packet(scene, p, opts, ctx, stats),
            Integrator::Path(params) => path::camera_packet(scene, p, &params, opts, ctx, stats),
        };
        if opts.clamp.is_some() {
            for l in &mut out {
                *l = opts.clamped(*l);
            }
        }
        out
    }
}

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
