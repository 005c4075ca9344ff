//! A direct, unoptimised SGM recurrence along any set of straight paths: the independent
//! reference the aggregation tests of both modes compare with.

/// A cost volume (W·H·D, costs 0…22) whose minima move from pixel to pixel, so that every path
/// direction and both penalties matter: the input both modes' tests aggregate.
pub(super) fn test_volume(w: usize, h: usize, d: usize) -> Vec<u8> {
    (0..w * h * d)
        .map(|i| ((i * 7919 + i / 5 * 31) % 23) as u8)
        .collect()
}

/// Sums over `dirs` ((dx, dy): each pixel's path comes from (x − dx, y − dy)) of
/// L(p, d) = C(p, d) + min(L(p−r, d), L(p−r, d±1) + P1, min_k L(p−r, k) + P2) − min_k L(p−r, k).
pub(super) fn reference(
    cost: &[u8],
    (w, h, d): (usize, usize, usize),
    dirs: &[(i32, i32)],
    (p1, p2): (u32, u32),
) -> Vec<u16> {
    let mut s = vec![0u32; w * h * d];
    for &(dx, dy) in dirs {
        let mut l = vec![0u32; w * h * d];
        // Visit pixels so that p − r is done before p.
        let ys: Vec<usize> = if dy >= 0 {
            (0..h).collect()
        } else {
            (0..h).rev().collect()
        };
        let xs: Vec<usize> = if dx >= 0 {
            (0..w).collect()
        } else {
            (0..w).rev().collect()
        };
        for &y in &ys {
            for &x in &xs {
                let (px, py) = (x as i32 - dx, y as i32 - dy);
                let p = (y * w + x) * d;
                if px < 0 || py < 0 || px >= w as i32 || py >= h as i32 {
                    for k in 0..d {
                        l[p + k] = u32::from(cost[p + k]);
                    }
                    continue;
                }
                let q = (py as usize * w + px as usize) * d;
                let mn = (0..d).map(|k| l[q + k]).min().unwrap();
                for k in 0..d {
                    let mut v = l[q + k].min(mn + p2);
                    if k > 0 {
                        v = v.min(l[q + k - 1] + p1);
                    }
                    if k + 1 < d {
                        v = v.min(l[q + k + 1] + p1);
                    }
                    l[p + k] = u32::from(cost[p + k]) + v - mn;
                }
            }
        }
        s.iter_mut().zip(&l).for_each(|(a, b)| *a += b);
    }
    s.into_iter().map(|v| v as u16).collect()
}
