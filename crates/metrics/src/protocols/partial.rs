//! What aggregating a protocol needs of each scored sample, typed per protocol so that pooling
//! reads named counts instead of positions in a vector, and every kind merges the same way.

use crate::pixel::Accum;

/// One sample's share of a protocol's aggregate.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Partial {
    /// Protocols averaged per image need only the sample's own metrics.
    #[default]
    None,
    /// Pixel counts pooled over images (SceneFlow, `all`, DrivingStereo, RAFT-Stereo).
    Pixels(Accum),
    /// The DSSMD validation loop's sums.
    Dssmd(DssmdCounts),
    /// The KITTI 2015 devkit's accumulators, on all and (when given) non-occluded GT.
    Kitti2015(Kitti2015Counts),
}

impl Partial {
    /// Adds `other` (a sample of the same protocol) into `self`; `None` takes `other` as is.
    pub fn merge(&mut self, other: &Partial) {
        match (&mut *self, other) {
            (Partial::None, o) => *self = o.clone(),
            (_, Partial::None) => {}
            (Partial::Pixels(a), Partial::Pixels(b)) => a.merge(b),
            (Partial::Dssmd(a), Partial::Dssmd(b)) => a.merge(b),
            (Partial::Kitti2015(a), Partial::Kitti2015(b)) => a.merge(b),
            (a, b) => panic!("partials of different protocols merged: {a:?} and {b:?}"),
        }
    }

    /// The merge of every partial in `parts`.
    pub fn total<'a>(parts: impl IntoIterator<Item = &'a Partial>) -> Partial {
        let mut t = Partial::None;
        for p in parts {
            t.merge(p);
        }
        t
    }
}

/// Sums of DSSMD's `utils/metric.py` over a batch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DssmdCounts {
    /// Σ|e| over 0 < gt < max_disp (`Disparity_EPE_Loss`), pixels.
    pub epe_sum: f64,
    /// Pixels with 0 < gt < max_disp.
    pub epe_n: f64,
    /// Pixels with |e| > 1 over every pixel, invalid GT read as 0 (`P1_metric`).
    pub p1_all: f64,
    /// Every pixel of the images.
    pub all: f64,
    /// Pixels with |e| > 1 over gt > 0 (`P1_Value`).
    pub p1_valid: f64,
    /// D1 outliers over gt > 0.
    pub d1: f64,
    /// Pixels with gt > 0.
    pub n_gt: f64,
}

impl DssmdCounts {
    /// Adds another batch's sums.
    pub fn merge(&mut self, o: &DssmdCounts) {
        self.epe_sum += o.epe_sum;
        self.epe_n += o.epe_n;
        self.p1_all += o.p1_all;
        self.all += o.all;
        self.p1_valid += o.p1_valid;
        self.d1 += o.d1;
        self.n_gt += o.n_gt;
    }
}

/// Outliers and pixels of one region, over every valid GT pixel and over those the original
/// submission had ("_result").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct D1Region {
    /// Outliers over every valid GT pixel.
    pub err: f64,
    /// Valid GT pixels.
    pub n: f64,
    /// Outliers over the pixels the submission predicted.
    pub err_result: f64,
    /// Valid GT pixels the submission predicted.
    pub n_result: f64,
}

impl D1Region {
    fn merge(&mut self, o: &D1Region) {
        self.err += o.err;
        self.n += o.n;
        self.err_result += o.err_result;
        self.n_result += o.n_result;
    }
}

/// The devkit's counts on one GT map: background, foreground, all, and the summed |e|.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct D1Counts {
    /// Background pixels (`obj_map` 0, or every pixel without one).
    pub bg: D1Region,
    /// Foreground pixels (`obj_map` ≠ 0).
    pub fg: D1Region,
    /// Both.
    pub all: D1Region,
    /// Σ|e| over valid GT, pixels.
    pub abs_err_sum: f64,
    /// Valid GT pixels.
    pub n: f64,
}

impl D1Counts {
    /// Adds another image's counts.
    pub fn merge(&mut self, o: &D1Counts) {
        self.bg.merge(&o.bg);
        self.fg.merge(&o.fg);
        self.all.merge(&o.all);
        self.abs_err_sum += o.abs_err_sum;
        self.n += o.n;
    }
}

/// The KITTI 2015 devkit's accumulators on one image or a merged set.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kitti2015Counts {
    /// Counts on the all-pixels GT (`disp_occ`).
    pub occ: D1Counts,
    /// Counts on the non-occluded GT; kept in a merge only when every sample has them.
    pub noc: Option<D1Counts>,
    /// Whether the foreground mask was given (every sample, after a merge).
    pub has_fg: bool,
}

impl Kitti2015Counts {
    /// Adds another image's counts.
    pub fn merge(&mut self, o: &Kitti2015Counts) {
        self.occ.merge(&o.occ);
        self.noc = match (self.noc, o.noc) {
            (Some(mut a), Some(b)) => {
                a.merge(&b);
                Some(a)
            }
            _ => None,
        };
        self.has_fg &= o.has_fg;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merges_add_counts_and_keep_only_what_every_sample_has() {
        let region = |e: f64, n: f64| D1Region {
            err: e,
            n,
            err_result: e / 2.0,
            n_result: n / 2.0,
        };
        let counts = |k: f64| D1Counts {
            bg: region(k, 10.0 * k),
            fg: region(2.0 * k, 20.0),
            all: region(3.0 * k, 30.0),
            abs_err_sum: k,
            n: 4.0,
        };
        let a = Partial::Kitti2015(Kitti2015Counts {
            occ: counts(1.0),
            noc: Some(counts(1.0)),
            has_fg: true,
        });
        let b = Partial::Kitti2015(Kitti2015Counts {
            occ: counts(2.0),
            noc: None,
            has_fg: true,
        });
        let Partial::Kitti2015(t) = Partial::total([&a, &b]) else {
            panic!("a KITTI partial")
        };
        assert_eq!(t.occ.bg, region(3.0, 30.0));
        assert_eq!(t.occ.all.err_result, 4.5);
        assert_eq!((t.occ.abs_err_sum, t.occ.n), (3.0, 8.0));
        assert!(t.noc.is_none(), "one sample lacked the noc map");
        assert!(t.has_fg);
        let d = |k: f64| {
            Partial::Dssmd(DssmdCounts {
                epe_sum: k,
                epe_n: 1.0,
                p1_all: k,
                all: 2.0,
                p1_valid: 0.0,
                d1: k,
                n_gt: 1.0,
            })
        };
        assert_eq!(
            Partial::total([&d(1.0), &Partial::None, &d(2.0)]),
            Partial::Dssmd(DssmdCounts {
                epe_sum: 3.0,
                epe_n: 2.0,
                p1_all: 3.0,
                all: 4.0,
                p1_valid: 0.0,
                d1: 3.0,
                n_gt: 2.0,
            })
        );
    }
}
