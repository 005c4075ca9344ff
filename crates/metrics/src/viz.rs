//! Pictures of disparity and error: the KITTI devkit's false colours (`io_disp.h`
//! `writeFalseColors`) and log-scale error map (`errorImage`, `log_colormap.h`), and the turbo,
//! magma and jet maps papers use.

/// A colour map for disparity pictures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colormap {
    /// The KITTI devkit's `writeFalseColors`.
    Kitti,
    /// Google's Turbo, from 17 samples of matplotlib's table, interpolated linearly.
    Turbo,
    /// matplotlib's magma, from 17 samples, interpolated linearly.
    Magma,
    /// jet (matplotlib's, after MATLAB's), from 17 samples, interpolated linearly.
    Jet,
}

impl std::str::FromStr for Colormap {
    type Err = crate::MetricsError;
    fn from_str(s: &str) -> crate::Result<Self> {
        match s {
            "kitti" => Ok(Colormap::Kitti),
            "turbo" => Ok(Colormap::Turbo),
            "magma" => Ok(Colormap::Magma),
            "jet" => Ok(Colormap::Jet),
            _ => Err(crate::MetricsError::UnknownColormap(s.to_string())),
        }
    }
}

// matplotlib's maps sampled at 17 evenly spaced points, interpolated linearly in between.
const TURBO: [[f32; 3]; 17] = [
    [0.1900, 0.0718, 0.2322],
    [0.2511, 0.2524, 0.6337],
    [0.2763, 0.4212, 0.8912],
    [0.2586, 0.5796, 0.9988],
    [0.1584, 0.7355, 0.9231],
    [0.0927, 0.8655, 0.7623],
    [0.1966, 0.9490, 0.5947],
    [0.4278, 0.9942, 0.3857],
    [0.6436, 0.9900, 0.2336],
    [0.8047, 0.9245, 0.2046],
    [0.9330, 0.8124, 0.2267],
    [0.9931, 0.6741, 0.2035],
    [0.9836, 0.4929, 0.1285],
    [0.9211, 0.3149, 0.0548],
    [0.8161, 0.1846, 0.0181],
    [0.6645, 0.0844, 0.0042],
    [0.4796, 0.0158, 0.0106],
];
const MAGMA: [[f32; 3]; 17] = [
    [0.0015, 0.0005, 0.0139],
    [0.0396, 0.0311, 0.1335],
    [0.1131, 0.0655, 0.2768],
    [0.2117, 0.0620, 0.4186],
    [0.3167, 0.0717, 0.4854],
    [0.4147, 0.1104, 0.5047],
    [0.5128, 0.1482, 0.5076],
    [0.6136, 0.1818, 0.4985],
    [0.7164, 0.2150, 0.4753],
    [0.8169, 0.2559, 0.4365],
    [0.9043, 0.3196, 0.3881],
    [0.9609, 0.4183, 0.3596],
    [0.9867, 0.5356, 0.3822],
    [0.9961, 0.6537, 0.4462],
    [0.9969, 0.7696, 0.5349],
    [0.9924, 0.8843, 0.6401],
    [0.9871, 0.9914, 0.7495],
];
const JET: [[f32; 3]; 17] = [
    [0.0000, 0.0000, 0.5000],
    [0.0000, 0.0000, 0.7852],
    [0.0000, 0.0020, 1.0000],
    [0.0000, 0.2529, 1.0000],
    [0.0000, 0.5039, 1.0000],
    [0.0000, 0.7549, 1.0000],
    [0.0854, 1.0000, 0.8824],
    [0.2878, 1.0000, 0.6799],
    [0.4902, 1.0000, 0.4775],
    [0.6926, 1.0000, 0.2751],
    [0.8950, 1.0000, 0.0727],
    [1.0000, 0.8141, 0.0000],
    [1.0000, 0.5817, 0.0000],
    [1.0000, 0.3493, 0.0000],
    [1.0000, 0.1169, 0.0000],
    [0.7674, 0.0000, 0.0000],
    [0.5000, 0.0000, 0.0000],
];

fn sample(table: &[[f32; 3]; 17], v: f32) -> [u8; 3] {
    let t = v.clamp(0.0, 1.0) * 16.0;
    let i = (t.floor() as usize).min(15);
    let f = t - i as f32;
    std::array::from_fn(|c| ((table[i][c] * (1.0 - f) + table[i + 1][c] * f) * 255.0).round() as u8)
}

/// The KITTI devkit's false colour of `v = clamp(d / max, 0, 1)`: eight control colours with
/// weights 114, 185, 114, 174, 114, 185, 114, values truncated to 8 bits as the devkit does.
pub fn kitti_color(v: f32) -> [u8; 3] {
    const MAP: [[f32; 4]; 8] = [
        [0., 0., 0., 114.],
        [0., 0., 1., 185.],
        [1., 0., 0., 114.],
        [1., 0., 1., 174.],
        [0., 1., 0., 114.],
        [0., 1., 1., 185.],
        [1., 1., 0., 114.],
        [1., 1., 1., 0.],
    ];
    let sum: f32 = MAP.iter().map(|m| m[3]).sum();
    let mut cumsum = [0f32; 8];
    let mut weights = [0f32; 8];
    for i in 0..7 {
        weights[i] = sum / MAP[i][3];
        cumsum[i + 1] = cumsum[i] + MAP[i][3] / sum;
    }
    let v = v.clamp(0.0, 1.0);
    let Some(i) = (0..7).find(|&i| v < cumsum[i + 1]) else {
        return [255, 255, 255];
    };
    let w = 1.0 - (v - cumsum[i]) * weights[i];
    std::array::from_fn(|c| ((w * MAP[i][c] + (1.0 - w) * MAP[i + 1][c]) * 255.0) as u8)
}

/// A disparity map as an RGB picture (invalid pixels black), scaled by `max_disp`.
pub fn disparity_rgb(d: &[f32], max_disp: f32, map: Colormap) -> Vec<u8> {
    let mut out = Vec::with_capacity(d.len() * 3);
    for &v in d {
        let c = if !v.is_finite() {
            [0, 0, 0]
        } else {
            let n = v / max_disp;
            match map {
                Colormap::Kitti => kitti_color(n),
                Colormap::Turbo => sample(&TURBO, n),
                Colormap::Magma => sample(&MAGMA, n),
                Colormap::Jet => sample(&JET, n),
            }
        };
        out.extend_from_slice(&c);
    }
    out
}

/// The devkit's log error colours: rows [lo, hi) of n = min(|Δd|/3, 20·|Δd|/|d_gt|).
pub const LOG_COLORS: [(f32, f32, [u8; 3]); 10] = [
    (0.0, 0.0625, [49, 54, 149]),
    (0.0625, 0.125, [69, 117, 180]),
    (0.125, 0.25, [116, 173, 209]),
    (0.25, 0.5, [171, 217, 233]),
    (0.5, 1.0, [224, 243, 248]),
    (1.0, 2.0, [254, 224, 144]),
    (2.0, 4.0, [253, 174, 97]),
    (4.0, 8.0, [244, 109, 67]),
    (8.0, 16.0, [215, 48, 39]),
    (16.0, f32::INFINITY, [165, 0, 38]),
];

/// The devkit's `errorImage(D_noc, D_occ, log_colors = true)`: every pixel valid in the occ GT
/// (except the one-pixel border) paints its log-error colour as a 3×3 block, halved where the
/// noc GT is invalid; everything else stays black. `noc` None means every pixel is non-occluded.
pub fn error_rgb(pred: &[f32], gt: &[f32], noc: Option<&[bool]>, w: usize, h: usize) -> Vec<u8> {
    let mut out = vec![0u8; w * h * 3];
    for v in 1..h.saturating_sub(1) {
        for u in 1..w.saturating_sub(1) {
            let i = v * w + u;
            let g = gt[i];
            if !(g.is_finite() && g >= 0.0) {
                continue;
            }
            let p = if pred[i].is_finite() { pred[i] } else { 0.0 };
            let e = (p - g).abs();
            let n = (e / 3.0).min(20.0 * e / g.abs());
            let mut c = LOG_COLORS
                .iter()
                .find(|(lo, hi, _)| n >= *lo && n < *hi)
                .map_or([0; 3], |x| x.2);
            if noc.is_some_and(|m| !m[i]) {
                c = c.map(|x| (f32::from(x) * 0.5) as u8);
            }
            for v2 in v - 1..=v + 1 {
                for u2 in u - 1..=u + 1 {
                    out[(v2 * w + u2) * 3..(v2 * w + u2) * 3 + 3].copy_from_slice(&c);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kitti_false_colours_at_the_control_points() {
        assert_eq!(kitti_color(0.0), [0, 0, 0]);
        assert_eq!(
            kitti_color(0.114),
            [0, 0, 255],
            "end of the first bin: blue"
        );
        assert_eq!(kitti_color(1.0), [255, 255, 255]);
        // Half-way through the first bin: (0,0,0)→(0,0,1) at w = 0.5.
        assert_eq!(kitti_color(0.057), [0, 0, 127]);
        assert_eq!(
            disparity_rgb(&[f32::NAN], 10.0, Colormap::Jet),
            vec![0, 0, 0]
        );
        assert_eq!(disparity_rgb(&[0.0], 10.0, Colormap::Magma), vec![0, 0, 4]);
    }

    #[test]
    fn log_error_colours_mark_d1_outliers() {
        // 3×3 image, only the centre is scored: error 4 px on gt 10 → n = min(1.33, 8) → [1, 2).
        let gt = [
            f32::NAN,
            f32::NAN,
            f32::NAN,
            f32::NAN,
            10.0,
            f32::NAN,
            f32::NAN,
            f32::NAN,
            f32::NAN,
        ];
        let pred = [0.0, 0.0, 0.0, 0.0, 14.0, 0.0, 0.0, 0.0, 0.0];
        let img = error_rgb(&pred, &gt, None, 3, 3);
        assert!(
            img.chunks(3).all(|c| c == [254, 224, 144]),
            "3×3 block of the first outlier colour"
        );
        let occluded = error_rgb(&pred, &gt, Some(&[false; 9]), 3, 3);
        assert_eq!(&occluded[12..15], &[127, 112, 72]);
        // 0.1 px on 10: n = min(0.033, 0.2) → the first row; 0.25 px: n = 0.083 → the second.
        let small = error_rgb(
            &[0.0, 0.0, 0.0, 0.0, 10.1, 0.0, 0.0, 0.0, 0.0],
            &gt,
            None,
            3,
            3,
        );
        assert_eq!(&small[12..15], &[49, 54, 149]);
        let q = error_rgb(
            &[0.0, 0.0, 0.0, 0.0, 10.25, 0.0, 0.0, 0.0, 0.0],
            &gt,
            None,
            3,
            3,
        );
        assert_eq!(&q[12..15], &[69, 117, 180]);
    }
}
