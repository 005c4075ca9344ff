#![no_main]
//! Calibration text: KITTI (`calib/*.txt`, `calib_cam_to_cam/*.txt`) for both camera pairs,
//! and Middlebury 2014 / ETH3D `calib.txt`.
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;
use stereo_io::calib::{KittiCameras, read_kitti, read_middlebury};

fuzz_target!(|data: &[u8]| {
    let p = write_input("calib.txt", data);
    let _ = read_kitti(&p, KittiCameras::Gray);
    let _ = read_kitti(&p, KittiCameras::Color);
    if let Ok(m) = read_middlebury(&p) {
        if let Some(c) = m.calib {
            let _ = c.depth(1.0);
            let _ = c.disparity(1.0);
        }
    }
});
