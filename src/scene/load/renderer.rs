//! A camera's renderer: the course's `Renderer` (HW6) and the path tracer's options.
//!
//! ```json
//! "Camera": {..., "Renderer": "PathTracing",
//!            "RendererParams": "NextEventEstimation ImportanceSampling RussianRoulette MIS_BALANCE",
//!            "SplittingFactor": "5", "MinRecursionDepth": "3"}
//! ```
//! Without `Renderer` (or with `RayTracing`) the camera is ray traced ([`Integrator::Whitted`]).
//! `RendererParams` is any subset of its words in any order (case ignored; `MIS` asks for
//! glint's power heuristic, `SampleOneLight` for one light sample per vertex); a missing or empty list is uniform sampling without NEE or Russian
//! roulette (the course's default). `SplittingFactor` defaults to 1; `MinRecursionDepth` to the
//! scene's (`Scene.MinRecursionDepth`, as 2024 files place it), else 0. Unknown renderers and
//! words are warned about (the camera is ray traced, the word ignored); path-tracing options on a
//! ray-traced camera are warned as ignored.

use super::values::abbreviate;
use super::{Ctx, R};
use crate::integrator::path::{MAX_SPLITTING, PARAM_WORDS};
use crate::integrator::{Integrator, PathParams};
use crate::scene::tree::Node;

impl Ctx {
    /// The integrator of the camera `node`; `scene` gives the scene-level `MinRecursionDepth`.
    pub(super) fn renderer(&mut self, scene: &Node, node: &Node, path: &str) -> R<Integrator> {
        let name = match node.get("Renderer") {
            Some(r) => self.text(r, &format!("{path}.Renderer"))?.trim().to_string(),
            None => String::new(),
        };
        let traced = name.is_empty() || name.eq_ignore_ascii_case("raytracing") || name.eq_ignore_ascii_case("whitted");
        let path_traced = name.eq_ignore_ascii_case("pathtracing") || name.eq_ignore_ascii_case("path");
        if !traced && !path_traced {
            let d = self
                .diag(
                    node.get("Renderer"),
                    &format!("{path}.Renderer"),
                    format!("unknown renderer \"{}\"; the camera is ray traced", abbreviate(&name)),
                )
                .with_help("accepted: PathTracing, RayTracing");
            self.warn(d);
        }
        if !path_traced {
            for key in ["RendererParams", "SplittingFactor", "MinRecursionDepth"] {
                if let Some(n) = node.get(key) {
                    let d = self.diag(
                        Some(n),
                        &format!("{path}.{key}"),
                        format!("{key} is for path tracing (Renderer PathTracing); this camera is ray traced, so it is ignored"),
                    );
                    self.warn(d);
                }
            }
            return Ok(Integrator::Whitted);
        }
        let mut params = PathParams::default();
        if let Some(n) = node.get("RendererParams") {
            let ppath = format!("{path}.RendererParams");
            let text = self.text(n, &ppath)?.to_string();
            for word in params.parse_flags(&text) {
                let d = self
                    .diag(Some(n), &ppath, format!("unknown path tracing option \"{}\"; ignored", abbreviate(&word)))
                    .with_help(format!("accepted: {}", PARAM_WORDS.join(", ")));
                self.warn(d);
            }
        }
        if let Some(k) = self.opt_int(node, path, "SplittingFactor", 1, i64::from(MAX_SPLITTING))? {
            params.splitting = k as u32;
        }
        let scene_min = self.opt_int(scene, "Scene", "MinRecursionDepth", 0, i64::from(u32::MAX))?;
        let own_min = self.opt_int(node, path, "MinRecursionDepth", 0, i64::from(u32::MAX))?;
        params.min_depth = own_min.or(scene_min).unwrap_or(0) as u32;
        Ok(Integrator::Path(params))
    }
}
