//! Where tract spends its time on an ONNX stereo network: every node timed on one run (after a
//! warm-up), summed by operator, largest first.
//!
//!     cargo run --release -p onnx --example profile -- MODEL.onnx HEIGHT WIDTH

use std::collections::HashMap;
use std::time::Instant;
use tract_linalg::multithread::{Executor, multithread_tract_scope};
use tract_onnx::prelude::*;
use tract_onnx::tract_core::plan::{SimpleState, eval};

fn main() -> TractResult<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, path, h, w] = args.as_slice() else {
        eprintln!("usage: profile MODEL.onnx HEIGHT WIDTH");
        std::process::exit(2);
    };
    let (h, w): (usize, usize) = (h.parse()?, w.parse()?);
    let mut model = tract_onnx::onnx().model_for_path(path)?;
    for i in 0..2 {
        model.set_input_fact(i, f32::fact([1, 3, h, w]).into())?;
    }
    let t = Instant::now();
    let plan = model.into_optimized()?.into_runnable()?;
    println!("plan: {:.2} s", t.elapsed().as_secs_f64());
    let input = || -> TVec<TValue> {
        let v: Vec<f32> = (0..3 * h * w).map(|i| (i * 7919 % 255) as f32).collect();
        let t = tract_ndarray::Array4::from_shape_vec((1, 3, h, w), v).unwrap();
        tvec![
            Tensor::from(t).into(),
            Tensor::from(tract_ndarray::Array4::from_shape_fn(
                (1, 3, h, w),
                |(_, c, y, x)| ((x * 13 + y * 7 + c) % 255) as f32
            ))
            .into()
        ]
    };
    multithread_tract_scope(Executor::RayonGlobal, || -> TractResult<()> {
        let t = Instant::now();
        plan.run(input())?;
        println!("warm-up run: {:.2} s", t.elapsed().as_secs_f64());
        let mut state = SimpleState::new(&plan)?;
        let mut by_op: HashMap<String, (f64, usize)> = HashMap::new();
        let mut nodes: Vec<(f64, String)> = Vec::new();
        let t = Instant::now();
        state.run_plan_with_eval(input(), |ctx, st, node, inputs| {
            let t = Instant::now();
            let r = eval(ctx, st, node, inputs);
            let e = by_op.entry(node.op().name().to_string()).or_default();
            e.0 += t.elapsed().as_secs_f64();
            nodes.push((
                t.elapsed().as_secs_f64(),
                format!("{} {}", node.name, node.op().name()),
            ));
            e.1 += 1;
            r
        })?;
        println!("profiled run: {:.2} s", t.elapsed().as_secs_f64());
        let mut rows: Vec<_> = by_op.into_iter().collect();
        rows.sort_by(|a, b| b.1.0.total_cmp(&a.1.0));
        for (op, (s, n)) in rows.iter().take(20) {
            println!("{op:>28} {s:8.3} s  {n:5} nodes");
        }
        nodes.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (s, n) in nodes.iter().take(15) {
            println!("{s:8.3} s  {n}");
        }
        Ok(())
    })
}
