//! The lane kernels and the Gram update: the cartpole's and the arm's batched control
//! period per lane (each instruction set; the arm also against its scalar reference), RFF predictions of a block of states against one at a time, and
//! the RFF Gram update in GFLOP/s (criterion's `elem/s` is FLOP/s there: the flops of the
//! lower triangle of ΨᵀΨ and of ΨᵀY), and the machine's peak rate of fused multiply-adds
//! (`fma_peak`, GFLOP/s as `elem/s`), the ceiling those rates are judged against.
//! `cargo bench --bench kernels`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dad::data::PairSet;
use dad::learn::rff::{Rff, BLOCK_ROWS};
use dad::learn::Learner;
use dad::simd::Isa;
use dad::system::arm::{self, Arm};
use dad::system::cartpole::{integrate_batch, Cartpole};
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, Col, Mat, Par};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Helicopter-sized pairs: n = 21, m = 4, smooth targets.
fn pairs(rows: usize, seed: u64) -> PairSet {
    let (nx, nu) = (21, 4);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p = PairSet::new(nx, nu);
    for _ in 0..rows {
        let x = Col::from_fn(nx, |_| rng.random_range(-1.0..1.0f64));
        let u = Col::from_fn(nu, |_| rng.random_range(-1.0..1.0f64));
        let next = Col::from_fn(nx, |i| x[i] + 0.1 * (x[(i + 1) % nx] + u[i % nu]).sin());
        p.push(&x, &u, &next);
    }
    p
}

fn cartpole_step(c: &mut Criterion) {
    let sys = Cartpole::default();
    let lanes = 64;
    let s0: Vec<f64> = (0..lanes)
        .flat_map(|k| [0.01 * k as f64, 0.0, 3.0 - 0.01 * k as f64, 0.1])
        .collect();
    let u: Vec<f64> = (0..lanes).map(|k| (k % 7) as f64 - 3.0).collect();
    let mut g = c.benchmark_group("cartpole_step");
    g.measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(lanes as u64));
    for isa in Isa::supported() {
        let id = format!("batch/lanes={lanes}/substeps=500/isa={}", isa.name());
        g.bench_function(id, |b| {
            b.iter(|| {
                let mut s = s0.clone();
                integrate_batch(isa, &sys, black_box(&mut s), black_box(&u));
                s
            })
        });
    }
    g.finish();
}

fn arm_step(c: &mut Criterion) {
    let sys = Arm::default();
    let lanes = 8;
    let s0: Vec<f64> = (0..lanes)
        .flat_map(|k| {
            let q = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];
            (0..14).map(move |i| if i < 7 { q[i] + 0.01 * k as f64 } else { 0.1 })
        })
        .collect();
    let tau: Vec<f64> = (0..lanes * 7).map(|i| (i % 5) as f64 - 2.0).collect();
    let plant = sys.plant();
    let mut g = c.benchmark_group("arm_step");
    g.measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(lanes as u64));
    for isa in Isa::supported() {
        let id = format!("batch/lanes={lanes}/substeps=50/isa={}", isa.name());
        g.bench_function(id, |b| {
            b.iter(|| {
                let mut s = s0.clone();
                arm::lanes::integrate_batch(isa, &plant, black_box(&mut s), black_box(&tau));
                s
            })
        });
    }
    g.bench_function(format!("reference/states={lanes}/substeps=50"), |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(s0.len());
            for (s, t) in s0.chunks_exact(14).zip(tau.chunks_exact(7)) {
                let x: [f64; 14] = std::array::from_fn(|i| s[i]);
                let t: [f64; 7] = std::array::from_fn(|i| t[i]);
                out.extend(sys.integrate(black_box(&x), black_box(&t)));
            }
            out
        })
    });
    g.finish();
}

fn rff_predict(c: &mut Criterion) {
    let learner = Rff {
        features: 500,
        ..Rff::default()
    };
    let model = learner.fit(&pairs(2000, 1), 3).expect("fit");
    let states = 64;
    let data = pairs(states, 2);
    let x: Vec<f64> = (0..states)
        .flat_map(|r| data.input(r)[..21].to_vec())
        .collect();
    let u: Vec<f64> = (0..states)
        .flat_map(|r| data.input(r)[21..].to_vec())
        .collect();
    let mut out = vec![0.0; x.len()];
    let mut g = c.benchmark_group("rff_predict");
    g.measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(states as u64));
    g.bench_function(format!("block/states={states}/features=500/n=21"), |b| {
        b.iter(|| model.predict_batch(black_box(&x), black_box(&u), &mut out))
    });
    let (x0, u0) = (Col::from_fn(21, |i| x[i]), Col::from_fn(4, |i| u[i]));
    g.throughput(Throughput::Elements(1));
    g.bench_function("single/features=500/n=21", |b| {
        b.iter(|| model.predict(black_box(x0.as_ref()), black_box(u0.as_ref())))
    });
    g.finish();
}

fn gram_update(c: &mut Criterion) {
    // ψ = [φ (500); z (25); 1]: p = 526 columns, one full block of rows.
    let (rows, p, n) = (BLOCK_ROWS, 526, 21);
    let psi = Mat::<f64>::from_fn(rows, p, |i, j| ((i * 31 + j * 17) % 97) as f64 * 0.01 - 0.5);
    let mut gram = Mat::<f64>::zeros(p, p);
    let lower = (rows * p * (p + 1)) as u64;
    let mut g = c.benchmark_group("rff_gram");
    g.measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(lower));
    g.bench_function(format!("lower_update/rows={rows}/p={p}"), |b| {
        b.iter(|| {
            triangular::matmul(
                &mut gram,
                BlockStructure::TriangularLower,
                Accum::Add,
                psi.transpose(),
                BlockStructure::Rectangular,
                black_box(&psi),
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            )
        })
    });
    // The fit's whole block: features on lanes, the Gram's lower triangle and ΨᵀY.
    let learner = Rff {
        features: 500,
        ..Rff::default()
    };
    let first = pairs(rows, 4);
    let block = pairs(rows, 5);
    let fit = learner.start(&first, 3).expect("start");
    g.throughput(Throughput::Elements(lower + (2 * rows * p * n) as u64));
    g.bench_function(format!("fit_add/rows={rows}/features=500/n={n}"), |b| {
        b.iter_batched(
            || fit.boxed_clone(),
            |mut f| {
                f.add(black_box(&block));
                f
            },
            criterion::BatchSize::LargeInput,
        )
    });
    g.finish();
}

/// `rounds` × 16 independent chains of 8-lane fused multiply-adds (AVX-512): 256 flops per
/// round, no memory traffic, as many chains as hide the FMA latency on both units.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn fma_chains_avx512(rounds: usize, a: f64, b: f64) -> f64 {
    use std::arch::x86_64::*;
    let (a, b) = (_mm512_set1_pd(a), _mm512_set1_pd(b));
    let mut acc = [_mm512_set1_pd(0.0); 16];
    for _ in 0..rounds {
        for x in &mut acc {
            *x = _mm512_fmadd_pd(a, *x, b);
        }
    }
    acc.iter().map(|x| _mm512_reduce_add_pd(*x)).sum()
}

/// [`fma_chains_avx512`] on 4-lane AVX2 registers, 12 chains: 96 flops per round.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn fma_chains_avx2(rounds: usize, a: f64, b: f64) -> f64 {
    use std::arch::x86_64::*;
    let (a, b) = (_mm256_set1_pd(a), _mm256_set1_pd(b));
    let mut acc = [_mm256_set1_pd(0.0); 12];
    for _ in 0..rounds {
        for x in &mut acc {
            *x = _mm256_fmadd_pd(a, *x, b);
        }
    }
    let mut lanes = [0.0; 4];
    let mut sum = 0.0;
    for x in acc {
        // SAFETY: `lanes` holds 4 writable f64.
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), x) };
        sum += lanes.iter().sum::<f64>();
    }
    sum
}

fn fma_peak(c: &mut Criterion) {
    let rounds = 100_000;
    let mut g = c.benchmark_group("fma_peak");
    g.measurement_time(Duration::from_secs(3));
    #[cfg(target_arch = "x86_64")]
    {
        if Isa::Avx512.is_supported() {
            g.throughput(Throughput::Elements((rounds * 256) as u64));
            g.bench_function("avx512/16_chains", |b| {
                // SAFETY: the processor supports AVX-512 F (checked).
                b.iter(|| unsafe { fma_chains_avx512(rounds, black_box(0.999_999), 1e-3) })
            });
        }
        if Isa::Avx2.is_supported() {
            g.throughput(Throughput::Elements((rounds * 96) as u64));
            g.bench_function("avx2/12_chains", |b| {
                // SAFETY: the processor supports AVX2 and FMA (checked).
                b.iter(|| unsafe { fma_chains_avx2(rounds, black_box(0.999_999), 1e-3) })
            });
        }
    }
    g.finish();
}

criterion_group!(
    benches,
    cartpole_step,
    arm_step,
    rff_predict,
    gram_update,
    fma_peak
);
criterion_main!(benches);
