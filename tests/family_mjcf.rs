//! MuJoCo export of the family ([`Mechanism::to_mjcf`], [`Mechanism::mujoco_state`]) on the
//! reference 3-RRR, the reference 3-PRR and a mixed RRR–PRR–RPR robot.
//!
//! The XML is read by a small parser written here (balanced tags, attributes, every number
//! finite), its names and counts checked, and the tree's forward kinematics computed from the
//! XML's own numbers (the bodies' `pos`, the joints' `type` and `axis`, the sites' `pos`) at
//! `mujoco_state`'s `qpos`: every `tip_i` lands on its `anchor_i` (an independent route from
//! the leg kernel, which only gave the state), and moving along `qvel` keeps them together
//! to first order (the rates are the tree's).

use rpr3_core::family::Mechanism;
use rpr3_core::leg::{JointRange, LegKind};
use rpr3_core::mjcf::MjcfSettings;
use rpr3_core::{Pose, Robot, Vec2, Vec3};
use std::f64::consts::TAU;

/// One XML element: its tag, attributes, and the index of its parent element.
#[derive(Debug, Clone)]
struct Element {
    tag: String,
    attrs: Vec<(String, String)>,
    parent: Option<usize>,
}

impl Element {
    fn get(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
    fn numbers(&self, key: &str) -> Option<Vec<f64>> {
        self.get(key)
            .map(|v| v.split_whitespace().map(|x| x.parse().unwrap()).collect())
    }
}

/// Parse `xml`: comments skipped, every opening tag closed by its own closing tag, attribute
/// values quoted. Panics on malformed input.
fn parse(xml: &str) -> Vec<Element> {
    let mut out: Vec<Element> = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut rest = xml;
    while let Some(at) = rest.find('<') {
        assert!(
            rest[..at].trim().is_empty(),
            "text between tags: {:?}",
            &rest[..at]
        );
        rest = &rest[at..];
        if rest.starts_with("<!--") {
            let end = rest.find("-->").expect("unterminated comment");
            assert!(!rest[4..end].contains("--"), "'--' inside a comment");
            rest = &rest[end + 3..];
            continue;
        }
        let end = rest.find('>').expect("unterminated tag");
        let inner = &rest[1..end];
        rest = &rest[end + 1..];
        if let Some(name) = inner.strip_prefix('/') {
            let open = stack.pop().expect("closing tag without an opening one");
            assert_eq!(out[open].tag, name.trim(), "mismatched closing tag");
            continue;
        }
        let (inner, self_closing) = match inner.strip_suffix('/') {
            Some(s) => (s, true),
            None => (inner, false),
        };
        let mut parts = inner.splitn(2, char::is_whitespace);
        let tag = parts.next().unwrap().to_string();
        assert!(
            !tag.is_empty() && tag.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'),
            "bad tag {tag:?}"
        );
        let mut attrs = Vec::new();
        let mut a = parts.next().unwrap_or("").trim();
        while !a.is_empty() {
            let eq = a.find("=\"").expect("attribute without a quoted value");
            let key = a[..eq].trim().to_string();
            let close = a[eq + 2..].find('"').expect("unterminated value") + eq + 2;
            assert!(
                attrs.iter().all(|(k, _): &(String, String)| *k != key),
                "duplicate {key}"
            );
            attrs.push((key, a[eq + 2..close].to_string()));
            a = a[close + 1..].trim_start();
        }
        out.push(Element {
            tag,
            attrs,
            parent: stack.last().copied(),
        });
        if !self_closing {
            stack.push(out.len() - 1);
        }
    }
    assert!(rest.trim().is_empty());
    assert!(stack.is_empty(), "unclosed tags");
    assert_eq!(out[0].tag, "mujoco");
    out
}

/// Every numeric attribute parses and is finite.
fn numbers_finite(elements: &[Element]) {
    const NUMERIC: &[&str] = &[
        "pos",
        "axis",
        "range",
        "size",
        "mass",
        "diaginertia",
        "fromto",
        "damping",
        "gravity",
        "timestep",
        "tolerance",
        "iterations",
        "solref",
        "solimp",
        "gear",
        "rgba",
        "qpos",
    ];
    for e in elements {
        for (k, v) in &e.attrs {
            if NUMERIC.contains(&k.as_str()) {
                let n: Vec<f64> = v
                    .split_whitespace()
                    .map(|x| x.parse().unwrap_or_else(|_| panic!("{k}={v:?}")))
                    .collect();
                assert!(
                    !n.is_empty() && n.iter().all(|x| x.is_finite()),
                    "{k}={v:?}"
                );
            }
        }
    }
}

fn named<'a>(elements: &'a [Element], tag: &str) -> Vec<&'a str> {
    elements
        .iter()
        .filter(|e| e.tag == tag)
        .map(|e| e.get("name").expect("unnamed"))
        .collect()
}

/// A planar rigid frame: translation and rotation angle.
#[derive(Debug, Clone, Copy)]
struct Frame {
    t: Vec2,
    angle: f64,
}

impl Frame {
    fn apply(&self, p: Vec2) -> Vec2 {
        let (s, c) = self.angle.sin_cos();
        self.t + Vec2::new(c * p.x - s * p.y, s * p.x + c * p.y)
    }
    fn rotate(&self, v: Vec2) -> Vec2 {
        let (s, c) = self.angle.sin_cos();
        Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }
}

fn planar(v: &[f64]) -> Vec2 {
    assert_eq!(v.len(), 3);
    assert_eq!(v[2], 0.0, "out of the plane");
    Vec2::new(v[0], v[1])
}

/// The world position of every site of the tree at `qpos` (the joints' coordinates in
/// document order, as MuJoCo numbers them): each body at its parent's frame moved by its
/// `pos`, then its joints applied in order (a slide translates along its axis, a hinge about
/// z rotates about the body's origin).
fn sites_at(elements: &[Element], qpos: &[f64]) -> Vec<(String, Vec2)> {
    let world = Frame {
        t: Vec2::zeros(),
        angle: 0.0,
    };
    let mut frames: Vec<Option<Frame>> = vec![None; elements.len()];
    let mut k = 0;
    let mut sites = Vec::new();
    let frame_of = |frames: &Vec<Option<Frame>>, parent: Option<usize>| match parent {
        Some(p) if elements[p].tag == "body" => frames[p].expect("body frame"),
        _ => world,
    };
    for (n, e) in elements.iter().enumerate() {
        match e.tag.as_str() {
            "body" => {
                for key in ["quat", "euler", "axisangle", "xyaxes", "zaxis"] {
                    assert!(e.get(key).is_none(), "rotated body");
                }
                let parent = frame_of(&frames, e.parent);
                let pos = e.numbers("pos").map(|v| planar(&v)).unwrap_or_default();
                frames[n] = Some(Frame {
                    t: parent.apply(pos),
                    angle: parent.angle,
                });
            }
            // A fixed tendon's joint references (the platform revolutes' friction).
            "joint" if e.parent.is_some_and(|p| elements[p].tag == "fixed") => {}
            "joint" => {
                let b = e.parent.unwrap();
                assert_eq!(elements[b].tag, "body");
                assert!(e.get("pos").is_none());
                let axis = e.numbers("axis").unwrap();
                let mut fr = frames[b].unwrap();
                let q = qpos[k];
                k += 1;
                match e.get("type").unwrap() {
                    "slide" => fr.t += q * fr.rotate(planar(&axis)),
                    "hinge" => {
                        assert_eq!((axis[0], axis[1]), (0.0, 0.0));
                        assert_eq!(axis[2].abs(), 1.0);
                        fr.angle += axis[2] * q;
                    }
                    t => panic!("joint type {t}"),
                }
                frames[b] = Some(fr);
            }
            "site" => {
                let fr = frame_of(&frames, e.parent);
                let pos = planar(&e.numbers("pos").unwrap());
                sites.push((e.get("name").unwrap().to_string(), fr.apply(pos)));
            }
            _ => {}
        }
    }
    assert_eq!(k, qpos.len(), "qpos length is the number of joints");
    sites
}

/// `max_i |tip_i − anchor_i|` of the tree at `qpos`.
fn loop_residual(elements: &[Element], qpos: &[f64]) -> f64 {
    let s = sites_at(elements, qpos);
    let at = |name: String| s.iter().find(|(n, _)| *n == name).unwrap().1;
    (0..3)
        .map(|i| (at(format!("tip_{i}")) - at(format!("anchor_{i}"))).norm())
        .fold(0.0, f64::max)
}

/// The mixed robot: leg 0 the reference 3-RRR's, leg 1 the reference 3-PRR's, leg 2 the
/// reference 3-RPR's.
fn mixed() -> Mechanism {
    let rrr = Mechanism::reference_rrr().legs()[0];
    let prr = Mechanism::reference_prr().legs()[1];
    let rpr = Mechanism::from_robot(&Robot::reference()).legs()[2];
    Mechanism::new([rrr, prr, rpr]).unwrap()
}

fn robots() -> Vec<(&'static str, Mechanism)> {
    vec![
        ("3-RRR", Mechanism::reference_rrr()),
        ("3-PRR", Mechanism::reference_prr()),
        ("mixed", mixed()),
    ]
}

/// The expected body, joint names per leg and the actuated joint's name.
fn leg_names(kind: &LegKind, i: usize) -> ([String; 2], [String; 2], String) {
    let s = |a: &str| format!("{a}_{i}");
    match kind {
        LegKind::Rpr => (
            [s("cylinder"), s("piston")],
            [s("base"), s("slide")],
            s("slide"),
        ),
        LegKind::Rrr { .. } => (
            [s("proximal"), s("distal")],
            [s("base"), s("elbow")],
            s("base"),
        ),
        LegKind::Prr { .. } => (
            [s("slider"), s("distal")],
            [s("rail"), s("slider_joint")],
            s("rail"),
        ),
    }
}

/// Poses around home (those every leg reaches away from its type-1 singularity).
fn poses(m: &Mechanism) -> Vec<Pose> {
    let mut out = Vec::new();
    for dx in [-4.0, 0.0, 3.0] {
        for dy in [-3.0, 0.0, 2.5] {
            for dphi in [-0.3, 0.0, 0.2] {
                let x = m.home_pose() + Pose::new(dx, dy, dphi);
                if m.mujoco_state(&x, &Vec3::zeros()).is_ok() {
                    out.push(x);
                }
            }
        }
    }
    out
}

#[test]
fn the_xml_is_well_formed_with_the_expected_names_and_counts() {
    for (name, m) in robots() {
        let xml = m.to_mjcf(&MjcfSettings::default()).unwrap();
        let el = parse(&xml);
        numbers_finite(&el);
        let kinds = m.kinds();
        let mut bodies = Vec::new();
        let mut joints = Vec::new();
        for (i, k) in kinds.iter().enumerate() {
            let (b, j, _) = leg_names(k, i);
            bodies.extend(b);
            joints.extend(j);
        }
        bodies.push("platform".into());
        joints.extend(["platform_x", "platform_y", "platform_phi"].map(String::from));
        assert_eq!(named(&el, "body"), bodies, "{name}");
        assert_eq!(named(&el, "joint"), joints, "{name}");
        let mut sites = Vec::new();
        for i in 0..3 {
            sites.extend([format!("base_anchor_{i}"), format!("tip_{i}")]);
        }
        sites.extend((0..3).map(|i| format!("anchor_{i}")));
        assert_eq!(named(&el, "site"), sites, "{name}");
        // Each leg's second body inside its first, the platform in the world.
        for e in el.iter().filter(|e| e.tag == "body") {
            let parent = &el[e.parent.unwrap()];
            let n = e.get("name").unwrap();
            if n.starts_with("piston") || n.starts_with("distal") {
                assert_eq!(parent.tag, "body", "{name}: {n}");
            } else {
                assert_eq!(parent.tag, "worldbody", "{name}: {n}");
            }
        }
        let connects: Vec<&Element> = el.iter().filter(|e| e.tag == "connect").collect();
        assert_eq!(connects.len(), 3);
        for (i, c) in connects.iter().enumerate() {
            assert_eq!(c.get("name"), Some(format!("loop_{i}").as_str()));
            assert_eq!(c.get("site1"), Some(format!("tip_{i}").as_str()));
            assert_eq!(c.get("site2"), Some(format!("anchor_{i}").as_str()));
            assert_eq!(el[c.parent.unwrap()].tag, "equality");
        }
        let motors: Vec<&Element> = el.iter().filter(|e| e.tag == "motor").collect();
        assert_eq!(motors.len(), 3);
        for (i, mo) in motors.iter().enumerate() {
            assert_eq!(mo.get("name"), Some(format!("act_{i}").as_str()));
            assert_eq!(mo.get("joint"), Some(leg_names(&kinds[i], i).2.as_str()));
        }
        // Every body has a positive mass and inertia; no contact geometry.
        let inertials: Vec<&Element> = el.iter().filter(|e| e.tag == "inertial").collect();
        assert_eq!(inertials.len(), 7);
        for e in &inertials {
            assert!(e.numbers("mass").unwrap()[0] > 0.0);
            assert!(e.numbers("diaginertia").unwrap().iter().all(|v| *v > 0.0));
        }
        for g in el.iter().filter(|e| e.tag == "geom") {
            assert_eq!(
                (g.get("contype"), g.get("conaffinity")),
                (Some("0"), Some("0"))
            );
        }
        // The actuated slides' ranges are the legs' ranges; the RRR's full circles unlimited.
        for (i, l) in m.legs().iter().enumerate() {
            let (_, j, act) = leg_names(&l.kind, i);
            let joint = el
                .iter()
                .find(|e| e.tag == "joint" && e.get("name") == Some(act.as_str()))
                .unwrap();
            match l.kind {
                LegKind::Rrr { .. } => assert_eq!(joint.get("range"), None),
                _ => assert_eq!(joint.numbers("range"), Some(vec![l.range.min, l.range.max])),
            }
            let actuated_type = match l.kind {
                LegKind::Rrr { .. } => "hinge",
                _ => "slide",
            };
            assert_eq!(joint.get("type"), Some(actuated_type));
            assert_eq!(j.iter().filter(|n| **n == act).count(), 1);
        }
        // The home keyframe is the mapped home state.
        let key: Vec<&Element> = el.iter().filter(|e| e.tag == "key").collect();
        assert_eq!(key.len(), 1, "{name}");
        let (home, _) = m.mujoco_state(&m.home_pose(), &Vec3::zeros()).unwrap();
        assert_eq!(key[0].numbers("qpos").unwrap(), home);
        assert!(loop_residual(&el, &home) < 1e-14 * m.length_scale());
    }
}

#[test]
fn the_tree_closes_at_the_mapped_state_and_its_rates_keep_it_closed() {
    let v = [
        Vec3::new(3.0, -2.0, 0.4),
        Vec3::new(-1.0, 4.0, -0.7),
        Vec3::new(0.5, 0.5, 1.5),
    ];
    for (name, m) in robots() {
        let el = parse(&m.to_mjcf(&MjcfSettings::default()).unwrap());
        let scale = m.length_scale();
        let xs = poses(&m);
        assert!(xs.len() >= 20, "{name}: {} poses", xs.len());
        let mut worst = 0.0f64;
        for (k, x) in xs.iter().enumerate() {
            let xd = v[k % 3];
            let (qpos, qvel) = m.mujoco_state(x, &xd).unwrap();
            let res = loop_residual(&el, &qpos);
            worst = worst.max(res);
            assert!(res < 1e-14 * scale, "{name} at {x:?}: {res:e}");
            // The actuated coordinates are the kernel's, the pose and velocity rpr3's own.
            let q = m.inverse_kinematics(x).unwrap();
            let qd = m.actuated_rates(x, &xd).unwrap();
            for (i, l) in m.legs().iter().enumerate() {
                let a = if matches!(l.kind, LegKind::Rpr) {
                    2 * i + 1
                } else {
                    2 * i
                };
                assert_eq!(qvel[a], qd[i]);
                if matches!(l.kind, LegKind::Rrr { .. }) {
                    // The kernel's angle on a whole circle; on a narrower range, it shifted by
                    // whole turns into the range (to rounding: min + (q - min) mod 2 pi).
                    if l.range.max - l.range.min >= TAU - 1e-12 {
                        assert_eq!(qpos[a], q[i], "{name}: leg {i}");
                    } else {
                        let d = qpos[a] - q[i];
                        let off = d - (d / TAU).round() * TAU;
                        let tol = 8.0 * f64::EPSILON * (q[i].abs() + l.range.min.abs() + TAU);
                        assert!(off.abs() <= tol, "{name}: leg {i}: {} vs {}", qpos[a], q[i]);
                    }
                } else {
                    assert_eq!(qpos[a], q[i]);
                }
                assert!(l.within_range(qpos[a]), "{name}: leg {i} at {}", qpos[a]);
            }
            assert_eq!(&qpos[6..], x.as_slice());
            assert_eq!(&qvel[6..], xd.as_slice());
            // Along qvel the loops stay closed to first order: the central difference of the
            // residual vector vanishes (a wrong rate would leave O(|ẋ|)).
            let h = 1e-5;
            let moved = |s: f64| -> Vec<f64> {
                let q: Vec<f64> = qpos.iter().zip(&qvel).map(|(p, v)| p + s * v).collect();
                let sites = sites_at(&el, &q);
                let at = |n: String| sites.iter().find(|(m, _)| *m == n).unwrap().1;
                (0..3)
                    .flat_map(|i| {
                        let d = at(format!("tip_{i}")) - at(format!("anchor_{i}"));
                        [d.x, d.y]
                    })
                    .collect()
            };
            let (p, n) = (moved(h), moved(-h));
            for c in 0..6 {
                let rate = (p[c] - n[c]) / (2.0 * h);
                assert!(rate.abs() < 1e-6, "{name}: loop rate {rate:e} at {x:?}");
            }
            // The rates have teeth: the platform's velocity alone moves the loops apart.
            let mut still = qvel.clone();
            still[..6].fill(0.0);
            let q: Vec<f64> = qpos.iter().zip(&still).map(|(p, v)| p + h * v).collect();
            assert!(loop_residual(&el, &q) > 1e-3 * h);
        }
        println!("{name}: {} poses, worst loop residual {worst:e}", xs.len());
    }
}

/// An all-RPR member maps its state as the 3-RPR's export does (the robot's own joint
/// state, another route), and its legs are the 3-RPR's bodies and joints.
#[test]
fn an_all_rpr_member_maps_like_the_3rpr_export() {
    let r = Robot::reference();
    let m = Mechanism::from_robot(&r);
    let el = parse(&m.to_mjcf(&MjcfSettings::default()).unwrap());
    let robot_el = parse(&r.to_mjcf(&MjcfSettings::default()).unwrap());
    assert_eq!(named(&el, "joint"), named(&robot_el, "joint"));
    assert_eq!(named(&el, "body"), named(&robot_el, "body"));
    assert_eq!(named(&el, "site"), named(&robot_el, "site"));
    for x in poses(&m) {
        let xd = Vec3::new(2.0, -1.0, 0.3);
        let (qpos, qvel) = m.mujoco_state(&x, &xd).unwrap();
        let (rq, rv) = r.mujoco_state(&x, &xd).unwrap();
        for k in 0..9 {
            assert!((qpos[k] - rq[k]).abs() < 1e-12, "qpos[{k}]");
            assert!((qvel[k] - rv[k]).abs() < 1e-11, "qvel[{k}]");
        }
        assert!(loop_residual(&el, &qpos) < 1e-14 * m.length_scale());
    }
}

/// A limited RRR range that does not contain the inverse kinematics' `(−π, π]` angle but
/// one a turn away: the mapped angle is shifted into it, and the hinge is limited to it.
#[test]
fn a_limited_rrr_angle_is_mapped_into_its_range() {
    let base = Mechanism::reference_rrr();
    let theta = base.inverse_kinematics(&base.home_pose()).unwrap();
    let mut legs = *base.legs();
    for (i, l) in legs.iter_mut().enumerate() {
        let c = theta[i] + TAU;
        l.range = JointRange {
            min: c - 0.5,
            max: c + 0.5,
        };
    }
    let m = Mechanism::new(legs).unwrap();
    let el = parse(&m.to_mjcf(&MjcfSettings::default()).unwrap());
    let (qpos, _) = m.mujoco_state(&m.home_pose(), &Vec3::zeros()).unwrap();
    for i in 0..3 {
        assert!((qpos[2 * i] - (theta[i] + TAU)).abs() < 1e-12);
        let joint = el
            .iter()
            .find(|e| e.get("name") == Some(format!("base_{i}").as_str()))
            .unwrap();
        let r = joint.numbers("range").unwrap();
        assert_eq!(joint.get("limited"), Some("true"));
        assert!(r[0] <= qpos[2 * i] && qpos[2 * i] <= r[1]);
    }
    assert!(loop_residual(&el, &qpos) < 1e-14 * m.length_scale());
}

#[test]
fn bad_settings_and_states_are_errors() {
    let m = mixed();
    let bad = MjcfSettings {
        impedance: 1.0,
        ..Default::default()
    };
    assert_eq!(m.to_mjcf(&bad).unwrap_err().setting, "impedance");
    let far = m.home_pose() + Pose::new(500.0, 0.0, 0.0);
    assert!(m.mujoco_state(&far, &Vec3::zeros()).is_err());
    let nan = Vec3::new(f64::NAN, 0.0, 0.0);
    assert!(m.mujoco_state(&m.home_pose(), &nan).is_err());
}

/// Every robot file of examples/robots, read as a member of the family (the 3-RPR files as
/// all-RPR members), exports a model whose tree closes at the mapped home state and the poses
/// around it.
#[test]
fn every_example_robot_exports_a_closed_tree() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/robots");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 7, "{files:?}");
    for path in files {
        let m = Mechanism::from_file(&path).unwrap();
        let el = parse(&m.to_mjcf(&MjcfSettings::default()).unwrap());
        numbers_finite(&el);
        assert_eq!(named(&el, "connect").len(), 3);
        let xs = poses(&m);
        assert!(!xs.is_empty(), "{path:?}");
        for x in xs {
            let (qpos, _) = m.mujoco_state(&x, &Vec3::zeros()).unwrap();
            let res = loop_residual(&el, &qpos);
            assert!(res < 1e-14 * m.length_scale(), "{path:?} at {x:?}: {res:e}");
        }
    }
}
