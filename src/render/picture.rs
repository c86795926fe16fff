//! A rendered RGBA8 picture and its atomic PNG writer.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::error::RenderError;

/// An 8-bit RGBA image (sRGB-encoded, rows top to bottom, no padding).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderedImage {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl RenderedImage {
    /// An image from tightly packed RGBA8 rows; `None` if the length does not match.
    #[must_use]
    pub fn from_rgba(width: u32, height: u32, rgba: Vec<u8>) -> Option<Self> {
        (rgba.len() as u64 == u64::from(width) * u64::from(height) * 4).then_some(Self {
            width,
            height,
            rgba,
        })
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, RGBA8, row after row.
    #[must_use]
    pub fn as_rgba(&self) -> &[u8] {
        &self.rgba
    }

    /// The pixel at column `x`, row `y` (top-left origin); `None` outside the image.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = ((u64::from(y) * u64::from(self.width) + u64::from(x)) * 4) as usize;
        let p = self.rgba.get(i..i + 4)?;
        Some([p[0], p[1], p[2], p[3]])
    }

    /// Iterates over all pixels.
    pub fn pixels(&self) -> impl Iterator<Item = [u8; 4]> + '_ {
        self.rgba.chunks_exact(4).map(|p| [p[0], p[1], p[2], p[3]])
    }

    /// Converts into an [`image::RgbaImage`].
    #[must_use]
    pub fn into_image(self) -> Option<::image::RgbaImage> {
        ::image::RgbaImage::from_raw(self.width, self.height, self.rgba)
    }

    /// Writes a PNG atomically: to a temporary file in the same folder, then renamed over `path`.
    ///
    /// # Errors
    /// [`RenderError::Io`] when the folder is not writable, [`RenderError::Png`] when encoding fails.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), RenderError> {
        let path = path.as_ref();
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "image.png".to_owned());
        let temp = folder.join(format!(".{name}.{}.tmp", std::process::id()));
        let result = self.write_png_to(&temp).and_then(|()| {
            std::fs::rename(&temp, path).map_err(|source| RenderError::Io {
                path: path.to_path_buf(),
                source,
            })
        });
        if result.is_err() {
            let _ = std::fs::remove_file(&temp);
        }
        result
    }

    fn write_png_to(&self, temp: &Path) -> Result<(), RenderError> {
        use ::image::ImageEncoder;
        let io_error = |source| RenderError::Io {
            path: temp.to_path_buf(),
            source,
        };
        let file = std::fs::File::create(temp).map_err(io_error)?;
        let mut writer = std::io::BufWriter::new(file);
        ::image::codecs::png::PngEncoder::new(&mut writer)
            .write_image(
                &self.rgba,
                self.width,
                self.height,
                ::image::ExtendedColorType::Rgba8,
            )
            .map_err(|e| RenderError::Png {
                path: temp.to_path_buf(),
                message: e.to_string(),
            })?;
        let file = writer.into_inner().map_err(|e| io_error(e.into_error()))?;
        file.sync_all().map_err(io_error)?;
        let mut file = file;
        file.flush().map_err(io_error)
    }
}
