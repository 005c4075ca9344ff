//! Invariants of scoring on random inputs: a pooled protocol equals its per-pixel definition,
//! and the result depends neither on the order of the samples nor on the number of threads.

use metrics::{EvalSample, Protocol, evaluate};
use proptest::prelude::*;
use stereo_io::DisparityMap;

/// (width, prediction, ground truth) of one sample; some GT pixels invalid, one always valid.
fn sample() -> impl Strategy<Value = (usize, Vec<f32>, Vec<f32>)> {
    (1usize..6, 1usize..5).prop_flat_map(|(w, h)| {
        let n = w * h;
        (
            Just(w),
            prop::collection::vec(0.0f32..120.0, n),
            prop::collection::vec(prop_oneof![4 => 0.5f32..100.0, 1 => Just(f32::NAN)], n)
                .prop_map(|mut g| {
                    if g.iter().all(|v| v.is_nan()) {
                        g[0] = 10.0;
                    }
                    g
                }),
        )
    })
}

fn build(raw: &[(usize, Vec<f32>, Vec<f32>)]) -> Vec<EvalSample> {
    raw.iter()
        .enumerate()
        .map(|(i, (w, p, g))| {
            let h = p.len() / w;
            EvalSample::new(
                format!("s{i:02}"),
                DisparityMap::from_vec(*w, h, p.clone()),
                DisparityMap::from_vec(*w, h, g.clone()),
            )
        })
        .collect()
}

fn score(p: &Protocol, samples: &[EvalSample], ids: &[String]) -> Vec<(String, f64)> {
    let load = |id: &str| Ok(samples.iter().find(|s| s.id == id).cloned());
    evaluate(p, ids, &load, &|| {}).unwrap().summary
}

/// A summary with every value as its bit pattern, so NaN (an empty foreground, say) compares.
fn bits(r: &[(String, f64)]) -> Vec<(String, u64)> {
    r.iter().map(|(k, v)| (k.clone(), v.to_bits())).collect()
}

fn get(r: &[(String, f64)], k: &str) -> f64 {
    r.iter()
        .find(|(n, _)| n == k)
        .map_or_else(|| panic!("no {k} in {r:?}"), |x| x.1)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn pooled_metrics_equal_their_per_pixel_definition(raw in prop::collection::vec(sample(), 1..5)) {
        let samples = build(&raw);
        let ids: Vec<String> = samples.iter().map(|s| s.id.clone()).collect();
        let r = score(&Protocol::All { max_disp: None }, &samples, &ids);
        let errs: Vec<(f64, f64)> = raw
            .iter()
            .flat_map(|(_, p, g)| p.iter().zip(g))
            .filter(|(_, g)| g.is_finite())
            .map(|(p, g)| (f64::from(p - g).abs(), f64::from(*g)))
            .collect();
        let n = errs.len() as f64;
        let epe = errs.iter().map(|e| e.0).sum::<f64>() / n;
        let bad3 = errs.iter().filter(|e| e.0 > 3.0).count() as f64 / n;
        let d1 = errs.iter().filter(|e| e.0 > 3.0 && e.0 > 0.05 * e.1).count() as f64 / n;
        prop_assert!((get(&r, "epe") - epe).abs() <= 1e-6 * epe.max(1.0), "epe {} vs {epe}", get(&r, "epe"));
        prop_assert!((get(&r, "bad3") - bad3).abs() <= 1e-12, "bad3 {} vs {bad3}", get(&r, "bad3"));
        prop_assert!((get(&r, "d1") - d1).abs() <= 1e-12, "d1 {} vs {d1}", get(&r, "d1"));
    }

    #[test]
    fn order_and_threads_change_nothing(
        raw in prop::collection::vec(sample(), 2..6),
        protocol in prop_oneof![
            Just("all"), Just("sceneflow"), Just("kitti2015"), Just("middlebury"), Just("raft-stereo:things"),
        ],
        threads in 2usize..5,
    ) {
        let p = Protocol::parse(protocol, None).unwrap();
        let samples = build(&raw);
        let ids: Vec<String> = samples.iter().map(|s| s.id.clone()).collect();
        let mut reversed = ids.clone();
        reversed.reverse();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let many = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let a = one.install(|| score(&p, &samples, &ids));
        let b = many.install(|| score(&p, &samples, &ids));
        prop_assert_eq!(bits(&a), bits(&b), "thread count changed the result");
        let c = many.install(|| score(&p, &samples, &reversed));
        for ((k, x), (_, y)) in a.iter().zip(&c) {
            prop_assert!(
                (x.is_nan() && y.is_nan()) || (x - y).abs() <= 1e-12 * x.abs().max(1.0),
                "{k}: {x} vs {y} with the samples reversed"
            );
        }
    }
}
