//! The renderer's error type.

use std::path::PathBuf;

/// Everything the renderer can fail at. No GPU or user input path panics; it returns one of these.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No graphics adapter could be found.
    #[error("no graphics adapter found (tried: {tried}); {hint}")]
    NoAdapter {
        /// What was tried (backends from the environment, adapters listed, the request error).
        tried: String,
        /// How to get a software adapter on a machine without a GPU.
        hint: String,
    },
    /// The adapter refused to create a device.
    #[error("could not create a device on adapter {adapter}: {message}")]
    RequestDevice {
        /// The adapter's name and backend.
        adapter: String,
        /// The error reported by wgpu.
        message: String,
    },
    /// An image size of zero or beyond the device's texture limit was asked for.
    #[error("invalid image size {width}x{height}: each side must be between 1 and {max} pixels")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// The largest side the device supports (`max_texture_dimension_2d`).
        max: u32,
    },
    /// A sample count other than 1 or 4 was asked for.
    #[error("unsupported MSAA sample count {0}: use 1 or 4")]
    InvalidSampleCount(u32),
    /// The GPU reported a validation, out-of-memory or internal error.
    #[error("GPU error: {0}")]
    Device(String),
    /// Copying the rendered image back to the CPU failed.
    #[error("reading the image back from the GPU failed: {0}")]
    Readback(String),
    /// Encoding the PNG failed.
    #[error("PNG encoding of {path} failed: {message}")]
    Png {
        /// The file that was being written.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// A file operation failed.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// The file or folder concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}
