//! Photographic textures: crops of real photographs from a folder, as FlyingThings3D textures
//! its objects, so networks trained on the scenes see the statistics of real images.
//!
//! A [`PhotoBank`] holds every image of a folder (searched recursively, files sorted by their
//! relative path), each shrunk to at most [`MAX_SIDE`] pixels a side, as 8-bit RGB with a mip
//! pyramid for sampling without aliasing. Its [`fingerprint`](PhotoBank::fingerprint) hashes the
//! relative paths and bytes of every file, so a scene's provenance names exactly the photos it
//! was drawn from, and the same folder gives the same scenes on any machine.

use crate::GenerateError;
use std::path::{Path, PathBuf};

/// Longest side a photo is kept at: finer detail than a texture crop ever shows at the sizes
/// FlyingShapes renders, and 2.4 MB a photo with its pyramid.
pub const MAX_SIDE: usize = 768;

/// The most photos a bank holds (memory stays under ~2.5 GB); a larger folder is refused.
pub const MAX_PHOTOS: usize = 1024;

/// File endings read as photos.
const EXTENSIONS: [&str; 4] = ["png", "jpg", "jpeg", "webp"];

/// One level of a photo's pyramid: 8-bit RGB, row-major.
#[derive(Clone)]
struct Level {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Level {
    /// Bilinear sample at level coordinates, mirrored at the borders (so the photo tiles the
    /// plane without seams).
    fn sample(&self, x: f64, y: f64) -> [f64; 3] {
        let (w, h) = (self.width as f64, self.height as f64);
        let mirror = |v: f64, n: f64| {
            let m = (v + 0.5).rem_euclid(2.0 * n);
            (if m >= n { 2.0 * n - m } else { m }) - 0.5
        };
        let (x, y) = (mirror(x, w), mirror(y, h));
        let x0 = x.floor().clamp(0.0, w - 1.0);
        let y0 = y.floor().clamp(0.0, h - 1.0);
        let (fx, fy) = ((x - x0).clamp(0.0, 1.0), (y - y0).clamp(0.0, 1.0));
        let (x0, y0) = (x0 as usize, y0 as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let at =
            |xx: usize, yy: usize, c: usize| f64::from(self.rgb[(yy * self.width + xx) * 3 + c]);
        std::array::from_fn(|c| {
            let top = at(x0, y0, c) + (at(x1, y0, c) - at(x0, y0, c)) * fx;
            let bot = at(x0, y1, c) + (at(x1, y1, c) - at(x0, y1, c)) * fx;
            (top + (bot - top) * fy) / 255.0
        })
    }

    /// The next coarser level: 2×2 means (odd edges repeat their last row or column).
    fn halve(&self) -> Level {
        let (w, h) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let mut rgb = vec![0u8; w * h * 3];
        for y in 0..h {
            for x in 0..w {
                for c in 0..3 {
                    let mut s = 0u32;
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let xx = (2 * x + dx).min(self.width - 1);
                        let yy = (2 * y + dy).min(self.height - 1);
                        s += u32::from(self.rgb[(yy * self.width + xx) * 3 + c]);
                    }
                    rgb[(y * w + x) * 3 + c] = ((s + 2) / 4) as u8;
                }
            }
        }
        Level {
            width: w,
            height: h,
            rgb,
        }
    }
}

/// One photo and its pyramid, finest level first.
#[derive(Clone)]
pub struct Photo {
    levels: Vec<Level>,
}

impl Photo {
    /// A photo from 8-bit RGB pixels, at their size (the loader shrinks to [`MAX_SIDE`]).
    pub fn from_rgb8(width: usize, height: usize, rgb: Vec<u8>) -> Photo {
        let mut levels = vec![Level { width, height, rgb }];
        while levels.last().is_some_and(|l| l.width.max(l.height) > 1) {
            let next = levels.last().map(Level::halve);
            levels.extend(next);
        }
        Photo { levels }
    }

    /// Width and height of the finest level.
    pub fn size(&self) -> (usize, usize) {
        (self.levels[0].width, self.levels[0].height)
    }

    /// Colour at finest-level pixel coordinates (x, y), averaged over a footprint of
    /// `footprint` finest-level pixels (trilinear between the two nearest pyramid levels).
    pub fn sample(&self, x: f64, y: f64, footprint: f64) -> [f64; 3] {
        let lod = footprint
            .max(1.0)
            .log2()
            .min((self.levels.len() - 1) as f64);
        let k = lod.floor() as usize;
        let f = lod - k as f64;
        let at = |k: usize| {
            let s = f64::from(1u32 << k.min(31));
            self.levels[k].sample(x / s, y / s)
        };
        let a = at(k);
        if f == 0.0 || k + 1 >= self.levels.len() {
            return a;
        }
        let b = at(k + 1);
        std::array::from_fn(|c| a[c] + (b[c] - a[c]) * f)
    }
}

/// The photos of a folder, with the fingerprint of its files.
#[derive(Clone)]
pub struct PhotoBank {
    photos: Vec<Photo>,
    fingerprint: String,
    dir: PathBuf,
}

impl std::fmt::Debug for PhotoBank {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "PhotoBank({} photos from {}, {})",
            self.photos.len(),
            self.dir.display(),
            self.fingerprint
        )
    }
}

/// Two banks are the same texture source when their files are: the fingerprint decides.
impl PartialEq for PhotoBank {
    fn eq(&self, other: &Self) -> bool {
        self.fingerprint == other.fingerprint
    }
}

fn config(reason: String) -> GenerateError {
    GenerateError::Config(reason)
}

/// Image files under `dir`, recursively, as (relative path with `/`, full path), sorted.
fn list_images(dir: &Path) -> Result<Vec<(String, PathBuf)>, GenerateError> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).map_err(|e| {
            config(format!(
                "--textures {}: cannot read folder: {e}",
                d.display()
            ))
        })?;
        for e in entries {
            let e = e.map_err(|e| config(format!("--textures {}: {e}", d.display())))?;
            let path = e.path();
            // Symbolic links are followed for files only, so a link loop cannot hang the walk.
            let meta = std::fs::symlink_metadata(&path)
                .map_err(|e| config(format!("--textures {}: {e}", path.display())))?;
            if meta.is_dir() {
                stack.push(path);
                continue;
            }
            let is_image = path
                .extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| EXTENSIONS.contains(&x.to_ascii_lowercase().as_str()));
            if is_image && path.is_file() {
                let rel = path
                    .strip_prefix(dir)
                    .unwrap_or(&path)
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join("/");
                out.push((rel, path));
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Shrinks a float RGB image to at most [`MAX_SIDE`] a side and quantises it.
fn to_photo(img: &stereo_io::Image) -> Photo {
    let rgb = if img.channels == 3 {
        img.clone()
    } else {
        img.to_rgb()
    };
    let (w, h) = (rgb.width, rgb.height);
    let s = (MAX_SIDE as f64 / w.max(h) as f64).min(1.0);
    let (nw, nh) = (
        ((w as f64 * s).round() as usize).max(1),
        ((h as f64 * s).round() as usize).max(1),
    );
    let data = if (nw, nh) == (w, h) {
        rgb.data.clone()
    } else {
        imgproc::resize_bilinear(&rgb.data, w, h, 3, nw, nh)
    };
    Photo::from_rgb8(
        nw,
        nh,
        data.iter()
            .map(|&v| stereo_io::image::quantize8(v))
            .collect(),
    )
}

impl PhotoBank {
    /// Reads every PNG, JPEG and WebP image under `dir`. An unreadable image is an error naming
    /// it (a texture set that silently lost files would change the scenes without a word).
    pub fn load(dir: &Path) -> Result<PhotoBank, GenerateError> {
        let files = list_images(dir)?;
        if files.is_empty() {
            return Err(config(format!(
                "--textures {}: no PNG, JPEG or WebP image in the folder",
                dir.display()
            )));
        }
        if files.len() > MAX_PHOTOS {
            return Err(config(format!(
                "--textures {}: {} images, more than the {MAX_PHOTOS} a texture bank holds; point it at a smaller folder",
                dir.display(),
                files.len()
            )));
        }
        let mut hasher = stereo_io::hash::Sha256Hex::new();
        let mut photos = Vec::with_capacity(files.len());
        for (rel, path) in &files {
            let bytes = std::fs::read(path).map_err(|source| stereo_io::IoError::Open {
                path: path.clone(),
                source,
            })?;
            hasher.update((rel.len() as u64).to_le_bytes());
            hasher.update(rel.as_bytes());
            hasher.update((bytes.len() as u64).to_le_bytes());
            hasher.update(&bytes);
            let img = stereo_io::image::decode_image(path, &bytes)?;
            photos.push(to_photo(&img));
        }
        let fingerprint = hasher.finish();
        Ok(PhotoBank {
            photos,
            fingerprint,
            dir: dir.to_path_buf(),
        })
    }

    /// A bank of photos made in memory (tests, callers with their own images).
    pub fn from_photos(photos: Vec<Photo>, fingerprint: &str) -> PhotoBank {
        PhotoBank {
            photos,
            fingerprint: fingerprint.to_string(),
            dir: PathBuf::new(),
        }
    }

    /// SHA-256 over every file's relative path, length and bytes, in sorted order (hex).
    pub fn fingerprint(&self) -> &str {
        &self.fingerprint
    }

    /// Number of photos.
    pub fn len(&self) -> usize {
        self.photos.len()
    }

    /// Whether the bank holds no photo (never true for a loaded one).
    pub fn is_empty(&self) -> bool {
        self.photos.is_empty()
    }

    /// Photo `i`.
    pub fn photo(&self, i: usize) -> &Photo {
        &self.photos[i % self.photos.len()]
    }

    /// What a manifest records about the bank.
    pub fn source(&self) -> TextureSource {
        TextureSource {
            dir: self.dir.clone(),
            photos: self.photos.len(),
            sha256: self.fingerprint.clone(),
        }
    }
}

/// The texture folder a set was drawn from, as its manifest records it.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TextureSource {
    /// The folder as given.
    pub dir: PathBuf,
    /// Number of images read.
    pub photos: usize,
    /// [`PhotoBank::fingerprint`].
    pub sha256: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(n: usize) -> Photo {
        let rgb = (0..n * n)
            .flat_map(|i| {
                let v = if (i % n + i / n).is_multiple_of(2) {
                    0
                } else {
                    255
                };
                [v, v, v]
            })
            .collect();
        Photo::from_rgb8(n, n, rgb)
    }

    #[test]
    fn a_wide_footprint_averages_a_pixel_checkerboard_to_grey() {
        let p = checker(16);
        let sharp = p.sample(3.0, 5.0, 1.0)[0];
        assert!(sharp == 0.0 || sharp == 1.0, "{sharp}");
        // Footprint 2 → the first coarser level: every 2×2 mean is 127.5 → 128/255.
        let blurred = p.sample(3.0, 5.0, 2.0)[0];
        assert!((blurred - 128.0 / 255.0).abs() < 1e-9, "{blurred}");
    }

    #[test]
    fn sampling_mirrors_at_the_borders() {
        let rgb: Vec<u8> = (0..4u8).flat_map(|v| [v * 50, 0, 0]).collect();
        let p = Photo::from_rgb8(4, 1, rgb);
        // Pixel −1 mirrors pixel 0, pixel 4 mirrors pixel 3, pixel 9 (= 2·4 + 1) is pixel 1.
        assert_eq!(p.sample(-1.0, 0.0, 1.0)[0], 0.0);
        assert!((p.sample(4.0, 0.0, 1.0)[0] - 150.0 / 255.0).abs() < 1e-12);
        assert!((p.sample(9.0, 0.0, 1.0)[0] - 50.0 / 255.0).abs() < 1e-12);
    }

    #[test]
    fn the_fingerprint_follows_names_and_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let img = stereo_io::Image::from_vec(8, 6, 3, vec![0.5; 8 * 6 * 3]);
        stereo_io::write_image(&dir.path().join("a.png"), &img).unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        stereo_io::write_image(&dir.path().join("sub/b.png"), &img).unwrap();
        std::fs::write(dir.path().join("notes.txt"), "not an image").unwrap();
        let a = PhotoBank::load(dir.path()).unwrap();
        assert_eq!(a.len(), 2);
        assert_eq!(a, PhotoBank::load(dir.path()).unwrap());
        std::fs::rename(dir.path().join("sub/b.png"), dir.path().join("sub/c.png")).unwrap();
        let renamed = PhotoBank::load(dir.path()).unwrap();
        assert_ne!(a.fingerprint(), renamed.fingerprint());
        std::fs::write(dir.path().join("broken.jpg"), b"\xff\xd8 not really").unwrap();
        let e = PhotoBank::load(dir.path()).unwrap_err().to_string();
        assert!(e.contains("broken.jpg"), "{e}");
    }
}
