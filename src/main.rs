//! The `glint` command line: renders scenes and compares images. It owns the terminal: progress
//! bars, warnings and errors go to stderr, results to stdout. Exit codes: 0 success, 1 a scene
//! could not be rendered (or images differ more than allowed), 2 bad command line.
//!
//! A scene writes its images only once every camera of it has rendered, each atomically (temporary
//! file, then rename), so a failure never leaves a partial or truncated image; with `--strict`
//! any warning fails the scene the same way. Should glint itself fail (a panic, i.e. a bug), the
//! scene is reported as failed and the others still render.

mod cli;
mod inspect;
mod ui;

use anyhow::{Context, bail};
use clap::Parser;
use cli::{BenchRaysArgs, Cli, Command, ConvertArgs, ExportArgs, RenderArgs, TonemapArgs, VideoArgs};
use glint::error::{escape_controls, shown};
use glint::image::{self, AnyImage, write_film};
use glint::pipeline::{self, Failure, Outputs, Prepared, error_chain, output_path};
use glint::render::Stopped;
use glint::report::records::{ImageRecord, Measured, Timings};
use glint::scene::GeometryCache;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use ui::Ui;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    std::panic::set_hook(Box::new(|info| {
        eprintln!("error: internal error in glint (a bug; please report it with the scene): {info}");
    }));
    let result = match cli.command {
        Command::Render(args) => render(&args),
        Command::Compare(args) => inspect::compare(&args),
        Command::BenchRays(args) => bench_rays(&args),
        Command::Video(args) => video(&args),
        Command::Report(args) => inspect::report(&args),
        Command::Convert(args) => convert(&args),
        Command::Export(args) => export(&args),
        Command::Tonemap(args) => tonemap(&args),
        Command::Check(args) => inspect::check(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            // The chain may echo paths and scene text: no control character reaches the terminal.
            eprintln!("error: {}", escape_controls(&format!("{e:#}")));
            ExitCode::from(1)
        }
    }
}

/// Expands directories into their scene files, in name order.
fn scene_files(inputs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| format!("{}: cannot list the directory", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && glint::scene::source::Format::from_extension(f).is_some())
                .collect();
            files.sort();
            if files.is_empty() {
                bail!("{}: the directory holds no .json or .xml scene files", p.display());
            }
            out.extend(files);
        } else if !p.exists() && p.to_string_lossy().contains(['*', '?', '[']) {
            // A quoted glob such as 'frames/windmill_*.json' or 'windmill_00[0-4].json':
            // expanded here, in name order.
            let pattern = p.to_string_lossy();
            let paths = glob::glob(&pattern).with_context(|| format!("{pattern}: not a valid file pattern"))?;
            let mut files: Vec<PathBuf> = paths.filter_map(Result::ok).filter(|f| f.is_file()).collect();
            files.sort();
            if files.is_empty() {
                bail!("{}: no file matches", p.display());
            }
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

fn render(args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        pool = pool.num_threads(usize::from(n));
    }
    let pool = pool.build().context("cannot start the thread pool")?;
    let files = scene_files(&args.scenes)?;
    std::fs::create_dir_all(&args.output_dir)
        .with_context(|| format!("{}: cannot create the output directory", args.output_dir.display()))?;
    // What a run killed before renaming its images left behind (hidden .NAME.tmp-PID-N files).
    if let Ok(stale) = image::remove_stale_temp_files(&args.output_dir)
        && !stale.is_empty()
        && !args.quiet
    {
        eprintln!(
            "note: {}: removed {} temporary file(s) left by an interrupted run ({})",
            shown(&args.output_dir),
            stale.len(),
            escape_controls(&stale.join(", "))
        );
    }
    let cache = GeometryCache::new();
    let mut popts = args.flags.pipeline_options();
    popts.budget = glint::render::Budget { seconds: args.time_limit, interruptible: true };
    let aovs = args.aovs();
    popts.object_ids = aovs.iter().any(|a| matches!(a, glint::aov::Aov::Object | glint::aov::Aov::Material));
    // Ctrl-C: renders going in passes stop after the current one and their images are written
    // as NAME.interrupted-Nspp.EXT; otherwise, or at a second Ctrl-C, the process ends at once.
    let _ = ctrlc::set_handler(|| {
        if glint::render::stop_requested() || glint::render::progressive_renders() == 0 {
            std::process::exit(130);
        }
        glint::render::request_stop();
    });
    let ui = Ui::new(args.quiet, files.len());
    let started = Instant::now();
    let mut failed = 0;
    let records = std::sync::Mutex::new(Vec::<ImageRecord>::new());
    // Scenes are loaded and built one ahead on a second thread (its parallel parts join the same
    // pool), so the cores never wait between frames of an animation.
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::sync_channel::<(PathBuf, Result<Prepared, Failure>)>(1);
        let (pool, cache, files, popts) = (&pool, &cache, &files, &popts);
        s.spawn(move || {
            for file in files {
                let loaded = (file.clone(), pool.install(|| pipeline::prepare(file, cache, popts)));
                if tx.send(loaded).is_err() {
                    return;
                }
            }
        });
        // Images are encoded and written on a third thread, off the render's critical path.
        let (wtx, wrx) = std::sync::mpsc::sync_channel::<Vec<Finished>>(2);
        let ui = &ui;
        let records = &records;
        let writer = s.spawn(move || {
            let mut failed = 0;
            for scene in wrx {
                let mut ok = true;
                for f in scene {
                    // On the render's pool: a scene's files are encoded side by side.
                    let written = pool.install(|| f.outputs.write(&f.film)).and_then(|_| match &f.aovs {
                        Some((frame, which)) => {
                            glint::aov::write::write_aovs(&f.outputs.path, frame, which).map(|_| ())
                        }
                        None => Ok(()),
                    });
                    let record = match written {
                        Ok(_) => {
                            ui.result(&f.summary);
                            f.record
                        }
                        Err(e) => {
                            let message = error_chain(&e);
                            ui.println(&format!("error: {}", escape_controls(&message)));
                            ok = false;
                            ImageRecord::failed(&f.record.scene, f.record.image.as_deref(), message)
                        }
                    };
                    records.lock().unwrap_or_else(|p| p.into_inner()).push(record);
                }
                failed += usize::from(!ok);
            }
            failed
        });
        // Which scene (and camera) each output file was claimed by, to catch two writing one name.
        let mut claimed = Claims::new();
        for (file, loaded) in rx {
            if glint::render::stop_requested() {
                break;
            }
            let r = catch_unwind(AssertUnwindSafe(|| {
                pool.install(|| render_scene(loaded, args, popts, ui, &mut claimed, &wtx))
            }));
            let r = r.unwrap_or_else(|_| Err(vec![format!("{}: stopped by the internal error above", shown(&file))]));
            if let Err(lines) = r {
                ui.errors(&lines);
                records.lock().unwrap_or_else(|p| p.into_inner()).push(ImageRecord::failed(
                    &file,
                    None,
                    lines.join("; "),
                ));
                failed += 1;
            }
            ui.scene_done();
        }
        drop(wtx);
        failed += writer.join().unwrap_or(1);
    });
    ui.finish();
    let mut records = records.into_inner().unwrap_or_else(|p| p.into_inner());
    // In scene order (the writer thread lags the renders); a scene's cameras keep their order.
    records.sort_by_key(|r| files.iter().position(|f| *f == r.scene));
    if let Some(report) = &args.report {
        glint::report::records::write_records(report, &records)?;
        eprintln!("report: {} record(s) written to {}", records.len(), report.display());
    }
    if let Some(video) = &args.video {
        let mut frames: Vec<PathBuf> =
            records.iter().filter(|r| r.error.is_none()).filter_map(|r| r.output.clone()).collect();
        glint::video::sort_frames(&mut frames);
        frames.dedup(); // two scenes may write the same ImageName
        if frames.is_empty() {
            eprintln!("error: no frame was rendered, so there is no video");
            return Ok(ExitCode::from(1));
        }
        let made = glint::video::assemble(&frames, video, args.fps)?;
        eprintln!("video: {} ({:.1} s in all)", made.summary(), started.elapsed().as_secs_f64());
    }
    if failed > 0 {
        if files.len() > 1 {
            eprintln!("error: {failed} of {} scene(s) failed", files.len());
        }
        return Ok(ExitCode::from(1));
    }
    if glint::render::stop_requested() {
        eprintln!(
            "interrupted: the images begun were written as NAME.interrupted-Nspp; later scenes were not rendered"
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

/// A rendered image on its way to the disk, and the line to print once it is there. The writer
/// develops the film for a PNG and writes it as it is for a float format (by the extension).
struct Finished {
    outputs: Outputs,
    film: glint::render::Film,
    /// The camera's AOVs and which of them to write beside the image (`--aov`).
    aovs: Option<(glint::aov::AovFrame, Vec<glint::aov::Aov>)>,
    summary: String,
    record: ImageRecord,
}

/// The lines that say why a scene failed (each names the file); its warnings are shown first.
fn failure_lines(ui: &Ui, f: Failure) -> Vec<String> {
    ui.warnings(&f.warnings);
    f.errors.iter().map(ToString::to_string).collect()
}

/// The output files of a batch so far, each with the scene and camera that writes it.
type Claims = std::collections::HashMap<PathBuf, (PathBuf, usize)>;

/// Claims the output files of a scene's cameras before any is rendered. One already claimed by
/// an earlier scene of the batch would silently replace that scene's image: a warning naming both, or with `--strict` an error (the scene is not rendered).
fn claim_outputs(
    claims: &mut Claims,
    file: &Path,
    outputs: &[PathBuf],
    strict: bool,
) -> Result<Vec<String>, Vec<String>> {
    let mut clashes = Vec::new();
    for (ci, out) in outputs.iter().enumerate() {
        // (Two cameras of one scene with one name: the loader has warned.)
        if let Some((other, oc)) = claims.get(out).filter(|(other, _)| other != file) {
            let by = format!("{} (camera {})", shown(other), oc + 1);
            clashes.push(format!(
                "{}: camera {} writes {}, as {by} does: {}",
                shown(file),
                ci + 1,
                shown(out),
                if strict { "--strict: no image written" } else { "the later image replaces the earlier" }
            ));
        }
    }
    if strict && !clashes.is_empty() {
        return Err(clashes);
    }
    for (ci, out) in outputs.iter().enumerate() {
        claims.insert(out.clone(), (file.to_path_buf(), ci));
    }
    Ok(clashes)
}

/// Renders every camera of a scene and hands the images to the writer, all of them or none.
fn render_scene(
    prepared: Result<Prepared, Failure>,
    args: &RenderArgs,
    popts: &pipeline::Options,
    ui: &Ui,
    claims: &mut Claims,
    writer: &std::sync::mpsc::SyncSender<Vec<Finished>>,
) -> Result<(), Vec<String>> {
    let p = prepared.map_err(|f| failure_lines(ui, f))?;
    let file = &p.file;
    ui.warnings(&p.warnings);
    let scene = &p.scene;
    if args.stats {
        ui.result(&format!(
            "{}: {} object(s) ({} in the top-level BVH), {} plane(s), {} triangle(s) placed, {} light(s), {} camera(s)",
            shown(file),
            scene.file_objects,
            scene.objects.len(),
            scene.planes.len(),
            scene.triangle_count,
            scene.lights.len(),
            scene.cameras.len()
        ));
    }
    let outputs = (scene.cameras.iter())
        .map(|cam| {
            output_path(&args.output_dir, &cam.image_name)
                .map_err(|e| vec![format!("{}: {}", shown(file), escape_controls(&e))])
        })
        .collect::<Result<Vec<_>, _>>()?;
    let clashes = claim_outputs(claims, file, &outputs, popts.strict)?;
    ui.warning_lines(&clashes);
    let mut images = Vec::with_capacity(outputs.len());
    for (ci, (cam, out)) in scene.cameras.iter().zip(outputs).enumerate() {
        let bar = ui.image_bar(&cam.image_name, cam.width as u64 * cam.height as u64);
        let r = pipeline::render_camera(&p, ci, popts, &|n| bar.inc(n));
        bar.finish_and_clear();
        ui.multi.remove(&bar);
        let r = r.map_err(|f| failure_lines(ui, f))?;
        ui.warnings(&r.warnings);
        let (stats, render_s) = (r.stats, r.render_s);
        let out = if r.stopped == Some(Stopped::Interrupted) { interrupted_path(&out, r.samples) } else { out };
        let mut summary = format!(
            "{}: {}x{}, parse {:.3} s, build {:.3} s, render {:.3} s, {:.1} Mrays/s",
            shown(&out),
            cam.width,
            cam.height,
            p.parse_s,
            p.build_s,
            render_s,
            stats.total() as f64 / render_s.max(1e-9) / 1e6
        );
        if let Some(why) = r.stopped {
            summary += &format!(", {} of {} samples per pixel", r.samples, r.asked);
            summary += match why {
                Stopped::TimeLimit => " (time limit)",
                Stopped::Interrupted => " (interrupted)",
            };
        }
        if args.stats {
            summary += &format!("\n  rays: {} camera/secondary, {} shadow", stats.rays, stats.shadow_rays);
        }
        let measured = Measured {
            width: cam.width,
            height: cam.height,
            spp: args.flags.spp.unwrap_or(cam.samples).max(1),
            timings: Timings { parse_s: p.parse_s, build_s: p.build_s, render_s },
            rays: stats.total(),
        };
        let record = ImageRecord::rendered(file, &cam.image_name, &out, measured);
        let outputs = Outputs::new(out, cam, &popts.develop);
        let aovs = args.aovs();
        let aovs = if aovs.is_empty() {
            None
        } else {
            Some((pipeline::render_aovs(&p, ci, popts).map_err(|f| failure_lines(ui, f))?, aovs))
        };
        images.push(Finished { outputs, film: r.film, aovs, summary, record });
    }
    writer.send(images).map_err(|_| vec![format!("{}: the image writer stopped", shown(file))])
}

/// Where an interrupted render's image goes: `NAME.interrupted-Nspp.EXT` beside `out`, so that
/// it never replaces a complete image of the same name.
fn interrupted_path(out: &Path, samples: u32) -> PathBuf {
    let stem = out.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = out.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    out.with_file_name(format!("{stem}.interrupted-{samples}spp{ext}"))
}

fn bench_rays(args: &BenchRaysArgs) -> anyhow::Result<ExitCode> {
    let threads = args.threads.map_or(0, usize::from);
    use glint::bench::Mode;
    let modes: &[Mode] = if args.packets { &[Mode::Single, Mode::Packet8] } else { &[Mode::Single] };
    let lines = glint::bench::run_dump(&args.dump, threads, args.reps as usize, modes)?;
    for line in lines {
        println!("{line}");
    }
    Ok(ExitCode::SUCCESS)
}

fn video(args: &VideoArgs) -> anyhow::Result<ExitCode> {
    let mut frames = Vec::new();
    for p in &args.frames {
        if p.is_dir() {
            let dir = std::fs::read_dir(p).with_context(|| format!("{}: cannot list the directory", p.display()))?;
            frames.extend(
                dir.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|f| f.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))),
            );
        } else {
            frames.push(p.clone());
        }
    }
    glint::video::sort_frames(&mut frames);
    if frames.is_empty() {
        bail!("no PNG frames given");
    }
    let made = glint::video::assemble(&frames, &args.output, args.fps)?;
    println!("{}", made.summary());
    Ok(ExitCode::SUCCESS)
}

fn tonemap(args: &TonemapArgs) -> anyhow::Result<ExitCode> {
    let film = match image::read_image(&args.input)? {
        AnyImage::Float(f) => f,
        AnyImage::Rgb8(img) => glint::render::Film {
            width: img.width,
            height: img.height,
            pixels: img.data.chunks_exact(3).map(|c| glam::Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32)).collect(),
        },
    };
    write_film(&args.output, &film, &args.develop_options())?;
    println!("{}: {}x{} developed from {}", args.output.display(), film.width, film.height, args.input.display());
    Ok(ExitCode::SUCCESS)
}

fn convert(args: &ConvertArgs) -> anyhow::Result<ExitCode> {
    match glint::scene::convert::convert_file(&args.input, &args.output) {
        Ok(notes) => {
            for n in &notes {
                eprintln!("warning: {n}");
            }
            println!("wrote {}", args.output.display());
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            for d in pipeline::Locator::new(&args.input).diagnostics(&e) {
                eprintln!("error: {d}");
            }
            Ok(ExitCode::from(1))
        }
    }
}

/// `glint export`: each scene exported on its own (one that fails does not stop the others).
fn export(args: &ExportArgs) -> anyhow::Result<ExitCode> {
    let cli::ExportTarget::Mitsuba = args.to;
    let cache = GeometryCache::new();
    let mut failed = 0;
    for scene in scene_files(&args.scenes)? {
        let locator = pipeline::Locator::new(&scene);
        let exported = match catch_unwind(AssertUnwindSafe(|| glint::export::mitsuba::export_file(&scene, &cache))) {
            Ok(Ok(e)) => e,
            Ok(Err(e)) => {
                for d in locator.diagnostics(&e) {
                    eprintln!("error: {d}");
                }
                failed += 1;
                continue;
            }
            Err(_) => {
                failed += 1;
                continue;
            }
        };
        let kind = if args.strict { "error" } else { "warning" };
        for w in &exported.warnings {
            eprintln!("{kind}: {}", locator.place(w.clone()));
        }
        if args.strict && !exported.warnings.is_empty() {
            eprintln!("error: {}: --strict: the warnings above are errors; nothing written", shown(&scene));
            failed += 1;
            continue;
        }
        let dir = glint::export::mitsuba::scene_dir(&args.output, &scene);
        if let Err(e) = exported.write(&dir) {
            eprintln!("error: {}", error_chain(&e));
            failed += 1;
            continue;
        }
        for c in &exported.cameras {
            println!("wrote {} ({})", shown(&dir.join(&c.xml)), escape_controls(&c.image_name));
        }
    }
    Ok(ExitCode::from(u8::from(failed > 0)))
}
