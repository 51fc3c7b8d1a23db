//! The keyword options of `glint.render` and `glint.develop`, by the names and values the
//! `glint` command line's flags take (`sampler="jittered"`, `filter="gaussian"`, ...), as the
//! library's options.

use glint::camera::Aperture;
use glint::develop::{DevelopOptions, Photographic, Tonemap};
use glint::integrator::{Integrator, PathParams};
use glint::pipeline;
use glint::render::Quantize;
use glint::sampling::SamplerKind;
use glint::sampling::filter::Filter;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// What `glint.render` takes besides the scene and camera.
#[derive(Debug, Clone, Default)]
pub struct RenderArgs {
    pub spp: Option<u32>,
    pub seed: Option<u32>,
    pub sampler: Option<String>,
    pub filter: Option<String>,
    pub renderer: Option<String>,
    pub aperture: Option<String>,
    pub cull_backfaces: bool,
    pub strict: bool,
}

fn bad(what: &str, value: &str, choices: &str) -> PyErr {
    PyValueError::new_err(format!("{what}={value:?}: expected one of {choices}"))
}

impl RenderArgs {
    pub fn options(&self) -> PyResult<pipeline::Options> {
        let mut opts = pipeline::Options { strict: self.strict, ..Default::default() };
        let r = &mut opts.render;
        r.spp = self.spp;
        r.seed = self.seed.unwrap_or(0);
        r.trace.cull_backfaces = self.cull_backfaces;
        if let Some(name) = &self.sampler {
            let names: Vec<&str> = SamplerKind::ALL.iter().map(|k| k.name()).collect();
            r.sampler = (SamplerKind::ALL.into_iter().find(|k| k.name() == name))
                .ok_or_else(|| bad("sampler", name, &names.join(", ")))?;
        }
        if let Some(name) = &self.filter {
            r.filter = Filter::by_name(name).ok_or_else(|| bad("filter", name, "box, gaussian, tent, mitchell"))?;
        }
        r.integrator = match self.renderer.as_deref() {
            None => None,
            Some("whitted") => Some(Integrator::Whitted),
            Some("path") => Some(Integrator::Path(PathParams::RECOMMENDED)),
            Some(other) => return Err(bad("renderer", other, "whitted, path")),
        };
        opts.aperture = match self.aperture.as_deref() {
            None | Some("square") => None,
            Some("disk") => Some(Aperture::Disk),
            Some(other) => return Err(bad("aperture", other, "square, disk")),
        };
        Ok(opts)
    }
}

/// What `glint.develop` takes besides the film.
pub struct DevelopArgs<'a> {
    pub tonemap: &'a str,
    pub quantize: &'a str,
    pub key: f32,
    pub burn: f32,
    pub saturation: f32,
    pub gamma: f32,
}

impl DevelopArgs<'_> {
    pub fn options(&self) -> PyResult<DevelopOptions> {
        let p = Photographic { key: self.key, burn: self.burn, saturation: self.saturation, gamma: self.gamma };
        let tonemap = match self.tonemap {
            "clamp" => Tonemap::Clamp,
            "photographic" => Tonemap::Photographic(p),
            "filmic" => Tonemap::Filmic(p),
            "aces" => Tonemap::Aces(p),
            other => return Err(bad("tonemap", other, "clamp, photographic, filmic, aces")),
        };
        let quantize = match self.quantize {
            "truncate" => Quantize::Truncate,
            "round" => Quantize::Round,
            other => return Err(bad("quantize", other, "truncate, round")),
        };
        Ok(DevelopOptions { tonemap, quantize })
    }
}
