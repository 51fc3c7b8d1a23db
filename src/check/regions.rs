//! The difference of two images broken down by what each pixel shows (from the AOVs): per object,
//! per material shared by several objects, background, seen directly or through a mirror or
//! glass, lit by or in the shadow of each light.
//!
//! A region's **score** is the share of the error it holds less the share of the pixels it
//! covers: 0 for a region no worse than the rest, near 1 for a small region that holds all the
//! error (one wrong object), so that regions that explain the difference come first and big
//! regions do not win by size alone.

use super::ErrorMap;
use crate::aov::{AovFrame, ObjectTable, PathClass, Visibility};

/// What a region is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RegionKind {
    /// The pixels whose camera ray first meets object `k` ([`ObjectTable`] id).
    Object(u32),
    /// The pixels of every object of material `m` (only for materials of several objects).
    Material(u32),
    Background,
    /// A surface seen directly (not a mirror, conductor or dielectric).
    Direct,
    /// A mirror, conductor or dielectric first: what is seen through or in it.
    Specular,
    /// Surfaces light `l` reaches.
    Lit(u32),
    /// Surfaces in the shadow of light `l`.
    Shadowed(u32),
}

impl RegionKind {
    /// The word the JSON records carry.
    pub fn word(self) -> &'static str {
        match self {
            RegionKind::Object(_) => "object",
            RegionKind::Material(_) => "material",
            RegionKind::Background => "background",
            RegionKind::Direct => "direct",
            RegionKind::Specular => "specular",
            RegionKind::Lit(_) => "lit",
            RegionKind::Shadowed(_) => "shadowed",
        }
    }

    /// The object, material or light number (from 0), where the kind has one.
    pub fn index(self) -> Option<u32> {
        match self {
            RegionKind::Object(k) | RegionKind::Material(k) | RegionKind::Lit(k) | RegionKind::Shadowed(k) => Some(k),
            _ => None,
        }
    }
}

/// One region and how much of the difference it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub kind: RegionKind,
    /// `object 3 (Sphere id 2, material 3, dielectric)`, `lit by light 1`, ...
    pub name: String,
    pub pixels: usize,
    /// Share of the squared error inside, of the pixels inside.
    pub error_share: f64,
    pub area_share: f64,
    /// PSNR over the region's pixels and over all the others.
    pub psnr_inside: f64,
    pub psnr_outside: f64,
}

impl Region {
    /// How much more of the error than of the pixels the region holds (see the module doc).
    pub fn score(&self) -> f64 {
        self.error_share - self.area_share
    }
}

/// Every region with pixels, by score, highest first.
pub fn regions(err: &ErrorMap, frame: &AovFrame, objects: &ObjectTable) -> Vec<Region> {
    let n = err.e.len();
    let mut masks: Vec<(RegionKind, String, Vec<bool>)> = Vec::new();
    for k in 0..objects.objects.len() as u32 {
        masks.push((RegionKind::Object(k), objects.name(k), frame.object.iter().map(|o| *o == Some(k)).collect()));
    }
    // Materials that several seen objects share.
    let mut by_material: Vec<(u32, Vec<u32>)> = Vec::new();
    for (k, o) in objects.objects.iter().enumerate() {
        if !frame.object.contains(&Some(k as u32)) {
            continue;
        }
        match by_material.iter_mut().find(|(m, _)| *m == o.material) {
            Some((_, ks)) => ks.push(k as u32),
            None => by_material.push((o.material, vec![k as u32])),
        }
    }
    for (m, ks) in by_material.into_iter().filter(|(_, ks)| ks.len() > 1) {
        let list: Vec<String> = ks.iter().map(|k| (k + 1).to_string()).collect();
        let kind = &objects.objects[ks[0] as usize].material_kind;
        let material = &objects.objects[ks[0] as usize].origin.material;
        let name = format!("objects {} (material {material}, {kind})", join_and(&list));
        masks.push((
            RegionKind::Material(m),
            name,
            frame.object.iter().map(|o| o.is_some_and(|o| ks.contains(&o))).collect(),
        ));
    }
    let by_path = |c: PathClass| frame.path.iter().map(|p| *p == c).collect::<Vec<bool>>();
    masks.push((RegionKind::Background, "background".into(), by_path(PathClass::Background)));
    masks.push((RegionKind::Direct, "surfaces seen directly".into(), by_path(PathClass::Direct)));
    masks.push((RegionKind::Specular, "seen in a mirror or through glass".into(), by_path(PathClass::Specular)));
    for (l, vis) in frame.visibility.iter().enumerate() {
        let l32 = l as u32;
        masks.push((
            RegionKind::Lit(l32),
            format!("lit by light {}", l + 1),
            vis.iter().map(|v| *v == Visibility::Lit).collect(),
        ));
        let shadow = vis.iter().map(|v| *v == Visibility::Shadowed).collect();
        masks.push((RegionKind::Shadowed(l32), format!("in the shadow of light {}", l + 1), shadow));
    }
    let mut out: Vec<Region> = masks
        .into_iter()
        .filter_map(|(kind, name, mask)| {
            let pixels = mask.iter().filter(|&&m| m).count();
            if pixels == 0 || pixels == n {
                return None;
            }
            let inside: f64 = err.e.iter().zip(&mask).filter(|(_, m)| **m).map(|(e, _)| e).sum();
            let outside = (err.total - inside).max(0.0);
            Some(Region {
                kind,
                name,
                pixels,
                error_share: if err.total > 0.0 { inside / err.total } else { 0.0 },
                area_share: pixels as f64 / n as f64,
                psnr_inside: super::psnr(inside, pixels),
                psnr_outside: super::psnr(outside, n - pixels),
            })
        })
        .collect();
    out.sort_by(|a, b| b.score().total_cmp(&a.score()).then(a.pixels.cmp(&b.pixels)));
    out
}

/// `1, 2 and 3`.
fn join_and(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}
