//! The cartpole expert's Jacobians of one control period (dt = 0.05 s, 500 RK4 sub-steps):
//! exact by dual numbers (one RK4 pass on 5-gradient duals) against central differences
//! (ten RK4 passes). `cargo bench --bench cartpole_jacobians`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dad::control::oracle::TrueModel;
use dad::system::cartpole::Cartpole;
use dad::system::System;
use faer::Col;

fn jacobians(c: &mut Criterion) {
    let sys = Cartpole::default();
    let x = Col::from_fn(4, |i| [0.1, -0.2, 2.0, 0.5][i]);
    let u = Col::from_fn(1, |_| 1.5);
    let central = TrueModel::new(&sys);
    let mut g = c.benchmark_group("cartpole_jacobians");
    g.measurement_time(Duration::from_secs(4));
    g.bench_function("dual/substeps=500", |b| {
        b.iter(|| sys.step_jacobians(black_box(x.as_ref()), black_box(u.as_ref())))
    });
    g.bench_function("central/substeps=500", |b| {
        b.iter(|| central.central_jacobians(black_box(x.as_ref()), black_box(u.as_ref())))
    });
    g.bench_function("step/substeps=500", |b| {
        b.iter(|| sys.step(black_box(x.as_ref()), black_box(u.as_ref()), None))
    });
    g.finish();
}

criterion_group!(benches, jacobians);
criterion_main!(benches);
