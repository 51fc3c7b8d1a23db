//! Finding the course's reference image for a rendered image.
//!
//! The course's folders look like `hwN/inputs/<sub>/scene.json` with references in
//! `hwN/reference/<sub>/` (or `hwN/reference_2022xml/` for HW3). [`find_reference`] tries the
//! same subfolder first, then any file of that name (case-insensitive) anywhere under the
//! homework's reference folders, nearest to the scene's subfolder first.

use std::path::{Component, Path, PathBuf};

/// Folders of a homework that hold references, in the order searched.
const REFERENCE_DIRS: [&str; 2] = ["reference", "reference_2022xml"];

/// The reference image of `image_name` (a camera's `ImageName`; only its file name counts, and a
/// non-PNG extension is also tried as `.png`) for the scene at `scene_path`, which must lie under
/// `scenes_root/hwN/inputs/`. `None` when there is none or the scene is elsewhere.
pub fn find_reference(scene_path: &Path, image_name: &str, scenes_root: &Path) -> Option<PathBuf> {
    let (hw_dir, sub) = locate_scene(scene_path, scenes_root)?;
    let names = candidate_names(image_name)?;
    for dir in REFERENCE_DIRS {
        let folder = hw_dir.join(dir).join(&sub);
        for name in &names {
            if let Some(found) = find_in_dir(&folder, name) {
                return Some(found);
            }
        }
    }
    // Anywhere under the reference folders: the candidate that shares the most leading folders
    // with the scene's subfolder, then the shortest path, then name order.
    let mut found = Vec::new();
    for dir in REFERENCE_DIRS {
        walk(&hw_dir.join(dir), 0, &mut |p| {
            let file = p.file_name().and_then(|f| f.to_str()).unwrap_or("");
            if names.iter().any(|n| n.eq_ignore_ascii_case(file)) {
                found.push(p.to_path_buf());
            }
        });
    }
    let shared = |p: &Path| {
        let rel = p.parent().and_then(|d| d.strip_prefix(&hw_dir).ok()).map(|d| d.components().skip(1).collect());
        rel.map_or(0, |d: PathBuf| d.components().zip(sub.components()).take_while(|(a, b)| a == b).count())
    };
    found.sort_by(|a, b| {
        (shared(b).cmp(&shared(a))).then(a.components().count().cmp(&b.components().count())).then(a.cmp(b))
    });
    found.into_iter().next()
}

/// The scenes root of a scene that lies in the course's layout (`ROOT/hwN/inputs/.../file`):
/// the nearest ancestor folder named `inputs` whose parent is named `hw...`, two levels up.
pub fn infer_scenes_root(scene_path: &Path) -> Option<PathBuf> {
    let scene = std::fs::canonicalize(scene_path).ok()?;
    let mut dir = scene.parent()?;
    loop {
        let parent = dir.parent()?;
        let is_hw = parent.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("hw"));
        if dir.file_name() == Some("inputs".as_ref()) && is_hw {
            return parent.parent().map(Path::to_path_buf);
        }
        dir = parent;
    }
}

/// `(scenes_root/hwN, <sub>)` for a scene at `scenes_root/hwN/inputs/<sub>/file`.
fn locate_scene(scene_path: &Path, scenes_root: &Path) -> Option<(PathBuf, PathBuf)> {
    let root = std::fs::canonicalize(scenes_root).ok()?;
    let scene = std::fs::canonicalize(scene_path).ok()?;
    let rel = scene.strip_prefix(&root).ok()?;
    let mut parts = rel.parent()?.components();
    let hw = match parts.next()? {
        Component::Normal(hw) => hw.to_owned(),
        _ => return None,
    };
    if parts.next()? != Component::Normal("inputs".as_ref()) {
        return None;
    }
    Some((root.join(hw), parts.as_path().to_path_buf()))
}

/// The file names a reference of `image_name` may have.
fn candidate_names(image_name: &str) -> Option<Vec<String>> {
    let last = image_name.trim().rsplit(['/', '\\']).next()?;
    if last.is_empty() {
        return None;
    }
    let mut names = vec![last.to_string()];
    let png = Path::new(last).with_extension("png").to_string_lossy().into_owned();
    if !png.eq_ignore_ascii_case(last) {
        names.push(png);
    }
    Some(names)
}

/// `dir/name`, matched case-insensitively (an exact match wins).
fn find_in_dir(dir: &Path, name: &str) -> Option<PathBuf> {
    let exact = dir.join(name);
    if exact.is_file() {
        return Some(exact);
    }
    let mut matches: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_str().is_some_and(|f| f.eq_ignore_ascii_case(name)))
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    matches.sort();
    matches.into_iter().next()
}

/// Calls `f` for every file under `dir` (not following links to folders, at most 16 deep).
fn walk(dir: &Path, depth: usize, f: &mut dyn FnMut(&Path)) {
    if depth > 16 {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<_> = entries.filter_map(|e| e.ok()).collect();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let Ok(kind) = e.file_type() else { continue };
        if kind.is_dir() {
            walk(&e.path(), depth + 1, f);
        } else if kind.is_file() {
            f(&e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    #[test]
    fn looks_in_the_same_subfolder_then_anywhere() {
        let root = std::env::temp_dir().join(format!("glint-ref-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        for d in ["hw1/inputs/a/b", "hw1/reference/a/b", "hw1/reference/x", "hw3/inputs", "hw3/reference_2022xml/z"] {
            fs::create_dir_all(root.join(d)).unwrap();
        }
        for f in [
            "hw1/inputs/a/b/s.json",
            "hw1/inputs/top.json",
            "hw1/reference/a/b/Same.PNG",
            "hw1/reference/x/moved.png",
            "hw1/reference/top.png",
            "hw3/inputs/t.json",
            "hw3/reference_2022xml/z/tap.png",
        ] {
            fs::write(root.join(f), b"x").unwrap();
        }
        let s = root.join("hw1/inputs/a/b/s.json");
        let canon = |p: &str| fs::canonicalize(root.join(p)).unwrap();
        assert_eq!(find_reference(&s, "same.png", &root), Some(canon("hw1/reference/a/b/Same.PNG")));
        assert_eq!(find_reference(&s, "out/MOVED.png", &root), Some(canon("hw1/reference/x/moved.png")));
        assert_eq!(find_reference(&s, "moved.exr", &root), Some(canon("hw1/reference/x/moved.png")));
        assert_eq!(
            find_reference(&root.join("hw1/inputs/top.json"), "top.png", &root),
            Some(canon("hw1/reference/top.png"))
        );
        assert_eq!(
            find_reference(&root.join("hw3/inputs/t.json"), "tap.png", &root),
            Some(canon("hw3/reference_2022xml/z/tap.png"))
        );
        assert_eq!(find_reference(&s, "absent.png", &root), None);
        assert_eq!(find_reference(&s, "", &root), None);
        assert_eq!(infer_scenes_root(&s), Some(fs::canonicalize(&root).unwrap()));
        assert_eq!(infer_scenes_root(&root.join("hw1/reference/top.png")), None);
        // Outside the root, or not under inputs/.
        assert_eq!(find_reference(&s, "same.png", &root.join("hw3")), None);
        assert_eq!(find_reference(&root.join("hw1/reference/top.png"), "top.png", &root), None);
        fs::remove_dir_all(&root).unwrap();
    }
}
