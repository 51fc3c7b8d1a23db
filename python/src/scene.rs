//! `glint.Scene`: a scene file loaded (read and checked) and, on first need, built (meshes read,
//! BVHs built), through the library's pipeline. What the file holds (cameras, image names,
//! object and light counts) is known from loading alone, so a driver can plan a batch without
//! building anything.

use crate::errors::scene_error;
use glint::develop::DevelopOptions;
use glint::pipeline::{self, Failure, Loaded, Outputs, Prepared, output_path};
use glint::scene::GeometryCache;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

/// Meshes and texture images, read once per process and shared by every scene that names them
/// (the frames of an animation, the tiles of a frame): a process keeps them until it ends, until
/// their files change (the cache's keys hold each file's modification time and length), or until
/// `clear_cache`.
pub fn cache() -> &'static GeometryCache {
    static CACHE: OnceLock<GeometryCache> = OnceLock::new();
    CACHE.get_or_init(GeometryCache::new)
}

/// One camera of a scene, as the file describes it.
#[pyclass(frozen, module = "glint", get_all)]
#[derive(Clone)]
pub struct Camera {
    /// The camera's index in the scene (0 first).
    pub index: usize,
    /// Its `ImageName` as written in the scene.
    pub image_name: String,
    /// The file `glint render` writes its image to (only the name: outputs go into one directory).
    pub output: Option<String>,
    pub width: u32,
    pub height: u32,
    /// Samples per pixel (`NumSamples`).
    pub spp: u32,
}

#[pymethods]
impl Camera {
    fn __repr__(&self) -> String {
        format!("Camera({}, {:?}, {}x{}, spp={})", self.index, self.image_name, self.width, self.height, self.spp)
    }
}

/// Where a scene is between loading and building.
enum Stage {
    Loaded(Box<Loaded>),
    Built(Arc<Prepared>),
    Failed(Failure),
    /// (Only while a build runs.)
    Building,
}

/// A scene file, loaded.
#[pyclass(frozen, module = "glint")]
pub struct Scene {
    file: PathBuf,
    cameras: Vec<Camera>,
    /// The cameras as the file describes them (what writing their images needs).
    described: Vec<glint::camera::Camera>,
    counts: Vec<(&'static str, usize)>,
    warnings: Vec<glint::Diagnostic>,
    stage: Mutex<Stage>,
    options: pipeline::Options,
}

impl Scene {
    pub fn load(file: PathBuf, opts: &pipeline::Options) -> Result<Scene, Failure> {
        let loaded = pipeline::load(&file, opts)?;
        let d = &loaded.desc;
        let cameras = (d.cameras.iter().enumerate())
            .map(|(index, c)| Camera {
                index,
                image_name: c.image_name.clone(),
                output: output_path(std::path::Path::new(""), &c.image_name)
                    .ok()
                    .map(|p| p.to_string_lossy().into_owned()),
                width: c.width,
                height: c.height,
                spp: c.samples,
            })
            .collect();
        let counts = vec![
            ("meshes", d.meshes.len()),
            ("spheres", d.spheres.len()),
            ("planes", d.planes.len()),
            ("emitters", d.emitters.len()),
            ("lights", d.lights.len() + d.environments.len()),
            ("materials", d.materials.len()),
            ("textures", d.textures.len()),
        ];
        let warnings = loaded.warnings.clone();
        let described = d.cameras.clone();
        Ok(Scene {
            file,
            cameras,
            described,
            counts,
            warnings,
            stage: Mutex::new(Stage::Loaded(Box::new(loaded))),
            options: *opts,
        })
    }

    /// The built scene, building it on first use (once; later calls wait for it). Call without
    /// the GIL: building reads meshes.
    pub fn prepared(&self) -> Result<Arc<Prepared>, Failure> {
        let mut stage = self.stage.lock().unwrap_or_else(|p| p.into_inner());
        match std::mem::replace(&mut *stage, Stage::Building) {
            Stage::Loaded(loaded) => match pipeline::build_scene(*loaded, cache(), &self.options) {
                Ok(p) => {
                    let p = Arc::new(p);
                    *stage = Stage::Built(p.clone());
                    Ok(p)
                }
                Err(f) => {
                    *stage = Stage::Failed(f.clone());
                    Err(f)
                }
            },
            Stage::Built(p) => {
                *stage = Stage::Built(p.clone());
                Ok(p)
            }
            Stage::Failed(f) => {
                *stage = Stage::Failed(f.clone());
                Err(f)
            }
            Stage::Building => unreachable!("the lock is held while building"),
        }
    }

    pub fn camera_index(&self, camera: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
        let Some(camera) = camera else { return Ok(0) };
        if let Ok(i) = camera.extract::<usize>() {
            if i < self.cameras.len() {
                return Ok(i);
            }
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "camera {i}: the scene has {} camera(s)",
                self.cameras.len()
            )));
        }
        let name: String = camera.extract()?;
        (self.cameras.iter().position(|c| c.image_name == name || c.output.as_deref() == Some(name.as_str())))
            .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err(format!("no camera has the ImageName {name:?}")))
    }

    pub fn cameras_ref(&self) -> &[Camera] {
        &self.cameras
    }

    pub fn file(&self) -> &std::path::Path {
        &self.file
    }

    /// Where camera `ci`'s images go in `dir`, developed with `develop` where no Tonemap entry
    /// says otherwise; an error for an ImageName without a file name.
    pub fn outputs_of(&self, ci: usize, dir: &std::path::Path, develop: &DevelopOptions) -> Result<Outputs, String> {
        let cam = &self.described[ci];
        Ok(Outputs::new(output_path(dir, &cam.image_name)?, cam, develop))
    }
}

#[pymethods]
impl Scene {
    /// The scene file.
    #[getter(file)]
    fn file_py(&self) -> String {
        self.file.to_string_lossy().into_owned()
    }

    #[getter]
    fn cameras(&self) -> Vec<Camera> {
        self.cameras.clone()
    }

    /// The `ImageName` of every camera, in order.
    #[getter]
    fn image_names(&self) -> Vec<String> {
        self.cameras.iter().map(|c| c.image_name.clone()).collect()
    }

    /// The files `glint render` writes, one per camera (names inside the output directory),
    /// besides the PNGs of further Tonemap entries.
    #[getter]
    fn outputs(&self) -> Vec<Option<String>> {
        self.cameras.iter().map(|c| c.output.clone()).collect()
    }

    /// Every file `glint render` writes for this scene, inside `output_dir` (default: bare
    /// names): each camera's image, then the PNGs of its further Tonemap entries.
    #[pyo3(signature = (output_dir = None))]
    fn expected_outputs(&self, output_dir: Option<PathBuf>) -> Vec<String> {
        let dir = output_dir.unwrap_or_default();
        (0..self.described.len())
            .filter_map(|ci| self.outputs_of(ci, &dir, &DevelopOptions::default()).ok())
            .flat_map(|o| o.paths().map(|p| p.to_string_lossy().into_owned()).collect::<Vec<_>>())
            .collect()
    }

    /// How many of each thing the file declares: meshes, spheres, planes, emitters, lights,
    /// materials, textures.
    #[getter]
    fn contents(&self) -> std::collections::BTreeMap<&'static str, usize> {
        self.counts.iter().copied().collect()
    }

    /// What loading warned about, as dicts (file, line, column, path, message, help).
    #[getter]
    fn warnings<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, pyo3::types::PyDict>>> {
        self.warnings.iter().map(|d| crate::errors::diagnostic_dict(py, d)).collect()
    }

    /// Builds the scene now (reads meshes and textures, builds BVHs) instead of at the first
    /// render; returns the number of triangles placed. Raises SceneError when building fails.
    fn build(&self, py: Python<'_>) -> PyResult<u64> {
        let p = py.detach(|| self.prepared()).map_err(|f| scene_error(py, &f))?;
        Ok(p.scene.triangle_count as u64)
    }

    fn __repr__(&self) -> String {
        format!("Scene({:?}, {} camera(s))", self.file, self.cameras.len())
    }
}
