//! The log's settings.

use super::LogError;

/// Chunk compression (MCAP's own: Foxglove and every MCAP reader decompress the chunks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// zstd (level 1, the default): the logs of the demo's 20 runs (scene at 60 Hz) 102 MB,
    /// written in 2.6 s; the JSON signals' digits are most of what is left.
    #[default]
    Zstd,
    /// lz4: the same logs 167 MB, in 3.3 s (measured in the test profile on the project's
    /// 2-core machine).
    Lz4,
    /// None (the chunks as written).
    None,
}

/// Log settings.
///
/// The defaults make compact logs: zstd chunks and the 3D scene at 60 Hz (the rate Foxglove
/// draws at), every signal at every step. [`LogSettings::full`] keeps every step of the scene
/// too, uncompressed: about 6× larger (a 20 s run at 1 kHz: 8.3 MB by default, 49 MB in
/// full).
///
/// ```
/// use rpr3_core::log::{Compression, LogSettings};
/// let s = LogSettings::default();
/// assert_eq!((s.metres_per_unit, s.chunk_size, s.singularity_threshold, s.scene), (0.01, 1 << 20, 0.05, true));
/// assert_eq!((s.compression, s.scene_rate), (Compression::Zstd, Some(60.0)));
/// let full = LogSettings::full();
/// assert_eq!((full.compression, full.scene_rate), (Compression::None, None));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogSettings {
    /// Metres per model length unit in the 3D scene (default 0.01: the report's units are
    /// centimetres; the reference design's base triangle is then 1 m wide). The signals keep
    /// the model's units.
    pub metres_per_unit: f64,
    /// Target size of a chunk before compression, bytes (default 1 MiB, about 400 steps of a
    /// full simulation log): a run killed half-way loses at most the chunk being filled.
    pub chunk_size: u64,
    /// Chunk compression (default zstd).
    pub compression: Compression,
    /// The conditioning (`σ_min/σ_max` of `J_A·diag(1, 1, 1/ℓ)`) below which the run is
    /// reported near a singularity (default 0.05): an event, and the platform drawn amber.
    pub singularity_threshold: f64,
    /// Draw the mechanism (`/tf`, `/scene/*`; default true). Without it the log holds
    /// the signals and events only.
    pub scene: bool,
    /// How often the mechanism is drawn (`/tf`, `/scene/mechanism`), in Hz of the run's time
    /// (default `Some(60.0)`, the frame rate Foxglove draws at); `None`: at every step. A step
    /// is drawn when it is the first of a new `1/scene_rate` period of the run's time, when the
    /// drawing changes state (a leg leaving or re-entering its stroke, the platform turning amber
    /// or back, the reference outline appearing or going) and at the end (the last step, drawn
    /// when the log is finished). The signals and events are written at every step whatever the
    /// rate.
    pub scene_rate: Option<f64>,
}

impl Default for LogSettings {
    fn default() -> Self {
        Self {
            metres_per_unit: 0.01,
            chunk_size: 1 << 20,
            compression: Compression::Zstd,
            singularity_threshold: 0.05,
            scene: true,
            scene_rate: Some(60.0),
        }
    }
}

impl LogSettings {
    /// The default settings with every step drawn and no compression: the largest logs, each
    /// step of the scene as the run computed it (as rpr3's logs were before the compact
    /// defaults).
    pub fn full() -> Self {
        Self {
            compression: Compression::None,
            scene_rate: None,
            ..Self::default()
        }
    }

    /// Check every setting is in range.
    pub(crate) fn check(&self) -> Result<(), LogError> {
        let s = self;
        let bad = |setting, reason: String| Err(LogError::InvalidSettings { setting, reason });
        if !(s.metres_per_unit.is_finite() && s.metres_per_unit > 0.0) {
            return bad(
                "metres_per_unit",
                format!("must be finite and > 0, got {}", s.metres_per_unit),
            );
        }
        if !(1024..=1 << 30).contains(&s.chunk_size) {
            return bad(
                "chunk_size",
                format!("must be in [1 KiB, 1 GiB], got {}", s.chunk_size),
            );
        }
        if !(s.singularity_threshold.is_finite() && s.singularity_threshold >= 0.0) {
            return bad(
                "singularity_threshold",
                format!("must be finite and >= 0, got {}", s.singularity_threshold),
            );
        }
        if let Some(r) = s.scene_rate {
            if !(r.is_finite() && r > 0.0) {
                return bad(
                    "scene_rate",
                    format!("must be finite and > 0 (or None: every step), got {r}"),
                );
            }
        }
        Ok(())
    }
}
