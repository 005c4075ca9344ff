//! MiddEval3 (bad-2.0 and avgerr on nonocc and all) and ETH3D two-view (bad-1, bad-2, avgerr on
//! nonocc), per image then averaged. Invalid estimates are scored as disparity 0.

use super::Scored;
use crate::info::MetricInfo;
use crate::pixel::accumulate;
use crate::sample::EvalSample;

const T: [f32; 2] = [1.0, 2.0];

fn masks(s: &EvalSample) -> (Vec<bool>, Vec<bool>) {
    let n = s.gt.data.len();
    let finite: Vec<bool> = s.gt.data.iter().map(|g| g.is_finite()).collect();
    let noc = s.noc_mask.clone().unwrap_or_else(|| finite.clone());
    let all = s.all_mask.clone().unwrap_or_else(|| vec![true; n]);
    let noc = (0..n).map(|i| noc[i] && finite[i]).collect();
    let all = (0..n).map(|i| all[i] && finite[i]).collect();
    (noc, all)
}

/// MiddEval3's bad-2.0 and avgerr, on nonocc then all.
pub(super) fn middlebury_declared() -> Vec<MetricInfo> {
    ["nonocc", "all"]
        .iter()
        .flat_map(|r| [MetricInfo::bad(2.0, r), MetricInfo::avgerr(r)])
        .collect()
}

/// ETH3D's bad-1, bad-2 and avgerr on nonocc.
pub(super) fn eth3d_declared() -> Vec<MetricInfo> {
    vec![
        MetricInfo::bad(1.0, ""),
        MetricInfo::bad(2.0, ""),
        MetricInfo::avgerr(""),
    ]
}

pub fn score_middlebury(s: &EvalSample) -> Scored {
    let (noc, all) = masks(s);
    let a_noc = accumulate(&s.pred.data, &s.gt.data, &T, |i, _| noc[i]);
    let a_all = accumulate(&s.pred.data, &s.gt.data, &T, |i, _| all[i]);
    Scored {
        metrics: vec![
            ("bad2_nonocc".into(), a_noc.bad_rate(1)),
            ("avgerr_nonocc".into(), a_noc.epe()),
            ("bad2_all".into(), a_all.bad_rate(1)),
            ("avgerr_all".into(), a_all.epe()),
        ],
        valid_pixels: a_all.n as usize,
        ..Default::default()
    }
}

pub fn score_eth3d(s: &EvalSample) -> Scored {
    let (noc, _) = masks(s);
    let a = accumulate(&s.pred.data, &s.gt.data, &T, |i, _| noc[i]);
    Scored {
        metrics: vec![
            ("bad1".into(), a.bad_rate(0)),
            ("bad2".into(), a.bad_rate(1)),
            ("avgerr".into(), a.epe()),
        ],
        valid_pixels: a.n as usize,
        ..Default::default()
    }
}
