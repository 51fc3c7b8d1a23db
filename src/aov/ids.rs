//! Object ids: which object of the scene file a hit landed on, stable and explainable.
//!
//! An object's id is its place in the scene file's objects as the loader lists them: meshes and
//! mesh instances (in file order, meshes first), light meshes, loose triangles (one object per
//! material and transformation), spheres, light spheres, then planes; numbered from 0 here and
//! shown from 1 (`object 3`), with its element, `_id` and material (`Mesh id 3, material 2,
//! dielectric`).
//!
//! A built scene merges small scenes' objects into one mesh, which forgets where each triangle
//! came from; what it keeps is each triangle's material. [`tag_objects`] therefore gives every
//! object a material of its own (a copy of its material, so the image is unchanged) before the
//! scene is built: a hit's material then names its object.

use crate::material::{Material, MaterialKind};
use crate::scene::desc::{Origin, SceneDesc};

/// What an object is, for names in messages and check reports.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectInfo {
    /// Where the file wrote it.
    pub origin: Origin,
    /// Its material in the built scene before tagging (an index into the desc's materials).
    pub material: u32,
    /// The material's kind, in a word: `diffuse`, `mirror`, `conductor`, `dielectric`, with
    /// `emissive` and `textured` where they apply.
    pub material_kind: String,
}

impl ObjectInfo {
    /// `Mesh id 3, material 2, dielectric` (ids as the file writes them).
    pub fn describe(&self) -> String {
        let o = &self.origin;
        let id = if o.id.is_empty() { String::new() } else { format!(" id {}", o.id) };
        let material = if o.material.is_empty() { String::new() } else { format!(", material {}", o.material) };
        format!("{}{id}{material}, {}", o.kind(), self.material_kind)
    }
}

/// The objects of a tagged scene, by id.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObjectTable {
    /// The scene's materials before tagging: material `base + k` is object `k`'s own.
    pub base: u32,
    pub objects: Vec<ObjectInfo>,
}

impl ObjectTable {
    /// The object a hit whose material is `material` landed on.
    #[inline]
    pub fn object_of(&self, material: u32) -> Option<u32> {
        let k = material.checked_sub(self.base)?;
        ((k as usize) < self.objects.len()).then_some(k)
    }

    /// The material (before tagging) of a hit whose material is `material`.
    #[inline]
    pub fn material_of(&self, material: u32) -> u32 {
        match self.object_of(material) {
            Some(k) => self.objects[k as usize].material,
            None => material,
        }
    }

    /// `object 3 (Mesh id 3, material 2, dielectric)` for id 2.
    pub fn name(&self, id: u32) -> String {
        match self.objects.get(id as usize) {
            Some(o) => format!("object {} ({})", id + 1, o.describe()),
            None => format!("object {}", id + 1),
        }
    }
}

/// The kind of `m`, in a word or two.
pub fn material_kind(m: &Material) -> String {
    let mut kind = match m.kind {
        MaterialKind::Plain => "diffuse",
        MaterialKind::Mirror => "mirror",
        MaterialKind::Conductor { .. } => "conductor",
        MaterialKind::Dielectric { .. } => "dielectric",
    }
    .to_string();
    if m.emitter.is_some() {
        kind += ", emissive";
    }
    if m.textures.is_some() {
        kind += ", textured";
    }
    kind
}

/// Gives every object of `desc` a material of its own (a copy of the one it has, appended
/// after the others) and returns who is who.
pub fn tag_objects(desc: &mut SceneDesc) -> ObjectTable {
    let base = desc.materials.len() as u32;
    let mut objects = Vec::new();
    let materials = &mut desc.materials;
    let mut tag = |material: &mut u32, origin: &Origin| {
        let m = materials[*material as usize];
        objects.push(ObjectInfo { origin: origin.clone(), material: *material, material_kind: material_kind(&m) });
        *material = materials.len() as u32;
        materials.push(m);
    };
    for m in &mut desc.meshes {
        tag(&mut m.material, &m.origin);
    }
    for s in &mut desc.spheres {
        tag(&mut s.material, &s.origin);
    }
    for (p, origin) in desc.planes.iter_mut().zip(&desc.plane_origins) {
        tag(&mut p.material, origin);
    }
    ObjectTable { base, objects }
}
