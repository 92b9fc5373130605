//! Images as the analyzer sees them: [`RgbImage`] (owned, 8-bit RGB, row-major) and
//! [`ImageRef`] (borrowed), decoding JPEG/PNG from bytes or files, and writing PNG.

use std::path::Path;

use crate::error::{AnalyzeError, Result};

/// An 8-bit RGB image, row-major, `width * height * 3` bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// The pixels.
    pub data: Vec<u8>,
}

/// A borrowed 8-bit RGB image (`data.len() == width * height * 3`).
#[derive(Clone, Copy, Debug)]
pub struct ImageRef<'a> {
    /// Width (px).
    pub width: u32,
    /// Height (px).
    pub height: u32,
    /// The pixels, row-major.
    pub data: &'a [u8],
}

impl<'a> ImageRef<'a> {
    /// A view of `data`, checked to hold `width * height` RGB pixels.
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::Image`] if the length does not match or the image is empty.
    pub fn new(width: u32, height: u32, data: &'a [u8]) -> Result<Self> {
        let expected = width as usize * height as usize * 3;
        if width == 0 || height == 0 || data.len() != expected {
            return Err(AnalyzeError::Image {
                name: "buffer".into(),
                reason: format!(
                    "{} bytes for a {width}x{height} RGB image (expected {expected})",
                    data.len()
                ),
            });
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }
}

impl RgbImage {
    /// A borrowed view.
    pub fn view(&self) -> ImageRef<'_> {
        ImageRef {
            width: self.width,
            height: self.height,
            data: &self.data,
        }
    }

    /// Decodes a JPEG or PNG (any format the `image` crate was built with) from memory;
    /// `name` names it in errors.
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::Image`] if it does not decode.
    pub fn decode(name: &str, bytes: &[u8]) -> Result<Self> {
        let img = image::load_from_memory(bytes).map_err(|e| AnalyzeError::Image {
            name: name.to_owned(),
            reason: e.to_string(),
        })?;
        let rgb = img.into_rgb8();
        let (width, height) = rgb.dimensions();
        if width == 0 || height == 0 {
            return Err(AnalyzeError::Image {
                name: name.to_owned(),
                reason: "the image is empty".into(),
            });
        }
        Ok(Self {
            width,
            height,
            data: rgb.into_raw(),
        })
    }

    /// Reads and decodes an image file.
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::Io`] if it cannot be read, [`AnalyzeError::Image`] if it does not
    /// decode.
    pub fn load(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| AnalyzeError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::decode(&path.display().to_string(), &bytes)
    }

    /// Writes the image as PNG.
    ///
    /// # Errors
    ///
    /// [`AnalyzeError::Image`] if encoding or writing fails.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        image::save_buffer_with_format(
            path,
            &self.data,
            self.width,
            self.height,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| AnalyzeError::Image {
            name: path.display().to_string(),
            reason: e.to_string(),
        })
    }
}
