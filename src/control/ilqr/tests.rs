use super::*;
use crate::system::cartpole::Cartpole;

/// The noise-free cartpole as a model, Jacobians by central differences.
struct Exact(Cartpole);
impl Model for Exact {
    fn state_dim(&self) -> usize {
        4
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        self.0.step(x, u, None)
    }
    fn jacobians(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
        let h = 1e-5;
        let mut a = Mat::zeros(4, 4);
        let mut b = Mat::zeros(4, 1);
        for j in 0..5 {
            let (mut xp, mut xm, mut up, mut um) =
                (x.to_owned(), x.to_owned(), u.to_owned(), u.to_owned());
            if j < 4 {
                xp[j] += h;
                xm[j] -= h;
            } else {
                up[0] += h;
                um[0] -= h;
            }
            let d = (self.predict(xp.as_ref(), up.as_ref())
                - self.predict(xm.as_ref(), um.as_ref()))
                * Scale(0.5 / h);
            for i in 0..4 {
                if j < 4 {
                    a[(i, j)] = d[i];
                } else {
                    b[(i, 0)] = d[i];
                }
            }
        }
        (a, b)
    }
}

#[test]
fn swings_the_true_cartpole_up_from_hanging() {
    let sys = Cartpole {
        max_substep: 1e-3,
        ..Cartpole::default()
    };
    let task = sys.swing_up_task(100, &crate::system::cartpole::Nominal::default());
    let model = Exact(sys.clone());
    let x0 = sys.nominal_initial_state();
    let (policy, _) = Ilqr::default().plan(&model, &sys, &task, &x0).unwrap();
    let mut rng = crate::rng::stream(0, 0, crate::rng::Purpose::Eval, 0);
    let mut x = x0.clone();
    for t in 0..task.horizon {
        let u = policy.act(t, x.as_ref(), &mut rng);
        assert!(u[0].abs() <= sys.force_limit + 1e-12);
        x = sys.step(x.as_ref(), u.as_ref(), None);
    }
    assert!(x[2].abs() < 0.1, "final angle {}", x[2]);
}

/// Every row of the parameter table: its invalid values are rejected with its key.
#[test]
fn validate_rejects_each_parameter_out_of_range() {
    assert_eq!(Ilqr::default().validate(), Ok(()));
    type Edit = fn(&mut Ilqr);
    let bad: [(&str, Edit); 11] = [
        ("max_iterations", |c| c.max_iterations = 0),
        ("tolerance", |c| c.tolerance = 0.0),
        ("tolerance", |c| c.tolerance = f64::NAN),
        ("expert_max_iterations", |c| c.expert_max_iterations = 0),
        ("expert_tolerance", |c| c.expert_tolerance = 0.0),
        ("expert_tolerance", |c| c.expert_tolerance = -1e-9),
        ("expert_tolerance", |c| c.expert_tolerance = f64::INFINITY),
        ("mu_init", |c| c.mu_init = -1.0),
        ("mu_max", |c| c.mu_max = 1e-6),
        ("line_search_steps", |c| c.line_search_steps = 0),
        ("saturation_penalty", |c| c.saturation_penalty = -1.0),
    ];
    for (key, edit) in bad {
        let mut c = Ilqr::default();
        edit(&mut c);
        assert_eq!(c.validate().expect_err(key).field, key);
    }
    let mut ok = Ilqr::default();
    (ok.expert_max_iterations, ok.expert_tolerance) = (1, 1e-15);
    assert_eq!(ok.validate(), Ok(()));
}

#[test]
fn expert_settings_do_not_touch_learned_model_plans() {
    let sys = Cartpole {
        max_substep: 1e-2,
        ..Cartpole::default()
    };
    let task = sys.swing_up_task(20, &crate::system::cartpole::Nominal::default());
    let model = Exact(sys.clone());
    let x0 = sys.nominal_initial_state();
    let plain = Ilqr::default();
    let other = Ilqr {
        expert_max_iterations: 7,
        expert_tolerance: 0.5,
        ..Ilqr::default()
    };
    let (p, a) = plain.plan_report(&model, &sys, &task, &x0).unwrap();
    let (q, b) = other.plan_report(&model, &sys, &task, &x0).unwrap();
    assert_eq!(
        (p.controls, p.gains, a.cost.to_bits()),
        (q.controls, q.gains, b.cost.to_bits())
    );
    let e = other.for_expert();
    assert_eq!((e.max_iterations, e.tolerance), (7, 0.5));
    assert_eq!(
        (e.mu_init, e.line_search_steps),
        (plain.mu_init, plain.line_search_steps)
    );
}

#[test]
fn the_expert_converges_below_its_tolerance_and_beats_the_capped_plan() {
    let sys = Cartpole {
        max_substep: 1e-2,
        ..Cartpole::default()
    };
    let task = sys.swing_up_task(40, &crate::system::cartpole::Nominal::default());
    let ctl = Ilqr {
        max_iterations: 10,
        ..Ilqr::default()
    };
    let x0 = sys.nominal_initial_state();
    let model = TrueModel::new(&sys);
    let (_, capped) = ctl.plan_report(&model, &sys, &task, &x0).unwrap();
    assert_eq!(
        (capped.stop, capped.iterations),
        (IlqrStop::IterationCap, 10)
    );
    let (_, expert) = ctl
        .for_expert()
        .plan_report(&model, &sys, &task, &x0)
        .unwrap();
    assert_eq!(expert.stop, IlqrStop::Converged, "{expert:?}");
    assert!(expert.last_relative_decrease < ctl.expert_tolerance);
    assert!(expert.iterations <= ctl.expert_max_iterations);
    assert!(
        expert.cost < capped.cost,
        "{} vs {}",
        expert.cost,
        capped.cost
    );
    let note = ctl.expert_report(&sys, &task).unwrap().note.unwrap();
    assert!(note.starts_with("iLQR converged: yes"), "{note}");
    assert!(
        note.contains(&format!("{} of 2000 iterations", expert.iterations)),
        "{note}"
    );
}

/// [`Exact`] claiming that a batch of `width` predictions costs one, so iLQR's line search
/// rolls that many step sizes out together; counts its single predictions.
struct Batched(Exact, usize, std::sync::atomic::AtomicUsize);
impl Model for Batched {
    fn state_dim(&self) -> usize {
        4
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn predict(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> Col<f64> {
        self.2.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.0.predict(x, u)
    }
    fn jacobians(&self, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
        self.0.jacobians(x, u)
    }
    fn batch_width(&self) -> usize {
        self.1
    }
}

#[test]
fn a_line_search_over_several_step_sizes_at_once_takes_the_same_steps_to_the_bit() {
    let sys = Cartpole {
        max_substep: 1e-2,
        ..Cartpole::default()
    };
    let task = sys.swing_up_task(60, &crate::system::cartpole::Nominal::default());
    let x0 = sys.nominal_initial_state();
    let ilqr = Ilqr {
        max_iterations: 30,
        ..Ilqr::default()
    };
    let plan = |width: usize| {
        let model = Batched(Exact(sys.clone()), width, Default::default());
        let (policy, report) = ilqr.plan_report(&model, &sys, &task, &x0).unwrap();
        if width == 1 {
            // Forward passes: the initial one and one per step size tried. More tries than
            // iterations: some steps were not taken at α = 1, so a batched search judges
            // later candidates of its group too.
            let forwards = model.2.load(std::sync::atomic::Ordering::Relaxed) / task.horizon;
            assert!(
                forwards > 1 + report.iterations,
                "{forwards} forward passes, {} iterations",
                report.iterations
            );
        }
        let bits = |v: &[Col<f64>]| -> Vec<u64> {
            v.iter()
                .flat_map(|c| c.iter().map(|x| x.to_bits()))
                .collect()
        };
        (
            bits(&policy.states),
            bits(&policy.controls),
            report.cost.to_bits(),
            (report.iterations, report.accepted),
        )
    };
    let one = plan(1);
    for width in [2, 3, 8] {
        assert!(plan(width) == one, "width {width}");
    }
}
