//! Writes `sample.png` and `sample.svg`, a two-panel line chart, into the folder given (default
//! `.`): a quick look at the figures' style without a training run.

use figures::{Chart, Series, lines::draw};

fn main() -> std::io::Result<()> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| ".".into());
    let loss = (0..400)
        .map(|i| {
            let x = f64::from(i) * 2.5;
            (
                x,
                40.0 * (-x / 300.0).exp() + 8.0 + 6.0 * (x * 0.37).sin().abs(),
            )
        })
        .collect();
    let val = |a: f64, b: f64| {
        (1..=8)
            .map(|i| (f64::from(i) * 125.0, a / f64::from(i).sqrt() + b))
            .collect()
    };
    let charts = [
        Chart {
            title: "total loss (means of 5 steps)".into(),
            x_label: "step".into(),
            series: vec![Series {
                label: "total loss".into(),
                points: loss,
            }],
        },
        Chart {
            title: "validation EPE (px) ± σ, β ≤ 0.08".into(),
            x_label: "step".into(),
            series: vec![
                Series {
                    label: "clean".into(),
                    points: val(3.0, 0.8),
                },
                Series {
                    label: "fog".into(),
                    points: val(3.6, 1.1),
                },
                Series {
                    label: "fog, A ∈ [0.7, 1]".into(),
                    points: val(4.1, 1.3),
                },
            ],
        },
    ];
    let f = draw(&charts);
    for (ext, bytes) in f.outputs() {
        std::fs::write(format!("{dir}/sample.{ext}"), bytes)?;
    }
    Ok(())
}
