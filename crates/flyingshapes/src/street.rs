//! Street scenes: a road plane seen in perspective, building facades along both sides, car-like
//! boxes on the road and at the kerbs, poles with signs (thin structures), and sky at infinity
//! or a building closing the street.
//!
//! Dimensions are KITTI's in metres (camera 1.65 m above the road, lanes, cars, buildings),
//! scaled by the rig's baseline against KITTI's 0.54 m, so that at this camera the ground and
//! the objects show KITTI's disparities: the bottom row of the road sits near 0.3·H·b/h px, and
//! the nearest objects reach the set's `max_disp` (~W/5, 248 px at KITTI's full width).

use crate::scene::{Background, Painter, Planar, Scene, SceneConfig, V3, boxed, normalize, rect};
use stereo_io::seed::Rng;

/// KITTI's stereo baseline in metres: the street is built in metres for that rig.
const KITTI_BASELINE: f64 = 0.54;

/// Draws one street; dimensions in metres × `k` (the baseline against KITTI's).
pub(crate) fn street_scene(cfg: &SceneConfig, painter: &Painter, rng: &mut Rng) -> Scene {
    let cam = cfg.camera();
    let k = cam.baseline / KITTI_BASELINE;
    let fb = cam.focal * cam.baseline;
    // Nothing is nearer than the depth of the set's largest disparity.
    let z_min = fb / cfg.max_disp;
    let cam_h = k * rng.uniform(1.45, 1.85);
    let road_half = k * rng.uniform(3.0, 7.5);
    let far = k * rng.uniform(80.0, 160.0);
    let mut objects: Vec<Planar> = Vec::new();

    // Road: the ground plane, with lane markings as thin strips just above it.
    // Textured for its depth at the bottom row, three times coarser for the grazing view.
    let ground_z = cam_h * cam.focal / (cam.height as f64 - 1.0 - cam.cy).max(1.0);
    let mut ground = painter.texture(rng, ground_z);
    ground.period *= 3.0;
    let marking = painter.texture(rng, 10.0 * k);
    let lanes = 1 + rng.below(3) as usize;
    for lane in 0..lanes {
        let x = -road_half + 2.0 * road_half * (lane as f64 + 1.0) / (lanes as f64 + 1.0);
        let mut z = z_min + k * rng.uniform(0.0, 3.0);
        while z < far * 0.5 {
            let len = k * 3.0;
            objects.push(rect(
                [x, cam_h - 0.002 * k, z + len / 2.0],
                [0.0, 0.0, 1.0],
                [1.0, 0.0, 0.0],
                len / 2.0,
                0.07 * k,
                marking.clone(),
            ));
            z += len + k * 6.0;
        }
    }

    // Facades: buildings in a row on each side, with gaps and setbacks.
    for side in [-1.0f64, 1.0] {
        let x0 = road_half + k * rng.uniform(1.5, 5.0);
        let mut z = k * rng.uniform(0.0, 8.0);
        while z < far {
            let len = k * rng.uniform(6.0, 25.0);
            if rng.next_f64() < 0.2 {
                z += k * rng.uniform(2.0, 10.0);
                continue;
            }
            let height = k * rng.uniform(5.0, 25.0);
            let x = side * (x0 + k * rng.uniform(0.0, 1.5));
            let zc = z + len / 2.0;
            let texture = painter.texture(rng, zc.max(z_min));
            objects.push(rect(
                [x, cam_h - height / 2.0, zc],
                [0.0, 0.0, 1.0],
                [0.0, 1.0, 0.0],
                len / 2.0,
                height / 2.0,
                texture,
            ));
            // The front wall of a setback building faces the street's direction.
            if rng.below(3) == 0 {
                let depth = k * rng.uniform(2.0, 6.0);
                let t = painter.texture(rng, z.max(z_min));
                objects.push(rect(
                    [x + side * depth / 2.0, cam_h - height / 2.0, z],
                    [1.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0],
                    depth / 2.0,
                    height / 2.0,
                    t,
                ));
            }
            z += len;
        }
    }

    // Cars: boxes in the lanes and parked at the kerbs, nearer ones more likely.
    let cars = rng.below(9) as usize;
    for _ in 0..cars {
        let (w, h, l) = (
            k * rng.uniform(1.6, 2.0),
            k * rng.uniform(1.3, 1.8),
            k * rng.uniform(3.8, 5.0),
        );
        let crossing = rng.below(8) == 0;
        let yaw = if crossing {
            std::f64::consts::FRAC_PI_2 + rng.uniform(-0.2, 0.2)
        } else {
            rng.uniform(-0.15, 0.15)
        };
        // Half the diagonal: no corner comes nearer than z_min whatever the turn.
        let reach = w.hypot(l) / 2.0 + 0.05 * k;
        let u = rng.next_f64();
        let z = z_min + reach + u * u * (k * 50.0);
        let x = if rng.below(3) == 0 {
            let s = if rng.below(2) == 0 { -1.0 } else { 1.0 };
            s * (road_half - w / 2.0 - 0.2 * k)
        } else {
            rng.uniform(-road_half + w, road_half - w)
        };
        let body = painter.texture(rng, z);
        let top = painter.texture(rng, z);
        objects.extend(boxed(
            [x, cam_h, z],
            [w, h, l],
            yaw,
            &[body.clone(), top, body],
            &[],
        ));
    }

    // Poles and signs: thin structures near the kerbs.
    let poles = 2 + rng.below(9) as usize;
    for _ in 0..poles {
        let side = if rng.below(2) == 0 { -1.0 } else { 1.0 };
        let width = k * rng.uniform(0.08, 0.3);
        let height = k * rng.uniform(3.0, 9.0);
        let u = rng.next_f64();
        let z = z_min + width + u * u * (k * 60.0);
        let x = side * (road_half + k * rng.uniform(0.3, 1.5));
        let t = painter.texture(rng, z);
        objects.extend(boxed(
            [x, cam_h, z],
            [width, height, width],
            0.0,
            &[t.clone(), t.clone(), t],
            &[2, 3],
        ));
        if rng.below(2) == 0 {
            let (sw, sh) = (k * rng.uniform(0.5, 1.2), k * rng.uniform(0.4, 0.9));
            let sign = painter.texture(rng, z);
            objects.push(rect(
                [
                    x - side * sw / 2.0,
                    cam_h - height + sh,
                    z - width / 2.0 - 0.01 * k,
                ],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                sw / 2.0,
                sh / 2.0,
                sign,
            ));
        }
    }

    let background = if rng.below(3) == 0 {
        Background::Plane {
            z: far,
            texture: painter.texture(rng, far),
        }
    } else {
        Background::Sky
    };
    let light: V3 = normalize([rng.uniform(-0.6, 0.6), rng.uniform(-1.0, -0.4), -1.0]);
    Scene {
        camera: cam,
        ground_height: cam_h,
        ground,
        background,
        objects,
        light,
        photos: None,
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::{SceneConfig, SceneKind};

    #[test]
    fn street_disparities_span_kittis_range_without_exceeding_the_limit() {
        let mut cfg = SceneConfig::for_size(621, 188);
        cfg.kinds = vec![SceneKind::Street];
        let (mut lo, mut hi) = (f32::INFINITY, 0f32);
        let mut sky = 0usize;
        for i in 0..4 {
            let p = crate::render_pair(&cfg, 7, i);
            for &d in &p.disp_left.data {
                if d == 0.0 {
                    sky += 1;
                } else {
                    lo = lo.min(d);
                    hi = hi.max(d);
                }
            }
        }
        assert!(hi <= cfg.max_disp as f32 + 1e-3, "{hi} > {}", cfg.max_disp);
        // The road's bottom row: 0.2·(H/2)/(k·1.65) px with k = 0.2/0.54 ≈ 25 px at H = 188.
        assert!(hi > 20.0, "largest disparity {hi}");
        assert!(lo < 2.0, "smallest disparity {lo}");
        assert!(sky > 0, "no sky pixel in four streets");
    }
}
