//! What can go wrong while building a figure.

/// A figure that cannot be drawn as asked.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// A picture's buffer does not hold `width × height` RGB pixels.
    #[error("a {width}×{height} picture needs {} bytes of RGB, got {len}", width * height * 3)]
    ImageSize {
        /// The picture's width in pixels.
        width: usize,
        /// The picture's height in pixels.
        height: usize,
        /// The buffer's length in bytes.
        len: usize,
    },
}
