//! One evaluation of the discretized map F with its exact Jacobians.

use criterion::{criterion_group, criterion_main, Criterion};
use morphoplan::model::{hover_input, hover_state, ix, Discretizer, VehicleParams};
use std::hint::black_box;

fn bench_model(c: &mut Criterion) {
    let d = Discretizer::new(VehicleParams::default(), 0.1, 1);
    let mut x = hover_state([1.0, 0.5, -1.2], 0.3);
    x[ix::VN] = 0.2;
    x[ix::ALPHA] = 0.7;
    let u = hover_input(&d.params);
    c.bench_function("model/F", |b| {
        b.iter(|| d.step(black_box(&x), black_box(&u)))
    });
    c.bench_function("model/F_with_jacobians", |b| {
        b.iter(|| d.linearize(black_box(&x), black_box(&u)))
    });
}

criterion_group!(benches, bench_model);
criterion_main!(benches);
