//! Indoor scenes at Middlebury's depth range: a floor below the cameras, a back wall and side
//! walls 1.5–6 m away, boxes standing on the floor and stacked on each other, and panels
//! (books, boards, pictures) leaning at random slants, the nearest at the set's largest
//! disparity. No sky: every pixel has a finite depth, as in Middlebury's scenes.
//!
//! Dimensions are metres for Middlebury 2014's rig (baseline ≈ 0.18 m), scaled by the
//! rig's baseline against it.

use crate::scene::{
    Background, Painter, Planar, Scene, SceneConfig, Shape, V3, boxed, cross, normalize, rect,
    rotate,
};
use stereo_io::seed::Rng;

/// Middlebury 2014's typical baseline in metres (176–193 mm across its scenes).
const MIDDLEBURY_BASELINE: f64 = 0.18;

/// Draws one room; dimensions in metres × `k` (the baseline against Middlebury's).
pub(crate) fn indoor_scene(cfg: &SceneConfig, painter: &Painter, rng: &mut Rng) -> Scene {
    let cam = cfg.camera();
    let k = cam.baseline / MIDDLEBURY_BASELINE;
    let fb = cam.focal * cam.baseline;
    let z_min = fb / cfg.max_disp;
    // The room's depth: the back wall 2–6 times the nearest depth, so disparities span
    // Middlebury's ratio of nearest to farthest (3–6×).
    let wall_z = z_min * rng.uniform(2.5, 6.0);
    // Low enough that the floor's bottom row stays within the disparity limit.
    let floor_limit = cam.baseline * (cam.height as f64 - 1.0 - cam.cy) / cfg.max_disp * 1.05;
    let cam_h = (k * rng.uniform(0.4, 1.2)).max(floor_limit);
    let half_w = wall_z * rng.uniform(0.5, 1.0);
    let mut objects: Vec<Planar> = Vec::new();
    // Side walls, when they fall inside the view.
    for side in [-1.0f64, 1.0] {
        if rng.below(2) == 0 {
            let t = painter.texture(rng, wall_z);
            let height = cam_h + wall_z;
            objects.push(rect(
                [side * half_w, cam_h - height / 2.0, (z_min + wall_z) / 2.0],
                [0.0, 0.0, 1.0],
                [0.0, 1.0, 0.0],
                (wall_z - z_min) / 2.0,
                height / 2.0,
                t,
            ));
        }
    }
    // Boxes on the floor, some with a second box on top.
    let boxes = 3 + rng.below(10) as usize;
    for _ in 0..boxes {
        let size = [
            k * rng.uniform(0.1, 0.7),
            k * rng.uniform(0.1, 0.8),
            k * rng.uniform(0.1, 0.7),
        ];
        let reach = size[0].hypot(size[2]) / 2.0;
        let z = rng.uniform(z_min + reach, (wall_z - reach).max(z_min + reach + 1e-3));
        let x = rng.uniform(-half_w + reach, half_w - reach);
        let yaw = rng.uniform(-0.8, 0.8);
        let tex: [_; 3] = std::array::from_fn(|_| painter.texture(rng, z));
        objects.extend(boxed([x, cam_h, z], size, yaw, &tex, &[]));
        if rng.below(3) == 0 {
            let top = [
                size[0] * rng.uniform(0.4, 0.9),
                k * rng.uniform(0.05, 0.4),
                size[2] * rng.uniform(0.4, 0.9),
            ];
            let tex: [_; 3] = std::array::from_fn(|_| painter.texture(rng, z));
            objects.extend(boxed(
                [x, cam_h - size[1], z],
                top,
                yaw + rng.uniform(-0.5, 0.5),
                &tex,
                &[],
            ));
        }
    }
    // Panels and discs at random slants between the nearest depth and the wall.
    let panels = 2 + rng.below(7) as usize;
    for _ in 0..panels {
        let r = k * rng.uniform(0.08, 0.5);
        // A rectangle's corner reaches √2·r from its centre.
        let reach = r * std::f64::consts::SQRT_2;
        let z = rng.uniform(z_min + reach, (wall_z - reach).max(z_min + reach + 1e-3));
        let u = rng.uniform(0.0, cam.width as f64);
        let v = rng.uniform(0.0, cam.height as f64);
        let origin: V3 = [
            (u - cam.cx) * z / cam.focal,
            ((v - cam.cy) * z / cam.focal).min(cam_h - r),
            z,
        ];
        let normal = normalize(rotate(
            [0.0, 0.0, -1.0],
            rng.uniform(-1.0, 1.0),
            rng.uniform(-0.7, 0.7),
        ));
        let e1 = normalize(cross([0.0, 1.0, 0.0], normal));
        let e2 = cross(normal, e1);
        let texture = painter.texture(rng, z);
        if rng.below(3) == 0 {
            objects.push(Planar {
                bound: r,
                origin,
                e1,
                e2,
                normal,
                shape: Shape::Disc(r),
                texture,
            });
        } else {
            let aspect = rng.uniform(0.3, 1.0);
            objects.push(rect(origin, e1, e2, r, r * aspect, texture));
        }
    }
    let mut floor = painter.texture(rng, wall_z / 2.0);
    floor.period *= 2.0;
    let light = normalize([rng.uniform(-0.6, 0.6), rng.uniform(-1.0, -0.4), -1.0]);
    Scene {
        camera: cam,
        ground_height: cam_h,
        ground: floor,
        background: Background::Plane {
            z: wall_z,
            texture: painter.texture(rng, wall_z),
        },
        objects,
        light,
        photos: None,
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::{SceneConfig, SceneKind};

    #[test]
    fn rooms_have_no_sky_and_a_middlebury_like_depth_ratio() {
        let mut cfg = SceneConfig::for_size(240, 160);
        cfg.kinds = vec![SceneKind::Indoor];
        for i in 0..3 {
            let p = crate::render_pair(&cfg, 5, i);
            let d = &p.disp_left.data;
            assert!(d.iter().all(|&v| v > 0.0), "scene {i} has sky");
            let hi = d.iter().copied().fold(0f32, f32::max);
            let lo = d.iter().copied().fold(f32::INFINITY, f32::min);
            assert!(hi <= cfg.max_disp as f32 + 1e-3, "{hi}");
            // The wall sits at 2.5–6 times the nearest depth; the floor's far edge meets it.
            assert!(lo >= cfg.max_disp as f32 / 6.0 - 1e-3, "{lo}");
            assert!(hi / lo > 1.5, "depth ratio {hi}/{lo}");
        }
    }
}
