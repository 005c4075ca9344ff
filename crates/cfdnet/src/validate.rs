//! Validation scores of a stereo network on the shared loop's held-out set: EPE and bad-3 over
//! the supervised pixels (`train::stereo_scores`), on the clean pairs and on their foggy
//! versions.

use crate::checkpoint::Network;
use crate::error::CfdError;
use crate::inference::NetMatcher;
use ::train::{Scores, ValSet};
use burn::prelude::*;
use matcher::{Matcher, StereoInput};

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
    ::train::stereo_scores(set, max_disp, |l, r, c| {
        let mut input = StereoInput::new(l, r);
        input.clean = Some((&c.0, &c.1));
        m.predict(&input)
            .map_err(|e| CfdError::Data(format!("validation: {e}")))
    })
}
