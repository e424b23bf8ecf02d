//! Identification end to end (issue 6): parameters identified from a `simulate` run of the
//! 3-RPR under a tracking force law, with and without measurement noise; the pendulum's
//! algebraic reconstruction against the noise level. Run with `--nocapture` for the tables.

use rpr3_core::ident::{
    ExcitationSettings, IdentificationSettings, ParameterLayout, ParameterOptions,
    ReconstructionSettings, Sample, design_excitation, estimate::samples_from_record, identify,
    reconstruct_pendulum,
};
use rpr3_core::{ForceError, Pose, Robot, SimulationSettings, Vec3, simulate};

mod common;
use common::excited_pendulum;

/// SplitMix64 and Box–Muller: seeded Gaussian noise.
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
    fn vec(&mut self, s: Vec3) -> Vec3 {
        Vec3::new(
            s[0] * self.normal(),
            s[1] * self.normal(),
            s[2] * self.normal(),
        )
    }
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn identification_from_a_simulated_run() {
    let robot = Robot::reference();
    let ex = design_excitation(
        &robot,
        &ExcitationSettings {
            iterations: 200,
            ..Default::default()
        },
    )
    .unwrap();
    println!(
        "exciting trajectory: condition number {:.2} ({} evaluations)",
        ex.condition_number, ex.evaluations
    );
    // Computed-torque tracking of the exciting trajectory, 10 s at 1 kHz.
    let law = |t: f64, x: &Pose, v: &Vec3| {
        let (xd, vd, ad) = ex.state(t);
        let a = ad + 20.0 * (vd - v) + 100.0 * (xd - x);
        robot
            .inverse_dynamics(x, v, &a, &Vec3::zeros())
            .map_err(|e| ForceError(e.to_string()))
    };
    let (x0, v0, _) = ex.state(0.0);
    let tr = simulate(
        &robot,
        &x0,
        &v0,
        law,
        &SimulationSettings {
            duration: 10.0,
            ..Default::default()
        },
    )
    .unwrap();
    let truth_pi = ParameterLayout::new(&robot, ParameterOptions::default())
        .values(&robot)
        .unwrap();
    let samples: Vec<Sample> = (0..tr.len())
        .map(|k| Sample {
            pose: tr.pose[k],
            velocity: tr.velocity[k],
            acceleration: tr.acceleration[k],
            force: tr.force[k],
        })
        .collect();
    let id = identify(&robot, &samples, &IdentificationSettings::default()).unwrap();
    let truth = id.base.apply(&truth_pi);
    let e0 = max_rel(&id.values, &truth);
    println!(
        "noise-free, recorded accelerations: max relative error {e0:.2e} (rank {}, {} samples)",
        id.base.rank, id.samples
    );
    assert!(e0 <= 1e-6 && id.consistent);

    // A validation run: another trajectory, the forces predicted by the identified model.
    let val = design_excitation(
        &robot,
        &ExcitationSettings {
            iterations: 100,
            harmonics: 3,
            period: 7.0,
            seed: 5,
            ..Default::default()
        },
    )
    .unwrap();
    let vstates = val.states(700, 7.0);
    let vforce: Vec<Vec3> = vstates
        .iter()
        .map(|(x, v, a)| robot.inverse_dynamics(x, v, a, &Vec3::zeros()).unwrap())
        .collect();
    let prediction = |id: &rpr3_core::ident::Identification| {
        let (mut e, mut n) = (0.0, 0.0);
        for ((x, v, a), f) in vstates.iter().zip(&vforce) {
            e += (id.predict(x, v, a).unwrap() - f).norm_squared();
            n += f.norm_squared();
        }
        (e / n).sqrt()
    };

    // Measured poses and forces with noise; velocities and accelerations by Savitzky–Golay.
    let rms = (samples.iter().map(|s| s.force.norm_squared()).sum::<f64>()
        / (3 * samples.len()) as f64)
        .sqrt();
    println!("force RMS {rms:.2}");
    println!(
        "| force noise | pose noise (x, y; φ) | SG window | max rel. error | validation force error (RMS) | OLS consistent |"
    );
    let mut rng = Noise(3);
    for (fnoise, pnoise, window, bound) in [
        (0.0, 0.0, 21usize, 1e-4),
        (0.01, 0.0, 21, 5e-2),
        (0.01, 1e-4, 201, 5e-2),
        (0.05, 1e-3, 401, 2e-1),
    ] {
        let poses: Vec<Pose> = tr
            .pose
            .iter()
            .map(|x| x + rng.vec(Vec3::new(pnoise, pnoise, pnoise / 10.0)))
            .collect();
        let forces: Vec<Vec3> = tr
            .force
            .iter()
            .map(|f| f + rng.vec(Vec3::repeat(fnoise * rms)))
            .collect();
        let s = samples_from_record(&tr.t, &poses, &forces, None, None, window, 5).unwrap();
        let id = identify(&robot, &s, &IdentificationSettings::default()).unwrap();
        let e = max_rel(&id.values, &truth);
        let pe = prediction(&id);
        println!(
            "| {:.0}% RMS | {pnoise:.0e}; {:.0e} | {window} | {e:.2e} | {pe:.2e} | {} |",
            100.0 * fnoise,
            pnoise / 10.0,
            id.ols_consistent
        );
        assert!(
            e < bound && pe < bound / 10.0,
            "noise {fnoise}/{pnoise}: {e} {pe}"
        );
        assert!(id.consistent);
    }
}

#[test]
fn pendulum_reconstruction_against_noise() {
    let (p, tr) = excited_pendulum();
    let taud: Vec<f64> =
        tr.t.iter()
            .map(|t| 1.04 * (1.3 * t).cos() - 1.45 * (2.9 * t).sin())
            .collect();
    let rel = |e: [f64; 2]| {
        (e[0] / p.pi1() - 1.0)
            .abs()
            .max((e[1] / p.pi2() - 1.0).abs())
    };
    println!(
        "| noise on y (rad) | SG window | valid samples | median of pointwise (rel. err.) | least squares (rel. err.) |"
    );
    // The window grows with the noise (bias against variance); bounds on the least squares.
    for (sigma, window, bound) in [
        (0.0, 21usize, 1e-7),
        (1e-6, 101, 1e-4),
        (1e-5, 201, 5e-4),
        (1e-4, 401, 5e-3),
        (1e-3, 801, 5e-2),
    ] {
        let mut rng = Noise(11);
        let y: Vec<f64> = tr.theta.iter().map(|v| v + sigma * rng.normal()).collect();
        let r = reconstruct_pendulum(
            &tr.t,
            &y,
            &tr.torque,
            Some(&taud),
            &ReconstructionSettings {
                window,
                ..Default::default()
            },
        )
        .unwrap();
        let ls = rel(r.least_squares.unwrap());
        let med = r.median.map(rel).unwrap_or(f64::INFINITY);
        println!(
            "| {sigma:.0e} | {window} | {} / {} | {med:.2e} | {ls:.2e} |",
            r.index.len(),
            tr.t.len()
        );
        assert!(ls < bound, "σ {sigma}: {ls}");
    }
}
