//! Robot files for every member of the planar 3-DOF parallel family (`Mechanism`): the
//! shipped examples, exact round trips, every 3-RPR file read as an all-RPR mechanism, and
//! errors that name the key and the line.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rpr3_core::domain::{MAX_MAGNITUDE, MIN_POSITIVE};
use rpr3_core::{FileError, JointRange, Leg, LegKind, Mechanism, Robot, Vec2};
use std::cell::Cell;
use std::f64::consts::{FRAC_1_SQRT_2, PI, TAU};
use std::path::{Path, PathBuf};

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/robots")
}

fn err(text: &str) -> FileError {
    Mechanism::from_toml(text).expect_err("the file must be rejected")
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

/// The line of the `n`-th (0-based) occurrence of `needle`.
fn line_of_nth(text: &str, needle: &str, n: usize) -> usize {
    let at = text.match_indices(needle).nth(n).expect("needle in text").0;
    text[..at].matches('\n').count() + 1
}

/// `text` with the `n`-th (0-based) occurrence of `from` replaced by `to`.
fn replace_nth(text: &str, from: &str, to: &str, n: usize) -> String {
    let at = text.match_indices(from).nth(n).expect("from in text").0;
    format!("{}{to}{}", &text[..at], &text[at + from.len()..])
}

/// `text` with its first line that starts with `start` replaced by `line`.
fn set_line(text: &str, start: &str, line: &str) -> String {
    let at = text
        .find(&format!("\n{start}"))
        .expect("a line that starts so")
        + 1;
    let end = at + text[at..].find('\n').unwrap_or(text.len() - at);
    format!("{}{line}{}", &text[..at], &text[end..])
}

/// Every number of a leg, as bits, besides a PRR leg's rail direction (see `direction_bits`).
fn leg_bits(l: &Leg) -> Vec<u64> {
    let mut v = vec![
        l.base.x.to_bits(),
        l.base.y.to_bits(),
        l.platform.x.to_bits(),
        l.platform.y.to_bits(),
        l.range.min.to_bits(),
        l.range.max.to_bits(),
        l.working_mode as u64,
    ];
    match l.kind {
        LegKind::Rpr => v.push(0),
        LegKind::Rrr {
            proximal_length,
            distal_length,
        } => v.extend([1, proximal_length.to_bits(), distal_length.to_bits()]),
        LegKind::Prr { distal_length, .. } => v.extend([2, distal_length.to_bits()]),
    }
    v
}

fn direction_bits(l: &Leg) -> Option<[u64; 2]> {
    match l.kind {
        LegKind::Prr { rail_direction, .. } => {
            Some([rail_direction.x.to_bits(), rail_direction.y.to_bits()])
        }
        _ => None,
    }
}

/// Every number of a mechanism, as bits, in leg order.
fn bits(m: &Mechanism) -> Vec<u64> {
    m.legs()
        .iter()
        .flat_map(|l| {
            let mut v = leg_bits(l);
            v.extend(direction_bits(l).into_iter().flatten());
            v
        })
        .collect()
}

/// Read back exactly, and the text written twice is the same.
fn assert_exact_round_trip(m: &Mechanism, what: &str) {
    let text = m.to_toml();
    let back = Mechanism::from_toml(&text).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(&back, m, "{what}");
    assert_eq!(bits(&back), bits(m), "{what}");
    assert_eq!(back.to_toml(), text, "{what}");
}

fn unlimited_angles() -> JointRange {
    JointRange { min: -PI, max: PI }
}

/// The 3-RRR of Kotlarski et al. (2012), as the PASS benchmark carries it.
fn kotlarski() -> Mechanism {
    let b = [[0.6, 1.039230484541327], [0.0, 0.0], [1.2, 0.0]];
    let p = [
        [-0.000066580445834, 0.106954081945581],
        [-0.092751709777083, -0.053477040972790],
        [0.092818290222917, -0.053477040972790],
    ];
    Mechanism::new(std::array::from_fn(|i| Leg {
        kind: LegKind::Rrr {
            proximal_length: 0.6,
            distal_length: 0.6,
        },
        base: Vec2::new(b[i][0], b[i][1]),
        platform: Vec2::new(p[i][0], p[i][1]),
        working_mode: 1,
        range: unlimited_angles(),
    }))
    .unwrap()
}

/// The reference legs: RPR leg 1, RRR leg 2, PRR leg 3.
fn mixed_legs() -> [Leg; 3] {
    [
        Mechanism::from_robot(&Robot::reference()).legs()[0],
        Mechanism::reference_rrr().legs()[1],
        Mechanism::reference_prr().legs()[2],
    ]
}

#[test]
fn shipped_family_files_are_the_designs_they_say() {
    let read = |name: &str| Mechanism::from_file(robots().join(name)).unwrap();
    assert_eq!(read("3rrr-reference.toml"), Mechanism::reference_rrr());
    assert_eq!(
        bits(&read("3rrr-reference.toml")),
        bits(&Mechanism::reference_rrr())
    );
    assert_eq!(read("3prr-reference.toml"), Mechanism::reference_prr());
    assert_eq!(
        bits(&read("3prr-reference.toml")),
        bits(&Mechanism::reference_prr())
    );
    let mixed = read("mixed-rpr-rrr-prr.toml");
    assert_eq!(mixed.architecture(), "RPR-RRR-PRR");
    assert_eq!(*mixed.legs(), mixed_legs());
    let k = read("3rrr-kotlarski.toml");
    assert_eq!(k, kotlarski());
    assert_eq!(k.architecture(), "3-RRR");
    // Each design's home pose is reachable, within every range, away from singularities.
    for name in [
        "3rrr-reference.toml",
        "3prr-reference.toml",
        "mixed-rpr-rrr-prr.toml",
        "3rrr-kotlarski.toml",
    ] {
        let m = read(name);
        let home = m.home_pose();
        let q = m
            .inverse_kinematics(&home)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(m.within_limits(&q), "{name}: {q:?}");
        assert!(m.type2_measure(&home).unwrap() > 0.1, "{name}");
        let t1 = m.type1_measures(&home).unwrap();
        assert!(t1.iter().all(|t| t.abs() > 0.1), "{name}: {t1:?}");
        // A family file is not a 3-RPR robot file, except an all-RPR one.
        let e = Robot::from_file(robots().join(name)).unwrap_err();
        assert!(
            e.to_string()
                .contains("the 3-RPR Robot reads only RPR legs"),
            "{name}: {e}"
        );
    }
}

#[test]
fn shipped_family_files_round_trip_exactly() {
    let mut n = 0;
    for entry in std::fs::read_dir(robots()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let m = Mechanism::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
            assert_exact_round_trip(&m, &path.display().to_string());
            n += 1;
        }
    }
    assert!(n >= 7, "{n} robot files");
    for m in [
        Mechanism::reference_rrr(),
        Mechanism::reference_prr(),
        kotlarski(),
        Mechanism::new(mixed_legs()).unwrap(),
        Mechanism::from_robot(&Robot::reference()),
    ] {
        assert_exact_round_trip(&m, &m.architecture());
    }
}

/// Every 3-RPR robot file shipped reads as the all-RPR mechanism of its robot (the dynamic
/// keys, gravity and `[platform]` accepted), and an all-RPR mechanism's file is a robot file.
#[test]
fn every_3rpr_file_reads_as_its_all_rpr_mechanism() {
    let mut n = 0;
    for entry in std::fs::read_dir(robots()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let m = Mechanism::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let robot = match Robot::from_file(&path) {
            Ok(r) => r,
            Err(e) => {
                // A family file: refused by the 3-RPR Robot only for a leg's kind.
                assert!(e.key().is_some_and(|k| k.ends_with(".kind")), "{e}");
                assert_ne!(m.architecture(), "3-RPR", "{}", path.display());
                continue;
            }
        };
        assert_eq!(m, Mechanism::from_robot(&robot), "{}", path.display());
        assert_eq!(bits(&m), bits(&Mechanism::from_robot(&robot)));
        assert_eq!(m.architecture(), "3-RPR");
        // The mechanism's own file is a 3-RPR robot file with the default dynamics.
        let r = Robot::from_toml(&m.to_toml()).unwrap();
        assert_eq!(r.base(), robot.base());
        assert_eq!(r.platform(), robot.platform());
        assert_eq!(r.strokes(), robot.strokes());
        n += 1;
    }
    assert!(n >= 3, "the shipped 3-RPR files: {n}");
    // A leg of an existing file left without a stroke takes the 3-RPR default, [30, 90].
    let text = Robot::reference()
        .to_toml()
        .replacen("stroke = [30.0, 90.0]", "", 1);
    let m = Mechanism::from_toml(&text).unwrap();
    assert_eq!(
        m.legs()[0].range,
        JointRange {
            min: 30.0,
            max: 90.0
        }
    );
}

#[test]
fn the_3rpr_robot_reads_only_rpr_legs() {
    let good = Robot::reference().to_toml();
    // kind = "RPR" is accepted, and changes nothing.
    let text = good.replace("[[leg]]  # leg[1]\n", "[[leg]]  # leg[1]\nkind = \"RPR\"\n");
    assert_eq!(Robot::from_toml(&text).unwrap(), Robot::reference());
    // Any other kind is refused at its key, pointing at Mechanism.
    let rpr = Mechanism::from_robot(&Robot::reference());
    let rrr = Mechanism::reference_rrr();
    let prr = Mechanism::reference_prr();
    for (legs, leg, kind) in [
        ([rrr.legs()[0], rpr.legs()[1], rpr.legs()[2]], 0, "RRR"),
        ([rpr.legs()[0], rpr.legs()[1], prr.legs()[2]], 2, "PRR"),
    ] {
        let text = Mechanism::new(legs).unwrap().to_toml();
        let e = Robot::from_toml(&text).unwrap_err();
        let key = format!("leg[{leg}].kind");
        assert_eq!(
            at(&e),
            (
                Some(key.as_str()),
                Some(line_of(&text, &format!("kind = \"{kind}\"")))
            )
        );
        assert!(
            e.to_string()
                .contains("the 3-RPR Robot reads only RPR legs")
                && e.to_string().contains("Mechanism"),
            "{e}"
        );
    }
    // An unknown kind is refused by both.
    let text = good.replacen(
        "[[leg]]  # leg[0]\n",
        "[[leg]]  # leg[0]\nkind = \"RPP\"\n",
        1,
    );
    for e in [Robot::from_toml(&text).unwrap_err(), err(&text)] {
        assert_eq!(
            at(&e),
            (Some("leg[0].kind"), Some(line_of(&text, "kind = \"RPP\"")))
        );
        assert!(e.to_string().contains("must be one of"), "{e}");
    }
}

#[test]
fn errors_name_the_key_and_the_line() {
    let good = Mechanism::new(mixed_legs()).unwrap().to_toml();
    Mechanism::from_toml(&good).unwrap();
    let leg_line = |text: &str, i: usize| line_of_nth(text, "[[leg]]", i);

    // A key of another kind.
    let text = good.replacen("rail_range", "proximal_length = 3.0\nrail_range", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[2].proximal_length"),
            Some(line_of(&text, "proximal_length = 3.0"))
        )
    );
    assert!(
        e.to_string()
            .contains("is a key of an RRR leg, and this leg is PRR"),
        "{e}"
    );
    let text = good.replacen("stroke =", "working_mode = 1\nstroke =", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[0].working_mode"),
            Some(line_of(&text, "working_mode = 1\nstroke"))
        )
    );
    assert!(e.to_string().contains("an RRR or PRR leg"), "{e}");
    let text = good.replacen("angle_range", "rail_direction = [1.0, 0.0]\nangle_range", 1);
    assert_eq!(
        at(&err(&text)),
        (
            Some("leg[1].rail_direction"),
            Some(line_of(&text, "rail_direction = [1.0, 0.0]\nangle"))
        )
    );
    // An RRR leg with the 3-RPR's dynamic keys.
    let text = good.replacen("angle_range", "piston_mass = 1.0\nangle_range", 1);
    assert_eq!(
        at(&err(&text)),
        (
            Some("leg[1].piston_mass"),
            Some(line_of(&text, "piston_mass = 1.0\nangle_range"))
        )
    );

    // An unknown kind, a kind of the wrong type.
    let text = good.replacen("kind = \"RRR\"", "kind = \"RRP\"", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (Some("leg[1].kind"), Some(line_of(&text, "kind = \"RRP\"")))
    );
    assert!(
        e.to_string()
            .contains(r#"must be one of "RPR", "RRR", "PRR", got "RRP""#),
        "{e}"
    );
    let text = good.replacen("kind = \"PRR\"", "kind = 3", 1);
    assert_eq!(
        at(&err(&text)),
        (Some("leg[2].kind"), Some(line_of(&text, "kind = 3")))
    );

    // The wrong type.
    let text = good.replacen("distal_length = 35.0", "distal_length = \"long\"", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[1].distal_length"),
            Some(line_of(&text, "distal_length = \"long\""))
        )
    );
    assert!(
        e.to_string().contains("must be a number, got a string"),
        "{e}"
    );
    let text = replace_nth(&good, "working_mode = 1", "working_mode = 1.0", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[2].working_mode"),
            Some(line_of(&text, "working_mode = 1.0"))
        )
    );
    assert!(
        e.to_string().contains("must be +1 or -1, got a float"),
        "{e}"
    );
    let text = good.replacen("rail_range = [0.0, 100.0]", "rail_range = [0.0]", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[2].rail_range"),
            Some(line_of(&text, "rail_range = [0.0]"))
        )
    );
    assert!(e.to_string().contains("must hold 2 numbers, got 1"), "{e}");
    let text = good.replacen(
        "angle_range = [-3.141592653589793",
        "angle_range = [true",
        1,
    );
    assert_eq!(
        at(&err(&text)),
        (
            Some("leg[1].angle_range[0]"),
            Some(line_of(&text, "angle_range = [true"))
        )
    );

    // A missing required key: named, at its leg's table.
    for (key, i) in [
        ("proximal_length", 1),
        ("distal_length", 2),
        ("rail_direction", 2),
        ("rail_range", 2),
        ("base", 0),
        ("platform", 1),
    ] {
        // The key's line in leg i's table, taken out.
        let table = good.match_indices("[[leg]]").nth(i).unwrap().0;
        let start = table + good[table..].find(&format!("\n{key} = ")).unwrap() + 1;
        let end = start + good[start..].find('\n').unwrap() + 1;
        let text = format!("{}{}", &good[..start], &good[end..]);
        let e = err(&text);
        let full = format!("leg[{i}].{key}");
        assert_eq!(
            at(&e),
            (Some(full.as_str()), Some(leg_line(&text, i))),
            "{e}"
        );
        assert!(e.to_string().contains("missing key"), "{e}");
    }

    // Invalid values (Leg::new and Mechanism::new), at their keys.
    let cases: Vec<(String, &str, &str, &str)> = vec![
        (
            good.replacen("distal_length = 35.0", "distal_length = -1.0", 1),
            "leg[1].distal_length",
            "distal_length = -1.0",
            "must be > 0, got -1",
        ),
        (
            good.replacen("proximal_length = 40.0", "proximal_length = 1e-16", 1),
            "leg[1].proximal_length",
            "proximal_length = 1e-16",
            "below the accepted minimum",
        ),
        (
            replace_nth(&good, "working_mode = 1", "working_mode = 2", 0),
            "leg[1].working_mode",
            "working_mode = 2",
            "must be +1 or -1 (an RRR leg), got 2",
        ),
        (
            replace_nth(&good, "working_mode = 1", "working_mode = 300", 1),
            "leg[2].working_mode",
            "working_mode = 300",
            "must be +1 or -1, got 300",
        ),
        (
            good.replacen(
                "angle_range = [-3.141592653589793, 3.141592653589793]",
                "angle_range = [-1.0, 6.0]",
                1,
            ),
            "leg[1].angle_range",
            "angle_range = [-1.0, 6.0]",
            "max - min <= 2π",
        ),
        (
            good.replacen("rail_range = [0.0, 100.0]", "rail_range = [5.0, 5.0]", 1),
            "leg[2].rail_range",
            "rail_range = [5.0, 5.0]",
            "need min < max, got [5, 5]",
        ),
        (
            good.replacen("stroke = [30.0, 90.0]", "stroke = [-1.0, 90.0]", 1),
            "leg[0].stroke",
            "stroke = [-1.0, 90.0]",
            "0 <= min < max",
        ),
        (
            set_line(&good, "rail_direction = ", "rail_direction = [0.0, 0.0]"),
            "leg[2].rail_direction",
            "rail_direction = [0.0, 0.0]",
            "non-zero length",
        ),
        (
            set_line(&good, "rail_direction = ", "rail_direction = [1e-16, 0.0]"),
            "leg[2].rail_direction",
            "rail_direction = [1e-16, 0.0]",
            "its length 1e-16 is below the accepted minimum",
        ),
        (
            good.replacen("base = [100.0, 0.0]", "base = [1e16, 0.0]", 1),
            "leg[1].base",
            "base = [1e16, 0.0]",
            "outside the accepted domain",
        ),
        (
            good.replacen("base = [100.0, 0.0]", "base = [0.0, 0.0]", 1),
            "leg[1].base",
            "base = [0.0, 0.0]  # base joint B_2",
            "coincides with leg[0].base",
        ),
        (
            good.replacen("platform = [-5.0,", "platform = [5.0,", 1),
            "leg[2].platform",
            "platform = [5.0, 2.886751345948129]  # platform joint P_3",
            "coincides with leg[1].platform",
        ),
        (
            good.replacen("distal_length = 40.0", "distal_length = 1e400", 1),
            "leg[2].distal_length",
            "distal_length = 1e400",
            "must be finite",
        ),
    ];
    for (text, key, needle, message) in &cases {
        let e = err(text);
        assert_eq!(at(&e), (Some(*key), Some(line_of(text, needle))), "{e}");
        assert!(e.to_string().contains(message), "{e}");
    }

    // A misspelt key, a fourth leg, no version, a wrong version, not TOML, no legs.
    let text = good.replacen("stroke", "strok", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (Some("leg[0].strok"), Some(line_of(&text, "strok")))
    );
    assert!(e.to_string().contains("unknown key"), "{e}");
    let fourth = &good[good.rfind("[[leg]]").unwrap()..];
    let text = format!("{good}\n{fourth}");
    let e = err(&text);
    assert_eq!(at(&e), (Some("leg"), Some(leg_line(&text, 3))));
    assert!(e.to_string().contains("exactly 3 legs: found 4"), "{e}");
    assert_eq!(err(&good.replacen("rpr3_robot = 1", "", 1)).key(), Some(""));
    let text = good.replacen("rpr3_robot = 1", "rpr3_robot = 2", 1);
    assert_eq!(
        at(&err(&text)),
        (Some("rpr3_robot"), Some(line_of(&text, "rpr3_robot = 2")))
    );
    let text = format!("{good}\nextra = 1\n");
    assert_eq!(
        at(&err(&text)),
        (Some("leg[2].extra"), Some(line_of(&text, "extra = 1")))
    );
    let text = good.replacen("rpr3_robot = 1", "rpr3_robot = 1\nextra = 1", 1);
    assert_eq!(
        at(&err(&text)),
        (Some("extra"), Some(line_of(&text, "extra = 1")))
    );
    assert!(matches!(err("[[leg]\n"), FileError::Syntax { line: 1, .. }));
    assert_eq!(err("rpr3_robot = 1\n").key(), Some(""));
    // The 3-RPR's top-level keys are type-checked.
    let text = Robot::reference()
        .to_toml()
        .replacen("mass = 3.0", "mass = \"heavy\"", 1);
    assert_eq!(
        at(&err(&text)),
        (
            Some("platform.mass"),
            Some(line_of(&text, "mass = \"heavy\""))
        )
    );
    let text = Robot::reference()
        .to_toml()
        .replacen("gravity = [0.0, 0.0]", "gravity = [0.0]", 1);
    assert_eq!(
        at(&err(&text)),
        (Some("gravity"), Some(line_of(&text, "gravity = [0.0]")))
    );
}

/// A misspelt required key is reported as the key it replaced, missing (the leg's keys are
/// read before the unknown ones are looked for).
#[test]
fn a_misspelt_required_key_is_missing_first() {
    let good = Mechanism::reference_rrr().to_toml();
    let text = good.replacen("proximal_length", "proximal_lenght", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[0].proximal_length"),
            Some(line_of(&text, "[[leg]]"))
        )
    );
    // Present, a misspelt optional key is unknown.
    let text = good.replacen("angle_range", "angle_rang", 1);
    let e = err(&text);
    assert_eq!(
        at(&e),
        (
            Some("leg[0].angle_rang"),
            Some(line_of(&text, "angle_rang"))
        )
    );
    assert!(e.to_string().contains("unknown key"), "{e}");
}

#[test]
fn defaults_and_rail_directions() {
    // RRR: working mode +1 and every angle by default; an RPR leg's stroke [30, 90].
    let text = "rpr3_robot = 1\n\
        [[leg]]\nkind = \"RRR\"\nbase = [0, 0]\nplatform = [0, -1]\nproximal_length = 4\ndistal_length = 3\n\
        [[leg]]\nkind = \"PRR\"\nbase = [10, 0]\nplatform = [1, 0]\nrail_direction = [3, 4]\nrail_range = [-5, 5]\ndistal_length = 3\n\
        [[leg]]\nbase = [5, 8]\nplatform = [-1, 0]\n";
    let m = Mechanism::from_toml(text).unwrap();
    assert_eq!(m.architecture(), "RRR-PRR-RPR");
    let [rrr, prr, rpr] = *m.legs();
    assert_eq!(rrr.working_mode, 1);
    assert_eq!(rrr.range, unlimited_angles());
    assert_eq!(
        rrr.kind,
        LegKind::Rrr {
            proximal_length: 4.0,
            distal_length: 3.0
        }
    );
    assert_eq!(prr.working_mode, 1);
    assert_eq!(
        prr.range,
        JointRange {
            min: -5.0,
            max: 5.0
        }
    );
    assert_eq!(
        rpr.range,
        JointRange {
            min: 30.0,
            max: 90.0
        }
    );
    // The rail direction is normalised on reading, and that direction reads back unchanged.
    let LegKind::Prr { rail_direction, .. } = prr.kind else {
        panic!()
    };
    assert!((rail_direction - Vec2::new(0.6, 0.8)).norm() < 1e-15);
    assert_exact_round_trip(&m, "defaults");
    // A working mode of -1 is kept.
    let text = text.replacen(
        "distal_length = 3\n",
        "distal_length = 3\nworking_mode = -1\n",
        1,
    );
    assert_eq!(
        Mechanism::from_toml(&text).unwrap().legs()[0].working_mode,
        -1
    );
    // A direction of unit length to rounding is kept bit for bit.
    for d in [
        [0.6f64, 0.8],
        [-0.5, 0.8660254037844386],
        [FRAC_1_SQRT_2, FRAC_1_SQRT_2],
        [0.0, -1.0],
    ] {
        let t = text.replacen(
            "rail_direction = [3, 4]",
            &format!("rail_direction = {d:?}"),
            1,
        );
        let m = Mechanism::from_toml(&t).unwrap();
        let LegKind::Prr { rail_direction, .. } = m.legs()[1].kind else {
            panic!()
        };
        assert_eq!(
            [rail_direction.x.to_bits(), rail_direction.y.to_bits()],
            [d[0].to_bits(), d[1].to_bits()],
            "{d:?}"
        );
    }
}

#[test]
fn save_and_from_file() {
    let dir = std::env::temp_dir().join(format!("rpr3-family-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("m.toml");
    let m = Mechanism::new(mixed_legs()).unwrap();
    m.save(&path).unwrap();
    assert_eq!(Mechanism::from_file(&path).unwrap(), m);
    let missing = Mechanism::from_file(dir.join("nope.toml")).unwrap_err();
    assert!(matches!(missing, FileError::Io { .. }), "{missing}");
    std::fs::write(
        &path,
        m.to_toml()
            .replacen("distal_length = 35.0", "distal_length = 0.0", 1),
    )
    .unwrap();
    let e = Mechanism::from_file(&path).unwrap_err();
    assert_eq!(e.key(), Some("leg[1].distal_length"));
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

/// A coordinate of the accepted domain: ordinary values, the whole range, its edges and
/// awkward values (±1e15 and the float below, ±1e-15, ±0, subnormals, 0.1 + 0.2, 1/3).
fn awkward() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e3..1e3f64,
        2 => -MAX_MAGNITUDE..MAX_MAGNITUDE,
        1 => (-15.0..15.0f64, any::<bool>())
            .prop_map(|(e, neg)| if neg { -10f64.powf(e) } else { 10f64.powf(e) }),
        2 => proptest::sample::select(vec![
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
        ]),
    ]
}

/// A length: `1e-15 ..= 1e15`, log-uniform, and both edges.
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

/// The float just above `x`.
fn above(x: f64) -> f64 {
    if x == 0.0 {
        5e-324
    } else if x > 0.0 {
        up(x)
    } else {
        -down(-x)
    }
}

/// The float just below `x`.
fn below(x: f64) -> f64 {
    -above(-x)
}

/// An RRR leg's range from a start and a width in `(0, 2π]`: kept in the domain, at most
/// `2π` wide as computed, `min < max`.
fn angles(start: f64, width: f64) -> JointRange {
    let min = start.min(MAX_MAGNITUDE - 7.0);
    let mut max = min + width;
    while max - min > TAU {
        max = below(max);
    }
    if max <= min {
        max = above(min);
    }
    JointRange { min, max }
}

/// An ordered pair `min < max` of the domain from two draws (equal draws: `max` the edge).
fn ordered(a: f64, b: f64) -> JointRange {
    let (min, max) = (a.min(b), a.max(b));
    JointRange {
        min,
        max: if min == max { MAX_MAGNITUDE } else { max },
    }
}

/// One leg of any kind, every number drawn on its own from the accepted domain (edges
/// included); `Leg::new`'s rules kept by construction.
fn leg() -> impl Strategy<Value = Leg> {
    (
        0..3u8,
        prop::array::uniform4(awkward()),
        prop::array::uniform2(positive()),
        prop::array::uniform2(awkward()),
        any::<bool>(),
        // An RRR leg's range: a start and a width in (0, 2π] (its edge 2π included).
        (
            prop_oneof![3 => -10.0..10.0f64, 1 => awkward()],
            prop_oneof![3 => 1e-9..TAU, 1 => Just(TAU), 1 => Just(1e-12)],
        ),
        // A PRR leg's rail direction: any non-zero vector of the domain.
        prop::array::uniform2(awkward()),
    )
        .prop_map(|(kind, xy, len, r, neg, (start, width), d)| {
            let base = Vec2::new(xy[0], xy[1]);
            let platform = Vec2::new(xy[2], xy[3]);
            let mode = if neg { -1 } else { 1 };
            match kind {
                0 => Leg {
                    kind: LegKind::Rpr,
                    base,
                    platform,
                    working_mode: 1,
                    range: ordered(r[0].abs(), r[1].abs()),
                },
                1 => Leg {
                    kind: LegKind::Rrr {
                        proximal_length: len[0],
                        distal_length: len[1],
                    },
                    base,
                    platform,
                    working_mode: mode,
                    range: angles(start, width),
                },
                _ => Leg {
                    kind: LegKind::Prr {
                        rail_direction: if d[0].abs().max(d[1].abs()) < 1e-14 {
                            Vec2::new(d[0], 1.0)
                        } else {
                            // Its length within the domain too.
                            Vec2::new(d[0], d[1]) / 2.0
                        },
                        distal_length: len[0],
                    },
                    base,
                    platform,
                    working_mode: mode,
                    range: ordered(r[0], r[1]),
                },
            }
        })
}

fn ulps(a: f64, b: f64) -> u64 {
    let o = |x: f64| {
        let b = x.to_bits() as i64;
        if b < 0 { -(b & i64::MAX) } else { b }
    };
    o(a).abs_diff(o(b))
}

/// Random valid legs of every kind, extreme numbers included (1e-15 .. 1e15 lengths,
/// coordinates up to ±1e15, subnormals, ±0): the mechanism comes back bit for bit, and the
/// text written twice is the same. Only mechanisms `Mechanism::new` refuses (joints that
/// coincide to rounding) are skipped, and they must be few.
///
/// Rail directions included: `Leg::new` keeps a direction of unit length to rounding, so a
/// written direction reads back as it was (none may settle elsewhere).
#[test]
fn random_legs_of_every_kind_round_trip_exactly() {
    let accepted = Cell::new(0usize);
    let refused = Cell::new(0usize);
    let directions = Cell::new(0usize);
    let settled = Cell::new(0usize);
    let mut runner = TestRunner::new(Config {
        cases: 600,
        ..Config::default()
    });
    runner
        .run(&prop::array::uniform3(leg()), |legs| {
            let Ok(m) = Mechanism::new(legs) else {
                refused.set(refused.get() + 1);
                return Ok(());
            };
            accepted.set(accepted.get() + 1);
            let text = m.to_toml();
            let back = Mechanism::from_toml(&text)
                .map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
            for (a, b) in m.legs().iter().zip(back.legs()) {
                prop_assert_eq!(leg_bits(a), leg_bits(b), "{}", text);
                if let (Some(da), Some(db)) = (direction_bits(a), direction_bits(b)) {
                    directions.set(directions.get() + 1);
                    if da != db {
                        settled.set(settled.get() + 1);
                        for k in 0..2 {
                            let u = ulps(f64::from_bits(da[k]), f64::from_bits(db[k]));
                            prop_assert!(u <= 2, "{} ulps\n{}", u, text);
                        }
                    }
                }
            }
            if bits(&back) == bits(&m) {
                prop_assert_eq!(&back, &m);
                prop_assert_eq!(back.to_toml(), text);
            }
            // Read once, every number is final.
            let text2 = back.to_toml();
            let again = Mechanism::from_toml(&text2).unwrap();
            prop_assert_eq!(bits(&again), bits(&back));
            prop_assert_eq!(&again, &back);
            prop_assert_eq!(again.to_toml(), text2);
            Ok(())
        })
        .unwrap();
    let (a, r) = (accepted.get(), refused.get());
    assert!(a >= 9 * (a + r) / 10, "accepted {a}, refused {r}");
    let (d, s) = (directions.get(), settled.get());
    eprintln!("accepted {a}, refused {r}; rail directions {d}, settled instead of kept {s}");
    assert!(d >= 200, "{d} rail directions");
    assert_eq!(s, 0, "{s} of {d} rail directions settled instead of kept");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    /// Garbage never panics: a typed error or a mechanism.
    #[test]
    fn garbage_never_panics(cut in 0usize..2500, junk in "[\\[\\]=\"a-zRP0-9.,\\n -]{0,40}") {
        let text = Mechanism::new(mixed_legs()).unwrap().to_toml();
        let cut = cut.min(text.len());
        let mut t = text[..cut].to_string();
        t.push_str(&junk);
        let _ = Mechanism::from_toml(&t);
        let _ = Robot::from_toml(&t);
    }
}

/// The dynamics keys: every mass, centre, inertia and friction coefficient drawn per leg on
/// a mixed robot (an RPR leg's links not the 3-RPR's bars, so the override keys are written)
/// round-trips bit for bit; a 3-RPR robot file reads with the 3-RPR's own parameters; a bad
/// value is named by its key and line.
#[test]
fn dynamics_keys_round_trip_and_name_their_errors() {
    use rpr3_core::family::MechanismInertia;
    use rpr3_core::leg::LinkInertia;
    let m = Mechanism::new(mixed_legs()).unwrap();
    let mut s = 0.37_f64;
    let mut next = || {
        s = (s * 7919.0 + 0.123).fract();
        s * 10.0
    };
    let mut inertia = *m.inertia();
    for leg in &mut inertia.legs {
        leg.proximal = LinkInertia {
            mass: next(),
            com: next(),
            inertia: next(),
        };
        leg.distal = LinkInertia {
            mass: next(),
            com: next(),
            inertia: next(),
        };
        leg.actuator_damping = next();
        leg.passive_damping = next();
        leg.platform_damping = next();
    }
    // A PRR slider's centre and inertia are not used (and not written): 0.
    inertia.legs[2].proximal.com = 0.0;
    inertia.legs[2].proximal.inertia = 0.0;
    inertia.gravity = Vec2::new(next(), -next());
    inertia.platform.mass = next();
    inertia.platform.inertia = next();
    let m = m.with_inertia(inertia).unwrap();
    let text = m.to_toml();
    assert!(
        text.contains("cylinder_com") && text.contains("elbow_damping"),
        "{text}"
    );
    assert_eq!(Mechanism::from_toml(&text).unwrap(), m);

    // A 3-RPR robot file with gravity and friction.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/robots/vertical.toml");
    let robot = Robot::from_file(&path).unwrap();
    let read = Mechanism::from_file(&path).unwrap();
    assert_eq!(*read.inertia(), MechanismInertia::of_robot(&robot));
    assert_eq!(read, Mechanism::from_robot(&robot));
    // An all-RPR member's file is still a 3-RPR robot file, with its dynamics.
    assert_eq!(Robot::from_toml(&read.to_toml()).unwrap(), robot);

    for (from, to, key) in [
        (
            "elbow_damping = ",
            "elbow_damping = -",
            "leg[1].elbow_damping",
        ),
        ("slider_mass = ", "slider_mass = -", "leg[2].slider_mass"),
        ("piston_mass = ", "piston_mass = -", "leg[0].piston_mass"),
        (
            "distal_inertia = ",
            "distal_inertia = -",
            "leg[1].distal_inertia",
        ),
        ("\nmass = ", "\nmass = -", "platform.mass"),
    ] {
        let bad = text.replacen(from, to, 1);
        let e = err(&bad);
        let needle = to.trim_start_matches('\n');
        assert_eq!(at(&e), (Some(key), Some(line_of(&bad, needle))), "{e}");
    }
    let bad = text.replacen("cylinder_length = ", "cylinder_length = -", 1);
    let e = err(&bad);
    assert_eq!(
        at(&e),
        (
            Some("leg[0].cylinder_length"),
            Some(line_of(&bad, "cylinder_length = -"))
        )
    );
}
