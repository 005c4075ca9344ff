//! Validation scores of a stereo network on the shared loop's held-out set: EPE and bad-3 over
//! the supervised pixels, on the clean pairs and on their foggy versions.

use crate::checkpoint::Network;
use crate::error::CfdError;
use crate::inference::NetMatcher;
use ::train::ValSet;
use burn::prelude::*;
use matcher::{Matcher, StereoInput};
use stereo_io::{DisparityMap, Image};

/// EPE and bad-3 (%) of one condition over every supervised pixel of the set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    pub epe: f32,
    pub bad3: f32,
}

/// One validation: the clean pairs, and the foggy ones where the set has fog.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Scores {
    pub clean: Option<Score>,
    pub fog: Option<Score>,
}

/// Supervised pixels: finite ground truth below `max_disp` (the training loss's mask).
fn accumulate(pred: &DisparityMap, gt: &DisparityMap, max_disp: Option<f32>, acc: &mut [f64; 3]) {
    for (p, g) in pred.data.iter().zip(&gt.data) {
        if g.is_finite() && max_disp.is_none_or(|m| *g < m) {
            let e = f64::from((p - g).abs());
            acc[0] += e;
            acc[1] += f64::from(u8::from(e > 3.0));
            acc[2] += 1.0;
        }
    }
}

fn finish(acc: [f64; 3]) -> Option<Score> {
    (acc[2] > 0.0).then(|| Score {
        epe: (acc[0] / acc[2]) as f32,
        bad3: (100.0 * acc[1] / acc[2]) as f32,
    })
}

/// Scores `network` in inference mode (the set's iterations, else `default_iters`). The teacher
/// sees the clean pair beside each input, as it does at test time.
pub fn score(
    network: Network,
    set: &ValSet,
    default_iters: usize,
    max_disp: Option<f32>,
    device: &Device,
) -> Result<Scores, CfdError> {
    let m = NetMatcher {
        name: "validation".into(),
        network,
        device: device.clone(),
        iters: set.iters.unwrap_or(default_iters),
        path: Default::default(),
    };
    let run = |l: &Image, r: &Image, c: &(Image, Image)| {
        let mut input = StereoInput::new(l, r);
        input.clean = Some((&c.0, &c.1));
        m.predict(&input)
            .map_err(|e| CfdError::Data(format!("validation: {e}")))
    };
    let (mut clean, mut fog) = ([0.0f64; 3], [0.0f64; 3]);
    let mut any_fog = false;
    for h in &set.items {
        let p = run(&h.clean.0, &h.clean.1, &h.clean)?;
        accumulate(&p, &h.gt, max_disp, &mut clean);
        if let Some((fl, fr)) = &h.fog {
            any_fog = true;
            let p = run(fl, fr, &h.clean)?;
            accumulate(&p, &h.gt, max_disp, &mut fog);
        }
    }
    Ok(Scores {
        clean: finish(clean),
        fog: if any_fog { finish(fog) } else { None },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_count_only_supervised_pixels() {
        let gt = DisparityMap::from_vec(4, 1, vec![1.0, 2.0, f32::INFINITY, 300.0]);
        let pred = DisparityMap::from_vec(4, 1, vec![1.5, 6.0, 0.0, 0.0]);
        let mut acc = [0.0; 3];
        accumulate(&pred, &gt, Some(192.0), &mut acc);
        // Two pixels: errors 0.5 and 4 → EPE 2.25, one of two past 3 px.
        let s = finish(acc).unwrap();
        assert_eq!((s.epe, s.bad3), (2.25, 50.0));
        assert_eq!(finish([0.0; 3]), None);
    }
}
