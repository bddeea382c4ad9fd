//! Tests of the saved-model format.
use super::*;
use crate::data::PairSet;
use crate::learn::rff::Rff;
use crate::learn::ridge::Ridge;
use crate::learn::Learner;
use faer::Col;
use rand::{Rng, SeedableRng};

fn pairs() -> PairSet {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut p = PairSet::new(2, 1);
    for _ in 0..200 {
        let x = Col::from_fn(2, |_| rng.random_range(-2.0f64..2.0));
        let u = Col::from_fn(1, |_| rng.random_range(-1.0..1.0));
        let next = Col::from_fn(2, |i| (x[i] + 0.3 * u[0]).sin() + 0.01 * i as f64);
        p.push(&x, &u, &next);
    }
    p
}

fn file(model: &dyn Model) -> ModelFile {
    ModelFile {
        format: FORMAT.into(),
        version: VERSION,
        method: "dad".into(),
        dad_iteration: 3,
        validation_error: 0.125,
        state_columns: vec!["x0".into(), "x1".into()],
        control_columns: vec!["u0".into()],
        data: "d.csv".into(),
        config: "[fit]\nseed = 0\n".into(),
        model: SavedModel::of(model).unwrap(),
    }
}

fn same_predictions(a: &dyn Model, b: &dyn Model) {
    for k in 0..20 {
        let x = Col::from_fn(2, |i| (k as f64 * 0.37 + i as f64).sin() * 2.0);
        let u = Col::from_fn(1, |_| (k as f64 * 0.11).cos());
        let (ya, yb) = (
            a.predict(x.as_ref(), u.as_ref()),
            b.predict(x.as_ref(), u.as_ref()),
        );
        for i in 0..2 {
            assert_eq!(ya[i].to_bits(), yb[i].to_bits());
        }
    }
}

#[test]
fn ridge_and_rff_models_round_trip_to_the_same_bits() {
    let p = pairs();
    let ridge = Ridge::default().fit(&p, 0).unwrap();
    let rff = Rff {
        features: 50,
        ..Rff::default()
    }
    .fit(&p, 7)
    .unwrap();
    for m in [ridge, rff] {
        let f = file(m.as_ref());
        let text = f.to_json();
        let g = ModelFile::parse("m.json", &text).unwrap();
        assert_eq!(f, g);
        same_predictions(m.as_ref(), g.build().unwrap().as_ref());
    }
}

#[test]
fn non_finite_validation_errors_round_trip_and_null_reads_as_nan() {
    let m = Ridge::default().fit(&pairs(), 0).unwrap();
    for v in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.25] {
        let mut f = file(m.as_ref());
        f.validation_error = v;
        let g = ModelFile::parse("m.json", &f.to_json()).unwrap();
        assert_eq!(g.validation_error.to_bits(), v.to_bits(), "{v}");
    }
    let text = file(m.as_ref())
        .to_json()
        .replace("\"validation_error\": 0.125", "\"validation_error\": null");
    assert!(ModelFile::parse("m.json", &text)
        .unwrap()
        .validation_error
        .is_nan());
    let bad = text.replace(": null", ": \"huge\"");
    let e = ModelFile::parse("m.json", &bad).unwrap_err().to_string();
    assert!(e.starts_with("m.json:") && e.contains("\"huge\""), "{e}");
}

#[test]
fn a_model_that_is_not_finite_cannot_be_saved_and_huge_sizes_are_errors() {
    let m = Ridge::default().fit(&pairs(), 0).unwrap();
    let Some(Fitted::Ridge(ridge)) = m.fitted() else {
        panic!("a ridge fit gives a ridge model")
    };
    let mut broken = ridge.clone();
    broken.scaler.std[0] = f64::INFINITY;
    let e = SavedModel::of(&Learned::Ridge(broken))
        .unwrap_err()
        .to_string();
    assert!(e.contains("model.std[0] is not finite"), "{e}");
    // 2^32 × 2^32 wraps to 0 entries in 64 bits: still refused, not allocated.
    let huge = Matrix {
        rows: 1 << 32,
        cols: 1 << 32,
        data: vec![],
    };
    assert!(huge.to_mat("w").is_err());
    let wide = SavedModel::Ridge {
        n_x: usize::MAX,
        n_u: 2,
        mean: vec![0.0],
        std: vec![1.0],
        weights: huge,
    };
    assert!(wide.build().is_err());
}

#[test]
fn wrong_format_version_and_shapes_are_errors() {
    let p = pairs();
    let m = Ridge::default().fit(&p, 0).unwrap();
    let text = file(m.as_ref()).to_json();
    let v2 = text.replace("\"version\": 1", "\"version\": 2");
    let e = ModelFile::parse("m.json", &v2).unwrap_err().to_string();
    assert!(e.contains("version 2; this dad reads version 1"), "{e}");
    let other = text.replace("dad-model", "something");
    assert!(ModelFile::parse("m.json", &other)
        .unwrap_err()
        .to_string()
        .contains("not a dad model file"));
    let short = text.replace("\"rows\": 4", "\"rows\": 3");
    let e = ModelFile::parse("m.json", &short).unwrap_err().to_string();
    assert!(e.starts_with("m.json: model.weights"), "{e}");
    let e = ModelFile::parse("m.json", "{ not json")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("m.json:1:"), "{e}");
}
