//! Materials for Mitsuba 3: the course's material (a reflection model for light from the lights
//! plus the specular part of mirrors, conductors and dielectrics) as one Mitsuba BSDF.
//!
//! - The diffuse part `kd` (or the image map that replaces it: [`super::texture`]): Mitsuba's
//!   `diffuse` reflects `reflectance / pi * cos`. The course's
//!   non-normalized models (the default OriginalBlinnPhong, OriginalPhong, ModifiedPhong and
//!   ModifiedBlinnPhong without `normalized`) reflect `kd * cos` without the 1/pi, so their
//!   `reflectance` is `pi * kd`; the normalized models and Torrance-Sparrow's diffuse part have
//!   the 1/pi: `reflectance = kd`.
//! - The specular lobe `ks`: Torrance-Sparrow's (a Blinn microfacet distribution with the
//!   conductor Fresnel) is approximated by `roughconductor` (Beckmann, `alpha` =
//!   `sqrt(2 / (p + 2))`, the Beckmann width of the same Blinn exponent; Smith shadowing instead
//!   of V-cavities), said in a warning; `kdfresnel`'s `(1 - F)` on the diffuse part is dropped.
//!   The Phong and Blinn-Phong lobes have no Mitsuba twin: each is approximated, said in a
//!   warning, by a `roughconductor` of no Fresnel (`material="none"`) as wide (the Beckmann
//!   `alpha` of [`lobes::half_vector_exponent`]: a Phong lobe of exponent `p` is about a Blinn
//!   lobe of `4 p`) and as reflective along the normal (`specular_reflectance` = `ks` times
//!   [`lobes::specular_scale`]: 1 for the normalized models). Away from the normal they differ
//!   (the microfacet lobe stretches and loses light to shadowing at grazing angles).
//! - Mirrors: `conductor` with `material="none"` and `specular_reflectance` = `MirrorReflectance`;
//!   conductors: `conductor` with `eta`, `k` and that reflectance; dielectrics: `dielectric` with
//!   `int_ior` (absorption inside needs a medium: warned). `Roughness` (glint's perturbed
//!   directions) is warned.
//! - The course adds the parts; Mitsuba's `blendbsdf` mixes two with weights `1 - w` and `w`, so
//!   a sum `A + B` is `blendbsdf(0.5, 2A, 2B)` (every scale doubled). Reflectances above 1 (the
//!   course's models may reflect more than they receive) are written as `srgb` textures with
//!   `unbounded`, which Mitsuba accepts where a plain `rgb` reflectance must be in [0, 1].
//! - Diffuse and conductor BSDFs are one-sided in Mitsuba: they are wrapped in `twosided`, as the
//!   course's surfaces reflect on both sides. Dielectrics are two-sided already.

use super::xml::Element;
use crate::material::brdf::lobes;
use crate::material::{Brdf, Fresnel, Material, MaterialKind};
use glam::Vec3;
use std::f32::consts::PI;

/// The BSDF of `m` (an element without an id), with what does not map sent to `warn`, and the
/// factor its diffuse part's reflectance is `kd` times (pi for the models without the 1/pi, 2 for
/// each `blendbsdf` level above it). `kd_map`: the `bitmap` texture that gives `kd` times that
/// factor ([`super::texture`]), in place of the material's constant `kd`.
pub fn bsdf(
    m: &Material,
    ambient_light: Vec3,
    kd_map: Option<Element>,
    warn: &mut dyn FnMut(String),
) -> (Element, f32) {
    let mut parts: Vec<Part> = Vec::new();
    let scale = if normalized_diffuse(m.brdf) { 1.0 } else { PI };
    match kd_map {
        Some(map) => parts.push(Part::DiffuseMap(map)),
        None if m.diffuse != Vec3::ZERO => parts.push(Part::Diffuse(m.diffuse * scale)),
        None => {}
    }
    if m.specular != Vec3::ZERO {
        // The Beckmann width of the lobe's half-vector exponent (the lobe's own for
        // Torrance-Sparrow and Blinn-Phong).
        let alpha = beckmann_alpha(lobes::half_vector_exponent(m.brdf, m.phong_exponent));
        match m.brdf {
            Brdf::TorranceSparrow { kdfresnel, fresnel } => {
                warn(format!(
                    "Torrance-Sparrow's specular lobe (exponent {}) is approximated by Mitsuba's roughconductor (Beckmann alpha {:.4}, Smith shadowing)",
                    m.phong_exponent, alpha
                ));
                if kdfresnel {
                    warn("kdfresnel: the (1 - F) factor of the diffuse part is not exported".into());
                }
                parts.push(Part::Rough { ks: m.specular, alpha, fresnel });
            }
            model => {
                // A Phong or Blinn-Phong lobe: a rough perfect reflector of about its width and
                // its reflectance along the normal.
                let ks = m.specular * lobes::specular_scale(model, m.phong_exponent);
                warn(format!(
                    "the {} specular lobe (SpecularReflectance {}, exponent {}) has no Mitsuba twin: approximated by a roughconductor of no Fresnel (Beckmann alpha {:.4}, specular_reflectance {}: its width and its reflectance along the normal)",
                    model_name(model),
                    super::xml::triple(m.specular),
                    m.phong_exponent,
                    alpha,
                    super::xml::triple(ks)
                ));
                parts.push(Part::Rough { ks, alpha, fresnel: Fresnel::One });
            }
        }
    }
    match m.kind {
        MaterialKind::Plain => {}
        MaterialKind::Mirror => parts.push(Part::Conductor { km: m.mirror, eta_k: None }),
        MaterialKind::Conductor { eta, k } => parts.push(Part::Conductor { km: m.mirror, eta_k: Some((eta, k)) }),
        MaterialKind::Dielectric { eta, absorption } => {
            if absorption != Vec3::ZERO {
                warn(format!(
                    "the dielectric's AbsorptionCoefficient {} (Beer's law inside) needs a Mitsuba medium and the volpath integrator: not exported",
                    super::xml::triple(absorption)
                ));
            }
            parts.push(Part::Dielectric { eta });
        }
    }
    if m.roughness > 0.0 && m.kind != MaterialKind::Plain {
        warn(format!(
            "Roughness {} (glint's perturbed specular directions) is not exported: the surface is perfectly specular",
            m.roughness
        ));
    }
    if m.ambient * ambient_light != Vec3::ZERO {
        warn("the ambient term (AmbientReflectance times AmbientLight) has no Mitsuba twin: not exported".into());
    }
    let dielectric = parts.iter().any(|p| matches!(p, Part::Dielectric { .. }));
    let e = if parts.is_empty() { Part::Diffuse(Vec3::ZERO).element(1.0) } else { sum(&parts, 1.0) };
    // The diffuse part comes first, and `sum` doubles the first part's scale once when others
    // follow it.
    let kd_factor = if parts.len() > 1 { 2.0 * scale } else { scale };
    (if dielectric { e } else { Element::plugin("bsdf", "twosided").child(e) }, kd_factor)
}

/// Whether the model's diffuse part has the Lambertian 1/pi.
pub fn normalized_diffuse(model: Brdf) -> bool {
    match model {
        Brdf::OriginalBlinnPhong
        | Brdf::OriginalPhong
        | Brdf::ModifiedBlinnPhong { normalized: false }
        | Brdf::ModifiedPhong { normalized: false } => false,
        Brdf::ModifiedBlinnPhong { normalized: true }
        | Brdf::ModifiedPhong { normalized: true }
        | Brdf::TorranceSparrow { .. } => true,
    }
}

fn model_name(model: Brdf) -> &'static str {
    match model {
        Brdf::OriginalBlinnPhong => "OriginalBlinnPhong",
        Brdf::ModifiedBlinnPhong { normalized: false } => "ModifiedBlinnPhong",
        Brdf::ModifiedBlinnPhong { normalized: true } => "normalized ModifiedBlinnPhong",
        Brdf::OriginalPhong => "OriginalPhong",
        Brdf::ModifiedPhong { normalized: false } => "ModifiedPhong",
        Brdf::ModifiedPhong { normalized: true } => "normalized ModifiedPhong",
        Brdf::TorranceSparrow { .. } => "TorranceSparrow",
    }
}

/// The Beckmann roughness whose distribution is closest to a Blinn lobe of exponent `p`
/// (Walter et al. 2007: `p = 2 / alpha^2 - 2`).
pub fn beckmann_alpha(p: f32) -> f32 {
    (2.0 / (p.max(0.0) + 2.0)).sqrt()
}

/// `s` times the sum of `parts` (not empty): `A + rest = blend(0.5, 2A, 2 rest)`.
fn sum(parts: &[Part], s: f32) -> Element {
    match parts {
        [one] => one.element(s),
        [first, rest @ ..] => Element::plugin("bsdf", "blendbsdf")
            .float("weight", 0.5)
            .child(first.element(2.0 * s))
            .child(sum(rest, 2.0 * s)),
        [] => unreachable!("sum of no parts"),
    }
}

/// One part of the course's sum.
enum Part {
    /// Mitsuba `diffuse` reflectance.
    Diffuse(Vec3),
    /// A `diffuse` BSDF whose reflectance is this texture, made for the scale it is used at.
    DiffuseMap(Element),
    Conductor {
        km: Vec3,
        eta_k: Option<(f32, f32)>,
    },
    Dielectric {
        eta: f32,
    },
    Rough {
        ks: Vec3,
        alpha: f32,
        fresnel: Fresnel,
    },
}

impl Part {
    /// The part with every reflectance times `s`.
    fn element(&self, s: f32) -> Element {
        match *self {
            Part::Diffuse(r) => Element::plugin("bsdf", "diffuse").reflectance("reflectance", r * s),
            Part::DiffuseMap(ref map) => Element::plugin("bsdf", "diffuse").child(map.clone()),
            Part::Conductor { km, eta_k } => {
                let e = Element::plugin("bsdf", "conductor");
                let e = match eta_k {
                    None => e.string("material", "none"),
                    Some((eta, k)) => e.float("eta", eta).float("k", k),
                };
                e.reflectance("specular_reflectance", km * s)
            }
            Part::Dielectric { eta } => {
                let e = Element::plugin("bsdf", "dielectric").float("int_ior", eta).float("ext_ior", 1.0);
                if s == 1.0 { e } else { e.float("specular_reflectance", s).float("specular_transmittance", s) }
            }
            Part::Rough { ks, alpha, fresnel } => {
                let e =
                    Element::plugin("bsdf", "roughconductor").string("distribution", "beckmann").float("alpha", alpha);
                let e = match fresnel {
                    Fresnel::Conductor { n, k } => e.float("eta", n).float("k", k),
                    // Mitsuba's conductor has no dielectric Fresnel: a conductor of no absorption
                    // is the nearest.
                    Fresnel::Dielectric { n } => e.float("eta", n).float("k", 0.0),
                    Fresnel::One => e.string("material", "none"),
                };
                e.reflectance("specular_reflectance", ks * s)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use roxmltree::{Document, Node};

    /// The exported BSDF of `m` as XML, and its warnings.
    fn exported(m: &Material) -> (String, Vec<String>) {
        let mut warnings = Vec::new();
        let (e, _) = bsdf(m, Vec3::ZERO, None, &mut |w| warnings.push(w));
        (e.document(), warnings)
    }

    fn float(n: Node, name: &str) -> f32 {
        let p = n.children().find(|c| c.attribute("name") == Some(name)).unwrap_or_else(|| panic!("{name}"));
        let v = p.attribute("value").unwrap_or_else(|| panic!("{name} has a value"));
        v.split(',').next().unwrap().trim().parse().unwrap()
    }

    /// The roughconductor of an exported BSDF.
    fn rough<'a>(doc: &'a Document) -> Node<'a, 'a> {
        doc.descendants().find(|n| n.attribute("type") == Some("roughconductor")).expect("a roughconductor")
    }

    #[test]
    fn phong_and_blinn_phong_lobes_become_rough_reflectors_as_wide_and_as_bright_along_the_normal() {
        let lobe = |brdf, p: f32| Material {
            diffuse: Vec3::splat(0.5),
            specular: Vec3::splat(0.2),
            phong_exponent: p,
            brdf,
            ..Material::default()
        };
        // A normalized Phong lobe of exponent 90 is about a Blinn lobe of 360: alpha
        // sqrt(2 / 362); it reflects ks along the normal. The sum with the diffuse part is a
        // blend of both, each doubled.
        let (text, warnings) = exported(&lobe(Brdf::ModifiedPhong { normalized: true }, 90.0));
        let doc = Document::parse(&text).unwrap();
        let r = rough(&doc);
        assert!((float(r, "alpha") - (2.0f32 / 362.0).sqrt()).abs() < 1e-6);
        assert_eq!(
            r.children().find(|c| c.attribute("name") == Some("material")).unwrap().attribute("value"),
            Some("none")
        );
        assert!((float(r, "specular_reflectance") - 0.4).abs() < 1e-6);
        assert!(warnings.iter().any(|w| w.contains("approximated by a roughconductor")), "{warnings:?}");
        // A normalized Blinn-Phong lobe keeps its exponent.
        let (text, _) = exported(&lobe(Brdf::ModifiedBlinnPhong { normalized: true }, 50.0));
        let doc = Document::parse(&text).unwrap();
        assert!((float(rough(&doc), "alpha") - (2.0f32 / 52.0).sqrt()).abs() < 1e-6);
        // The original Phong lobe reflects ks 2 pi / (p + 1) along the normal.
        let (text, _) = exported(&lobe(Brdf::OriginalPhong, 9.0));
        let doc = Document::parse(&text).unwrap();
        let want = 2.0 * 0.2 * 2.0 * PI / 10.0;
        assert!((float(rough(&doc), "specular_reflectance") - want).abs() < 1e-5);
    }

    #[test]
    fn a_glass_lobe_is_added_to_the_dielectric() {
        let m = Material {
            specular: Vec3::splat(0.3),
            phong_exponent: 200.0,
            brdf: Brdf::ModifiedPhong { normalized: true },
            kind: MaterialKind::Dielectric { eta: 1.5, absorption: Vec3::ZERO },
            ..Material::default()
        };
        let (text, _) = exported(&m);
        let doc = Document::parse(&text).unwrap();
        let top = doc.root_element();
        // Not wrapped in twosided: the dielectric has both sides, and the one-sided lobe is not
        // seen from inside (where glint's paths go on by reflection and refraction alone).
        assert_eq!(top.attribute("type"), Some("blendbsdf"));
        let glass = top.children().find(|c| c.attribute("type") == Some("dielectric")).expect("the glass");
        assert!((float(glass, "specular_transmittance") - 2.0).abs() < 1e-6);
        assert!((float(rough(&doc), "specular_reflectance") - 0.6).abs() < 1e-6);
    }
}
