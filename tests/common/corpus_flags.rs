//! The flags column of `tests/corpus.tsv` (see its header): how a corpus scene is rendered and
//! compared. Shared by the corpus test and `examples/report_corpus.rs` (both include this file
//! by path), so that both render a row the same way.

use glint::integrator::Options;
use glint::pipeline;
use glint::render::RenderOptions;
use glint::texture::Interpolation;

#[derive(Debug, Clone, Copy, Default)]
pub struct CorpusFlags {
    /// `cull`: back-face culling of camera rays (`--cull-backfaces`).
    pub cull: bool,
    /// `bilinear`: every image texture read bilinearly (`--texture-filter bilinear`), for a
    /// reference measurably made with that filter where its file names another.
    pub bilinear: bool,
    /// `spp=N`: samples per pixel instead of the file's, to keep the sampled scenes quick.
    pub spp: Option<u32>,
    /// `region=X0:Y0:X1:Y1`: compare only the pixels with X0 <= x < X1 and Y0 <= y < Y1 (for a
    /// reference that shows an object its scene file lacks).
    pub region: Option<[u32; 4]>,
}

impl CorpusFlags {
    /// The flags of a comma-separated column (empty for none); panics on a flag it does not know.
    pub fn parse(column: &str) -> CorpusFlags {
        let flags: Vec<&str> = column.split(',').filter(|s| !s.is_empty()).collect();
        for flag in &flags {
            assert!(
                *flag == "cull" || *flag == "bilinear" || flag.starts_with("region=") || flag.starts_with("spp="),
                "corpus.tsv: unknown flag {flag:?}"
            );
        }
        CorpusFlags {
            cull: flags.contains(&"cull"),
            bilinear: flags.contains(&"bilinear"),
            spp: flags.iter().find_map(|f| f.strip_prefix("spp=")).map(|n| n.parse().expect("spp=N")),
            region: flags.iter().find_map(|f| f.strip_prefix("region=")).map(|r| {
                let n: Vec<u32> = r.split(':').map(|n| n.parse().expect("region=X0:Y0:X1:Y1")).collect();
                n.try_into().expect("region=X0:Y0:X1:Y1")
            }),
        }
    }

    /// The options `glint render` would have with these flags.
    pub fn pipeline_options(&self) -> pipeline::Options {
        let render = RenderOptions {
            trace: Options { cull_backfaces: self.cull, ..Default::default() },
            spp: self.spp,
            ..Default::default()
        };
        let texture_filter = self.bilinear.then_some(Interpolation::Bilinear);
        pipeline::Options { render, texture_filter, ..Default::default() }
    }
}
