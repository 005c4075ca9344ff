//! Qualitative grids, one PNG per chosen sample: the clean and foggy left views and the ground
//! truth on top, then per model its disparity on the clean pair, on the foggy pair and the
//! foggy error map, in the KITTI devkit's colours (disparity scaled by the GT's maximum).

use crate::run::Results;
use figures::Canvas;
use metrics::viz::{Colormap, disparity_rgb, error_rgb};
use stereo_io::image::quantize8;
use stereo_io::{DisparityMap, Image, read_disparity, read_image};

const PAD: usize = 4;
const HEAD: usize = 14;

fn image_rgb(img: &Image) -> Vec<u8> {
    img.to_rgb().data.iter().map(|&v| quantize8(v)).collect()
}

/// The grid of sample `id` of dataset `di` under condition `ci` (foggy) with `clean_ci`.
pub fn grid(
    r: &Results,
    di: usize,
    id: &str,
    ci: usize,
    clean_ci: Option<usize>,
) -> Result<Vec<u8>, String> {
    let data = &r.data[di].data;
    let s = data
        .samples
        .iter()
        .find(|s| s.id == id)
        .ok_or_else(|| format!("{} has no sample {id:?}", r.datasets[di].name))?;
    let gt = s
        .read_disp_left(None)
        .map_err(|e| e.to_string())?
        .ok_or_else(|| format!("sample {id} has no ground truth"))?;
    let (w, h) = (gt.width, gt.height);
    let step = w.div_ceil(420).max(1);
    let (tw, th) = (w / step, h / step);
    let max_disp = gt
        .data
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(1.0f32, f32::max);
    let clean = read_image(&s.left).map_err(|e| e.to_string())?;
    let fogged = r
        .fogged
        .get(&(r.datasets[di].name.clone(), r.conditions[ci].name.clone()))
        .ok_or("condition not run on this dataset")?;
    let (fl, _) = crate::fog::pair_paths(data, s, fogged);
    let foggy = read_image(&fl).map_err(|e| e.to_string())?;
    let noc = s.read_noc_mask_left().map_err(|e| e.to_string())?;
    let rows = 1 + r.models.len();
    let mut c = Canvas::new(
        3 * (tw + PAD) + PAD,
        rows * (th + HEAD + PAD) + PAD,
        [255; 3],
    );
    let tile = |c: &mut Canvas, row: usize, col: usize, rgb: Option<&[u8]>, label: &str| {
        let x = (PAD + col * (tw + PAD)) as i64;
        let y = (PAD + row * (th + HEAD + PAD)) as i64;
        let mut text = label.to_string();
        let max_chars = tw / 8;
        if text.chars().count() > max_chars {
            text = text
                .chars()
                .take(max_chars.saturating_sub(1))
                .collect::<String>()
                + "~";
        }
        c.text(x, y + 2, &text, 1, [0; 3]);
        match rgb {
            Some(px) => c.paste(x, y + HEAD as i64, px, w, h, step),
            None => {
                c.rect(x, y + HEAD as i64, tw as i64, th as i64, [200; 3]);
                c.text(x + 8, y + HEAD as i64 + 8, "failed", 1, [120, 0, 0]);
            }
        }
    };
    tile(&mut c, 0, 0, Some(&image_rgb(&clean)), "left, clean");
    tile(
        &mut c,
        0,
        1,
        Some(&image_rgb(&foggy)),
        &format!("left, {}", r.conditions[ci].name),
    );
    tile(
        &mut c,
        0,
        2,
        Some(&disparity_rgb(&gt.data, max_disp, Colormap::Kitti)),
        "ground truth",
    );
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
        );
        tile(
            &mut c,
            row,
            1,
            on_fog
                .as_ref()
                .map(|d| disparity_rgb(&d.data, max_disp, Colormap::Kitti))
                .as_deref(),
            &format!("{}, foggy", m.label),
        );
        tile(
            &mut c,
            row,
            2,
            on_fog
                .as_ref()
                .map(|d| error_rgb(&d.data, &gt.data, noc.as_deref(), w, h))
                .as_deref(),
            "error, foggy",
        );
    }
    Ok(c.png())
}
