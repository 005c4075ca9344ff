#![no_main]
//! Images: `read_image` (format guessed from content: PNG, JPEG, WebP). The first byte picks
//! the extension the file gets, as inputs arrive with any of them.
use fogbench_fuzz::write_input;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let ext = match data.first().map(|b| b % 3) {
        Some(0) => "png",
        Some(1) => "jpg",
        _ => "webp",
    };
    let p = write_input(&format!("input.{ext}"), data);
    if let Ok(img) = stereo_io::read_image(&p) {
        let _ = img.to_gray();
    }
});
