//! Small fixed-size 3-D algebra for the arm's rigid-body dynamics: vectors, rotation
//! matrices (URDF roll–pitch–yaw, axis–angle) and rigid bodies (mass, centre of mass,
//! inertia about the centre of mass) that can be re-expressed in another frame and
//! lumped together. Plain arrays: these run in the innermost loop of the simulator,
//! where a heap-allocated matrix per 3 × 3 product would dominate.

/// A 3-vector.
pub type V3 = [f64; 3];
/// A 3 × 3 matrix, row-major: `m[row][col]`.
pub type M3 = [[f64; 3]; 3];

/// The 3 × 3 identity.
pub const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// a + b.
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// a − b.
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// k a.
pub fn scale(k: f64, a: V3) -> V3 {
    [k * a[0], k * a[1], k * a[2]]
}
/// a · b.
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// a × b.
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// M v.
pub fn mv(m: &M3, v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
/// Mᵀ v.
pub fn mtv(m: &M3, v: V3) -> V3 {
    [
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    ]
}
/// A B.
pub fn mm(a: &M3, b: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    out
}
/// Aᵀ.
pub fn transpose(a: &M3) -> M3 {
    [
        [a[0][0], a[1][0], a[2][0]],
        [a[0][1], a[1][1], a[2][1]],
        [a[0][2], a[1][2], a[2][2]],
    ]
}
/// A + B.
pub fn madd(a: &M3, b: &M3) -> M3 {
    let mut out = *a;
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] += b[i][j];
        }
    }
    out
}

/// The URDF rotation of a fixed-axis roll–pitch–yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
pub fn rpy(r: f64, p: f64, y: f64) -> M3 {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// Rotation by `angle` about the unit vector `axis` (Rodrigues' formula).
pub fn axis_angle(axis: V3, angle: f64) -> M3 {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    let t = 1.0 - c;
    [
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
    ]
}

/// The symmetric inertia matrix from the URDF's six entries (ixx, ixy, ixz, iyy, iyz, izz).
pub fn inertia_matrix(i: [f64; 6]) -> M3 {
    [[i[0], i[1], i[2]], [i[1], i[3], i[4]], [i[2], i[4], i[5]]]
}

/// Parallel-axis term m (|d|² E − d dᵀ): the inertia of a point mass m at offset d.
fn point_inertia(m: f64, d: V3) -> M3 {
    let dd = dot(d, d);
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = m * (if i == j { dd } else { 0.0 } - d[i] * d[j]);
        }
    }
    out
}

/// A rigid body in some frame: mass, centre of mass, inertia about the centre of mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m.
    pub com: V3,
    /// Inertia about the centre of mass, kg·m², in the same frame's axes.
    pub inertia: M3,
}

impl Body {
    /// The same body expressed in a parent frame in which this frame has orientation `r`
    /// and origin `p`: c' = p + R c, I' = R I Rᵀ.
    pub fn transformed(&self, r: &M3, p: V3) -> Body {
        Body {
            mass: self.mass,
            com: add(p, mv(r, self.com)),
            inertia: mm(&mm(r, &self.inertia), &transpose(r)),
        }
    }
    /// Two bodies in the same frame, rigidly joined: masses add, the centre of mass is the
    /// weighted mean and the inertias move to it by the parallel-axis theorem.
    pub fn lumped(&self, other: &Body) -> Body {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return *self;
        }
        let com = scale(
            1.0 / mass,
            add(scale(self.mass, self.com), scale(other.mass, other.com)),
        );
        let a = madd(&self.inertia, &point_inertia(self.mass, sub(self.com, com)));
        let b = madd(
            &other.inertia,
            &point_inertia(other.mass, sub(other.com, com)),
        );
        Body {
            mass,
            com,
            inertia: madd(&a, &b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &M3, b: &M3, tol: f64) -> bool {
        (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() < tol))
    }

    #[test]
    fn rpy_matches_the_product_of_axis_rotations() {
        let (r, p, y) = (0.3, -1.1, 2.0);
        let want = mm(
            &axis_angle([0.0, 0.0, 1.0], y),
            &mm(
                &axis_angle([0.0, 1.0, 0.0], p),
                &axis_angle([1.0, 0.0, 0.0], r),
            ),
        );
        assert!(close(&rpy(r, p, y), &want, 1e-15));
        let rt = rpy(r, p, y);
        assert!(close(&mm(&rt, &transpose(&rt)), &I3, 1e-15));
    }

    #[test]
    fn lumping_two_point_masses_gives_the_dumbbell_inertia() {
        let zero = [[0.0; 3]; 3];
        let a = Body {
            mass: 1.0,
            com: [1.0, 0.0, 0.0],
            inertia: zero,
        };
        let b = Body {
            mass: 3.0,
            com: [-1.0, 0.0, 0.0],
            inertia: zero,
        };
        let c = a.lumped(&b);
        assert_eq!(c.mass, 4.0);
        assert!((c.com[0] + 0.5).abs() < 1e-15);
        // Two masses 2 m apart: I = m1 m2 / (m1 + m2) d² about y and z.
        assert!((c.inertia[1][1] - 3.0).abs() < 1e-14 && (c.inertia[2][2] - 3.0).abs() < 1e-14);
        assert!(c.inertia[0][0].abs() < 1e-15);
        // Moving the pair to a rotated frame keeps the principal moments.
        let t = c.transformed(
            &axis_angle([0.0, 0.0, 1.0], 0.5 * std::f64::consts::PI),
            [0.0; 3],
        );
        assert!((t.inertia[0][0] - 3.0).abs() < 1e-14 && t.inertia[1][1].abs() < 1e-14);
    }
}
