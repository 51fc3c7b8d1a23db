//! `build`: turns a [`SceneDesc`] into the immutable, `Sync` [`Scene`] that rendering reads.
//!
//! PLY files are read here (through a [`GeometryCache`], so that frames of an animation that name
//! the same file share one mesh and its BVH), per-mesh BVHs are built in parallel, and the
//! top-level BVH is built over every finite object. Infinite planes are kept beside it.

use super::desc::{GeometryDesc, GeometrySource, SceneDesc, Settings};
use super::desc::{TextureDesc, TextureSource};
use super::ply;
use crate::accel::aabb::Aabb;
use crate::accel::bvh::Bvh;
use crate::camera::Camera;
use crate::error::{Diagnostic, Error, Result};
use crate::geometry::interaction::{Primitive, SurfaceInteraction, UvGeometry};
use crate::geometry::mesh::{Mesh, Shading};
use crate::geometry::object::{Object, ObjectHit, Shape};
use crate::geometry::plane::Plane;
use crate::geometry::transform::Transform;
use crate::geometry::{Ray, Tolerance};
use crate::light::{AreaLight, EnvMap, EnvironmentLight, Light};
use crate::material::Material;
use crate::texture::{Image, ImageTexture, Interpolation, MipPyramid, Texture, TextureMap};
use glam::{DMat4, Vec2, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Meshes read from PLY files, shared between the scenes of one run.
///
/// Every entry is keyed by its file's canonical path and [`FileStamp`], so that a process that
/// lives on (a Python session, a kept Ray worker) reads a file again once it has changed rather
/// than rendering what it held before.
#[derive(Default)]
pub struct GeometryCache {
    meshes: Mutex<HashMap<(FileKey, bool), Arc<Mesh>>>,
    /// Texture images, decoded once per run.
    images: Mutex<HashMap<FileKey, Arc<Image>>>,
    /// Mip pyramids of the images that trilinear maps read, built once per run.
    mips: Mutex<HashMap<FileKey, Arc<MipPyramid>>>,
}

impl GeometryCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets every mesh and image (a long-lived process starting on other work).
    pub fn clear(&self) {
        if let Ok(mut m) = self.meshes.lock() {
            m.clear();
        }
        if let Ok(mut i) = self.images.lock() {
            i.clear();
        }
        if let Ok(mut m) = self.mips.lock() {
            m.clear();
        }
    }
}

/// What tells one version of a file from the next: its modification time and length (`None`
/// where they cannot be read; reading the file then gives its error).
type FileStamp = Option<(std::time::SystemTime, u64)>;

/// A cache key: the file's canonical path (the path as given where it has none) and stamp.
type FileKey = (PathBuf, FileStamp);

fn file_key(path: &std::path::Path) -> FileKey {
    let stamp = std::fs::metadata(path).ok().and_then(|m| Some((m.modified().ok()?, m.len())));
    (std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()), stamp)
}

/// The renderable scene.
pub struct Scene {
    pub settings: Settings,
    pub tolerance: Tolerance,
    pub cameras: Vec<Camera>,
    pub ambient: Vec3,
    pub lights: Vec<Light>,
    /// The environment lights among `lights` (what rays that escape see).
    pub environments: Vec<EnvironmentLight>,
    /// The course's square area lights among `lights`: not geometry, but the path tracer's
    /// multiple importance sampling finds them along its rays ([`crate::integrator::path`]).
    pub squares: Vec<AreaLight>,
    /// A box around every emitter that rays can find, where they are all light meshes (no
    /// light sphere, environment or square light), a little larger than them: a ray that misses
    /// it brings no emission wherever it ends. `None` where that cannot be said.
    pub emitter_bounds: Option<Aabb>,
    pub materials: Vec<Material>,
    /// Finite objects, in top-level BVH slot order.
    pub objects: Vec<Object>,
    pub tlas: Bvh,
    pub planes: Vec<Plane>,
    /// Texture maps, the lists of them that textured materials name ([`Material::textures`]),
    /// and the map that replaces the background colour.
    pub textures: Vec<TextureMap>,
    pub texture_sets: Vec<TextureSet>,
    pub background_texture: Option<u32>,
    /// Triangles as placed in the world (instances counted each time).
    pub triangle_count: usize,
    /// Meshes, mesh instances and spheres in the file (`objects` may hold fewer: small scenes
    /// merge into one).
    pub file_objects: usize,
}

/// The texture maps of a textured material, in the order they apply.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TextureSet {
    /// Indices into the scene's texture maps.
    pub maps: Vec<u32>,
    /// Whether a map of the set reads a footprint (a trilinear image map): only then do hits
    /// work one out.
    pub footprint: bool,
}

/// The closest intersection of a ray with the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Index into `objects`, or into `planes` when `plane` is set.
    pub index: u32,
    pub plane: bool,
    pub local: ObjectHit,
}

/// Choices of the build that do not change the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuildOptions {
    /// Placed triangles up to which mesh objects are merged into one BVH (see [`MERGE_BUDGET`]).
    pub merge_budget: usize,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions { merge_budget: MERGE_BUDGET }
    }
}

/// Builds the scene with default options; also returns warnings found while reading meshes.
pub fn build(desc: &SceneDesc, cache: &GeometryCache) -> Result<(Scene, Vec<Diagnostic>)> {
    build_with(desc, cache, &BuildOptions::default())
}

/// Builds the scene.
pub fn build_with(desc: &SceneDesc, cache: &GeometryCache, opts: &BuildOptions) -> Result<(Scene, Vec<Diagnostic>)> {
    let built: Vec<Result<(Arc<Mesh>, Option<String>)>> =
        desc.geometries.par_iter().map(|g| geometry(g, cache)).collect();
    let mut meshes = Vec::with_capacity(built.len());
    let mut warnings = Vec::new();
    for (g, r) in desc.geometries.iter().zip(built) {
        let (mesh, warning) = r?;
        if let Some(message) = warning {
            warnings.push(Diagnostic {
                file: desc.file.clone(),
                loc: None,
                path: g.origin.clone(),
                message,
                help: None,
            });
        }
        meshes.push(mesh);
    }
    let transform = |m: &DMat4, origin: &str| -> Result<Option<Transform>> {
        if *m == DMat4::IDENTITY {
            return Ok(None);
        }
        match Transform::from_dmat4(*m) {
            Some(t) => Ok(Some(t)),
            None => Err(Error::Scene(vec![Diagnostic {
                file: desc.file.clone(),
                loc: None,
                path: origin.to_string(),
                message: "the composed transformation is singular".into(),
                help: None,
            }])),
        }
    };
    let mut objects = Vec::with_capacity(desc.meshes.len() + desc.spheres.len());
    for m in &desc.meshes {
        let mesh = meshes[m.geometry].clone();
        let transform = transform(&m.world_from_object, &desc.geometries[m.geometry].origin)?;
        objects.push(Object { shape: Shape::Mesh(mesh), material: m.material, transform, motion: m.motion });
    }
    let triangle_count: usize = objects.iter().map(Object::triangle_count).sum();
    for s in &desc.spheres {
        // A sphere under a similarity (rotation, uniform scale, translation) is a sphere in the
        // world: bake it there, so that it needs no transform per ray and can join the merge.
        // Not a textured one: its uv and tangents are those of its own space, which a rotation
        // (or mirroring) would lose.
        let textured = desc.materials.get(s.material as usize).is_some_and(|m| m.textures.is_some());
        let baked = if textured { None } else { similarity_scale(&s.world_from_object) };
        let (center, radius, m) = match baked {
            Some(k) => {
                let c = s.world_from_object.transform_point3(s.center.as_dvec3()).as_vec3();
                (c, (s.radius as f64 * k) as f32, DMat4::IDENTITY)
            }
            None => (s.center, s.radius, s.world_from_object),
        };
        let transform = transform(&m, "Objects.Sphere")?;
        objects.push(Object {
            shape: Shape::Sphere { center, radius },
            material: s.material,
            transform,
            motion: s.motion,
        });
    }
    // Static objects merge into fewer meshes (textured ones only with those sharing their space).
    let textured = |o: &Object| desc.materials.get(o.material as usize).is_some_and(|m| m.textures.is_some());
    let objects =
        if triangle_count <= opts.merge_budget { super::merge::merge_objects(objects, textured) } else { objects };
    let boxes: Vec<Aabb> = objects.iter().map(Object::bounds).collect();
    let tlas = Bvh::build(&boxes);
    let mut slots: Vec<Option<Object>> = objects.into_iter().map(Some).collect();
    let objects = tlas.order.iter().map(|&i| slots[i as usize].take().expect("BVH order is a permutation")).collect();
    let textures = textures(desc, cache)?;
    let environments = environments(desc, cache)?;
    // The file's lights, then those of emissive objects (their materials name them by index),
    // then environments: the file's lights keep their sample dimensions.
    let mut lights = desc.lights.clone();
    lights.extend(super::emitters::emitter_lights(desc, &meshes)?);
    lights.extend(environments.iter().cloned().map(Light::Environment));
    let texture_sets = desc
        .texture_sets
        .iter()
        .map(|maps| TextureSet {
            footprint: maps.iter().any(|&t| textures.get(t as usize).is_some_and(TextureMap::wants_footprint)),
            maps: maps.clone(),
        })
        .collect();
    let scene = Scene {
        settings: desc.settings.clone(),
        tolerance: Tolerance::new(desc.settings.intersection_epsilon),
        cameras: desc.cameras.clone(),
        ambient: desc.ambient,
        squares: lights.iter().filter_map(|l| if let Light::Area(a) = l { Some(*a) } else { None }).collect(),
        emitter_bounds: emitter_bounds(&lights),
        lights,
        environments,
        materials: desc.materials.clone(),
        objects,
        tlas,
        planes: desc.planes.clone(),
        textures,
        texture_sets,
        background_texture: desc.background_texture,
        triangle_count,
        file_objects: desc.meshes.len() + desc.spheres.len(),
    };
    Ok((scene, warnings))
}

/// [`Scene::emitter_bounds`] of a scene's lights: their light meshes' box, grown by a
/// thousandth of its size (and a millionth of its distance from the origin) against the
/// rounding of a slab test of rays that meet an emitter at its edge.
fn emitter_bounds(lights: &[Light]) -> Option<Aabb> {
    let mut b = Aabb::EMPTY;
    for light in lights {
        match light {
            Light::Mesh(m) => b = b.union(m.bounds()),
            Light::Point(_) | Light::Directional(_) | Light::Spot(_) => {}
            Light::Area(_) | Light::Sphere(_) | Light::Environment(_) => return None,
        }
    }
    if b.is_empty() {
        return Some(b);
    }
    let margin = (b.max - b.min).max_element() * 1e-3 + b.min.abs().max(b.max.abs()).max_element() * 1e-6;
    Some(Aabb::new(b.min - margin, b.max + margin))
}

/// Up to this many placed triangles, static mesh objects are merged into one world-space mesh
/// with one BVH (textured ones under a transform into one mesh per transform: [`super::merge`]):
/// overlapping objects and instances then cost no more than their triangles, where a two-level
/// BVH would traverse every overlapping instance. Above it, instances keep sharing their mesh (a
/// thousand instances of one mesh never copy its triangles).
pub const MERGE_BUDGET: usize = 1 << 20;

/// The scale `k` when `m` is a similarity (its linear part is `k` times a rotation, possibly
/// mirrored), to a relative 1e-9.
pub(crate) fn similarity_scale(m: &DMat4) -> Option<f64> {
    let l = glam::DMat3::from_mat4(*m);
    let g = l.transpose() * l;
    let k2 = (g.x_axis.x + g.y_axis.y + g.z_axis.z) / 3.0;
    let off = (g - glam::DMat3::from_diagonal(glam::DVec3::splat(k2))).to_cols_array();
    (k2 > 0.0 && k2.is_finite() && off.iter().all(|v| v.abs() <= 1e-9 * k2)).then(|| k2.sqrt())
}

/// The texture maps, with their images decoded (once per run: through the cache) in parallel.
fn textures(desc: &SceneDesc, cache: &GeometryCache) -> Result<Vec<TextureMap>> {
    let built: Vec<Result<TextureMap>> = desc.textures.par_iter().map(|t| texture(desc, t, cache)).collect();
    built.into_iter().collect()
}

fn texture(desc: &SceneDesc, t: &TextureDesc, cache: &GeometryCache) -> Result<TextureMap> {
    let texture = match &t.source {
        TextureSource::Checkerboard(c) => Texture::Checkerboard(*c),
        TextureSource::Perlin(p) => Texture::Perlin(*p),
        TextureSource::Image { path, interpolation } => {
            let image = cached_image(desc, cache, path, &format!("{}.ImageId", t.origin))?;
            let mips = (*interpolation == Interpolation::Trilinear).then(|| cached_mips(cache, path, &image));
            Texture::Image(ImageTexture { image, interpolation: *interpolation, mips })
        }
    };
    Ok(TextureMap { texture, decal: t.decal, normalizer: t.normalizer, bump_factor: t.bump_factor })
}

/// The environment lights, with their images decoded (once per run: through the cache) and their
/// importance distributions built, in parallel.
fn environments(desc: &SceneDesc, cache: &GeometryCache) -> Result<Vec<EnvironmentLight>> {
    let built: Vec<Result<EnvironmentLight>> = desc
        .environments
        .par_iter()
        .map(|e| {
            let image = cached_image(desc, cache, &e.path, &format!("{}.ImageId", e.origin))?;
            Ok(EnvironmentLight::new(EnvMap { image, mapping: e.mapping }, e.sampling))
        })
        .collect();
    built.into_iter().collect()
}

/// The image at `path`, decoded once per run; `origin` is what names it, for messages.
pub(crate) fn cached_image(
    desc: &SceneDesc,
    cache: &GeometryCache,
    path: &std::path::Path,
    origin: &str,
) -> Result<Arc<Image>> {
    let key = file_key(path);
    let cached = cache.images.lock().map_err(|_| Error::Render("image cache poisoned".into()))?.get(&key).cloned();
    if let Some(i) = cached {
        return Ok(i);
    }
    let image = Image::read(path).map_err(|why| {
        Error::Scene(vec![Diagnostic {
            file: desc.file.clone(),
            loc: None,
            path: origin.to_string(),
            message: format!("image {} {why}", path.display()),
            help: Some("images are PNG or JPEG files, or EXR, HDR or PFM images".into()),
        }])
    })?;
    let image = Arc::new(image);
    if let Ok(mut c) = cache.images.lock() {
        c.insert(key, image.clone());
    }
    Ok(image)
}

/// The mip pyramid of `image`, the image at `path`: built once per run.
fn cached_mips(cache: &GeometryCache, path: &std::path::Path, image: &Image) -> Arc<MipPyramid> {
    let key = file_key(path);
    if let Some(m) = cache.mips.lock().ok().and_then(|c| c.get(&key).cloned()) {
        return m;
    }
    // Built outside the lock (maps are built in parallel); two maps of one image racing here
    // both build it, and the first kept is what both use from then on.
    let built = Arc::new(MipPyramid::new(image));
    match cache.mips.lock() {
        Ok(mut c) => c.entry(key).or_insert(built).clone(),
        Err(_) => built,
    }
}

/// Builds (or fetches from the cache) one geometry; the string is a warning worth showing.
/// (The exporters read meshes through it too.)
pub fn geometry(g: &GeometryDesc, cache: &GeometryCache) -> Result<(Arc<Mesh>, Option<String>)> {
    match &g.source {
        GeometrySource::Inline { positions, triangles } => {
            let (mesh, dropped) = Mesh::new(positions.clone(), triangles.clone(), g.shading, None);
            let mesh = mesh.with_uvs(g.uvs.clone());
            let warning = (dropped > 0).then(|| format!("{dropped} zero-area triangle(s) skipped"));
            Ok((Arc::new(mesh), warning))
        }
        GeometrySource::Ply(path) => {
            let key = (file_key(path), g.shading == Shading::Smooth);
            if let Some(m) = cache.meshes.lock().map_err(|_| Error::Render("geometry cache poisoned".into()))?.get(&key)
            {
                return Ok((m.clone(), None));
            }
            let ply = ply::read_ply(path).map_err(|cause| Error::Ply {
                path: path.clone(),
                context: format!("{}.Faces._plyFile", g.origin),
                cause: Box::new(cause),
            })?;
            let positions: Vec<Vec3> = ply.positions.iter().map(|&p| Vec3::from(p)).collect();
            let normals = ply.normals.map(|n| n.into_iter().map(Vec3::from).collect());
            // A PLY file that carries normals is smooth.
            let shading = if normals.is_some() { Shading::Smooth } else { g.shading };
            let (mesh, dropped) = Mesh::new(positions, ply.triangles, shading, normals);
            let mesh = mesh.with_uvs(ply.uvs.map(|uv| uv.into_iter().map(Vec2::from).collect()));
            let mut notes = Vec::new();
            if ply.skipped_faces > 0 {
                notes.push(format!("{} degenerate face(s) skipped", ply.skipped_faces));
            }
            if ply.trailing_bytes > 0 {
                notes.push(format!("{} byte(s) after the body its header declares, ignored", ply.trailing_bytes));
            }
            if dropped > 0 {
                notes.push(format!("{dropped} zero-area triangle(s) skipped"));
            }
            let warning = (!notes.is_empty()).then(|| format!("{}: {}", path.display(), notes.join(", ")));
            let mesh = Arc::new(mesh);
            if let Ok(mut c) = cache.meshes.lock() {
                c.insert(key, mesh.clone());
            }
            Ok((mesh, warning))
        }
    }
}

impl Scene {
    /// The closest hit along the ray before `tmax`; `cull` ignores back faces.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmax: f32, cull: bool) -> Option<Hit> {
        let tol = self.tolerance.culling(cull);
        let mut best = self.nearest_plane(ray, tmax, tol);
        let tmax = best.map_or(tmax, |h| h.t);
        // A lone object (a small scene merged into one mesh) needs no top level: its own BVH's
        // root rejects what misses it.
        if let [only] = &self.objects[..] {
            if let Some(h) = only.intersect(ray, tmax, tol) {
                best = Some(Hit { t: h.t, index: 0, plane: false, local: h });
            }
            return best;
        }
        self.tlas.traverse(ray.o, ray.d, tmax, &mut |first: usize, count: usize, tmax: &mut f32| {
            for slot in first..first + count {
                if let Some(h) = self.objects[slot].intersect(ray, *tmax, tol) {
                    *tmax = h.t;
                    best = Some(Hit { t: h.t, index: slot as u32, plane: false, local: h });
                }
            }
            false
        });
        best
    }

    /// Whether anything blocks the ray before `tmax`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, tmax: f32) -> bool {
        let tol = self.tolerance;
        if self.plane_blocks(ray, tmax) {
            return true;
        }
        if let [only] = &self.objects[..] {
            return only.occluded(ray, tmax, tol);
        }
        self.tlas.traverse_any(ray.o, ray.d, tmax, &mut |first: usize, count: usize, tmax: &mut f32| {
            (first..first + count).any(|slot| self.objects[slot].occluded(ray, *tmax, tol))
        })
    }

    /// The closest hit on an infinite plane before `tmax`.
    #[inline]
    pub(super) fn nearest_plane(&self, ray: &Ray, tmax: f32, tol: Tolerance) -> Option<Hit> {
        let mut best = None;
        let mut tmax = tmax;
        for (i, p) in self.planes.iter().enumerate() {
            if let Some(t) = p.intersect(ray.o, ray.d, tmax, tol) {
                tmax = t;
                best = Some(Hit { t, index: i as u32, plane: true, local: ObjectHit { t, slot: 0, u: 0.0, v: 0.0 } });
            }
        }
        best
    }

    /// Whether an infinite plane blocks the ray before `tmax`.
    #[inline]
    pub(super) fn plane_blocks(&self, ray: &Ray, tmax: f32) -> bool {
        self.planes.iter().any(|p| p.intersect(ray.o, ray.d, tmax, self.tolerance).is_some())
    }

    /// What a ray that hits nothing sees, `depth` bounces from the camera: the environment
    /// lights' radiance along it at any depth (`../shared/FORMAT-HW4-6.md` section 2.6: the
    /// references' backgrounds and mirror reflections show the map); without one, the
    /// background ([`Scene::background`]) for camera rays and black for the others.
    #[inline(always)]
    pub fn escaped(&self, ray: &Ray, depth: u32) -> Vec3 {
        if !self.environments.is_empty() {
            self.environment_radiance(ray)
        } else if depth == 0 {
            self.background(ray)
        } else {
            Vec3::ZERO
        }
    }

    /// The environment lights' radiance along `ray` (`ray.d` a unit direction).
    #[inline(never)]
    pub fn environment_radiance(&self, ray: &Ray) -> Vec3 {
        let d = ray.d.normalize();
        self.environments.iter().map(|e| e.le(d)).sum()
    }

    /// What a camera ray that hits nothing sees: the background colour, or the `replace_background`
    /// texture as the near plane's (u, v from the near plane's left and top edges, pixel (i, j) of a
    /// W x H image at u = i / W, v = j / H for every sample of the pixel: galactica's bilinear 1280 x 720 galaxy on its
    /// 1280 x 720 film shows each texel 1:1 in the reference), its raw texels as
    /// radiance, like BackgroundColor (galactica's has no Normalizer, which would make it
    /// black: its reference shows the image as it is). The camera is the
    /// one the ray leaves from (the first, for rays of a lens).
    #[inline]
    pub fn background(&self, ray: &Ray) -> Vec3 {
        match self.background_texture {
            None => self.settings.background,
            Some(t) => self.background_texel(t, ray),
        }
    }

    #[cold]
    fn background_texel(&self, t: u32, ray: &Ray) -> Vec3 {
        let Some(cam) = self.cameras.iter().find(|c| c.position == ray.o).or(self.cameras.first()) else {
            return self.settings.background;
        };
        let along = -ray.d.dot(cam.w);
        if along <= 0.0 {
            return self.settings.background;
        }
        let s = ray.d * (cam.near_distance / along);
        let [l, r, b, top] = cam.near_plane;
        let uv = Vec2::new((s.dot(cam.u) - l) / (r - l), (top - s.dot(cam.v)) / (top - b));
        // One lookup per pixel, whichever sample of the pixel the ray is, and from the pixel's
        // corner, not its centre: pixel (i, j) reads the texture at (i / W, j / H), so that an
        // image the size of the film shows texel (i, j) whatever the interpolation. Measured:
        // galactica_dynamic's reference (100 samples) has exactly the background of
        // galactica_static's (1 sample), texel for texel; a lookup per sample blurs it.
        let size = Vec2::new(cam.width as f32, cam.height as f32);
        let uv = (uv * size).floor().clamp(Vec2::ZERO, size - 1.0) / size;
        let map = &self.textures[t as usize];
        // A trilinear background averages what a pixel covers: a texel per pixel of the film.
        let footprint = if map.wants_footprint() { 1.0 / (size.x * size.y).sqrt() } else { 0.0 };
        map.background(crate::texture::Lookup { uv, p: ray.o + ray.d, footprint })
    }

    /// The surface at a hit: where, which way it faces, and what it is. Its parameterisation
    /// (uv and tangents) costs more (a sphere's takes two inverse trigonometric functions) and
    /// only textures read it: [`Scene::uv_geometry`] gives it.
    #[inline(always)]
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let p = ray.at(hit.t);
        let primitive = Primitive { index: hit.index, plane: hit.plane, slot: hit.local.slot };
        if hit.plane {
            let pl = &self.planes[hit.index as usize];
            return SurfaceInteraction {
                p,
                ng: pl.normal,
                ns: pl.normal,
                material: pl.material,
                primitive,
                light: None,
            };
        }
        let obj = &self.objects[hit.index as usize];
        let (ng, ns) = obj.normals(ray, &hit.local);
        SurfaceInteraction { p, ng, ns, material: obj.material_at(hit.local.slot), primitive, light: None }
    }

    /// The material of the surface at a hit (what [`Scene::interaction`] names, without the
    /// rest of it).
    #[inline(always)]
    pub fn hit_material(&self, hit: &Hit) -> &Material {
        let m = if hit.plane {
            self.planes[hit.index as usize].material
        } else {
            self.objects[hit.index as usize].material_at(hit.local.slot)
        };
        &self.materials[m as usize]
    }

    /// The surface parameterisation at a hit (see [`crate::geometry::interaction`]).
    #[inline(always)]
    pub fn uv_geometry(&self, ray: &Ray, hit: &Hit) -> UvGeometry {
        let g = if hit.plane {
            self.planes[hit.index as usize].geometry(ray.at(hit.t))
        } else {
            self.objects[hit.index as usize].geometry(ray, &hit.local)
        };
        UvGeometry { p_object: g.p, uv: g.uv, dpdu: g.dpdu, dpdv: g.dpdv }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Shading;
    use crate::geometry::transform::build as xf;
    use crate::scene::desc::{MeshObjectDesc, SphereDesc};

    struct Lcg(u64);
    impl Lcg {
        fn f(&mut self) -> f32 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 40) as f32) / (1u64 << 24) as f32
        }
        fn v(&mut self, s: f32) -> Vec3 {
            Vec3::new(self.f() - 0.5, self.f() - 0.5, self.f() - 0.5) * s
        }
    }

    fn empty_desc() -> SceneDesc {
        SceneDesc {
            file: PathBuf::from("test.json"),
            settings: Settings {
                background: Vec3::ZERO,
                shadow_epsilon: 1e-3,
                intersection_epsilon: 1e-6,
                max_recursion_depth: 1,
            },
            cameras: Vec::new(),
            ambient: Vec3::ZERO,
            lights: Vec::new(),
            materials: Vec::new(),
            geometries: Vec::new(),
            meshes: Vec::new(),
            spheres: Vec::new(),
            planes: Vec::new(),
            plane_origins: Vec::new(),
            emitters: Vec::new(),
            textures: Vec::new(),
            texture_sets: Vec::new(),
            background_texture: None,
            environments: Vec::new(),
            warnings: Vec::new(),
        }
    }

    /// Two random meshes instanced 40 times under random transforms, plus transformed spheres.
    fn random_scene(r: &mut Lcg) -> SceneDesc {
        let mut desc = empty_desc();
        for _ in 0..2 {
            let positions: Vec<Vec3> = (0..60).map(|_| r.v(2.0)).collect();
            let triangles = (0..20).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
            desc.geometries.push(GeometryDesc {
                source: GeometrySource::Inline { positions, triangles },
                shading: Shading::Flat,
                origin: "Objects.Mesh".into(),
                uvs: None,
            });
        }
        let random_m = |r: &mut Lcg| {
            let t = r.v(12.0);
            let axis = r.v(1.0) + Vec3::splat(0.01);
            let s = [0.3 + r.f() as f64, 0.3 + r.f() as f64, 0.3 + r.f() as f64];
            xf::translation(t.as_dvec3().into())
                * xf::rotation(r.f() as f64 * 360.0, axis.as_dvec3().into())
                * xf::scaling(s)
        };
        for i in 0..40 {
            let world_from_object = random_m(r);
            desc.meshes.push(MeshObjectDesc {
                geometry: i % 2,
                material: i as u32,
                world_from_object,
                motion: Vec3::ZERO,
                origin: Default::default(),
            });
        }
        for i in 0..10 {
            // Even spheres stay spheres in the world (uniform scale, once mirrored): those bake
            // into world space and join the merge; odd ones are ellipsoids.
            let world_from_object = if i % 2 == 0 {
                let k = 0.5 + r.f() as f64;
                let mirror = if i == 4 { -1.0 } else { 1.0 };
                xf::translation(r.v(12.0).as_dvec3().into())
                    * xf::rotation(r.f() as f64 * 360.0, (r.v(1.0) + Vec3::splat(0.01)).as_dvec3().into())
                    * xf::scaling([k * mirror, k, k])
            } else {
                random_m(r)
            };
            desc.spheres.push(SphereDesc {
                center: r.v(1.0),
                radius: 0.2 + r.f(),
                material: 100 + i,
                world_from_object,
                motion: Vec3::ZERO,
                origin: Default::default(),
            });
        }
        desc
    }

    /// The closest hit by testing every triangle and sphere in world space.
    fn brute_force(desc: &SceneDesc, ray: &Ray) -> Option<(f32, u32)> {
        let tol = Tolerance::new(desc.settings.intersection_epsilon);
        let mut best: Option<(f32, u32)> = None;
        let mut consider = |t: f32, m: u32| {
            if best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, m));
            }
        };
        for m in &desc.meshes {
            let GeometrySource::Inline { positions, triangles } = &desc.geometries[m.geometry].source else { continue };
            let w = m.world_from_object.as_mat4();
            for t in triangles {
                let [a, b, c] = t.map(|i| w.transform_point3(positions[i as usize]));
                let tri = crate::geometry::triangle::TriAccel::new(a, b, c);
                if let Some((t, _, _)) = tri.intersect(ray.o, ray.d, f32::INFINITY, tol) {
                    consider(t, m.material);
                }
            }
        }
        for s in &desc.spheres {
            let x = Transform::from_dmat4(s.world_from_object).unwrap();
            let (o, d) = (x.point_to_object(ray.o), x.vector_to_object(ray.d));
            if let Some(t) = crate::geometry::sphere::intersect_sphere(s.center, s.radius, o, d, f32::INFINITY, tol) {
                consider(t, s.material);
            }
        }
        best
    }

    #[test]
    fn two_level_and_merged_bvhs_agree_with_brute_force() {
        let mut r = Lcg(2024);
        for _scene in 0..4 {
            let desc = random_scene(&mut r);
            let cache = GeometryCache::new();
            let two_level = build_with(&desc, &cache, &BuildOptions { merge_budget: 0 }).unwrap().0;
            assert_eq!(two_level.objects.len(), 50, "instances stay separate objects");
            let merged = build(&desc, &cache).unwrap().0;
            assert_eq!(merged.objects.len(), 6, "meshes and spheres merge, ellipsoids stay");
            for _ in 0..400 {
                let o = r.v(40.0);
                let ray = Ray::new(o, (r.v(10.0) - o).normalize());
                let expected = brute_force(&desc, &ray);
                for scene in [&two_level, &merged] {
                    let got = scene.intersect(&ray, f32::INFINITY, false).map(|h| {
                        let it = scene.interaction(&ray, &h);
                        (h.t, it.material)
                    });
                    match (expected, got) {
                        (None, None) => {}
                        (Some((te, me)), Some((tg, mg))) => {
                            assert!((te - tg).abs() <= 1e-3 * te.max(1.0), "t {te} vs {tg}");
                            // Near-ties between two surfaces may resolve either way.
                            if (te - tg).abs() < 1e-5 * te.max(1.0) {
                                assert_eq!(me, mg);
                            }
                        }
                        other => panic!("brute force and BVH disagree: {other:?}"),
                    }
                }
            }
        }
    }

    #[test]
    fn packets_get_what_single_rays_get() {
        use crate::geometry::packet::{F8, LANES, RayPacket};
        use crate::geometry::plane::Plane;
        let mut r = Lcg(99);
        for round in 0..6 {
            let mut desc = random_scene(&mut r);
            let moving = round >= 4;
            if moving {
                // Motion blur: every third mesh and sphere moves, and each lane has its own time.
                for m in desc.meshes.iter_mut().step_by(3) {
                    m.motion = r.v(3.0);
                }
                for s in desc.spheres.iter_mut().step_by(3) {
                    s.motion = r.v(3.0);
                }
            }
            if round % 2 == 0 && !moving {
                // Without ellipsoids the scene merges into one mesh, a lone object: no top level.
                desc.spheres.retain(|s| s.material % 2 == 0);
                desc.planes.push(Plane::new(Vec3::new(0.0, -3.0, 0.0), Vec3::Y, 7));
            }
            let (scene, _) = build(&desc, &GeometryCache::new()).unwrap();
            assert_eq!(scene.objects.len() == 1, round % 2 == 0 && !moving);
            let mut hits = 0;
            for k in 0..300 {
                // Nearly parallel rays from nearby origins (a pixel's samples), or any rays.
                let (o, aim) = (r.v(40.0), r.v(10.0));
                let spread = if k % 3 == 0 { 30.0 } else { 0.3 };
                let rays: Vec<Ray> = (0..LANES)
                    .map(|_| {
                        let o = o + r.v(spread * 0.1);
                        let mut ray = Ray::new(o, (aim + r.v(spread) - o).normalize());
                        ray.time = if moving { r.f() } else { 0.0 };
                        ray
                    })
                    .collect();
                let active = if k % 5 == 0 { 0b1011_0110 } else { 0xff };
                let p = RayPacket::new(&rays, active);
                for cull in [false, true] {
                    let got = scene.intersect_packet(&p, cull);
                    // The baseline build of the lanes, which this CPU may not use by itself.
                    assert_eq!(scene.intersect_packet_in::<F8>(&p, cull), got, "round {round}, packet {k}");
                    for (i, ray) in rays.iter().enumerate() {
                        let want =
                            if active & (1 << i) != 0 { scene.intersect(ray, f32::INFINITY, cull) } else { None };
                        assert_eq!(got[i], want, "round {round}, packet {k}, lane {i}");
                        hits += want.is_some() as usize;
                    }
                }
                let tmax: [f32; LANES] = std::array::from_fn(|_| r.f() * 60.0);
                let blocked = scene.occluded_packet(&p, &tmax);
                assert_eq!(scene.occluded_packet_in::<F8>(&p, &tmax), blocked, "round {round}, packet {k}");
                for (i, ray) in rays.iter().enumerate() {
                    let want = active & (1 << i) != 0 && scene.occluded(ray, tmax[i]);
                    assert_eq!(blocked & (1 << i) != 0, want, "round {round}, packet {k}, lane {i}");
                }
            }
            assert!(hits > 500, "{hits}");
        }
    }

    #[test]
    fn similarities_are_recognised() {
        let rot = xf::rotation(33.0, [1.0, 2.0, 3.0]);
        let k = |m: DMat4| similarity_scale(&m);
        assert_eq!(k(DMat4::IDENTITY), Some(1.0));
        assert!((k(xf::translation([1.0, 2.0, 3.0]) * rot * xf::scaling([2.0; 3])).unwrap() - 2.0).abs() < 1e-12);
        assert!((k(rot * xf::scaling([-0.5, 0.5, 0.5])).unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(k(rot * xf::scaling([1.0, 1.0, 1.01])), None);
        assert_eq!(k(xf::scaling([0.0; 3])), None);
    }

    #[test]
    fn instances_share_their_mesh() {
        let mut r = Lcg(7);
        let desc = random_scene(&mut r);
        let (scene, _) = build_with(&desc, &GeometryCache::new(), &BuildOptions { merge_budget: 0 }).unwrap();
        let meshes: Vec<*const Mesh> = scene
            .objects
            .iter()
            .filter_map(|o| match &o.shape {
                Shape::Mesh(m) => Some(Arc::as_ptr(m)),
                _ => None,
            })
            .collect();
        let mut unique = meshes.clone();
        unique.sort();
        unique.dedup();
        assert_eq!((meshes.len(), unique.len()), (40, 2));
    }

    #[test]
    fn mirrored_instances_keep_their_front_when_merged() {
        // One triangle facing +z, placed as is and mirrored in x (scale -1 1 1), far apart.
        let source =
            GeometrySource::Inline { positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y], triangles: vec![[0, 1, 2]] };
        hit_as_is_and_mirrored(source, Vec2::new(0.2, 0.2), |budget, x, it, _| {
            // Mirroring in x keeps a +z normal +z.
            assert!((it.ng - Vec3::Z).length() < 1e-5, "budget {budget}, x {x}: {:?}", it.ng);
        });
    }

    /// A triangle of `source` (corners (0,0,0), (1,0,0), (0,1,0) facing +z) placed as is and
    /// mirrored in x at x = -5, built merged into one BVH and not: `check(budget, x, it)` sees the
    /// hit of a ray down -z through local `at` on each copy.
    fn hit_as_is_and_mirrored(
        source: GeometrySource,
        at: Vec2,
        check: impl Fn(usize, f32, &SurfaceInteraction, &UvGeometry),
    ) {
        let mut desc = empty_desc();
        desc.geometries.push(GeometryDesc { source, shading: Shading::Flat, origin: "Objects.Mesh".into(), uvs: None });
        let mirror = xf::translation([-5.0, 0.0, 0.0]) * xf::scaling([-1.0, 1.0, 1.0]);
        for m in [DMat4::IDENTITY, mirror] {
            desc.meshes.push(MeshObjectDesc {
                geometry: 0,
                material: 0,
                world_from_object: m,
                motion: Vec3::ZERO,
                origin: Default::default(),
            });
        }
        for budget in [0, MERGE_BUDGET] {
            let (scene, _) = build_with(&desc, &GeometryCache::new(), &BuildOptions { merge_budget: budget }).unwrap();
            for x in [at.x, -5.0 - at.x] {
                let ray = Ray::new(Vec3::new(x, at.y, 3.0), -Vec3::Z);
                let hit = scene.intersect(&ray, f32::INFINITY, false).unwrap();
                check(budget, x, &scene.interaction(&ray, &hit), &scene.uv_geometry(&ray, &hit));
            }
        }
    }

    /// A PLY triangle (0,0,0), (1,0,0), (0,1,0) with per-vertex u v (0.1 0.2, 0.9 0.2, 0.1 1.0), in
    /// a temporary directory of its own (`name` tells the tests' apart): the directory and file.
    fn uv_triangle_ply(name: &str) -> (PathBuf, PathBuf) {
        let dir = std::env::temp_dir().join(format!("glint-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ply = dir.join("tri.ply");
        std::fs::write(
            &ply,
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
             property float u\nproperty float v\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
             0 0 0 0.1 0.2\n1 0 0 0.9 0.2\n0 1 0 0.1 1.0\n3 0 1 2\n",
        )
        .unwrap();
        (dir, ply)
    }

    #[test]
    fn a_cache_reads_a_file_again_once_it_has_changed() {
        // One cache (a Python session's, a kept Ray worker's) over two versions of a PLY: the
        // second build sees the second version, and an unchanged file is not read again.
        let (dir, ply) = uv_triangle_ply("stamp");
        let mut desc = empty_desc();
        desc.geometries.push(GeometryDesc {
            source: GeometrySource::Ply(ply.clone()),
            shading: Shading::Flat,
            origin: "Objects.Mesh".into(),
            uvs: None,
        });
        desc.meshes.push(MeshObjectDesc {
            geometry: 0,
            material: 0,
            world_from_object: xf::translation([0.0, 0.0, 0.0]),
            motion: Vec3::ZERO,
            origin: Default::default(),
        });
        let cache = GeometryCache::new();
        let mesh = |cache: &GeometryCache| geometry(&desc.geometries[0], cache).unwrap().0;
        let first = mesh(&cache);
        assert!(Arc::ptr_eq(&first, &mesh(&cache)), "an unchanged file is read once");
        // The same triangle and a second one: a longer file.
        std::fs::write(
            &ply,
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
             element face 2\nproperty list uchar int vertex_indices\nend_header\n\
             0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n",
        )
        .unwrap();
        let second = mesh(&cache);
        assert_eq!((first.triangle_count(), second.triangle_count()), (1, 2));
        let (scene, _) = build(&desc, &cache).unwrap();
        assert_eq!(scene.triangle_count, 2);
        cache.clear();
        assert!(!Arc::ptr_eq(&second, &mesh(&cache)), "a cleared cache reads the file again");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn textured_meshes_under_transforms_read_their_own_space_merged_or_not() {
        // A textured triangle with uvs under a scaling and a translation, beside an untextured
        // one in the world: merged into one mesh, a hit on the first still reports its point in
        // the triangle's own space (what solid textures read), its uv and its world tangents.
        let (dir, ply) = uv_triangle_ply("space");
        let mut desc = empty_desc();
        desc.materials = vec![Material::default(), Material { textures: Some(0), ..Material::default() }];
        desc.geometries.push(GeometryDesc {
            source: GeometrySource::Ply(ply),
            shading: Shading::Flat,
            origin: "Objects.Mesh".into(),
            uvs: None,
        });
        let placed = xf::translation([4.0, 1.0, -2.0]) * xf::scaling([1.8, 0.5, 1.0]);
        for (material, m) in [(1, placed), (0, xf::translation([-5.0, 0.0, 0.0]))] {
            desc.meshes.push(MeshObjectDesc {
                geometry: 0,
                material,
                world_from_object: m,
                motion: Vec3::ZERO,
                origin: Default::default(),
            });
        }
        for (budget, objects) in [(0, 2), (MERGE_BUDGET, 1)] {
            let (scene, _) = build_with(&desc, &GeometryCache::new(), &BuildOptions { merge_budget: budget }).unwrap();
            assert_eq!(scene.objects.len(), objects, "budget {budget}");
            // Down -z through the object-space point (0.25, 0.5, 0).
            let ray = Ray::new(Vec3::new(4.0 + 1.8 * 0.25, 1.0 + 0.5 * 0.5, 3.0), -Vec3::Z);
            let hit = scene.intersect(&ray, f32::INFINITY, false).unwrap();
            let it = scene.interaction(&ray, &hit);
            let g = scene.uv_geometry(&ray, &hit);
            assert_eq!(it.material, 1, "budget {budget}");
            assert!((g.p_object - Vec3::new(0.25, 0.5, 0.0)).length() < 1e-5, "budget {budget}: {}", g.p_object);
            assert!((g.uv - Vec2::new(0.3, 0.6)).length() < 1e-5, "budget {budget}: {}", g.uv);
            // u runs along object x (0.8 of it per unit): 1.8 / 0.8 world units per unit of u.
            assert!((g.dpdu - Vec3::new(1.8 / 0.8, 0.0, 0.0)).length() < 1e-4, "budget {budget}: {}", g.dpdu);
            assert!((it.ng - Vec3::Z).length() < 1e-5, "budget {budget}: {}", it.ng);
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn ply_uvs_survive_instancing_and_the_merge() {
        // A PLY triangle with per-vertex u v, placed as is and mirrored in x far away: both
        // copies report the uv of the point they are hit at, merged into one BVH or not.
        let (dir, ply) = uv_triangle_ply("uv");
        hit_as_is_and_mirrored(GeometrySource::Ply(ply), Vec2::new(0.25, 0.5), |budget, x, _, g| {
            // At local (0.25, 0.5): u = 0.1 + 0.8 * 0.25, v = 0.2 + 0.8 * 0.5.
            assert!((g.uv - Vec2::new(0.3, 0.6)).length() < 1e-5, "budget {budget}, x {x}: {}", g.uv);
        });
        std::fs::remove_dir_all(&dir).ok();
    }
}
