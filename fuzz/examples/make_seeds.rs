//! Writes small seed files for the stereo-io fuzz targets by cropping the real samples in
//! `datasets/samples` and writing them back in every format stereo-io writes:
//! `cargo +nightly run --example make_seeds -- <datasets/samples> <out-dir>`.
//! (Hand-written variants — big-endian PFM, other NumPy dtypes, .npz — come from
//! tools/make_seeds.py.)
use stereo_io::image::{Image, write_image};
use stereo_io::{DispFormat, DisparityMap, read_disparity, read_image, write_disparity};
use std::path::{Path, PathBuf};

fn crop_img(img: &Image, w: usize, h: usize) -> Image {
    let (x0, y0) = ((img.width - w) / 2, (img.height - h) / 2);
    let c = img.channels;
    let mut data = Vec::with_capacity(w * h * c);
    for y in y0..y0 + h {
        let row = &img.data[(y * img.width + x0) * c..(y * img.width + x0 + w) * c];
        data.extend_from_slice(row);
    }
    Image { width: w, height: h, channels: c, bit_depth: img.bit_depth, data }
}

fn crop_disp(d: &DisparityMap, w: usize, h: usize) -> DisparityMap {
    let (x0, y0) = ((d.width - w) / 2, (d.height - h) / 2);
    let mut data = Vec::with_capacity(w * h);
    for y in y0..y0 + h {
        data.extend_from_slice(&d.data[y * d.width + x0..y * d.width + x0 + w]);
    }
    DisparityMap::from_vec(w, h, data)
}

fn main() {
    let mut a = std::env::args().skip(1);
    let samples = PathBuf::from(a.next().expect("usage: make_seeds <samples> <out>"));
    let out = PathBuf::from(a.next().expect("usage: make_seeds <samples> <out>"));
    let dir = |t: &str| {
        let d = out.join(t);
        std::fs::create_dir_all(&d).unwrap();
        d
    };
    let s = |p: &str| samples.join(p);
    let say = |p: &Path| println!("{} {}", p.display(), std::fs::metadata(p).unwrap().len());

    // Images: colour (SceneFlow), grey (KITTI 2012), 16-bit grey as PNG.
    let (im, px) = (dir("image"), dir("disparity_png"));
    let rgb = read_image(&s("sceneflow/RGB_cleanpass/left/A-0032-0006.png")).unwrap();
    let grey = read_image(&s("kitti2012/training/image_0/000151_10.png")).unwrap();
    for (name, img) in [("rgb", crop_img(&rgb, 24, 16)), ("grey", crop_img(&grey, 24, 16))] {
        for ext in ["png", "jpg", "webp"] {
            let p = im.join(format!("{name}.{ext}"));
            write_image(&p, &img).unwrap();
            say(&p);
        }
    }
    let mut g16 = crop_img(&grey, 16, 8);
    g16.bit_depth = stereo_io::BitDepth::Sixteen;
    let p = im.join("grey16.png");
    write_image(&p, &g16).unwrap();
    say(&p);

    // Disparities: SceneFlow PFM and KITTI PNGs, cropped, in every format.
    let sf = read_disparity(&s("sceneflow/disparity/left/A-0032-0006.pfm"), None).unwrap();
    let k12 = read_disparity(&s("kitti2012/training/disp_occ/000151_10.png"), None).unwrap();
    let k15 = read_disparity(&s("kitti2015/training/disp_occ_0/000046_10.png"), None).unwrap();
    let mb = read_disparity(
        &s("middlebury2014/MiddEval3/trainingQ/Motorcycle/disp0GT.pfm"),
        None,
    )
    .unwrap();
    let maps = [
        ("sceneflow", crop_disp(&sf, 20, 12)),
        ("kitti2012", crop_disp(&k12, 20, 12)),
        ("kitti2015", crop_disp(&k15, 20, 12)),
        ("middlebury", crop_disp(&mb, 20, 12)),
    ];
    let (pfm, npy, exr) = (dir("pfm"), dir("npy"), dir("exr"));
    for (name, m) in &maps {
        for (d, ext) in [(&pfm, "pfm"), (&px, "png"), (&npy, "npy"), (&exr, "exr")] {
            let p = d.join(format!("{name}.{ext}"));
            write_disparity(&p, m, None).unwrap();
            say(&p);
        }
        // Middlebury 2006 PNGs hold at most 255 / scale px: scale the map into range.
        let max = m.range().map_or(1.0, |r| r.1).max(1.0);
        let small = DisparityMap::from_vec(
            m.width,
            m.height,
            m.data.iter().map(|v| v * 80.0 / max).collect(),
        );
        let p = px.join(format!("{name}-mb2006.png"));
        write_disparity(&p, &small, Some(DispFormat::Middlebury2006 { scale: 3.0 })).unwrap();
        say(&p);
    }
}
