//! Quaternion algebra for the helicopter (docs/systems.md §3): scalar-last (x, y, z, w)
//! Hamilton products, rotation of vectors, and the axis-angle map.

/// A quaternion (x, y, z, w), scalar last.
pub(super) type Quat = [f64; 4];

/// Hamilton product a ⊗ b.
pub(super) fn qmul(a: Quat, b: Quat) -> Quat {
    let (av, aw, bv, bw) = ([a[0], a[1], a[2]], a[3], [b[0], b[1], b[2]], b[3]);
    let c = cross(av, bv);
    [
        aw * bv[0] + bw * av[0] + c[0],
        aw * bv[1] + bw * av[1] + c[1],
        aw * bv[2] + bw * av[2] + c[2],
        aw * bw - (av[0] * bv[0] + av[1] * bv[1] + av[2] * bv[2]),
    ]
}

/// The conjugate q* = (−q_v, q_w).
pub(super) fn conj(q: Quat) -> Quat {
    [-q[0], -q[1], -q[2], q[3]]
}

/// The cross product a × b.
pub(super) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// rot(q, v) = vector part of q ⊗ (v, 0) ⊗ q* = R(q) v.
pub(super) fn rotate(q: Quat, v: [f64; 3]) -> [f64; 3] {
    let r = qmul(qmul(q, [v[0], v[1], v[2], 0.0]), conj(q));
    [r[0], r[1], r[2]]
}

/// Axis-angle vector a → quaternion (§3): q_v = a/2 below θ = 1e-4, else (a/θ) sin(θ/2).
pub(super) fn axis_angle(a: [f64; 3]) -> Quat {
    let th = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let s = if th < 1e-4 {
        0.5
    } else {
        (th / 2.0).sin() / th
    };
    let v = [a[0] * s, a[1] * s, a[2] * s];
    [
        v[0],
        v[1],
        v[2],
        (1.0 - v[0] * v[0] - v[1] * v[1] - v[2] * v[2]).sqrt(),
    ]
}

/// q / ‖q‖.
pub(super) fn normalized(q: Quat) -> Quat {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn norm(q: &[f64]) -> f64 {
        q.iter().map(|v| v * v).sum::<f64>().sqrt()
    }
    fn qs() -> [Quat; 3] {
        [
            [0.3, -0.2, 0.5, 0.7],
            [-0.1, 0.4, 0.2, -0.9],
            [0.6, 0.1, -0.3, 0.2],
        ]
    }

    #[test]
    fn product_is_associative_and_norm_multiplicative() {
        let [a, b, c] = qs();
        let l = qmul(qmul(a, b), c);
        let r = qmul(a, qmul(b, c));
        assert!((0..4).all(|i| (l[i] - r[i]).abs() < 1e-15));
        assert!((norm(&qmul(a, b)) - norm(&a) * norm(&b)).abs() < 1e-15);
        let e = qmul(normalized(a), conj(normalized(a)));
        assert!((e[3] - 1.0).abs() < 1e-15 && norm(&e[..3]) < 1e-15);
    }

    #[test]
    fn rotation_is_orthogonal_and_rolls_right_wing_down() {
        let q = normalized(qs()[0]);
        let v = [1.0, -2.0, 0.5];
        let w = rotate(q, v);
        assert!((norm(&w) - norm(&v)).abs() < 1e-14);
        let back = rotate(conj(q), w);
        assert!((0..3).all(|i| (back[i] - v[i]).abs() < 1e-14));
        // q(0.3 rad about x) maps body y to (0, cos φ, sin φ): y tips down (NED z).
        let r = rotate(axis_angle([0.3, 0.0, 0.0]), [0.0, 1.0, 0.0]);
        assert!((r[1] - 0.3f64.cos()).abs() < 1e-15 && (r[2] - 0.3f64.sin()).abs() < 1e-15);
    }

    #[test]
    fn axis_angle_turns_by_the_angle_about_the_axis_on_both_branches() {
        for th in [2e-5, 0.9e-4, 1.1e-4, 0.7, 2.5] {
            let axis = [2.0 / 3.0, -1.0 / 3.0, 2.0 / 3.0];
            let q = axis_angle([th * axis[0], th * axis[1], th * axis[2]]);
            assert!((norm(&q) - 1.0).abs() < 1e-15);
            let fixed = rotate(q, axis);
            assert!((0..3).all(|i| (fixed[i] - axis[i]).abs() < 1e-14));
            let v = [0.5f64.sqrt(), 0.0, -(0.5f64.sqrt())]; // orthogonal to the axis, unit length
            let w = rotate(q, v);
            let cos = v[0] * w[0] + v[1] * w[1] + v[2] * w[2];
            // The small-angle branch is exact to O(θ³).
            assert!((cos - th.cos()).abs() < 1e-12, "theta {th}");
        }
    }
}
