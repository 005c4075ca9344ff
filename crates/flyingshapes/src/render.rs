//! Ray casting of a scene from both cameras: colour (2×2 supersampled), exact disparity of
//! the surface at each pixel centre, and occlusion masks by shadow rays to the other camera.

use crate::scene::{Background, Scene, V3, dot, normalize, sub};
use rayon::prelude::*;

/// What a ray hits first.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Surface {
    Object(usize),
    Ground,
    Far,
    Sky,
}

#[derive(Clone, Copy, Debug)]
struct Hit {
    /// Ray parameter; rays have unit z component, so this is the depth z (inf for sky).
    t: f64,
    surface: Surface,
    point: V3,
}

/// The rendered pair: RGB in [0, 1], disparity (0 for sky), occlusion (true = occluded in the
/// other view or outside its frame).
pub struct Rendered {
    /// Left view, RGB interleaved row-major, in 0…1.
    pub left: Vec<f32>,
    /// Right view, RGB interleaved row-major, in 0…1.
    pub right: Vec<f32>,
    /// Disparity of the left view in pixels, row-major.
    pub disp_left: Vec<f32>,
    /// Disparity of the right view in pixels, row-major.
    pub disp_right: Vec<f32>,
    /// True where the left-view pixel is occluded in the right view or outside its frame.
    pub occ_left: Vec<bool>,
    /// True where the right-view pixel is occluded in the left view or outside its frame.
    pub occ_right: Vec<bool>,
}

fn ray_dir(scene: &Scene, u: f64, v: f64) -> V3 {
    let c = &scene.camera;
    [(u - c.cx) / c.focal, (v - c.cy) / c.focal, 1.0]
}

/// Nearest object hit along `o + t·d` with `t_min < t < t_max`, skipping object `skip`.
fn hit_objects(
    scene: &Scene,
    o: V3,
    d: V3,
    t_max: f64,
    skip: Option<usize>,
) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    let dd = dot(d, d);
    for (i, obj) in scene.objects.iter().enumerate() {
        if Some(i) == skip {
            continue;
        }
        // Cull by the bounding sphere: the squared distance from its centre to the ray's line.
        let oc = sub(obj.origin, o);
        let along = dot(oc, d);
        if dot(oc, oc) - along * along / dd > obj.bound * obj.bound * (1.0 + 1e-9) + 1e-12 {
            continue;
        }
        let den = dot(obj.normal, d);
        if den.abs() < 1e-12 {
            continue;
        }
        let t = dot(obj.normal, sub(obj.origin, o)) / den;
        if t <= 1e-9 || t >= t_max || best.is_some_and(|(bt, _)| t >= bt) {
            continue;
        }
        let p = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
        let rel = sub(p, obj.origin);
        if obj.shape.contains(dot(rel, obj.e1), dot(rel, obj.e2)) {
            best = Some((t, i));
        }
    }
    best
}

fn cast(scene: &Scene, o: V3, d: V3) -> Hit {
    let mut t_max = f64::INFINITY;
    let mut surface = Surface::Sky;
    if let Background::Plane { z, .. } = &scene.background {
        t_max = (z - o[2]) / d[2];
        surface = Surface::Far;
    }
    if d[1] > 0.0 {
        let t = (scene.ground_height - o[1]) / d[1];
        if t < t_max {
            t_max = t;
            surface = Surface::Ground;
        }
    }
    if let Some((t, i)) = hit_objects(scene, o, d, t_max, None) {
        t_max = t;
        surface = Surface::Object(i);
    }
    let point = if t_max.is_finite() {
        [
            o[0] + t_max * d[0],
            o[1] + t_max * d[1],
            o[2] + t_max * d[2],
        ]
    } else {
        d
    };
    Hit {
        t: t_max,
        surface,
        point,
    }
}

fn shade(scene: &Scene, normal: V3, d: V3) -> f64 {
    // Orient the normal towards the viewer so both sides of a patch are lit alike.
    let n = if dot(normal, d) > 0.0 {
        [-normal[0], -normal[1], -normal[2]]
    } else {
        normal
    };
    0.6 + 0.4 * dot(n, scene.light).max(0.0)
}

fn color(scene: &Scene, hit: &Hit, d: V3) -> [f64; 3] {
    let f = scene.camera.focal;
    let photos = scene.photos.as_deref();
    let dn = normalize(d);
    // World size of one pixel at the hit, grown by the foreshortening of the surface.
    let footprint = |normal: V3| hit.t / f / dot(normal, dn).abs().max(0.05);
    match hit.surface {
        Surface::Object(i) => {
            let o = &scene.objects[i];
            let rel = sub(hit.point, o.origin);
            let c = o
                .texture
                .color(dot(rel, o.e1), dot(rel, o.e2), footprint(o.normal), photos);
            let k = shade(scene, o.normal, d);
            c.map(|v| v * k)
        }
        Surface::Ground => {
            let n = [0.0, -1.0, 0.0];
            let c = scene
                .ground
                .color(hit.point[0], hit.point[2], footprint(n), photos);
            let k = shade(scene, n, d);
            c.map(|v| v * k)
        }
        Surface::Far => match &scene.background {
            Background::Plane { texture, .. } => texture.color(
                hit.point[0],
                hit.point[1],
                footprint([0.0, 0.0, -1.0]),
                photos,
            ),
            Background::Sky => unreachable!("far hits exist only with a background plane"),
        },
        Surface::Sky => {
            // A function of direction only: at infinite depth both views see the same colour.
            let (x, y) = (d[0] / d[2], d[1] / d[2]);
            let cloud = crate::texture::value_noise(x * 6.0, y * 12.0, 77) * 0.25;
            let up = (-y).clamp(-0.2, 1.0);
            [
                0.55 + cloud + 0.1 * up,
                0.68 + cloud + 0.05 * up,
                0.9 + 0.5 * cloud,
            ]
        }
    }
}

/// Whether the surface point seen by `hit` is hidden from (or outside) the camera at `other`.
fn occluded(scene: &Scene, hit: &Hit, d: V3, other: V3) -> bool {
    let c = &scene.camera;
    if hit.surface == Surface::Sky {
        let u = c.focal * d[0] / d[2] + c.cx;
        if u < -0.5 || u >= c.width as f64 - 0.5 {
            return true;
        }
        return hit_objects(scene, other, d, f64::INFINITY, None).is_some();
    }
    let p = hit.point;
    let u = c.focal * (p[0] - other[0]) / p[2] + c.cx;
    if u < -0.5 || u >= c.width as f64 - 0.5 {
        return true;
    }
    let skip = match hit.surface {
        Surface::Object(i) => Some(i),
        _ => None,
    };
    let seg = sub(p, other);
    hit_objects(scene, other, seg, 1.0 - 1e-9, skip).is_some()
}

/// Sub-pixel sample offsets (2×2 grid).
const SAMPLES: [(f64, f64); 4] = [(-0.25, -0.25), (0.25, -0.25), (-0.25, 0.25), (0.25, 0.25)];

fn render_view(scene: &Scene, origin: V3, other: V3) -> (Vec<f32>, Vec<f32>, Vec<bool>) {
    let c = &scene.camera;
    let (w, h) = (c.width, c.height);
    let fb = c.focal * c.baseline;
    let mut rgb = vec![0f32; w * h * 3];
    let mut disp = vec![0f32; w * h];
    let mut occ = vec![false; w * h];
    rgb.par_chunks_mut(w * 3)
        .zip(disp.par_chunks_mut(w))
        .zip(occ.par_chunks_mut(w))
        .enumerate()
        .for_each(|(y, ((rgb_row, disp_row), occ_row))| {
            for x in 0..w {
                let (u, v) = (x as f64, y as f64);
                let d = ray_dir(scene, u, v);
                let hit = cast(scene, origin, d);
                disp_row[x] = if hit.t.is_finite() {
                    (fb / hit.t) as f32
                } else {
                    0.0
                };
                occ_row[x] = occluded(scene, &hit, d, other);
                let mut acc = [0.0; 3];
                for (du, dv) in SAMPLES {
                    let ds = ray_dir(scene, u + du, v + dv);
                    let hs = cast(scene, origin, ds);
                    let col = color(scene, &hs, ds);
                    (0..3).for_each(|k| acc[k] += col[k]);
                }
                for k in 0..3 {
                    rgb_row[x * 3 + k] = (acc[k] / SAMPLES.len() as f64).clamp(0.0, 1.0) as f32;
                }
            }
        });
    (rgb, disp, occ)
}

/// Renders both views of `scene`.
pub fn render(scene: &Scene) -> Rendered {
    let left_c = [0.0, 0.0, 0.0];
    let right_c = [scene.camera.baseline, 0.0, 0.0];
    let (left, disp_left, occ_left) = render_view(scene, left_c, right_c);
    let (right, disp_right, occ_right) = render_view(scene, right_c, left_c);
    Rendered {
        left,
        right,
        disp_left,
        disp_right,
        occ_left,
        occ_right,
    }
}
