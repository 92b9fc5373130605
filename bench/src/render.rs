//! `SimCamera`: a [`CameraGeometry`] that renders frames. Per camera, once: the phantom background
//! (see `background.rs`), a table of pixel noise and the metallic shading table. Per frame:
//! copy the background adding noise read at a random offset of the table, draw the robot's
//! tubes (outer diameters, metallic grey shading across the tube with a specular highlight
//! stripe along it, anti-aliased edges) touching only pixels near the robot, then JPEG.

use std::sync::Arc;

use ctr_formats::msgs::{CompressedImage, Header};
use nalgebra::Vector3;

use crate::background::render_background;
use crate::camera::CameraGeometry;
use crate::error::{BenchError, Result};
use crate::obstacle::Obstacle;
use crate::raster::{Coverage, pieces, rasterize};
use crate::scenario::CameraConfig;
use crate::scene::Scene;
use ctr_rng::Rng;

/// Length of the pixel-noise table (bytes); not a multiple of common image widths, so the
/// pattern does not line up from row to row.
const NOISE_TABLE_LEN: usize = (1 << 21) + 4099;

/// How a camera's frames look.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// JPEG quality, 1-100. Default 85.
    pub jpeg_quality: u8,
    /// Pixel noise, standard deviation (8-bit levels). Default 2.
    pub noise_sigma_levels: f64,
    /// Number of clutter lines on the background. Default 10.
    pub clutter_count: u32,
    /// Specular highlight strength, 0-1. Default 0.6.
    pub highlight_strength: f64,
    /// Seed of the background texture, clutter and noise.
    pub seed: u64,
    /// The phantom's obstacles, drawn into the background. Default none.
    pub obstacles: Vec<Obstacle>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            jpeg_quality: 85,
            noise_sigma_levels: 2.0,
            clutter_count: 10,
            highlight_strength: 0.6,
            seed: 1,
            obstacles: Vec::new(),
        }
    }
}

impl RenderSettings {
    /// The settings of a scenario camera table, with `seed`.
    pub fn from_config(config: &CameraConfig, seed: u64) -> Self {
        Self {
            jpeg_quality: config.jpeg_quality,
            noise_sigma_levels: config.noise_sigma_levels,
            clutter_count: config.clutter_count,
            highlight_strength: config.highlight_strength,
            seed,
            obstacles: Vec::new(),
        }
    }
}

/// An RGB image, 8 bits per channel, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbFrame {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// `width * height * 3` bytes.
    pub data: Vec<u8>,
}

impl RgbFrame {
    /// The pixel in column `x`, row `y`.
    ///
    /// # Panics
    ///
    /// If the pixel is outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * self.width + x) * 3) as usize;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// JPEG-encodes the frame (baseline, 4:2:0 below quality 90).
    ///
    /// # Errors
    ///
    /// [`BenchError::Jpeg`] (with `camera` as the name) if the encoder fails.
    pub fn to_jpeg(&self, quality: u8, camera: &str) -> Result<Vec<u8>> {
        let fail = |reason: String| BenchError::Jpeg {
            camera: camera.to_owned(),
            reason,
        };
        let (w, h) = (
            u16::try_from(self.width).map_err(|_| fail("width above 65535".into()))?,
            u16::try_from(self.height).map_err(|_| fail("height above 65535".into()))?,
        );
        let mut out = Vec::with_capacity(self.data.len() / 12);
        jpeg_encoder::Encoder::new(&mut out, quality.clamp(1, 100))
            .encode(&self.data, w, h, jpeg_encoder::ColorType::Rgb)
            .map_err(|e| fail(e.to_string()))?;
        Ok(out)
    }
}

/// A camera that renders: geometry, settings and the precomputed background and noise.
/// Cheap to clone (the buffers are shared); `Send + Sync`, so camera worker threads can render
/// through `&SimCamera`.
#[derive(Clone, Debug)]
pub struct SimCamera {
    /// The geometry.
    pub model: CameraGeometry,
    /// How frames look.
    pub settings: RenderSettings,
    background: Arc<[u8]>,
    noise: Arc<[i8]>,
    shading: Arc<[[u8; 3]; 256]>,
}

impl SimCamera {
    /// A camera with `model` and `settings`; precomputes the background (tens of ms at
    /// 1920x1080).
    pub fn new(model: CameraGeometry, settings: RenderSettings) -> Self {
        let background = render_background(
            &model,
            settings.seed,
            settings.clutter_count,
            &settings.obstacles,
        )
        .into();
        let mut rng = Rng::new(settings.seed, 0x4015E);
        let sigma = settings.noise_sigma_levels;
        let noise = (0..NOISE_TABLE_LEN)
            .map(|_| (sigma * rng.normal()).round().clamp(-127.0, 127.0) as i8)
            .collect();
        let shading = Arc::new(shading_table(settings.highlight_strength));
        Self {
            model,
            settings,
            background,
            noise,
            shading,
        }
    }

    /// The camera of a scenario camera table (`seed`: the scenario's seed and the camera's
    /// index mixed).
    pub fn from_config(config: &CameraConfig, seed: u64) -> Self {
        Self::new(
            CameraGeometry::from_config(config),
            RenderSettings::from_config(config, seed),
        )
    }

    /// A camera from a recorded projection (robot frame m to pixels, row-major), e.g. a
    /// `CameraCalibration` message, with default render settings seeded by the name.
    ///
    /// # Errors
    ///
    /// [`BenchError::BadCamera`] for a projection that is not a camera.
    pub fn from_projection(
        name: &str,
        width: u32,
        height: u32,
        projection: &[f64; 12],
    ) -> Result<Self> {
        let model = CameraGeometry::from_projection(name, width, height, projection)?;
        let seed = ctr_rng::fnv1a64(name.as_bytes());
        Ok(Self::new(
            model,
            RenderSettings {
                seed,
                ..RenderSettings::default()
            },
        ))
    }

    /// The background without the robot and without noise (RGB).
    pub fn background_rgb(&self) -> &[u8] {
        &self.background
    }

    /// The frame without pixel noise.
    pub fn render_rgb(&self, scene: &Scene) -> RgbFrame {
        self.render(scene, None)
    }

    /// The frame with the pixel noise of frame `frame_index` (deterministic).
    pub fn render_rgb_noisy(&self, scene: &Scene, frame_index: u64) -> RgbFrame {
        self.render(scene, Some(frame_index))
    }

    /// The noisy frame `frame_index` as JPEG at the configured quality.
    ///
    /// # Errors
    ///
    /// [`BenchError::Jpeg`] if encoding fails.
    pub fn render_jpeg(&self, scene: &Scene, frame_index: u64) -> Result<Vec<u8>> {
        self.render_rgb_noisy(scene, frame_index)
            .to_jpeg(self.settings.jpeg_quality, &self.model.name)
    }

    /// [`SimCamera::render_jpeg`] as a `CompressedImage` stamped `stamp_nanos` in the optical
    /// frame.
    ///
    /// # Errors
    ///
    /// [`BenchError::Jpeg`] if encoding fails.
    pub fn compressed_image(
        &self,
        scene: &Scene,
        frame_index: u64,
        stamp_nanos: u64,
    ) -> Result<CompressedImage> {
        Ok(CompressedImage {
            header: Header::new(stamp_nanos, &self.model.optical_frame()),
            format: "jpeg".into(),
            data: self.render_jpeg(scene, frame_index)?,
        })
    }

    fn render(&self, scene: &Scene, frame_index: Option<u64>) -> RgbFrame {
        let (w, h) = (self.model.width as usize, self.model.height as usize);
        let offset = frame_index.map(|k| {
            (Rng::new(self.settings.seed ^ 0xF4A3_E000, k).next_u64() % NOISE_TABLE_LEN as u64)
                as usize
        });
        let mut data = match offset {
            Some(off) => self.noisy_background(off),
            None => self.background.to_vec(),
        };
        if let Some(cov) = self.robot_coverage(scene) {
            self.composite(&mut data, &cov, offset);
        }
        RgbFrame {
            width: w as u32,
            height: h as u32,
            data,
        }
    }

    /// The background plus the noise table read from `offset` (wrapping).
    fn noisy_background(&self, offset: usize) -> Vec<u8> {
        let bg = &self.background[..];
        let mut out = Vec::with_capacity(bg.len());
        let mut i = 0;
        while i < bg.len() {
            let start = (offset + i) % NOISE_TABLE_LEN;
            let n = (NOISE_TABLE_LEN - start).min(bg.len() - i);
            let noise = &self.noise[start..start + n];
            out.extend(
                bg[i..i + n]
                    .iter()
                    .zip(noise)
                    .map(|(&b, &z)| b.saturating_add_signed(z)),
            );
            i += n;
        }
        out
    }

    /// The robot's coverage (straight section behind the base included), if in view.
    fn robot_coverage(&self, scene: &Scene) -> Option<Coverage> {
        let backbone = scene.backbone()?;
        let (points, radii) = backbone.with_straight_section();
        let base_tangent = backbone
            .tangents
            .first()
            .copied()
            .unwrap_or_else(Vector3::z);
        let mut px = Vec::with_capacity(points.len());
        let mut pr = Vec::with_capacity(points.len());
        for (k, (p, r)) in points.iter().zip(&radii).enumerate() {
            let tangent = if k == 0 {
                base_tangent
            } else {
                backbone.tangents[k - 1]
            };
            let (Some((x, y)), Some(rad)) = (
                self.model.project_mm(p),
                self.model.pixel_radius(p, &tangent, *r),
            ) else {
                // A point behind the camera: the bench's cameras never see that.
                continue;
            };
            px.push([x as f32, y as f32]);
            pr.push(rad as f32);
        }
        rasterize(
            &pieces(&px, &pr),
            self.model.width as usize,
            self.model.height as usize,
        )
    }

    /// Blends the tube colour over the clean background by coverage, adding the frame's noise.
    fn composite(&self, data: &mut [u8], cov: &Coverage, offset: Option<usize>) {
        let w = self.model.width as usize;
        for y in 0..cov.height {
            for x in 0..cov.width {
                let k = y * cov.width + x;
                let c = cov.coverage[k];
                if c <= 0.0 {
                    continue;
                }
                let u = cov.across[k].clamp(-1.0, 1.0);
                let metal = self.shading[((u + 1.0) * 127.5).round() as usize];
                let i = ((cov.y0 + y) * w + cov.x0 + x) * 3;
                for ch in 0..3 {
                    let bg = f32::from(self.background[i + ch]);
                    let v = bg + (f32::from(metal[ch]) - bg) * c;
                    let noise = offset.map_or(0.0, |off| {
                        f32::from(self.noise[(off + i + ch) % NOISE_TABLE_LEN])
                    });
                    // `as` saturates: the clamp to 0..=255 comes with the cast.
                    data[i + ch] = (v + noise + 0.5) as u8;
                }
            }
        }
    }
}

/// The metallic tube colour by across-tube coordinate `u ∈ [-1, 1]` (index `(u + 1) * 127.5`):
/// a cylinder lit from the upper left (the side `u > 0`), ambient + diffuse + a specular
/// stripe, slightly blue-grey.
fn shading_table(highlight_strength: f64) -> [[u8; 3]; 256] {
    let light = Vector3::new(0.45, 0.0, 0.89).normalize();
    let half = (light + Vector3::z()).normalize();
    let mut table = [[0u8; 3]; 256];
    for (k, entry) in table.iter_mut().enumerate() {
        let u = k as f64 / 127.5 - 1.0;
        let normal = Vector3::new(u, 0.0, (1.0 - u * u).max(0.0).sqrt());
        let diffuse = normal.dot(&light).max(0.0);
        let specular = normal.dot(&half).max(0.0).powi(40);
        let grey = 45.0 + 120.0 * diffuse + 150.0 * highlight_strength * specular;
        let tint = [0.96, 0.99, 1.04];
        for c in 0..3 {
            entry[c] = (grey * tint[c]).round().clamp(0.0, 255.0) as u8;
        }
    }
    table
}
