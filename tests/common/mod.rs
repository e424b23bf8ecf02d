//! What several test files (and benchmarks, through `#[path]`) share: a deterministic
//! generator, the wrapped pose distance written independently of the library, the published
//! six-mode design, and the identification tests' excited pendulum. Each test crate uses a
//! part of it.
#![allow(dead_code)]

use rpr3_core::ident::{Pendulum, PendulumSettings, PendulumTrajectory, simulate_pendulum};
use rpr3_core::{Pose, Robot, RobotDescription, Stroke, Vec2};
use std::f64::consts::{PI, TAU};

/// A small deterministic generator (no dependency).
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// An angle wrapped to `(−π, π]`, written here rather than taken from the library.
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// Distance between two poses, in length units (`φ` difference wrapped, weighted by `ℓ`).
pub fn pose_distance(robot: &Robot, a: &Pose, b: &Pose) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1]) + wrap(a[2] - b[2]).abs() * robot.platform_radius()
}

/// The reference design with other anchors.
pub fn design(base: [(f64, f64); 3], platform: [(f64, f64); 3]) -> Robot {
    let mut d = RobotDescription::reference();
    d.base = base.map(|(x, y)| Vec2::new(x, y));
    d.platform = platform.map(|(x, y)| Vec2::new(x, y));
    Robot::new(d).unwrap()
}

/// The triangle with sides `|B1B2| = d1`, `|B2B3| = d2`, `|B3B1| = d3`, `B1` at the origin,
/// `B2` on the x axis, `B3` above it.
pub fn triangle(d1: f64, d2: f64, d3: f64) -> [(f64, f64); 3] {
    let x = (d1 * d1 + d3 * d3 - d2 * d2) / (2.0 * d1);
    [(0.0, 0.0), (d1, 0.0), (x, (d3 * d3 - x * x).sqrt())]
}

/// The 3-RPR of Innocenti & Parenti-Castelli (J. Mech. Design 120(1), 1998), studied again by
/// Zein, Wenger & Chablat (Robotica 25(6), 2007; Mech. Mach. Theory 43(4), 2008): base
/// A1 = (0, 0), A2 = (15.91, 0), A3 = (0, 10); platform sides d1 = 17.04 (B1B2), d2 = 16.54
/// (B2B3), d3 = 20.84 (B3B1). These are the numbers as the later literature cites them and
/// public code reproduces them; they are not checked here against the 1998 paper's text, and
/// the side-to-vertex assignment is ours. The published case that is checked against its
/// source's printed values is Sauer's (`tests/modes_workspace.rs`, `sauer_design`).
/// Strokes 2…35 cover the region those papers draw.
pub fn ipc_design() -> Robot {
    let mut d = RobotDescription::reference();
    d.base = [
        Vec2::new(0.0, 0.0),
        Vec2::new(15.91, 0.0),
        Vec2::new(0.0, 10.0),
    ];
    d.platform = triangle(17.04, 16.54, 20.84).map(|(x, y)| Vec2::new(x, y));
    d.strokes = [Stroke {
        min: 2.0,
        max: 35.0,
    }; 3];
    Robot::new(d).unwrap()
}

/// The pendulum of the reconstruction tests (`π1 = 0.35`, `π2 = 4.905`) driven from the
/// bottom by `τ = 0.8 sin 1.3t + 0.5 cos 2.9t` (default settings), and that trajectory.
pub fn excited_pendulum() -> (Pendulum, PendulumTrajectory) {
    let p = Pendulum::new(0.35, 4.905).unwrap();
    let law = |t: f64, _: f64, _: f64| Ok(0.8 * (1.3 * t).sin() + 0.5 * (2.9 * t).cos());
    let tr = simulate_pendulum(
        &p,
        -std::f64::consts::FRAC_PI_2,
        0.0,
        law,
        &PendulumSettings::default(),
    )
    .unwrap();
    (p, tr)
}
