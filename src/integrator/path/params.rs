//! The path tracer's options (the course's `RendererParams` and glint's own words, see the
//! module doc of [`super`]) and the weights of multiple importance sampling they choose.

use crate::light::LightSampling;

/// How emission found by directions drawn for the reflection model is weighed against light
/// samples when next-event estimation is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mis {
    /// Not at all: next-event estimation alone counts direct light (the course's rule).
    #[default]
    Off,
    /// The balance heuristic (`MIS_BALANCE`).
    Balance,
    /// The power heuristic with exponent 2 (`MIS`; Veach's recommendation).
    Power,
}

/// The path tracer's options (the course's `RendererParams`, `SplittingFactor`,
/// `MinRecursionDepth`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PathParams {
    pub next_event: bool,
    /// Draw directions by the reflection model's own sampling instead of uniformly.
    pub importance: bool,
    pub russian_roulette: bool,
    pub mis: Mis,
    /// Directions traced from a camera ray's first hit (at least 1).
    pub splitting: u32,
    /// Bounces before Russian roulette may stop a path.
    pub min_depth: u32,
    /// Next-event estimation samples one light per vertex, chosen uniformly, instead of every
    /// light (`SampleOneLight`, glint's own word; what Mitsuba 3's path tracer does).
    pub one_light: bool,
}

impl Default for PathParams {
    /// The course's default: uniform sampling, no NEE, no Russian roulette.
    fn default() -> Self {
        PathParams {
            next_event: false,
            importance: false,
            russian_roulette: false,
            mis: Mis::Off,
            splitting: 1,
            min_depth: 0,
            one_light: false,
        }
    }
}

/// The largest `SplittingFactor` accepted (each is a path per first hit), in files and on the
/// command line.
pub const MAX_SPLITTING: u32 = 4096;

/// The `RendererParams` words glint knows.
pub const PARAM_WORDS: [&str; 6] =
    ["NextEventEstimation", "ImportanceSampling", "RussianRoulette", "MIS_BALANCE", "MIS", "SampleOneLight"];

impl PathParams {
    /// What glint recommends when nothing is asked: NEE, importance sampling, Russian roulette
    /// and the power heuristic.
    pub const RECOMMENDED: PathParams = PathParams {
        next_event: true,
        importance: true,
        russian_roulette: true,
        mis: Mis::Power,
        splitting: 1,
        min_depth: 0,
        one_light: false,
    };

    /// Sets the flags of a `RendererParams` list (whitespace-separated, any order; case is
    /// ignored); the words it does not know are returned.
    pub fn parse_flags(&mut self, text: &str) -> Vec<String> {
        let mut unknown = Vec::new();
        for word in text.split_ascii_whitespace() {
            match word.to_ascii_lowercase().as_str() {
                "nexteventestimation" => self.next_event = true,
                "importancesampling" => self.importance = true,
                "russianroulette" => self.russian_roulette = true,
                "mis_balance" => self.mis = Mis::Balance,
                "mis" | "mis_power" => self.mis = Mis::Power,
                "sampleonelight" => self.one_light = true,
                _ => unknown.push(word.to_string()),
            }
        }
        unknown
    }

    /// The flags as a `RendererParams` list.
    pub fn flags(&self) -> String {
        let mut words = Vec::new();
        if self.next_event {
            words.push("NextEventEstimation");
        }
        if self.importance {
            words.push("ImportanceSampling");
        }
        if self.russian_roulette {
            words.push("RussianRoulette");
        }
        match self.mis {
            Mis::Off => {}
            Mis::Balance => words.push("MIS_BALANCE"),
            Mis::Power => words.push("MIS"),
        }
        if self.one_light {
            words.push("SampleOneLight");
        }
        words.join(" ")
    }

    /// The probability with which next-event estimation samples a given one of `lights` lights
    /// at a vertex.
    #[inline]
    pub(super) fn light_choice(&self, lights: usize) -> f32 {
        if self.one_light { 1.0 / lights as f32 } else { 1.0 }
    }

    /// How emissive meshes and squares are sampled: with MIS (glint's own estimators) over what
    /// the point sees of them (a small mesh's faces turned to it, a square's solid angle), else
    /// as the course's estimators sample them, by area (`light::mesh`, `light::area`). Light
    /// samples and the densities of hits and crossings agree through it.
    #[inline(always)]
    pub(super) fn light_sampling(&self) -> LightSampling {
        if self.mis == Mis::Off { LightSampling::Area } else { LightSampling::Seen }
    }

    /// The share of a sample drawn with density `a` where another strategy draws the same
    /// with density `b`. Where that is 0/0 or inf/inf (a square light sampled exactly edge-on,
    /// whose density is infinite and whose sample brings nothing), the limit of the ratio: 1
    /// when `a` is the larger, else 0, rather than a NaN that would blacken the pixel's sample.
    pub(super) fn mis_weight(&self, a: f32, b: f32) -> f32 {
        let w = match self.mis {
            Mis::Off => 1.0,
            Mis::Balance => a / (a + b),
            Mis::Power => a * a / (a * a + b * b),
        };
        if w.is_nan() { limit_weight(a, b) } else { w }
    }
}

/// [`PathParams::mis_weight`] where its ratio is undefined (out of line: it never is on the
/// common path).
#[cold]
fn limit_weight(a: f32, b: f32) -> f32 {
    if a > b { 1.0 } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mis_weights_are_shares_and_never_nan() {
        for mis in [Mis::Balance, Mis::Power] {
            let p = PathParams { mis, ..PathParams::default() };
            let (a, b) = (p.mis_weight(2.0, 3.0), p.mis_weight(3.0, 2.0));
            assert!((a + b - 1.0).abs() < 1e-6 && a < b, "{mis:?}: {a} + {b}");
            // A light sampled edge-on (infinite density) against a finite one, and 0/0.
            assert_eq!(p.mis_weight(f32::INFINITY, 0.5), 1.0, "{mis:?}");
            assert_eq!(p.mis_weight(0.5, f32::INFINITY), 0.0, "{mis:?}");
            assert_eq!(p.mis_weight(0.0, 0.0), 0.0, "{mis:?}");
            assert_eq!(p.mis_weight(f32::INFINITY, f32::INFINITY), 0.0, "{mis:?}");
        }
        assert_eq!(PathParams::default().mis_weight(f32::INFINITY, 1.0), 1.0, "without MIS every sample counts");
    }
}
