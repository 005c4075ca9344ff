//! Qualitative grids, one PNG and one SVG per chosen sample: the clean and foggy left views and
//! the ground truth on top, then per model its disparity on the clean pair, on the foggy pair
//! and the foggy error map, in the KITTI devkit's colours (disparity scaled by the GT's
//! maximum). The PNG keeps the pictures pixel for pixel (scale 1).

use crate::error::SuiteError;
use crate::run::Results;
use figures::font::{cap_height, text_width};
use figures::style::{INK, TICK};
use figures::{Anchor, Figure};
use metrics::viz::{Colormap, disparity_rgb, error_rgb};
use stereo_io::image::quantize8;
use stereo_io::{DisparityMap, Image, read_disparity, read_image};

const PAD: usize = 4;
const HEAD: usize = 16;

/// Fill of the pixels a picture smaller than the ground truth does not have.
const MISSING: [u8; 3] = [200; 3];

fn image_rgb(img: &Image) -> Vec<u8> {
    img.to_rgb().data.iter().map(|&v| quantize8(v)).collect()
}

/// Every `step`-th pixel of a `w`×`h` RGB picture: (w / step) × (h / step) pixels, grey where
/// the buffer is short (a prediction of another size than the ground truth).
fn shrink(rgb: &[u8], w: usize, h: usize, step: usize) -> Vec<u8> {
    let step = step.max(1);
    let mut out = Vec::with_capacity((w / step) * (h / step) * 3);
    for y in 0..h / step {
        for x in 0..w / step {
            let i = ((y * step) * w + x * step) * 3;
            out.extend_from_slice(rgb.get(i..i + 3).unwrap_or(&MISSING));
        }
    }
    out
}

/// `label` cut with an ellipsis to fit `width` at `size`.
fn fit(label: &str, width: f64, size: f64) -> String {
    if text_width(label, size) <= width {
        return label.to_string();
    }
    let mut chars: Vec<char> = label.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let s: String = chars.iter().collect::<String>() + "…";
        if text_width(&s, size) <= width {
            return s;
        }
    }
    String::new()
}

/// The grid of sample `id` of dataset `di` under condition `ci` (foggy) with `clean_ci`, as PNG.
pub fn grid(
    r: &Results,
    di: usize,
    id: &str,
    ci: usize,
    clean_ci: Option<usize>,
) -> crate::Result<Vec<u8>> {
    grid_figure(r, di, id, ci, clean_ci).map(|f| f.png())
}

/// The grid as a figure, for its PNG and SVG ([`Figure::outputs`]).
pub fn grid_figure(
    r: &Results,
    di: usize,
    id: &str,
    ci: usize,
    clean_ci: Option<usize>,
) -> crate::Result<Figure> {
    let data = &r.data[di].data;
    let s = data
        .samples
        .iter()
        .find(|s| s.id == id)
        .ok_or_else(|| SuiteError::NoSample {
            dataset: r.datasets[di].name.clone(),
            id: id.to_string(),
        })?;
    let gt = s
        .read_disp_left(None)?
        .ok_or_else(|| SuiteError::NoGroundTruth { id: id.to_string() })?;
    let (w, h) = (gt.width, gt.height);
    let step = w.div_ceil(420).max(1);
    let (tw, th) = (w / step, h / step);
    let max_disp = gt
        .data
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(1.0f32, f32::max);
    let clean = read_image(&s.left)?;
    let fogged = r
        .fogged
        .get(&(r.datasets[di].name.clone(), r.conditions[ci].name.clone()))
        .ok_or(SuiteError::ConditionNotRun)?;
    let (fl, _) = crate::fog::pair_paths(data, s, fogged);
    let foggy = read_image(&fl)?;
    let noc = s.read_noc_mask_left()?;
    let rows = 1 + r.models.len();
    let mut c = Figure::new(
        3 * (tw + PAD) + PAD,
        rows * (th + HEAD + PAD) + PAD,
        [255; 3],
    );
    let tile = |c: &mut Figure, row: usize, col: usize, rgb: Option<&[u8]>, label: &str| {
        let x = PAD + col * (tw + PAD);
        let y = PAD + row * (th + HEAD + PAD);
        let (fx, fy) = (x as f64, y as f64);
        let text = fit(label, tw as f64, TICK);
        c.text(fx, fy + 12.0, &text, TICK, INK, Anchor::Start);
        let top = (y + HEAD) as i64;
        match rgb {
            Some(px) => c.image(x as i64, top, tw, th, shrink(px, w, h, step)),
            None => {
                c.rect(fx, top as f64, tw as f64, th as f64, [200; 3]);
                let mid = top as f64 + th as f64 / 2.0 + cap_height(TICK) / 2.0;
                c.text(
                    fx + tw as f64 / 2.0,
                    mid,
                    "failed",
                    TICK,
                    [150, 0, 0],
                    Anchor::Middle,
                );
                Ok(())
            }
        }
        .map_err(SuiteError::from)
    };
    tile(&mut c, 0, 0, Some(&image_rgb(&clean)), "left, clean")?;
    tile(
        &mut c,
        0,
        1,
        Some(&image_rgb(&foggy)),
        &format!("left, {}", r.conditions[ci].name),
    )?;
    tile(
        &mut c,
        0,
        2,
        Some(&disparity_rgb(&gt.data, max_disp, Colormap::Kitti)),
        "ground truth",
    )?;
    let read = |cond: usize, mi: usize| -> Option<DisparityMap> {
        let p = r.preds.get(&(di, cond, mi, id.to_string()))?;
        read_disparity(p, None).ok()
    };
    for (mi, m) in r.models.iter().enumerate() {
        let row = 1 + mi;
        let on_clean = clean_ci.and_then(|cc| read(cc, mi));
        let on_fog = read(ci, mi);
        tile(
            &mut c,
            row,
            0,
            on_clean
                .as_ref()
                .map(|d| disparity_rgb(&d.data, max_disp, Colormap::Kitti))
                .as_deref(),
            &format!("{}, clean", m.label),
        )?;
        tile(
            &mut c,
            row,
            1,
            on_fog
                .as_ref()
                .map(|d| disparity_rgb(&d.data, max_disp, Colormap::Kitti))
                .as_deref(),
            &format!("{}, foggy", m.label),
        )?;
        tile(
            &mut c,
            row,
            2,
            on_fog
                .as_ref()
                .map(|d| error_rgb(&d.data, &gt.data, noc.as_deref(), w, h))
                .as_deref(),
            "error, foggy",
        )?;
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_cut_to_their_tile_and_short_pictures_padded() {
        assert_eq!(fit("SGM, clean", 200.0, TICK), "SGM, clean");
        let cut = fit("CFDNet small (teacher*), foggy", 80.0, TICK);
        assert!(
            cut.ends_with('…') && text_width(&cut, TICK) <= 80.0,
            "{cut}"
        );
        assert!(cut.len() > 4, "{cut}");
        assert_eq!(fit("abc", 1.0, TICK), "");
        // 4×2 shrunk by 2 is 2×1: pixels (0, 0) and (2, 0).
        let rgb: Vec<u8> = (0..24).collect();
        assert_eq!(shrink(&rgb, 4, 2, 2), vec![0, 1, 2, 6, 7, 8]);
        // A buffer shorter than its size says fills the rest in grey.
        assert_eq!(shrink(&rgb[..3], 2, 1, 1), vec![0, 1, 2, 200, 200, 200]);
    }
}
