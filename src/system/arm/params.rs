//! The Baxter left arm's kinematic and inertial parameters, transcribed by hand from
//! Rethink Robotics' published model `baxter.urdf` (package baxter_description of
//! baxter_common, © 2013–2015 Rethink Robotics, BSD 3-clause licence; the model and its
//! licence text are in tests/fixtures/baxter/). The numbers are copied as written
//! in the URDF (lengths in m, angles in rad, masses in kg, inertias in kg·m², torques in
//! N·m, damping in N·m·s/rad); the crate never reads the URDF at run time.
//!
//! What was kept, and why:
//! - The chain runs from the `torso` frame (fixed to `base` by the identity joint
//!   `torso_t0`, so gravity is −z there) through the fixed joint `left_torso_arm_mount`
//!   ([`MOUNT`]) and the seven revolute joints ([`LEFT_ARM`]). The mount transform is
//!   folded into the origin of `left_s0` when the model is built; the mount link itself
//!   (a 1e-4 kg placeholder) moves with the torso and carries no arm load.
//! - `left_hand` (0.19125 kg, fixed to `left_wrist` by the joint `left_hand`, [`HAND`]) is
//!   lumped into the wrist link.
//! - Nine further fixed links of the arm's subtree are Gazebo placeholders of 1e-4 kg and
//!   1e-8 kg·m² each (`left_upper_elbow_visual`, `left_upper_forearm_visual`,
//!   `left_arm_itb`, `left_hand_camera`, `left_hand_camera_axis`, `left_hand_range`,
//!   `left_hand_accelerometer`, `left_gripper_base`, `left_gripper`): dropped, 9e-4 kg in
//!   all (0.005 % of the arm's 19.711 kg).
//! - Every link's inertial frame has rpy = 0 in the URDF, so the inertias below are in the
//!   link frame's axes, about the centre of mass.
//! - The links' `<gravity>0</gravity>` tags are how the Gazebo model emulates Baxter's
//!   built-in gravity compensation; the simulator ignores them (compensation suppressed).
//! - Joint `friction` is 0.0 for every joint in the URDF and is not modelled.

/// A fixed (welded) joint: the child frame's origin and orientation in the parent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedJoint {
    /// URDF joint name.
    pub name: &'static str,
    /// Origin of the child frame in the parent frame, m.
    pub xyz: [f64; 3],
    /// Orientation of the child frame (URDF roll, pitch, yaw about fixed x, y, z), rad.
    pub rpy: [f64; 3],
}

/// A link's inertial block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// URDF link name.
    pub name: &'static str,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: [f64; 3],
    /// Inertia about the centre of mass, (ixx, ixy, ixz, iyy, iyz, izz), kg·m².
    pub inertia: [f64; 6],
}

/// One revolute joint and the link it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// URDF joint name.
    pub joint: &'static str,
    /// Joint origin in the parent link's frame, m.
    pub xyz: [f64; 3],
    /// Joint frame orientation in the parent link's frame (URDF rpy), rad.
    pub rpy: [f64; 3],
    /// Rotation axis in the joint (child) frame, unit.
    pub axis: [f64; 3],
    /// Lower position limit, rad.
    pub lower: f64,
    /// Upper position limit, rad.
    pub upper: f64,
    /// Velocity limit, rad/s.
    pub velocity: f64,
    /// Effort (torque) limit, N·m.
    pub effort: f64,
    /// Viscous damping, N·m·s/rad.
    pub damping: f64,
    /// The child link's inertial block.
    pub link: Inertial,
}

/// `left_torso_arm_mount`: `torso` → `left_arm_mount`.
// The yaw is the URDF's rounded 0.7854, not π/4: transcribed as written.
#[allow(clippy::approx_constant)]
pub const MOUNT: FixedJoint = FixedJoint {
    name: "left_torso_arm_mount",
    xyz: [0.024645, 0.219645, 0.118588],
    rpy: [0.0, 0.0, 0.7854],
};

/// `left_hand`: `left_wrist` → `left_hand`, and the hand's inertial block.
pub const HAND: (FixedJoint, Inertial) = (
    FixedJoint {
        name: "left_hand",
        xyz: [0.0, 0.0, 0.11355],
        rpy: [0.0, 0.0, 0.0],
    },
    Inertial {
        name: "left_hand",
        mass: 0.19125,
        com: [0.01093, 0.00042, -0.01532],
        inertia: [
            0.00017588,
            0.00000147073,
            0.0000243633,
            0.00021166377,
            0.00000172689,
            0.00023745397,
        ],
    },
);

const Z: [f64; 3] = [0.0, 0.0, 1.0];
// The URDF writes π/2 to 11 decimals; keep its value, not FRAC_PI_2 (differs by 5e-12).
#[allow(clippy::approx_constant)]
const HALF_PI: f64 = 1.57079632679;

/// The seven revolute joints, base to tip: left_s0, left_s1, left_e0, left_e1, left_w0,
/// left_w1, left_w2.
pub const LEFT_ARM: [Segment; 7] = [
    Segment {
        joint: "left_s0",
        xyz: [0.055695, 0.0, 0.011038],
        rpy: [0.0, 0.0, 0.0],
        axis: Z,
        lower: -1.70167993878,
        upper: 1.70167993878,
        velocity: 1.5,
        effort: 50.0,
        damping: 0.7,
        link: Inertial {
            name: "left_upper_shoulder",
            mass: 5.70044,
            com: [0.01783, 0.00086, 0.19127],
            inertia: [
                0.04709102262,
                0.00012787556,
                0.00614870039,
                0.03766976455,
                0.00078086899,
                0.03595988478,
            ],
        },
    },
    Segment {
        joint: "left_s1",
        xyz: [0.069, 0.0, 0.27035],
        rpy: [-HALF_PI, 0.0, 0.0],
        axis: Z,
        lower: -2.147,
        upper: 1.047,
        velocity: 1.5,
        effort: 100.0,
        damping: 0.7,
        link: Inertial {
            name: "left_lower_shoulder",
            mass: 3.22698,
            com: [0.06845, 0.00269, -0.00529],
            inertia: [
                0.01175209419,
                -0.00030096398,
                0.00207675762,
                0.0278859752,
                -0.00018821993,
                0.02078749298,
            ],
        },
    },
    Segment {
        joint: "left_e0",
        xyz: [0.102, 0.0, 0.0],
        rpy: [HALF_PI, 0.0, HALF_PI],
        axis: Z,
        lower: -3.05417993878,
        upper: 3.05417993878,
        velocity: 1.5,
        effort: 50.0,
        damping: 0.7,
        link: Inertial {
            name: "left_upper_elbow",
            mass: 4.31272,
            com: [-0.00276, 0.00132, 0.18086],
            inertia: [
                0.02661733557,
                0.00029270634,
                0.00392189887,
                0.02844355207,
                0.0010838933,
                0.01248008322,
            ],
        },
    },
    Segment {
        joint: "left_e1",
        xyz: [0.069, 0.0, 0.26242],
        rpy: [-HALF_PI, -HALF_PI, 0.0],
        axis: Z,
        lower: -0.05,
        upper: 2.618,
        velocity: 1.5,
        effort: 50.0,
        damping: 0.7,
        link: Inertial {
            name: "left_lower_elbow",
            mass: 2.07206,
            com: [0.02611, 0.00159, -0.01117],
            inertia: [
                0.00711582686,
                0.00036036173,
                0.0007459496,
                0.01318227876,
                -0.00019663418,
                0.00926852064,
            ],
        },
    },
    Segment {
        joint: "left_w0",
        xyz: [0.10359, 0.0, 0.0],
        rpy: [HALF_PI, 0.0, HALF_PI],
        axis: Z,
        lower: -3.059,
        upper: 3.059,
        velocity: 4.0,
        effort: 15.0,
        damping: 0.7,
        link: Inertial {
            name: "left_upper_forearm",
            mass: 2.24665,
            com: [-0.00168, 0.0046, 0.13952],
            inertia: [
                0.01667742825,
                0.00018403705,
                0.00018657629,
                0.01675457264,
                -0.00064732352,
                0.0037463115,
            ],
        },
    },
    Segment {
        joint: "left_w1",
        xyz: [0.01, 0.0, 0.2707],
        rpy: [-HALF_PI, -HALF_PI, 0.0],
        axis: Z,
        lower: -HALF_PI,
        upper: 2.094,
        velocity: 4.0,
        effort: 15.0,
        damping: 0.7,
        link: Inertial {
            name: "left_lower_forearm",
            mass: 1.60979,
            com: [0.06041, 0.00697, 0.006],
            inertia: [
                0.00387607152,
                -0.00044384784,
                -0.00021115038,
                0.00700537914,
                0.00015348067,
                0.0055275524,
            ],
        },
    },
    Segment {
        joint: "left_w2",
        xyz: [0.115975, 0.0, 0.0],
        rpy: [HALF_PI, 0.0, HALF_PI],
        axis: Z,
        lower: -3.059,
        upper: 3.059,
        velocity: 4.0,
        effort: 15.0,
        damping: 0.7,
        link: Inertial {
            name: "left_wrist",
            mass: 0.35093,
            com: [0.00198, 0.00125, 0.01855],
            inertia: [
                0.00025289155,
                0.00000575311,
                -0.00000159345,
                0.0002688601,
                -0.00000519818,
                0.0003074118,
            ],
        },
    },
];
