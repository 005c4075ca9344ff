//! Images in and out of networks: RAFT-Stereo's centred padding to a multiple, and an image as
//! a padded planar `[1, 3, H, W]` tensor with replicated borders.

use burn::prelude::*;
use stereo_io::Image;

/// RAFT-Stereo's `InputPadder` (mode "sintel") to a multiple of `m`: (left, right, top, bottom).
pub fn padding(w: usize, h: usize, m: usize) -> (usize, usize, usize, usize) {
    let pw = (m - w % m) % m;
    let ph = (m - h % m) % m;
    (pw / 2, pw - pw / 2, ph / 2, ph - ph / 2)
}

/// `img` (0…1, grey taken as RGB) as `[1, 3, H + pads, W + pads]` times `scale`, its borders
/// replicated into the padding.
pub fn padded_tensor(
    img: &Image,
    pad: (usize, usize, usize, usize),
    scale: f32,
    dev: &Device,
) -> Tensor<4> {
    let img = if img.channels == 3 {
        img.clone()
    } else {
        img.to_rgb()
    };
    let (l, r, t, b) = pad;
    let (w, h) = (img.width, img.height);
    let (pw, ph) = (w + l + r, h + t + b);
    let mut v = Vec::with_capacity(3 * pw * ph);
    for c in 0..3 {
        for y in 0..ph {
            let sy = y.saturating_sub(t).min(h - 1);
            let row = img.row(sy);
            v.extend((0..pw).map(|x| row[x.saturating_sub(l).min(w - 1) * 3 + c] * scale));
        }
    }
    Tensor::from_data(TensorData::new(v, [1, 3, ph, pw]), dev)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_centres_and_borders_replicate() {
        assert_eq!(padding(10, 7, 4), (1, 1, 0, 1));
        assert_eq!(padding(8, 8, 4), (0, 0, 0, 0));
        // A 2×1 grey image [0.25, 0.5] padded by one on the left and right.
        let img = Image::from_vec(2, 1, 1, vec![0.25, 0.5]);
        let t = padded_tensor(&img, (1, 1, 0, 0), 2.0, &Device::flex());
        assert_eq!(t.dims(), [1, 3, 1, 4]);
        let v: Vec<f32> = t.into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(&v[..4], &[0.5, 0.5, 1.0, 1.0]);
    }
}
