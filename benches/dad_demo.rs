//! The authors' DaD demo job (docs/method.md, `dad::demo`): 50 cartpole trajectories × 50
//! steps, 25 for DaD's training and 25 for validation (the seeded half `dad fit` holds out),
//! ridge α = 1e-4 with an unpenalised intercept, 25 DaD iterations. Their Python takes
//! about 0.35 s for the DaD call; the target here is under 3.5 ms.
//! `cargo bench --bench dad_demo`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dad::commands::fit::{fit, fit_csv, summary_csv, FitConfig};
use dad::dad::multistep_offset_error;
use dad::data::PairSet;
use dad::learn::ridge::Ridge;
use dad::learn::Learner;
use dad::model_file::SavedModel;
use dad::trajio::{Columns, TrajectoryFile};

fn demo(c: &mut Criterion) {
    let job = dad::demo::dad_job(0).expect("defaults");
    let (train, validation) = (&job.train, &job.validation);
    assert_eq!((train.len(), validation.len()), (25, 25));
    let ridge = Ridge::default();
    let alg = job.dad.clone();
    assert_eq!((ridge.alpha, alg.iterations), (1e-4, 25));
    let mut g = c.benchmark_group("dad_demo");
    g.measurement_time(Duration::from_secs(4));
    g.bench_function("dad_run/ridge/trajs=25+25/steps=50/iters=25", |b| {
        b.iter(|| {
            let mut rng = job.rng.clone();
            let r = alg
                .run(&ridge, black_box(train), validation, None, 0, &mut rng)
                .expect("fit");
            black_box(r.validation_error)
        })
    });
    let pairs = PairSet::from_trajectories(4, 1, train);
    g.bench_function("initial_fit/ridge/pairs=1250", |b| {
        b.iter(|| black_box(ridge.fit(black_box(&pairs), 0).expect("fit").state_dim()))
    });
    // The two kernels every DaD iteration of the job runs, alone: the Gram update of one
    // iteration's kept pairs (26 945 over 25 iterations, ≈ 1 078 each; faer's products over
    // blocks of 128 rows, whose bits every ridge result carries) and one lockstep roll-out of
    // the 25 training trajectories with its errors (each iteration makes two: training and
    // validation; this one also copies the set in).
    let model = ridge.fit(&pairs, 0).expect("fit");
    let rows: Vec<usize> = (0..1078).collect();
    let kept = pairs.select(&rows);
    let start = ridge.start(&pairs, 0).expect("start");
    g.bench_function("gram_update/ridge/pairs=1078", |b| {
        b.iter_batched_ref(
            || start.boxed_clone(),
            |f| f.add(black_box(&kept)),
            criterion::BatchSize::SmallInput,
        )
    });
    // faer's two products of one full 128-row block (ΦᵀΦ and ΦᵀΔ, p = 6, n = 4), whose bits
    // the ridge Gram update (`learn/ridge/gram.rs`) reproduces in its own kernel; an
    // iteration's ≈ 1 078 pairs make 8 full blocks and a partial one.
    let phi = faer::Mat::<f64>::from_fn(128, 6, |i, j| ((i * 7 + j) % 13) as f64 * 0.1);
    let delta = faer::Mat::<f64>::from_fn(128, 4, |i, j| ((i + 3 * j) % 7) as f64 * 0.2);
    let (mut gram, mut cross) = (faer::Mat::<f64>::zeros(6, 6), faer::Mat::<f64>::zeros(6, 4));
    g.bench_function("faer_products/rows=128/p=6/n=4", |b| {
        b.iter(|| {
            use faer::linalg::matmul::matmul;
            let pt = black_box(&phi).transpose();
            matmul(
                &mut gram,
                faer::Accum::Add,
                pt,
                phi.as_ref(),
                1.0,
                faer::Par::Seq,
            );
            matmul(
                &mut cross,
                faer::Accum::Add,
                pt,
                delta.as_ref(),
                1.0,
                faer::Par::Seq,
            );
        })
    });
    g.bench_function("rollout/ridge/trajs=25/steps=50", |b| {
        b.iter(|| {
            black_box(multistep_offset_error(
                model.as_ref(),
                black_box(train),
                None,
            ))
        })
    });
    // `dad fit` of the authors' demo job without process start and file I/O: parse the CSV,
    // both fits, the outputs.
    let (cfg, _) = FitConfig::load(None, &[dad::demo::AUTHORS.to_string()]).expect("defaults");
    let text = dad::demo::file(0).to_csv();
    g.bench_function("fit_in_process/trajs=50/steps=50", |b| {
        b.iter(|| {
            let f = TrajectoryFile::parse("demo.csv", black_box(&text), &Columns::default())
                .expect("parse");
            let o = fit(&f, &cfg, "demo.csv").expect("fit");
            let json = serde_json::to_string(&SavedModel::of(o.dad.model.as_ref()).expect("save"))
                .expect("json");
            black_box((
                fit_csv(&o.dad).len(),
                summary_csv(&o.summary).len(),
                json.len(),
            ))
        })
    });
    g.finish();
}

criterion_group!(benches, demo);
criterion_main!(benches);
