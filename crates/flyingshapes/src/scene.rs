//! Scene description and its random draw: cameras, a ground plane, a far background plane (or
//! sky at infinity) and planar objects. Which objects depends on the scene's [`SceneKind`]: the
//! original floating shapes (polygons and discs, fronto-parallel or slanted, drawn here), a
//! street (`street.rs`) or indoor clutter (`indoor.rs`), all built of textured planar patches.

use crate::photo::{PhotoBank, TextureSource};
use crate::realism::Realism;
use crate::texture::{Pattern, Texture};
use std::sync::Arc;
use stereo_io::seed::Rng;

/// A point or direction in left-camera coordinates (x right, y down, z forward), world units.
pub type V3 = [f64; 3];

pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(crate) fn normalize(a: V3) -> V3 {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// A rectified pair: the left camera at the origin, the right one at (baseline, 0, 0), both
/// looking along +z with y pointing down.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Camera {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Focal length in pixels, the same for both axes.
    pub focal: f64,
    /// Principal point column in pixels.
    pub cx: f64,
    /// Principal point row in pixels.
    pub cy: f64,
    /// Distance between the camera centres in world units (metres).
    pub baseline: f64,
}

/// The outline of a planar object in its own (s, t) coordinates.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Star-convex polygon, vertices in order.
    Polygon(Vec<[f64; 2]>),
    /// Disc of this radius (world units) around (s, t) = (0, 0).
    Disc(f64),
}

impl Shape {
    pub(crate) fn contains(&self, s: f64, t: f64) -> bool {
        match self {
            Shape::Disc(r) => s * s + t * t <= r * r,
            Shape::Polygon(v) => {
                // Even-odd rule.
                let mut inside = false;
                let n = v.len();
                for i in 0..n {
                    let (a, b) = (v[i], v[(i + 1) % n]);
                    if (a[1] > t) != (b[1] > t) {
                        let x = a[0] + (t - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                        if s < x {
                            inside = !inside;
                        }
                    }
                }
                inside
            }
        }
    }
}

/// A textured planar patch: `origin + s·e1 + t·e2`, facing the cameras along `normal`.
#[derive(Clone, Debug, PartialEq)]
pub struct Planar {
    /// Radius of a sphere around `origin` that holds the whole outline (ray culling).
    pub bound: f64,
    /// Point at (s, t) = (0, 0), the centre of the outline.
    pub origin: V3,
    /// Unit vector of the s axis, in the plane.
    pub e1: V3,
    /// Unit vector of the t axis, in the plane, orthogonal to `e1`.
    pub e2: V3,
    /// Unit normal of the plane.
    pub normal: V3,
    /// Outline in (s, t), world units.
    pub shape: Shape,
    /// Texture in (s, t), world units.
    pub texture: Texture,
}

/// What lies behind all objects.
#[derive(Clone, Debug, PartialEq)]
pub enum Background {
    /// A fronto-parallel plane at depth `z`.
    Plane {
        /// Depth of the plane in world units.
        z: f64,
        /// Texture in (x, y), world units.
        texture: Texture,
    },
    /// Nothing: rays that miss everything see sky at infinite depth (disparity 0).
    Sky,
}

/// One scene: cameras, ground, background, objects and light; everything the renderer needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The rectified pair that views the scene.
    pub camera: Camera,
    /// Ground plane `y = height` (camera height above the ground), textured in (x, z).
    pub ground_height: f64,
    /// Texture of the ground plane in (x, z).
    pub ground: Texture,
    /// Plane or sky behind the objects.
    pub background: Background,
    /// Planar objects; where they overlap, the renderer shows the nearest.
    pub objects: Vec<Planar>,
    /// Unit vector towards the light, for view-independent Lambert shading.
    pub light: V3,
    /// The photos that photographic textures read, if any surface has one.
    pub photos: Option<Arc<PhotoBank>>,
}

/// What a scene shows: each a named layout, mixable in one set (`kinds`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SceneKind {
    /// Textured polygons and discs at random depths and slants over a ground plane (the
    /// original FlyingShapes).
    Shapes,
    /// A street: road with perspective, building facades, car-like boxes, poles and signs, sky
    /// at infinity (KITTI's range of disparities at this camera).
    Street,
    /// Indoor clutter: floor, walls and stacked boxes and panels 1–5 m away (Middlebury's depth
    /// range).
    Indoor,
}

impl SceneKind {
    /// Every kind, in the order `--kinds` lists them.
    pub const ALL: [SceneKind; 3] = [SceneKind::Shapes, SceneKind::Street, SceneKind::Indoor];

    /// The name configs and the command line use.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Shapes => "shapes",
            SceneKind::Street => "street",
            SceneKind::Indoor => "indoor",
        }
    }

    /// The kind named `s`.
    pub fn parse(s: &str) -> Option<SceneKind> {
        SceneKind::ALL.into_iter().find(|k| k.name() == s)
    }
}

fn default_kinds() -> Vec<SceneKind> {
    vec![SceneKind::Shapes]
}
fn default_baseline() -> f64 {
    0.2
}
fn default_photo_share() -> f64 {
    0.8
}
fn is_default_share(s: &f64) -> bool {
    *s == default_photo_share()
}
fn is_default_kinds(k: &[SceneKind]) -> bool {
    k == [SceneKind::Shapes]
}
fn is_default_baseline(b: &f64) -> bool {
    *b == default_baseline()
}

/// Generation settings shared by every scene of a dataset.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneConfig {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Largest disparity of an object, in pixels.
    pub max_disp: f64,
    /// Replace the background plane by sky at infinity.
    pub sky: bool,
    /// Objects per scene, inclusive range.
    pub min_objects: usize,
    /// Largest number of objects per scene (inclusive).
    pub max_objects: usize,
    /// The kinds of scene to draw; scene `i` takes one at random (equal odds).
    #[serde(default = "default_kinds", skip_serializing_if = "is_default_kinds")]
    pub kinds: Vec<SceneKind>,
    /// Distance between the cameras in metres (0.2 by default; KITTI's is 0.54). Street and
    /// indoor scenes are built in metres scaled by this against their reference rigs, so their
    /// disparities stay those of the real datasets at any baseline.
    #[serde(
        default = "default_baseline",
        skip_serializing_if = "is_default_baseline"
    )]
    pub baseline: f64,
    /// The photo folder textures are cropped from (`--textures`), as its fingerprint records it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub textures: Option<TextureSource>,
    /// With photos: the chance that a surface takes a photo instead of a procedural pattern.
    #[serde(
        default = "default_photo_share",
        skip_serializing_if = "is_default_share"
    )]
    pub photo_share: f64,
    /// Camera effects applied to the rendered views (all off by default).
    #[serde(default, skip_serializing_if = "Realism::is_off")]
    pub realism: Realism,
}

impl SceneConfig {
    /// Defaults for a size: max disparity W/5, 3–10 objects, no sky.
    pub fn for_size(width: usize, height: usize) -> Self {
        SceneConfig {
            width,
            height,
            max_disp: (width as f64 / 5.0).round().max(4.0),
            sky: false,
            min_objects: 3,
            max_objects: 10,
            kinds: default_kinds(),
            baseline: default_baseline(),
            textures: None,
            photo_share: default_photo_share(),
            realism: Realism::default(),
        }
    }

    /// Height of the cameras above the ground plane (scene units): the bottom image row sees
    /// the ground at a third of the largest disparity.
    pub fn camera_height(&self) -> f64 {
        let cam = self.camera();
        cam.baseline * (cam.height as f64 - cam.cy) / (self.max_disp / 3.0)
    }

    /// The camera every scene of this configuration uses (~58° horizontal field of view,
    /// baseline 0.2 m).
    pub fn camera(&self) -> Camera {
        Camera {
            width: self.width,
            height: self.height,
            focal: 0.9 * self.width as f64,
            cx: (self.width as f64 - 1.0) / 2.0,
            cy: (self.height as f64 - 1.0) / 2.0,
            baseline: self.baseline,
        }
    }
}

fn random_color(rng: &mut Rng) -> [f64; 3] {
    [
        rng.uniform(0.08, 0.92),
        rng.uniform(0.08, 0.92),
        rng.uniform(0.08, 0.92),
    ]
}

/// Chooses the textures of one scene: photographs from the bank (at `share` odds) or
/// procedural patterns.
pub(crate) struct Painter<'a> {
    pub photos: Option<&'a PhotoBank>,
    pub share: f64,
    pub focal: f64,
}

impl Painter<'_> {
    /// A texture whose detail is a few pixels large at depth `z`. Without photos the draw is
    /// the original FlyingShapes one, so old seeds keep their scenes.
    pub fn texture(&self, rng: &mut Rng, z: f64) -> Texture {
        if let Some(bank) = self.photos
            && rng.next_f64() < self.share
        {
            return photo_texture(rng, bank, z, self.focal);
        }
        random_texture(rng, z, self.focal)
    }
}

/// A random crop of a random photo, one photo pixel 0.6–2.5 image pixels large at depth `z`,
/// rotated a little, with a mild per-channel gain so one photo yields many surfaces.
fn photo_texture(rng: &mut Rng, bank: &PhotoBank, z: f64, focal: f64) -> Texture {
    let index = rng.below(bank.len() as u64) as usize;
    let (w, h) = bank.photo(index).size();
    let angle = if rng.below(4) == 0 {
        rng.uniform(-0.5, 0.5)
    } else {
        0.0
    };
    let gain = rng.uniform(0.75, 1.25);
    Texture {
        pattern: Pattern::Photo {
            index,
            angle,
            offset: [rng.uniform(0.0, w as f64), rng.uniform(0.0, h as f64)],
        },
        period: rng.uniform(0.6, 2.5) * z / focal,
        color_a: std::array::from_fn(|_| gain * rng.uniform(0.85, 1.15)),
        color_b: [0.0; 3],
        salt: rng.next_u64(),
        grain: 0.0,
    }
}

/// A texture whose wavelength is `period_px` pixels at depth `z`.
fn random_texture(rng: &mut Rng, z: f64, focal: f64) -> Texture {
    let pattern = match rng.below(3) {
        0 => Pattern::Noise,
        1 => Pattern::Stripes {
            angle: rng.uniform(0.0, std::f64::consts::PI),
        },
        _ => Pattern::Checker,
    };
    let period_px = match pattern {
        Pattern::Noise => rng.uniform(8.0, 32.0),
        _ => rng.uniform(6.0, 24.0),
    };
    let a = random_color(rng);
    let mut b = random_color(rng);
    // Keep enough contrast between the two colours for matching to be possible.
    let contrast: f64 = (0..3).map(|c| (a[c] - b[c]).abs()).sum();
    if contrast < 0.6 {
        b = [1.0 - a[0], 1.0 - a[1], 1.0 - a[2]];
    }
    Texture {
        pattern,
        period: period_px * z / focal,
        color_a: a,
        color_b: b,
        salt: rng.next_u64(),
        grain: if pattern == Pattern::Noise {
            0.0
        } else {
            rng.uniform(0.2, 0.5)
        },
    }
}

pub(crate) fn rotate(v: V3, yaw: f64, pitch: f64) -> V3 {
    let (sy, cy) = yaw.sin_cos();
    let v = [cy * v[0] + sy * v[2], v[1], -sy * v[0] + cy * v[2]];
    let (sp, cp) = pitch.sin_cos();
    [v[0], cp * v[1] - sp * v[2], sp * v[1] + cp * v[2]]
}

/// Draws one scene of one of `cfg.kinds`; everything random comes from `rng`. Photo textures
/// need `photos`, the bank `cfg.textures` names.
pub fn random_scene(cfg: &SceneConfig, photos: Option<&Arc<PhotoBank>>, rng: &mut Rng) -> Scene {
    // One kind draws nothing, so the original sets keep their scenes.
    let kind = match cfg.kinds.as_slice() {
        [] => SceneKind::Shapes,
        [one] => *one,
        many => *rng.choose(many),
    };
    let painter = Painter {
        photos: photos.map(AsRef::as_ref),
        share: cfg.photo_share,
        focal: cfg.camera().focal,
    };
    let mut scene = match kind {
        SceneKind::Shapes => shapes_scene(cfg, &painter, rng),
        SceneKind::Street => crate::street::street_scene(cfg, &painter, rng),
        SceneKind::Indoor => crate::indoor::indoor_scene(cfg, &painter, rng),
    };
    scene.photos = photos.cloned();
    scene
}

/// The original FlyingShapes layout.
fn shapes_scene(cfg: &SceneConfig, painter: &Painter, rng: &mut Rng) -> Scene {
    let cam = cfg.camera();
    let fb = cam.focal * cam.baseline;
    let zfar = fb / (cfg.max_disp / 32.0).max(0.5);
    let d_bottom = cfg.max_disp / 3.0;
    let ground_height = cfg.camera_height();
    let ground_z = fb / d_bottom;
    // The ground is seen at a grazing angle (foreshortened about 3×), so its pattern is drawn
    // three times coarser to stay visible.
    let mut ground = painter.texture(rng, ground_z);
    ground.period *= 3.0;
    let background = if cfg.sky {
        Background::Sky
    } else {
        Background::Plane {
            z: zfar,
            texture: painter.texture(rng, zfar),
        }
    };
    let span = cfg.max_objects.saturating_sub(cfg.min_objects) as u64 + 1;
    let n = cfg.min_objects + rng.below(span) as usize;
    let dmin = (cfg.max_disp / 8.0).max(1.0);
    let mut objects = Vec::with_capacity(n);
    let size = cam.width.min(cam.height) as f64;
    for _ in 0..n {
        let d = rng.uniform(dmin, 0.95 * cfg.max_disp);
        let z = fb / d;
        let u0 = rng.uniform(0.0, cam.width as f64);
        let v0 = rng.uniform(0.0, 0.9 * cam.height as f64);
        let origin = [
            (u0 - cam.cx) * z / cam.focal,
            (v0 - cam.cy) * z / cam.focal,
            z,
        ];
        let r = rng.uniform(0.06, 0.25) * size * z / cam.focal;
        let shape = if rng.below(10) < 3 {
            Shape::Disc(r)
        } else {
            let k = 3 + rng.below(5) as usize;
            let mut angles: Vec<f64> = (0..k)
                .map(|i| (i as f64 + rng.uniform(-0.3, 0.3)) * std::f64::consts::TAU / k as f64)
                .collect();
            angles.sort_by(f64::total_cmp);
            Shape::Polygon(
                angles
                    .into_iter()
                    .map(|a| {
                        let rr = r * rng.uniform(0.5, 1.0);
                        [rr * a.cos(), rr * a.sin()]
                    })
                    .collect(),
            )
        };
        let normal = if rng.below(2) == 0 {
            [0.0, 0.0, -1.0]
        } else {
            normalize(rotate(
                [0.0, 0.0, -1.0],
                rng.uniform(-0.9, 0.9),
                rng.uniform(-0.6, 0.6),
            ))
        };
        let e1 = normalize(cross([0.0, 1.0, 0.0], normal));
        let e2 = cross(normal, e1);
        let texture = painter.texture(rng, z);
        let bound = match &shape {
            Shape::Disc(r) => *r,
            Shape::Polygon(v) => v.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max),
        };
        objects.push(Planar {
            bound,
            origin,
            e1,
            e2,
            normal,
            shape,
            texture,
        });
    }
    let light = normalize([rng.uniform(-0.6, 0.6), rng.uniform(-1.0, -0.4), -1.0]);
    Scene {
        camera: cam,
        ground_height,
        ground,
        background,
        objects,
        light,
        photos: None,
    }
}

/// A rectangle `centre ± hs·e1 ± ht·e2` (e1, e2 orthonormal); its normal is e1 × e2.
pub(crate) fn rect(centre: V3, e1: V3, e2: V3, hs: f64, ht: f64, texture: Texture) -> Planar {
    Planar {
        bound: hs.hypot(ht),
        origin: centre,
        e1,
        e2,
        normal: cross(e1, e2),
        shape: Shape::Polygon(vec![[-hs, -ht], [hs, -ht], [hs, ht], [-hs, ht]]),
        texture,
    }
}

/// The six faces of a box standing on `bottom` (centre of its base), `size` = (width along
/// x, height up, length along z) before a turn by `yaw` about the vertical axis. Faces in
/// `skip` (0–5: ±x, ±y, ±z) are left out where they can never be seen (a pole's top).
pub(crate) fn boxed(
    bottom: V3,
    size: [f64; 3],
    yaw: f64,
    textures: &[Texture; 3],
    skip: &[usize],
) -> Vec<Planar> {
    let ax = rotate([1.0, 0.0, 0.0], yaw, 0.0);
    let ay = [0.0, 1.0, 0.0];
    let az = rotate([0.0, 0.0, 1.0], yaw, 0.0);
    let [a, b, c] = [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0];
    let centre = [bottom[0], bottom[1] - b, bottom[2]];
    let at = |dir: V3, k: f64| {
        [
            centre[0] + k * dir[0],
            centre[1] + k * dir[1],
            centre[2] + k * dir[2],
        ]
    };
    let faces = [
        (at(ax, a), az, ay, c, b, 0),
        (at(ax, -a), az, ay, c, b, 0),
        (at(ay, b), ax, az, a, c, 1),
        (at(ay, -b), ax, az, a, c, 1),
        (at(az, c), ax, ay, a, b, 2),
        (at(az, -c), ax, ay, a, b, 2),
    ];
    faces
        .into_iter()
        .enumerate()
        .filter(|(i, _)| !skip.contains(i))
        .map(|(_, (o, e1, e2, hs, ht, t))| rect(o, e1, e2, hs, ht, textures[t].clone()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_contains_follows_even_odd_rule() {
        let sq = Shape::Polygon(vec![[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]);
        assert!(sq.contains(0.0, 0.0));
        assert!(sq.contains(0.99, -0.99));
        assert!(!sq.contains(1.01, 0.0));
        assert!(Shape::Disc(2.0).contains(1.4, 1.4));
        assert!(!Shape::Disc(2.0).contains(1.5, 1.5));
    }

    #[test]
    fn object_disparities_stay_in_range() {
        let cfg = SceneConfig::for_size(320, 192);
        let mut rng = Rng::new(3);
        for _ in 0..20 {
            let s = random_scene(&cfg, None, &mut rng);
            assert!((cfg.min_objects..=cfg.max_objects).contains(&s.objects.len()));
            let fb = s.camera.focal * s.camera.baseline;
            for o in &s.objects {
                let d = fb / o.origin[2];
                assert!(d >= cfg.max_disp / 8.0 - 1e-9 && d <= cfg.max_disp, "{d}");
                assert!((dot(o.e1, o.normal)).abs() < 1e-12 && (dot(o.e2, o.normal)).abs() < 1e-12);
            }
        }
    }
}
