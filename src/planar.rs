//! Planar kinematics of a wheeled base: the exact unicycle arc and angle wrapping, shared by
//! the Erratic simulator (`system::erratic`) and the open-loop planner (`control::open_loop`),
//! which steers any base whose observations start (x, y, θ).

/// sin(a)/a, safe at a = 0.
fn sinc(a: f64) -> f64 {
    if a.abs() < 1e-4 {
        1.0 - a * a / 6.0
    } else {
        a.sin() / a
    }
}

/// The exact pose after driving at constant (v, ω) for `h` seconds from (x, y, θ): the
/// chord of the arc has length v h sinc(ω h / 2) and heading θ + ω h / 2.
pub fn unicycle_arc(pose: [f64; 3], v: f64, w: f64, h: f64) -> [f64; 3] {
    let half = 0.5 * w * h;
    let chord = v * h * sinc(half);
    let dir = pose[2] + half;
    [
        pose[0] + chord * dir.cos(),
        pose[1] + chord * dir.sin(),
        pose[2] + w * h,
    ]
}

/// Wraps an angle into [−π, π).
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    (a + PI).rem_euclid(TAU) - PI
}
