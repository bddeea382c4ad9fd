//! Tests of [`super`].

use super::*;

/// Total mechanical energy of the frictionless cart-pole with a point-mass pole.
fn energy(c: &Cartpole, s: [f64; 4]) -> f64 {
    let (m, big_m, l, g) = (c.pole_mass, c.cart_mass, c.pole_length, c.gravity);
    let (xd, th, thd) = (s[1], s[2], s[3]);
    0.5 * (big_m + m) * xd * xd
        + m * l * xd * thd * th.cos()
        + 0.5 * m * l * l * thd * thd
        + m * g * l * th.cos()
}

#[test]
fn frictionless_free_motion_conserves_energy() {
    let c = Cartpole {
        friction: 0.0,
        ..Cartpole::default()
    };
    let mut s = [0.0, 0.3, 2.0, 1.0];
    let e0 = energy(&c, s);
    for _ in 0..200 {
        s = c.integrate(s, 0.0);
    }
    let rel = (energy(&c, s) - e0).abs() / e0.abs();
    assert!(rel < 1e-9, "energy drift {rel}");
}

#[test]
fn hanging_rest_is_an_equilibrium_and_upright_is_unstable() {
    let c = Cartpole::default();
    let s = c.integrate([0.0, 0.0, std::f64::consts::PI, 0.0], 0.0);
    assert!(s[2] - std::f64::consts::PI < 1e-12 && s[3].abs() < 1e-12);
    let mut s = [0.0, 0.0, 1e-3, 0.0];
    for _ in 0..40 {
        s = c.integrate(s, 0.0);
    }
    assert!(
        s[2].abs() > 0.1,
        "upright perturbation should grow, got {}",
        s[2]
    );
}

/// The plain f64 formula of the module docs, as it was written before the generic one.
fn derivative_reference(c: &Cartpole, s: [f64; 4], u: f64) -> [f64; 4] {
    let (big_m, m, l, f, g) = (
        c.cart_mass,
        c.pole_mass,
        c.pole_length,
        c.friction,
        c.gravity,
    );
    let (xd, th, thd) = (s[1], s[2], s[3]);
    let (sin, cos) = th.sin_cos();
    let d = big_m + (1.0 - cos * cos) * m;
    let xdd = (-m * g * sin * cos + m * l * thd * thd * sin + f * m * thd * cos + u) / d;
    let thdd = ((big_m + m) * (g * sin - f * thd) - (l * m * thd * thd * sin + u) * cos) / (l * d);
    [xd, xdd, thd, thdd]
}

/// States and forces the Jacobian tests visit: hanging, upright, mid-swing, fast, and
/// forces inside and beyond the limit.
pub(crate) const POINTS: [([f64; 4], f64); 6] = [
    ([0.0, 0.0, std::f64::consts::PI, 0.0], 0.0),
    ([0.1, -0.2, 2.0, 0.5], 1.5),
    ([-0.4, 1.3, 0.05, -2.0], -7.0),
    ([1.5, -2.5, -1.0, 6.0], 9.99),
    ([0.2, 0.3, 4.0, -3.0], 3.0),
    ([0.0, 0.5, 1.0, 1.0], -25.0),
];

#[test]
fn generic_f64_dynamics_round_exactly_as_the_plain_formula() {
    let c = Cartpole::default();
    for (s, u) in POINTS {
        let got = c.derivative(s, u);
        let want = derivative_reference(&c, s, u);
        assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{s:?} {u}");
    }
}

#[test]
fn dual_step_value_is_the_noise_free_step_bit_for_bit() {
    let c = Cartpole::default();
    for (s, u) in POINTS {
        let (v, _, _) = c.step_with_jacobians(s, u);
        let x = Col::from_fn(4, |i| s[i]);
        let step = c.step(x.as_ref(), Col::from_fn(1, |_| u).as_ref(), None);
        let step = [step[0], step[1], step[2], step[3]];
        assert_eq!(v.map(f64::to_bits), step.map(f64::to_bits), "{s:?} {u}");
    }
}

#[test]
fn force_accelerates_the_cart_and_is_clipped() {
    let c = Cartpole::default();
    let x = Col::from_fn(4, |i| [0.0, 0.0, std::f64::consts::PI, 0.0][i]);
    let a = c.step(x.as_ref(), Col::from_fn(1, |_| 100.0).as_ref(), None);
    let b = c.step(x.as_ref(), Col::from_fn(1, |_| 10.0).as_ref(), None);
    assert!(a[1] > 0.0);
    assert_eq!(a, b);
}
