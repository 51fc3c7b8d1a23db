//! `glint._glint`, the compiled half of the Python package `glint`: the library's pipeline
//! (load -> build -> render -> develop -> write) for Python, with films as numpy arrays. Every
//! render runs without the GIL, on the library's thread pool or on one of the asked size.
//! Nothing here renders or writes in its own way: it calls `glint::pipeline`.

mod errors;
mod options;
mod scene;

use errors::{SceneError, file_error, scene_error};
use glam::Vec3;
use glint::develop::DevelopOptions;
use glint::film::Film;
use glint::pipeline::{self, Outputs};
use glint::region::Region;
use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use options::{DevelopArgs, RenderArgs};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use scene::{Camera, Scene};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Loads (reads and checks) a scene file; building waits for the first render or `Scene.build()`.
/// `threads`: read its meshes with that many threads (default: the library's pool, all cores).
#[pyfunction]
#[pyo3(signature = (path, *, strict = false, aperture = None, threads = None))]
fn load(
    py: Python<'_>,
    path: PathBuf,
    strict: bool,
    aperture: Option<String>,
    threads: Option<usize>,
) -> PyResult<Scene> {
    let opts = RenderArgs { strict, aperture, ..Default::default() }.options()?;
    let pool = threads.map(pool).transpose()?;
    py.detach(|| in_pool(pool.as_deref(), || Scene::load(path, &opts))).map_err(|f| scene_error(py, &f))
}

/// Runs `work` on `pool`'s threads (so that everything it does in parallel stays on them), or
/// on the library's own pool without one.
fn in_pool<T: Send>(pool: Option<&rayon::ThreadPool>, work: impl FnOnce() -> T + Send) -> T {
    match pool {
        Some(pool) => pool.install(work),
        None => work(),
    }
}

/// A rayon pool of `threads` threads, made once per size.
fn pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    static POOLS: Mutex<Option<HashMap<usize, Arc<rayon::ThreadPool>>>> = Mutex::new(None);
    let mut pools = POOLS.lock().unwrap_or_else(|p| p.into_inner());
    let pools = pools.get_or_insert_with(HashMap::new);
    if let Some(p) = pools.get(&threads) {
        return Ok(p.clone());
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyValueError::new_err(format!("cannot start {threads} render thread(s): {e}")))?;
    let p = Arc::new(p);
    pools.insert(threads, p.clone());
    Ok(p)
}

/// Renders one camera (an index or an ImageName; the first by default) into linear radiance:
/// a float32 array (height, width, 3), or (y1 - y0, x1 - x0, 3) for `region=(x0, y0, x1, y1)`,
/// bit for bit those pixels of the whole image.
#[pyfunction]
#[pyo3(signature = (scene, camera = None, spp = None, *, seed = None, sampler = None, filter = None,
    renderer = None, cull_backfaces = false, strict = false, threads = None, region = None))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    scene: &Scene,
    camera: Option<&Bound<'py, PyAny>>,
    spp: Option<u32>,
    seed: Option<u32>,
    sampler: Option<String>,
    filter: Option<String>,
    renderer: Option<String>,
    cull_backfaces: bool,
    strict: bool,
    threads: Option<usize>,
    region: Option<(u32, u32, u32, u32)>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let ci = scene.camera_index(camera)?;
    let args = RenderArgs { spp, seed, sampler, filter, renderer, cull_backfaces, strict, aperture: None };
    let opts = args.options()?;
    let pool = threads.map(pool).transpose()?;
    let region = region.map(|(x0, y0, x1, y1)| Region { x0, y0, x1, y1 });
    // The build (BVHs) too runs on the asked threads: on the library's pool, a process with
    // `threads=1` would still build with all cores and leave their threads spinning.
    let rendered = py.detach(|| {
        in_pool(pool.as_deref(), || {
            let p = scene.prepared()?;
            match region {
                None => pipeline::render_camera(&p, ci, &opts, &|_| {}),
                Some(r) => pipeline::render_camera_region(&p, ci, r, &opts, &|_| {}),
            }
        })
    });
    let film = rendered.map_err(|f| scene_error(py, &f))?.film;
    film_array(py, film)
}

/// A film as a (height, width, 3) float32 array.
fn film_array(py: Python<'_>, film: Film) -> PyResult<Bound<'_, PyArray3<f32>>> {
    let (w, h) = (film.width as usize, film.height as usize);
    let flat: Vec<f32> = film.pixels.iter().flat_map(|p| p.to_array()).collect();
    PyArray1::from_vec(py, flat).reshape([h, w, 3])
}

/// A (height, width, 3) float32 array as a film.
fn array_film(array: &PyReadonlyArray3<'_, f32>) -> PyResult<Film> {
    let shape = array.shape();
    let (h, w) = (shape[0], shape[1]);
    if shape[2] != 3 {
        return Err(PyValueError::new_err(format!("expected an array of shape (height, width, 3), got {shape:?}")));
    }
    let view = array.as_array();
    let mut pixels = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            pixels.push(Vec3::new(view[[y, x, 0]], view[[y, x, 1]], view[[y, x, 2]]));
        }
    }
    let size = |n: usize| u32::try_from(n).map_err(|_| PyValueError::new_err("the array is too large"));
    Ok(Film { width: size(w)?, height: size(h)?, pixels })
}

/// Develops linear radiance into 8-bit levels, a uint8 array of the same shape: by default as
/// `glint render` writes a HW1-HW3 PNG (clamp to [0, 255], truncate).
#[pyfunction]
#[pyo3(signature = (array, tonemap = "clamp", quantize = "truncate", *, key = 0.18, burn = 1.0,
    saturation = 1.0, gamma = 2.2))]
#[allow(clippy::too_many_arguments)]
fn develop<'py>(
    py: Python<'py>,
    array: PyReadonlyArray3<'py, f32>,
    tonemap: &str,
    quantize: &str,
    key: f32,
    burn: f32,
    saturation: f32,
    gamma: f32,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let opts = DevelopArgs { tonemap, quantize, key, burn, saturation, gamma }.options()?;
    let film = array_film(&array)?;
    let img = py.detach(|| glint::develop::develop(&film, &opts));
    PyArray1::from_vec(py, img.data).reshape([img.height as usize, img.width as usize, 3])
}

/// Writes camera `camera`'s film (a float32 (height, width, 3) array, e.g. from `render`) into
/// `output_dir` as `glint render` does: its ImageName's file, atomically (a temporary file, then
/// a rename), then the PNGs of its further Tonemap entries. Returns the paths written.
#[pyfunction]
#[pyo3(signature = (scene, camera, film, output_dir, *, quantize = "truncate"))]
fn write_images<'py>(
    py: Python<'py>,
    scene: &Scene,
    camera: &Bound<'py, PyAny>,
    film: PyReadonlyArray3<'py, f32>,
    output_dir: PathBuf,
    quantize: &str,
) -> PyResult<Vec<String>> {
    let ci = scene.camera_index(Some(camera))?;
    let develop = image_develop(quantize)?;
    let film = array_film(&film)?;
    let (w, h) = (scene.cameras_ref()[ci].width, scene.cameras_ref()[ci].height);
    if (w, h) != (film.width, film.height) {
        let message = format!("the film is {}x{}, camera {} renders {w}x{h}", film.width, film.height, ci + 1);
        return Err(PyValueError::new_err(message));
    }
    let outputs = scene.outputs_of(ci, &output_dir, &develop).map_err(|m| file_error(py, scene.file(), m))?;
    write_outputs(py, scene, &output_dir, &[outputs], &[film], None)
}

/// How `glint render` develops a camera's own image (a Tonemap entry's PNG carries its own
/// options): clamped to [0, 255], then quantized by `quantize`.
fn image_develop(quantize: &str) -> PyResult<DevelopOptions> {
    DevelopArgs { tonemap: "clamp", quantize, key: 0.18, burn: 1.0, saturation: 1.0, gamma: 2.2 }.options()
}

/// Writes each camera's `outputs` from its film, in order, into `output_dir` (made first),
/// without the GIL, on `pool` (else the global pool); a failure is the scene's error. Returns the paths written.
fn write_outputs(
    py: Python<'_>,
    scene: &Scene,
    output_dir: &Path,
    outputs: &[Outputs],
    films: &[Film],
    pool: Option<&rayon::ThreadPool>,
) -> PyResult<Vec<String>> {
    py.detach(|| {
        std::fs::create_dir_all(output_dir)
            .map_err(|e| format!("{}: cannot create the output directory: {e}", output_dir.display()))?;
        in_pool(pool, || {
            for (o, film) in outputs.iter().zip(films) {
                o.write(film).map_err(|e| pipeline::error_chain(&e))?;
            }
            Ok(())
        })
    })
    .map_err(|m: String| file_error(py, scene.file(), m))?;
    Ok(outputs.iter().flat_map(|o| o.paths()).map(|p| p.to_string_lossy().into_owned()).collect())
}

/// Renders every camera of the scene and writes their images into `output_dir`, as `glint
/// render` does for one scene file: all cameras are rendered before any image is written, so a
/// scene that fails writes none. Returns the paths written. The films never become numpy arrays
/// (this is the Ray workers' call: a worker that only renders frames never imports numpy).
#[pyfunction]
#[pyo3(signature = (scene, output_dir, *, threads = None))]
fn render_images(py: Python<'_>, scene: &Scene, output_dir: PathBuf, threads: Option<usize>) -> PyResult<Vec<String>> {
    let opts = RenderArgs::default().options()?;
    let develop = image_develop("truncate")?;
    let cameras = scene.cameras_ref().len();
    let outputs = (0..cameras)
        .map(|ci| scene.outputs_of(ci, &output_dir, &develop))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|m| file_error(py, scene.file(), m))?;
    let pool = threads.map(pool).transpose()?;
    let films = py.detach(|| -> Result<Vec<Film>, _> {
        in_pool(pool.as_deref(), || {
            let p = scene.prepared()?;
            (0..cameras).map(|ci| pipeline::render_camera(&p, ci, &opts, &|_| {}).map(|r| r.film)).collect()
        })
    });
    let films = films.map_err(|f| scene_error(py, &f))?;
    write_outputs(py, scene, &output_dir, &outputs, &films, pool.as_deref())
}

/// A `width` x `height` image split into at most `n` regions `(x0, y0, x1, y1)` on tile
/// boundaries, covering it once (see the library's `Region::split`).
#[pyfunction]
fn split(width: u32, height: u32, n: u32) -> Vec<(u32, u32, u32, u32)> {
    Region::split(width, height, n).into_iter().map(|r| (r.x0, r.y0, r.x1, r.y1)).collect()
}

/// Removes the temporary files (`.NAME.tmp-PID-N`) that processes killed before their rename
/// left in `dir`, where that process no longer runs on this machine; returns their names.
#[pyfunction]
fn remove_stale_temp_files(dir: PathBuf) -> PyResult<Vec<String>> {
    glint::image::remove_stale_temp_files(&dir)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{}: {e}", dir.display())))
}

/// Forgets the meshes and images this process read (its cache keeps each file until it changes:
/// for a long-lived process that moves on to other scenes, such as a kept Ray worker).
#[pyfunction]
fn clear_cache() {
    scene::cache().clear();
}

#[pymodule]
fn _glint(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(develop, m)?)?;
    m.add_function(wrap_pyfunction!(write_images, m)?)?;
    m.add_function(wrap_pyfunction!(render_images, m)?)?;
    m.add_function(wrap_pyfunction!(split, m)?)?;
    m.add_function(wrap_pyfunction!(remove_stale_temp_files, m)?)?;
    m.add_function(wrap_pyfunction!(clear_cache, m)?)?;
    m.add_class::<Scene>()?;
    m.add_class::<Camera>()?;
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
