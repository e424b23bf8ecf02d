//! Robot files and run files: exact round trips, errors that name the key and the line,
//! and the report's scenarios shipped as run files giving the built-in scenarios' numbers.

use proptest::prelude::*;
use rpr3_core::domain::{MAX_MAGNITUDE, MIN_POSITIVE};
use rpr3_core::files::run::{RunFile, RunLaw, RunReference};
use rpr3_core::reference::Reference;
use rpr3_core::scenario::{ScenarioOptions, ScenarioResult, run_scenario};
use rpr3_core::{FileError, Pose, Robot, RobotDescription, Vec2, Vec3};
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn err(text: &str) -> FileError {
    Robot::from_toml(text).expect_err("the file must be rejected")
}

/// The key and the line of an error.
fn at(e: &FileError) -> (Option<&str>, Option<usize>) {
    (e.key(), e.line())
}

/// The line of the first occurrence of `needle` in `text` (1-based).
fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).expect("needle in text")]
        .matches('\n')
        .count()
        + 1
}

#[test]
fn shipped_reference_file_is_the_reference_design() {
    let r = Robot::from_file(examples().join("robots/reference.toml")).unwrap();
    assert_eq!(r, Robot::reference());
}

#[test]
fn shipped_designs_round_trip_exactly() {
    for name in ["reference", "asymmetric", "vertical"] {
        let r = Robot::from_file(examples().join(format!("robots/{name}.toml"))).unwrap();
        let back = Robot::from_toml(&r.to_toml()).unwrap();
        assert_eq!(back, r, "{name}");
        // Written twice, the same text.
        assert_eq!(back.to_toml(), r.to_toml());
    }
    let a = Robot::from_file(examples().join("robots/asymmetric.toml")).unwrap();
    assert_ne!(a.legs()[0], a.legs()[1]);
    assert!(a.within_strokes(&a.leg_lengths(&a.home_pose())));
    let v = Robot::from_file(examples().join("robots/vertical.toml")).unwrap();
    assert_eq!(*v.gravity(), Vec2::new(0.0, -981.0));
    assert!(v.damping().platform_joint.iter().all(|c| *c > 0.0));
}

#[test]
fn save_and_from_file() {
    let dir = std::env::temp_dir().join(format!("rpr3-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("a.toml");
    let r = Robot::from_file(examples().join("robots/asymmetric.toml")).unwrap();
    r.save(&path).unwrap();
    assert_eq!(Robot::from_file(&path).unwrap(), r);
    let missing = Robot::from_file(dir.join("nope.toml")).unwrap_err();
    assert!(matches!(missing, FileError::Io { .. }), "{missing}");
    std::fs::write(&path, "rpr3_robot = 1\n[[leg]]\nbase = [0.0, 0.0\n").unwrap();
    let e = Robot::from_file(&path).unwrap_err();
    assert!(matches!(e, FileError::Syntax { line: 3, .. }), "{e}");
    assert!(
        e.to_string().starts_with(&path.display().to_string()),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The float after / before a positive `x` (`f64::next_up`/`next_down` need Rust 1.86).
fn up(x: f64) -> f64 {
    f64::from_bits(x.to_bits() + 1)
}
fn down(x: f64) -> f64 {
    f64::from_bits(x.to_bits() - 1)
}

/// A number of the accepted domain (`domain.rs`: finite, |x| <= `MAX_MAGNITUDE` = 1e15), its
/// edges and awkward values inside it: ±1e15 and the largest floats below, subnormals,
/// ±0, 0.1 + 0.2, 1/3.
fn awkward() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e3..1e3f64,
        2 => -MAX_MAGNITUDE..MAX_MAGNITUDE,
        1 => 1e-300..1e-290f64,
        3 => proptest::sample::select(vec![
            MAX_MAGNITUDE,
            -MAX_MAGNITUDE,
            down(MAX_MAGNITUDE),
            MIN_POSITIVE,
            -MIN_POSITIVE,
            0.0,
            -0.0,
            0.1 + 0.2,
            1.0 / 3.0,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
        ]),
    ]
}

/// A positive parameter of the accepted domain: `MIN_POSITIVE` (1e-15) ..= `MAX_MAGNITUDE`
/// (1e15), log-uniform, and both edges.
fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => (-15.0..15.0f64).prop_map(|e| 10f64.powf(e).clamp(MIN_POSITIVE, MAX_MAGNITUDE)),
        1 => proptest::sample::select(vec![
            MIN_POSITIVE,
            MAX_MAGNITUDE,
            up(MIN_POSITIVE),
            down(MAX_MAGNITUDE),
            0.1 + 0.2,
        ]),
    ]
}

/// A parameter that may be zero (a cylinder mass, a damping, a stroke's minimum).
fn non_negative() -> impl Strategy<Value = f64> {
    prop_oneof![3 => positive(), 1 => proptest::sample::select(vec![0.0, 5e-324, f64::MIN_POSITIVE])]
}

/// Every number of a description, by the name `Robot::new` gives it, with the check it gets.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// Finite and within ±1e15 (anchors, gravity).
    Any,
    /// In `1e-15 ..= 1e15` (lengths, the piston's and the platform's mass, the inertia).
    Positive,
    /// In `0 ..= 1e15` (the cylinder's mass, the dampings, the strokes).
    NonNegative,
}

fn fields(d: &mut RobotDescription) -> Vec<(String, Kind, &mut f64)> {
    let mut out: Vec<(String, Kind, &mut f64)> = Vec::new();
    for (name, anchors) in [("base", &mut d.base), ("platform", &mut d.platform)] {
        for (i, a) in anchors.iter_mut().enumerate() {
            let [x, y] = &mut a.data.0[0];
            out.push((format!("{name}[{i}].x"), Kind::Any, x));
            out.push((format!("{name}[{i}].y"), Kind::Any, y));
        }
    }
    for (i, l) in d.legs.iter_mut().enumerate() {
        out.push((
            format!("legs[{i}].cylinder_length"),
            Kind::Positive,
            &mut l.cylinder_length,
        ));
        out.push((
            format!("legs[{i}].cylinder_mass"),
            Kind::NonNegative,
            &mut l.cylinder_mass,
        ));
        out.push((
            format!("legs[{i}].piston_length"),
            Kind::Positive,
            &mut l.piston_length,
        ));
        out.push((
            format!("legs[{i}].piston_mass"),
            Kind::Positive,
            &mut l.piston_mass,
        ));
    }
    out.push((
        "platform_inertia.mass".into(),
        Kind::Positive,
        &mut d.platform_inertia.mass,
    ));
    out.push((
        "platform_inertia.inertia".into(),
        Kind::Positive,
        &mut d.platform_inertia.inertia,
    ));
    for (i, s) in d.strokes.iter_mut().enumerate() {
        out.push((format!("strokes[{i}].min"), Kind::NonNegative, &mut s.min));
        out.push((format!("strokes[{i}].max"), Kind::NonNegative, &mut s.max));
    }
    let [gx, gy] = &mut d.gravity.data.0[0];
    out.push(("gravity[0]".into(), Kind::Any, gx));
    out.push(("gravity[1]".into(), Kind::Any, gy));
    let dm = &mut d.damping;
    for (name, c) in [
        ("actuated", &mut dm.actuated),
        ("base_joint", &mut dm.base_joint),
        ("platform_joint", &mut dm.platform_joint),
    ] {
        for (i, v) in c.iter_mut().enumerate() {
            out.push((format!("damping.{name}[{i}]"), Kind::NonNegative, v));
        }
    }
    out
}

/// The bits of every number of a description, in `fields` order.
fn bits(d: &RobotDescription) -> Vec<u64> {
    let mut d = d.clone();
    fields(&mut d)
        .into_iter()
        .map(|(_, _, v)| v.to_bits())
        .collect()
}

/// A description drawn from the accepted domain, every number on its own (per leg), the edges
/// included; only the ones `Robot::new` accepts (distinct anchors, `min < max` strokes) are
/// kept, so that every case round-trips something.
fn description() -> impl Strategy<Value = RobotDescription> {
    (
        prop::collection::vec(awkward(), 14),
        prop::collection::vec(positive(), 11),
        prop::collection::vec(non_negative(), 18),
    )
        .prop_map(|(any, pos, nonneg)| {
            let mut d = RobotDescription::reference();
            let (mut a, mut p, mut n) = (any.into_iter(), pos.into_iter(), nonneg.into_iter());
            let mut strokes = Vec::new();
            for (name, kind, v) in fields(&mut d) {
                *v = match kind {
                    Kind::Any => a.next(),
                    Kind::Positive => p.next(),
                    Kind::NonNegative if name.starts_with("strokes") => {
                        strokes.push(v);
                        continue;
                    }
                    Kind::NonNegative => n.next(),
                }
                .expect("enough draws");
            }
            // Strokes: 0 <= min < max, both in the domain.
            for pair in strokes.chunks_mut(2) {
                let (x, y) = (n.next().unwrap(), n.next().unwrap());
                *pair[0] = x.min(y);
                *pair[1] = if x == y { MAX_MAGNITUDE } else { x.max(y) };
            }
            d
        })
        .prop_filter("Robot::new refuses it (coincident anchors)", |d| {
            Robot::new(d.clone()).is_ok()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    /// Any description of the accepted domain, its edges and awkward numbers included
    /// (±1e15, 1e-15, subnormals, ±0, 0.1 + 0.2), comes back bit for bit: every case is a
    /// robot (`description` draws only accepted ones), every number compared by its bits.
    #[test]
    fn round_trip_is_exact(d in description()) {
        let r = Robot::new(d).expect("description() draws accepted descriptions");
        let text = r.to_toml();
        let back = Robot::from_toml(&text).unwrap();
        prop_assert_eq!(back.description(), r.description());
        prop_assert_eq!(bits(back.description()), bits(r.description()));
        prop_assert_eq!(back.to_toml(), text);
    }

    /// Garbage never panics: a typed error or a robot.
    #[test]
    fn garbage_never_panics(cut in 0usize..2000, junk in "[\\[\\]=\"a-z0-9.,\\n -]{0,40}") {
        let text = Robot::reference().to_toml();
        let cut = cut.min(text.len());
        let mut t = text[..cut].to_string();
        t.push_str(&junk);
        let _ = Robot::from_toml(&t);
        let _ = RunFile::from_toml(&t, None, "x");
    }
}

/// Values outside the accepted domain are refused by `Robot::new`, each error naming its
/// field: NaN, ±inf, just beyond ±1e15; a positive parameter
/// at 0, just below 1e-15 or negative; a non-negative one just below 0.
#[test]
fn values_outside_the_domain_are_refused() {
    let outside = |kind: Kind| -> Vec<f64> {
        let mut v = vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            up(MAX_MAGNITUDE),
            1e300,
        ];
        v.push(-up(MAX_MAGNITUDE));
        match kind {
            Kind::Any => {}
            Kind::Positive => v.extend([0.0, -0.0, down(MIN_POSITIVE), 5e-324, -1.0]),
            Kind::NonNegative => v.extend([-5e-324, -MIN_POSITIVE, -1.0]),
        }
        v
    };
    let n = fields(&mut RobotDescription::reference()).len();
    assert_eq!(n, 12 + 12 + 2 + 6 + 2 + 9);
    let mut refused = 0;
    for k in 0..n {
        let kind = fields(&mut RobotDescription::reference())[k].1;
        for bad in outside(kind) {
            let mut d = RobotDescription::reference();
            let name = {
                let mut f = fields(&mut d);
                *f[k].2 = bad;
                f[k].0.clone()
            };
            let e = Robot::new(d.clone()).expect_err(&format!("{name} = {bad} accepted"));
            // The message names the field (its last component: legs count from 1 in messages).
            let stem = name
                .rsplit(['.', '['])
                .next()
                .unwrap()
                .trim_end_matches(']');
            let stem = if stem.chars().all(|c| c.is_ascii_digit()) {
                name.split('[').next().unwrap()
            } else {
                stem
            };
            assert!(e.to_string().contains(stem), "{name} = {bad}: {e}");
            refused += 1;
        }
    }
    assert!(refused > 200, "{refused}");
}

#[test]
fn serde_derives_round_trip_too() {
    // The description types also (de)serialise with serde (any format); TOML here.
    let d = Robot::from_file(examples().join("robots/vertical.toml"))
        .unwrap()
        .description()
        .clone();
    let text = toml::to_string(&d).unwrap();
    let back: RobotDescription = toml::from_str(&text).unwrap();
    assert_eq!(back, d);
}

#[test]
fn errors_name_the_key_and_the_line() {
    let good = Robot::reference().to_toml();
    // A negative mass: the key of the second leg and its line.
    let text = {
        let second = good.match_indices("piston_mass = 1.0").nth(1).unwrap().0;
        format!(
            "{}piston_mass = -2.5{}",
            &good[..second],
            &good[second + 17..]
        )
    };
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[1].piston_mass"),
            Some(line_of(&text, "piston_mass = -2.5"))
        )
    );
    assert!(e.to_string().contains("must be > 0, got -2.5"), "{e}");
    // A misspelt key.
    let text = good.replacen("cylinder_mass", "cylindre_mass", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[0].cylindre_mass"),
            Some(line_of(&text, "cylindre_mass"))
        )
    );
    assert!(e.to_string().contains("unknown key"), "{e}");
    // The wrong type.
    let text = good.replacen("inertia = 25.0", "inertia = \"heavy\"", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("platform.inertia"),
            Some(line_of(&text, "inertia = \"heavy\""))
        )
    );
    assert!(
        e.to_string().contains("must be a number, got a string"),
        "{e}"
    );
    // An anchor with three numbers.
    let text = good.replacen("base = [0.0, 0.0]", "base = [0.0, 0.0, 1.0]", 1);
    assert_eq!(
        at(&err(&text)),
        (
            Some("leg[0].base"),
            Some(line_of(&text, "base = [0.0, 0.0, 1.0]"))
        )
    );
    // A stroke the wrong way round.
    let text = good.replacen("stroke = [30.0, 90.0]", "stroke = [90.0, 30.0]", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[0].stroke"),
            Some(line_of(&text, "stroke = [90.0, 30.0]"))
        )
    );
    // Coincident platform anchors: named at the second one.
    let p0 = Robot::reference().platform()[0];
    let p2 = Robot::reference().platform()[2];
    let from = format!("platform = [{:?}, {:?}]", p2.x, p2.y);
    let text = good.replacen(&from, &format!("platform = [{:?}, {:?}]", p0.x, p0.y), 1);
    let e = err(&text);
    assert_eq!(e.key(), Some("leg[2].platform"), "{e}");
    assert!(
        e.to_string().contains("coincides with leg[0].platform"),
        "{e}"
    );
    // A missing anchor: at its leg's table.
    let text = good.replacen("base = [100.0, 0.0]", "", 1);
    let e = err(&text);
    assert_eq!(e.key(), Some("leg[1]"), "{e}");
    assert!(e.to_string().contains("missing key `leg[1].base`"), "{e}");
    // A fourth leg.
    let fourth = &good[good.rfind("[[leg]]").unwrap()..];
    let text = format!("{good}\n{fourth}");
    let e = err(&text);
    assert_eq!(e.key(), Some("leg"), "{e}");
    assert!(e.to_string().contains("exactly 3 legs: found 4"), "{e}");
    // Not finite, a huge integer, no version, a wrong version, not TOML.
    let e = err(&good.replacen("gravity = [0.0, 0.0]", "gravity = [nan, 0.0]", 1));
    assert_eq!(at(&e), (Some("gravity[0]"), Some(5)));
    assert!(
        err(&good.replacen("mass = 3.0", "mass = 1e400", 1))
            .to_string()
            .contains("must be finite")
    );
    let e = err(&good.replacen(
        "cylinder_length = 60.0",
        "cylinder_length = 99999999999999999999",
        1,
    ));
    assert_eq!(e.key(), Some("leg[0].cylinder_length"), "{e}");
    assert_eq!(err(&good.replacen("rpr3_robot = 1", "", 1)).key(), Some(""));
    assert_eq!(
        at(&err(&good.replacen("rpr3_robot = 1", "rpr3_robot = 7", 1))),
        (Some("rpr3_robot"), Some(4))
    );
    assert!(matches!(err("[[leg]\n"), FileError::Syntax { line: 1, .. }));
    assert!(matches!(err(""), FileError::Invalid { .. }));
}

/// The first index where two series differ (`None`: equal, lengths included).
fn first_difference<T: PartialEq>(a: &[T], b: &[T]) -> Option<usize> {
    (0..a.len().max(b.len())).find(|&k| a.get(k) != b.get(k))
}

/// Bit-for-bit the same run.
fn same(a: &ScenarioResult, b: &ScenarioResult) {
    assert_eq!(first_difference(&a.t, &b.t), None, "{}: times", b.name);
    assert_eq!(
        first_difference(&a.reference, &b.reference),
        None,
        "{}: reference",
        b.name
    );
    assert_eq!(first_difference(&a.pose, &b.pose), None, "{}: pose", b.name);
    assert_eq!(
        first_difference(&a.force, &b.force),
        None,
        "{}: force",
        b.name
    );
    assert_eq!(
        first_difference(&a.limits, &b.limits),
        None,
        "{}: limits",
        b.name
    );
    assert_eq!(a.outcome, b.outcome, "{}: outcome", b.name);
    assert_eq!(a.summary, b.summary, "{}: summary", b.name);
}

#[test]
fn shipped_scenario_runs_give_the_built_in_results() {
    let robot = Robot::reference();
    for name in rpr3_core::scenario::SCENARIOS {
        let path = examples().join(format!("runs/{name}.toml"));
        let run = RunFile::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(run.name, name);
        assert_eq!(run.robot, robot);
        let from_file = run.run().unwrap();
        let built_in = run_scenario(name, &robot, &ScenarioOptions::default()).unwrap();
        same(&from_file, &built_in);
    }
}

#[test]
fn a_run_file_on_another_robot_follows_its_home_pose() {
    let a = Robot::from_file(examples().join("robots/asymmetric.toml")).unwrap();
    let path = examples().join("runs/clik-test2.toml");
    let run = RunFile::from_file_on(&path, Some(a.clone())).unwrap();
    assert_eq!(run.robot_source, "override");
    let r = run.run().unwrap();
    let built_in = run_scenario("clik-test2", &a, &ScenarioOptions::default()).unwrap();
    same(&r, &built_in);
}

const HEAD: &str = "rpr3_run = 1\nduration = 4.0\n";

#[test]
fn waypoints_quintic_and_spline() {
    let text = format!(
        "{HEAD}method = \"rk4\"\n[reference]\nkind = \"waypoints\"\ntiming = \"quintic\"\nrelative_to = \"home\"\n\
         t = [0.0, 1.5, 4.0]\nposes = [[0.0, 0.0, 0.0], [6.0, -3.0, 0.2], [-4.0, 5.0, -0.3]]\n\
         [law]\nkind = \"clik-inverse\"\ngain = [5.0, 5.0, 5.0]\n"
    );
    let run = RunFile::from_toml(&text, None, "w").unwrap();
    let home = Robot::reference().home_pose();
    let RunReference::Quintic(q) = &run.reference else {
        panic!("quintic")
    };
    // Rest at every waypoint, through it at its time; smooth in between (finite differences).
    for (t, p) in [
        (0.0, Pose::zeros()),
        (1.5, Pose::new(6.0, -3.0, 0.2)),
        (4.0, Pose::new(-4.0, 5.0, -0.3)),
    ] {
        let s = q.sample(t);
        assert!(
            (s.pose - (home + p)).norm() < 1e-12 && s.velocity.norm() < 1e-12,
            "{t}"
        );
    }
    for t in [0.7, 1.5 + 1e-3, 3.1] {
        let h = 1e-5;
        let (a, b, s) = (q.sample(t - h), q.sample(t + h), q.sample(t));
        assert!(((b.pose - a.pose) / (2.0 * h) - s.velocity).norm() < 1e-6);
        assert!(((b.velocity - a.velocity) / (2.0 * h) - s.acceleration).norm() < 1e-4);
    }
    let r = run.run().unwrap();
    assert_eq!(r.outcome, "completed");
    assert!(r.summary.peak_error < 1e-6, "{}", r.summary.peak_error);
    let spline = RunFile::from_toml(&text.replace("\"quintic\"", "\"spline\""), None, "w").unwrap();
    let RunReference::Spline(s) = &spline.reference else {
        panic!("spline")
    };
    assert!((s.sample(1.5).pose - (home + Pose::new(6.0, -3.0, 0.2))).norm() < 1e-12);
    assert!(s.sample(1.5).velocity.norm() > 1.0); // it passes through, without stopping
    // Times that do not increase: named at the element.
    let bad = text.replace("t = [0.0, 1.5, 4.0]", "t = [0.0, 1.5, 1.5]");
    let e = RunFile::from_toml(&bad, None, "w").unwrap_err();
    assert_eq!(at(&e), (Some("reference.t[2]"), Some(8)), "{e}");
    let bad = text.replace("[-4.0, 5.0, -0.3]]", "]");
    let e = RunFile::from_toml(&bad, None, "w").unwrap_err();
    assert_eq!(e.key(), Some("reference.poses"), "{e}");
}

#[test]
fn controllers_limits_and_models() {
    let reference =
        "[reference]\nkind = \"constant\"\nrelative_to = \"home\"\npose = [8.0, -4.0, 0.2]\n";
    // PD plus gravity compensation on the vertical design, Dormand–Prince.
    let text = format!(
        "{HEAD}robot = \"{}\"\nmethod = \"dormand-prince\"\n{reference}[law]\nkind = \"pd-gravity\"\nkp = 400.0\nkv = 80.0\n",
        examples().join("robots/vertical.toml").display()
    );
    let run = RunFile::from_toml(&text, None, "pd").unwrap();
    let r = run.run().unwrap();
    assert_eq!(r.outcome, "completed");
    assert!(
        r.summary.final_error < 0.05 * r.summary.peak_error,
        "{:?}",
        r.summary
    );
    // Force limits as a table, on the operational controller.
    let text = format!(
        "{HEAD}{reference}[law]\nkind = \"operational-computed-torque\"\nforce_limit = {{ min = [-5.0, -5.0, -5.0], max = [5.0, 5.0, 5.0] }}\n"
    );
    let r = RunFile::from_toml(&text, None, "lim")
        .unwrap()
        .run()
        .unwrap();
    assert!(r.summary.peak_force <= 5.0 + 1e-6 && r.summary.limits_active_fraction > 0.0);
    let bad = text.replace("max = [5.0, 5.0, 5.0]", "max = [5.0, -6.0, 5.0]");
    assert_eq!(
        RunFile::from_toml(&bad, None, "x").unwrap_err().key(),
        Some("law.force_limit.max")
    );
    // Limits on a controller that cannot enforce them: refused, named.
    let bad = text.replace("operational-computed-torque", "joint-computed-torque");
    let e = RunFile::from_toml(&bad, None, "x").unwrap_err();
    assert_eq!(at(&e), (Some("law.force_limit"), Some(9)), "{e}");
    // A mismatched model (inline).
    let text = format!(
        "{HEAD}{reference}[law]\nkind = \"joint-computed-torque\"\n[law.model]\nplatform = {{ mass = 4.5 }}\n{}",
        Robot::reference()
            .to_toml()
            .split_once("[[leg]]")
            .map(|(_, l)| format!(
                "[[law.model.leg]]{}",
                l.replace("[[leg]]", "[[law.model.leg]]")
            ))
            .unwrap()
    );
    let run = RunFile::from_toml(&text, None, "mm").unwrap();
    let RunLaw::Controller { model: Some(m), .. } = &run.law else {
        panic!("model")
    };
    assert_eq!(m.platform_inertia().mass, 4.5);
    assert_eq!(run.run().unwrap().outcome, "completed");
}

#[test]
fn run_file_errors() {
    let base = format!(
        "{HEAD}[reference]\nkind = \"constant\"\npose = [70.0, 40.0, 0.0]\n[law]\nkind = \"clik-damped\"\ndamping = 0.5\n"
    );
    assert!(RunFile::from_toml(&base, None, "ok").is_ok());
    for (edit, key, line) in [
        (("duration = 4.0", "duration = -4.0"), "duration", 2),
        (
            ("duration = 4.0", "duration = 1e9\ndt = 1e-3"),
            "duration",
            2,
        ),
        (("duration = 4.0", "dt = 0.0\nduration = 4.0"), "dt", 2),
        (
            ("kind = \"clik-damped\"", "kind = \"clik-fast\""),
            "law.kind",
            7,
        ),
        (("damping = 0.5", "damping = -0.5"), "law.damping", 8),
        (("damping = 0.5", "kp = 3.0"), "law.kp", 8),
        (
            ("pose = [70.0, 40.0, 0.0]", "pose = [70.0, 40.0]"),
            "reference.pose",
            5,
        ),
        (
            (
                "rpr3_run = 1\n",
                "rpr3_run = 1\nrobot = \"no/such/robot.toml\"\n",
            ),
            "robot",
            2,
        ),
        (("rpr3_run = 1\n", "rpr3_run = 1\nrobot = 3\n"), "robot", 2),
        (
            (
                "rpr3_run = 1\n",
                "rpr3_run = 1\nstart_velocity = [0.0, 0.0, 0.0]\n",
            ),
            "start_velocity",
            2,
        ),
        (
            ("damping = 0.5", "damping = 0.5\n[output]\nlog = 3"),
            "output.log",
            10,
        ),
    ] {
        let text = base.replacen(edit.0, edit.1, 1);
        let e = RunFile::from_toml(&text, None, "x").unwrap_err();
        assert_eq!(at(&e), (Some(key), Some(line)), "{edit:?}: {e}");
    }
    // An inline robot's error names its key under `robot`.
    let robot = Robot::reference()
        .to_toml()
        .replace("[[leg]]", "[[robot.leg]]")
        .replace("[platform]", "[robot.platform]")
        .replace("rpr3_robot = 1\n", "")
        .replace("gravity = [0.0, 0.0]", "");
    let text = format!(
        "{base}[robot]\n{}",
        robot.replacen("piston_length = 30.0", "piston_length = 0.0", 1)
    );
    let e = RunFile::from_toml(&text, None, "x").unwrap_err();
    assert_eq!(e.key(), Some("robot.leg[0].piston_length"), "{e}");
    assert!(RunFile::from_toml(&format!("{base}[robot]\n{robot}"), None, "x").is_ok());
    // A robot file's error names that file.
    let dir = std::env::temp_dir().join(format!("rpr3-runs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("r.toml"),
        Robot::reference()
            .to_toml()
            .replace("mass = 3.0", "mass = 0.0"),
    )
    .unwrap();
    std::fs::write(
        dir.join("run.toml"),
        base.replacen("rpr3_run = 1\n", "rpr3_run = 1\nrobot = \"r.toml\"\n", 1),
    )
    .unwrap();
    let e = RunFile::from_file(dir.join("run.toml")).unwrap_err();
    assert!(
        e.to_string()
            .contains("r.toml: line 8: platform.mass: must be > 0"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
    let _ = Vec3::zeros();
}

#[test]
fn every_shipped_run_file_runs() {
    let mut seen = 0;
    for entry in std::fs::read_dir(examples().join("runs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let run = RunFile::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
            assert!(
                run.outputs.log.is_some() && run.outputs.summary.is_some(),
                "{path:?}"
            );
            if !rpr3_core::scenario::SCENARIOS.contains(&run.name.as_str()) {
                let r = run.run().unwrap();
                assert_eq!(r.outcome, "completed", "{path:?}");
                assert!(
                    r.summary.final_error < 1e-2 * r.summary.peak_error,
                    "{path:?}: {:?}",
                    r.summary
                );
            }
            seen += 1;
        }
    }
    assert_eq!(seen, 9);
}

/// A run file whose waypoints put a leg outside its stroke: `check` (and `run`, which calls it
/// first) names the waypoint the motion heads to and its line, with the sample's time and leg;
/// the same sample as `reference_stroke_exit` finds, read independently from the legs.
#[test]
fn a_reference_that_leaves_the_strokes_is_refused_before_the_run() {
    use rpr3_core::files::run::{REFERENCE_CHECK_STEP, reference_stroke_exit};
    let text = "rpr3_run = 1\nduration = 4.0\n\n[reference]\nkind = \"waypoints\"\n\
        timing = \"quintic\"\nrelative_to = \"home\"\nt = [0.0, 3.0]\n\
        poses = [\n  [0.0, 0.0, 0.0],\n  [60.0, 0.0, 0.0],\n]\n\n[law]\n\
        kind = \"operational-computed-torque\"\n";
    let run = RunFile::from_toml(text, None, "leaves").unwrap();
    let e = run.check().unwrap_err();
    assert_eq!(
        at(&e),
        (Some("reference.poses[1]"), Some(line_of(text, "[60.0")))
    );
    assert_eq!(
        e.to_string(),
        "line 11: reference.poses[1]: x_d(t = 1.69 s) = (87.05, 28.87, 0.000) puts leg 1 at \
         90.06, outside its stroke [30, 90] (the reference is checked every 0.01 s against the \
         strokes before the run)"
    );
    assert_eq!(run.run().unwrap_err().0, e.to_string());
    let robot = Robot::reference();
    let exit = reference_stroke_exit(&robot, &run.reference, 4.0, None).unwrap();
    assert_eq!((exit.t, exit.leg), (Some(1.69), 0));
    let inside = |t: f64| robot.within_strokes(&robot.leg_lengths(&run.reference.sample(t).pose));
    assert!(!inside(1.69) && inside(1.69 - REFERENCE_CHECK_STEP));
    assert!((0..169).all(|k| inside(k as f64 * REFERENCE_CHECK_STEP)));

    // From a file: the error names the file; a constant pose names `reference.pose`.
    let dir = std::env::temp_dir().join(format!("rpr3-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("far.toml");
    let far = "rpr3_run = 1\nduration = 1.0\n[reference]\nkind = \"constant\"\n\
        pose = [150.0, 0.0, 0.0]\n[law]\nkind = \"clik-damped\"\n";
    std::fs::write(&path, far).unwrap();
    let e = RunFile::from_file(&path).unwrap().check().unwrap_err();
    assert_eq!(at(&e), (Some("reference.pose"), Some(5)));
    assert!(
        e.to_string().starts_with(&format!(
            "{}: line 5: reference.pose: x_d(t = 0.00 s) = (150.00, 0.00, 0.000) puts leg 1 at 150.11",
            path.display()
        )),
        "{e}"
    );
    // A controller's start outside the strokes names `start`.
    let start = "rpr3_run = 1\nduration = 1.0\nstart = [150.0, 0.0, 0.0]\n[reference]\n\
        kind = \"constant\"\nrelative_to = \"home\"\npose = [0.0, 0.0, 0.0]\n[law]\n\
        kind = \"joint-computed-torque\"\n";
    let e = RunFile::from_toml(start, None, "s")
        .unwrap()
        .check()
        .unwrap_err();
    assert_eq!(at(&e), (Some("start"), Some(3)));
    assert!(
        e.to_string()
            .contains("the start pose = (150.00, 0.00, 0.000) puts leg 1"),
        "{e}"
    );
    // Not enforced: not checked.
    let free = format!("{start}[simulation]\nenforce_strokes = false\n");
    assert!(
        RunFile::from_toml(&free, None, "s")
            .unwrap()
            .check()
            .is_ok()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The outputs are checked against the output folder before a run: a missing folder that can
/// be created passes; a file in the way, or an output that is a folder, names the key.
#[test]
fn outputs_that_cannot_be_written_are_refused_before_the_run() {
    let text = "rpr3_run = 1\nduration = 0.1\n[reference]\nkind = \"constant\"\n\
        relative_to = \"home\"\npose = [1.0, 0.0, 0.0]\n[law]\nkind = \"clik-inverse\"\n\
        [output]\nlog = \"logs/deep/run.mcap\"\nsummary = \"run.md\"\n";
    let run = RunFile::from_toml(text, None, "o").unwrap();
    let dir = std::env::temp_dir().join(format!("rpr3-outputs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    assert!(run.check_outputs(&dir.join("not/yet")).is_ok());
    std::fs::write(dir.join("logs"), "a file").unwrap();
    let e = run.check_outputs(&dir).unwrap_err();
    assert_eq!(at(&e), (Some("output.log"), Some(10)));
    assert_eq!(
        e.to_string(),
        format!(
            "line 10: output.log: cannot write {0}/logs/deep/run.mcap: {0}/logs is a file, not a folder",
            dir.display()
        )
    );
    std::fs::create_dir_all(dir.join("sub/run.md")).unwrap();
    let e = run.check_outputs(&dir.join("sub")).unwrap_err();
    assert_eq!(at(&e), (Some("output.summary"), Some(11)));
    assert!(e.to_string().ends_with("run.md: it is a folder"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every shipped run file passes the checks before a run.
#[test]
fn every_shipped_run_file_passes_its_checks() {
    for entry in std::fs::read_dir(examples().join("runs")).unwrap() {
        let path = entry.unwrap().path();
        let run = RunFile::from_file(&path).unwrap();
        run.check()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}
