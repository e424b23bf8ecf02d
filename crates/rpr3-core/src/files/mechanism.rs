//! The robot file for every member of the planar 3-DOF parallel family ([`Mechanism`]): the
//! 3-RPR robot file ([`crate::files::robot`]) with a `kind` per leg.
//!
//! A leg is RPR unless its table says otherwise, so every 3-RPR robot file reads as an
//! all-RPR [`Mechanism`], its strokes as the legs' ranges. Each kind has its own keys:
//!
//! ```toml
//! rpr3_robot = 1              # the format's version (required)
//!
//! [[leg]]                     # leg[0]; then leg[1] and leg[2], exactly three
//! kind = "RRR"                # "RPR", "RRR" or "PRR" (default "RPR")
//! base = [0.0, 0.0]           # base joint B_i, base frame [length] (required)
//! platform = [0.0, -5.7735]   # platform joint P_i, platform frame [length] (required)
//!
//! # kind = "RPR": a telescopic leg from B_i to the platform joint C_i, its length q_i
//! # actuated (one working mode).
//! stroke = [30.0, 90.0]       # min, max leg length q_i [length] (default 30, 90)
//!
//! # kind = "RRR": the revolute at B_i actuated, its angle θ_i measured from the base x
//! # axis; a proximal link to the elbow E_i = B_i + a_i (cos θ_i, sin θ_i), a distal link
//! # from E_i to C_i.
//! proximal_length = 40.0      # a_i, B_i to E_i [length] (required)
//! distal_length = 35.0        # b_i, E_i to C_i [length] (required)
//! working_mode = 1            # +1 or -1: the sign of the z of (E_i - B_i) x (C_i - E_i)
//!                             #   the inverse kinematics picks (default +1)
//! angle_range = [-3.141592653589793, 3.141592653589793]
//!                             # min, max θ_i [rad], read on the circle, at most 2π wide
//!                             #   (default [-π, π]: every angle)
//!
//! # kind = "PRR": a slider S_i = B_i + s_i d_i on a fixed rail through B_i, its position
//! # s_i actuated; a distal link from S_i to C_i.
//! rail_direction = [1.0, 0.0] # d_i, the rail's direction, base frame (required; any
//!                             #   non-zero length, normalised on reading)
//! rail_range = [0.0, 100.0]   # min, max slider position s_i [length] (required)
//! distal_length = 40.0        # b_i, S_i to C_i [length] (required)
//! working_mode = 1            # +1 or -1: the sign of (C_i - S_i)·d_i the inverse
//!                             #   kinematics picks (default +1)
//! ```
//!
//! The dynamics keys ([`crate::family::MechanismInertia`]; docs/model.md §12), each
//! optional, a missing one at its default:
//!
//! ```toml
//! gravity = [0.0, -9.81]      # in the base plane [length/s²] (top level; default none)
//! [platform]
//! mass = 3.0                  # at the platform frame's origin (default 3)
//! inertia = 25.0              # about it (default 25)
//!
//! # every leg: viscous friction (default 0)
//! actuator_damping = 0.0      # the actuated joint [effort/rate]
//! platform_damping = 0.0      # the platform revolute [torque/(rad/s)]
//! # RPR: the 3-RPR's slender cylinder (from B_i) and piston (ending at C_i)
//! cylinder_length = 60.0      # (default 60); cylinder_mass (2), piston_length (30),
//! piston_mass = 1.0           #   piston_mass (1); cylinder_com, cylinder_inertia,
//!                             #   piston_com, piston_inertia override the bars' centre
//!                             #   (the piston's from C_i) and inertia
//! base_damping = 0.0          # the base revolute
//! # RRR: each link's mass (default 1), centre of mass along it (default mid-link: the
//! # proximal link's from B_i, the distal link's from the elbow) and inertia about it
//! # (default a uniform bar's, m L²/12)
//! proximal_mass = 1.0         # and proximal_com, proximal_inertia
//! distal_mass = 1.0           # and distal_com, distal_inertia
//! elbow_damping = 0.0         # the elbow
//! # PRR: the slider carriage's mass and the distal link's (from the slider joint)
//! slider_mass = 1.0           # (default 1)
//! distal_mass = 1.0           # and distal_com, distal_inertia
//! slider_joint_damping = 0.0  # the slider's revolute
//! ```
//!
//! So a 3-RPR robot file reads with its dynamic parameters, and an all-RPR mechanism's file
//! is a 3-RPR robot file.
//!
//! Units are any consistent set; angles are radians. Keys are checked: a misspelt key, a key
//! of another kind (`proximal_length` on a PRR leg), an unknown `kind`, a value of the wrong
//! type, a missing required key or an invalid value ([`Mechanism::new`]'s rules: positive
//! lengths, `min < max`, distinct base joints and distinct platform joints, …) is a
//! [`FileError::Invalid`] naming the key (`leg[2].distal_length`) and its line; a missing key
//! is named by its path, at the line of its `[[leg]]` table.
//!
//! [`Mechanism::to_toml`] writes every key of each leg's kind, each number in the shortest
//! form that reads back to the same `f64`, so [`Mechanism::from_toml`] gives the mechanism
//! back bit for bit. A rail direction is normalised on reading ([`Leg::new`]); one already of
//! unit length to rounding — every direction the library writes — is kept bit for bit.

use super::{Doc, FileError, Place, Table, num, nums, read_text, write_text};
use crate::error::ModelError;
use crate::family::{Mechanism, MechanismInertia};
use crate::leg::{JointRange, Leg, LegInertia, LegKind, LinkInertia};
use crate::math::Vec2;
use crate::robot::{LegParameters, PlatformParameters};
use std::f64::consts::PI;
use std::path::Path;
use toml::de::DeValue;

use super::robot::ROBOT_FORMAT;

/// The kinds' names as the files write them.
const KINDS: [&str; 3] = ["RPR", "RRR", "PRR"];

/// The keys of an RPR leg besides `kind`, `base` and `platform`: its range, the 3-RPR's
/// slender cylinder and piston, their optional overrides, its joints' friction.
const RPR_KEYS: [&str; 12] = [
    "stroke",
    "cylinder_length",
    "cylinder_mass",
    "piston_length",
    "piston_mass",
    "cylinder_com",
    "cylinder_inertia",
    "piston_com",
    "piston_inertia",
    "actuator_damping",
    "base_damping",
    "platform_damping",
];
/// The keys of an RRR leg besides `kind`, `base` and `platform`.
const RRR_KEYS: [&str; 13] = [
    "proximal_length",
    "distal_length",
    "working_mode",
    "angle_range",
    "proximal_mass",
    "proximal_com",
    "proximal_inertia",
    "distal_mass",
    "distal_com",
    "distal_inertia",
    "actuator_damping",
    "elbow_damping",
    "platform_damping",
];
/// The keys of a PRR leg besides `kind`, `base` and `platform`.
const PRR_KEYS: [&str; 11] = [
    "rail_direction",
    "rail_range",
    "distal_length",
    "working_mode",
    "slider_mass",
    "distal_mass",
    "distal_com",
    "distal_inertia",
    "actuator_damping",
    "slider_joint_damping",
    "platform_damping",
];

/// The file key of a [`LegInertia`] field (as [`LegInertia::check`] names it) on a leg of
/// `kind`.
fn inertia_key(kind: &str, field: &str) -> Option<&'static str> {
    Some(match (kind, field) {
        ("RPR", "proximal.mass") => "cylinder_mass",
        ("RPR", "proximal.com") => "cylinder_com",
        ("RPR", "proximal.inertia") => "cylinder_inertia",
        ("RPR", "distal.mass") => "piston_mass",
        ("RPR", "distal.com") => "piston_com",
        ("RPR", "distal.inertia") => "piston_inertia",
        ("RPR", "passive_damping") => "base_damping",
        ("RRR", "proximal.mass") => "proximal_mass",
        ("RRR", "proximal.com") => "proximal_com",
        ("RRR", "proximal.inertia") => "proximal_inertia",
        ("RRR", "passive_damping") => "elbow_damping",
        ("PRR", "proximal.mass") => "slider_mass",
        ("PRR", "passive_damping") => "slider_joint_damping",
        (_, "distal.mass") => "distal_mass",
        (_, "distal.com") => "distal_com",
        (_, "distal.inertia") => "distal_inertia",
        (_, "actuator_damping") => "actuator_damping",
        (_, "platform_damping") => "platform_damping",
        _ => return None,
    })
}

fn kind_keys(kind: &str) -> &'static [&'static str] {
    match kind {
        "RRR" => &RRR_KEYS,
        "PRR" => &PRR_KEYS,
        _ => &RPR_KEYS,
    }
}

/// The key of a kind's range.
fn range_key(kind: &str) -> &'static str {
    match kind {
        "RRR" => "angle_range",
        "PRR" => "rail_range",
        _ => "stroke",
    }
}

/// The places of one leg's keys, to point a validation error of [`Mechanism::new`] at its
/// line (a key left out: its `[[leg]]` table's line).
struct LegPlaces {
    kind: &'static str,
    table: Place,
    fields: Vec<(&'static str, Place)>,
}

impl LegPlaces {
    /// The place of a field as the core names it after `legs[i].` (`distal_length`,
    /// `base.x`, `range`, `distal.mass`).
    fn of(&self, field: &str) -> Place {
        let field = match field {
            "range" => range_key(self.kind),
            f => inertia_key(self.kind, f).unwrap_or_else(|| f.split('.').next().unwrap_or(f)),
        };
        self.fields
            .iter()
            .find(|(k, _)| *k == field)
            .map_or_else(|| self.table.clone(), |(_, p)| p.clone())
    }
}

/// A required key: missing, it is named by its path at its table's line.
fn required<'d, 'i>(
    t: &Table<'d, 'i>,
    key: &'static str,
    kind: &str,
) -> Result<super::Item<'d, 'i>, FileError> {
    t.get(key).ok_or_else(|| {
        Place {
            key: t.key(key),
            line: t.line,
        }
        .error(format!("missing key (required for an {kind} leg)"))
    })
}

/// A working mode: the integer `+1` or `-1` (its value checked by [`Leg::new`]).
fn read_mode(t: &Table<'_, '_>) -> Result<i8, FileError> {
    let key = t.key("working_mode");
    let Some(item) = t.get("working_mode") else {
        return Ok(1);
    };
    let bad = |what: String| item.err(&key, format!("must be +1 or -1, got {what}"));
    match item.value {
        DeValue::Integer(i) => {
            let v = i64::from_str_radix(i.as_str(), i.radix())
                .map_err(|_| bad(i.as_str().to_string()))?;
            i8::try_from(v).map_err(|_| bad(v.to_string()))
        }
        _ => Err(bad(item.kind().to_string())),
    }
}

/// `[min, max]` as a range.
fn read_range(t: &Table<'_, '_>, key: &'static str) -> Result<Option<JointRange>, FileError> {
    Ok(t.numbers::<2>(key)?
        .map(|[min, max]| JointRange { min, max }))
}

/// A leg's mass properties and friction from its keys, each missing one at its default: a
/// link of length `L` and mass `m` (default 1) a uniform bar (centre `L/2`, inertia
/// `m L²/12`); an RPR leg's cylinder and piston the 3-RPR's bars of `cylinder_length`
/// (default 60), `cylinder_mass` (2), `piston_length` (30), `piston_mass` (1), whose centre
/// and inertia `cylinder_com`, `cylinder_inertia`, `piston_com`, `piston_inertia` override; a
/// PRR slider of `slider_mass` (1); no friction.
fn read_inertia(t: &Table<'_, '_>, kind: &str, leg: &LegKind) -> Result<LegInertia, FileError> {
    let get =
        |key: &'static str, default: f64| Ok::<_, FileError>(t.number(key)?.unwrap_or(default));
    let link =
        |mass: &'static str, com: &'static str, inertia: &'static str, length: f64, m0: f64| {
            let m = get(mass, m0)?;
            let bar = LinkInertia::bar(m, length);
            Ok::<_, FileError>(LinkInertia {
                mass: m,
                com: get(com, bar.com)?,
                inertia: get(inertia, bar.inertia)?,
            })
        };
    let positive = |key: &'static str, default: f64| {
        let v = get(key, default)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(t.place_of(key).error(format!("must be > 0, got {v}")))
        }
    };
    let (proximal, distal, passive) = match *leg {
        LegKind::Rrr {
            proximal_length: a,
            distal_length: b,
        } => (
            link("proximal_mass", "proximal_com", "proximal_inertia", a, 1.0)?,
            link("distal_mass", "distal_com", "distal_inertia", b, 1.0)?,
            "elbow_damping",
        ),
        LegKind::Prr {
            distal_length: b, ..
        } => (
            LinkInertia {
                mass: get("slider_mass", 1.0)?,
                com: 0.0,
                inertia: 0.0,
            },
            link("distal_mass", "distal_com", "distal_inertia", b, 1.0)?,
            "slider_joint_damping",
        ),
        LegKind::Rpr => {
            let d = LegParameters::default();
            let (d1, d2) = (
                positive("cylinder_length", d.cylinder_length)?,
                positive("piston_length", d.piston_length)?,
            );
            (
                link(
                    "cylinder_mass",
                    "cylinder_com",
                    "cylinder_inertia",
                    d1,
                    d.cylinder_mass,
                )?,
                link(
                    "piston_mass",
                    "piston_com",
                    "piston_inertia",
                    d2,
                    d.piston_mass,
                )?,
                "base_damping",
            )
        }
    };
    debug_assert!(kind_keys(kind).contains(&passive));
    Ok(LegInertia {
        proximal,
        distal,
        actuator_damping: get("actuator_damping", 0.0)?,
        passive_damping: get(passive, 0.0)?,
        platform_damping: get("platform_damping", 0.0)?,
    })
}

/// Read one `[[leg]]` table: the leg as given (not yet checked: [`Mechanism::new`] checks and
/// normalises it, once), its mass properties and where its keys are.
fn read_leg(t: &Table<'_, '_>) -> Result<(Leg, LegInertia, LegPlaces), FileError> {
    let kind = t.choice("kind", &KINDS)?.unwrap_or("RPR");
    // A key of another kind is named as such (before `finish` would call it unknown).
    let own = kind_keys(kind);
    for key in KINDS.iter().flat_map(|k| kind_keys(k)) {
        if !own.contains(key) && t.has(key) {
            let owners: Vec<&str> = KINDS
                .iter()
                .copied()
                .filter(|k| kind_keys(k).contains(key))
                .collect();
            let item = t.get(key).expect("present");
            return Err(item.err(
                &t.key(key),
                format!(
                    "is a key of an {} leg, and this leg is {kind} (its keys: kind, base, \
                     platform, {})",
                    owners.join(" or "),
                    own.join(", ")
                ),
            ));
        }
    }
    let base = required(t, "base", kind)?.numbers::<2>(&t.key("base"))?;
    let platform = required(t, "platform", kind)?.numbers::<2>(&t.key("platform"))?;
    let (leg_kind, working_mode, range) = match kind {
        "RRR" => {
            let a = required(t, "proximal_length", kind)?.number(&t.key("proximal_length"))?;
            let b = required(t, "distal_length", kind)?.number(&t.key("distal_length"))?;
            let mode = read_mode(t)?;
            let r = read_range(t, "angle_range")?.unwrap_or(JointRange { min: -PI, max: PI });
            let k = LegKind::Rrr {
                proximal_length: a,
                distal_length: b,
            };
            (k, mode, r)
        }
        "PRR" => {
            let d = required(t, "rail_direction", kind)?.numbers::<2>(&t.key("rail_direction"))?;
            let r = required(t, "rail_range", kind)?.numbers::<2>(&t.key("rail_range"))?;
            let b = required(t, "distal_length", kind)?.number(&t.key("distal_length"))?;
            let mode = read_mode(t)?;
            let k = LegKind::Prr {
                rail_direction: Vec2::new(d[0], d[1]),
                distal_length: b,
            };
            (
                k,
                mode,
                JointRange {
                    min: r[0],
                    max: r[1],
                },
            )
        }
        _ => {
            let r = read_range(t, "stroke")?.unwrap_or(JointRange {
                min: 30.0,
                max: 90.0,
            });
            (LegKind::Rpr, 1, r)
        }
    };
    let inertia = read_inertia(t, kind, &leg_kind)?;
    let fields: Vec<(&'static str, Place)> = ["kind", "base", "platform"]
        .iter()
        .chain(own.iter())
        .map(|k| (*k, t.place_of(k)))
        .collect();
    let leg = Leg {
        kind: leg_kind,
        base: Vec2::new(base[0], base[1]),
        platform: Vec2::new(platform[0], platform[1]),
        working_mode,
        range,
    };
    let places = LegPlaces {
        kind,
        table: t.place(),
        fields,
    };
    Ok((leg, inertia, places))
}

/// Point a validation error of [`Mechanism::new`] at the key it comes from: the core names
/// fields `legs[1].distal_length`, `legs[0].base.x`, `base[2].y`.
fn model_error(
    e: &ModelError,
    legs: &[LegPlaces],
    root: &Table<'_, '_>,
    platform: &[(&str, Place)],
    gravity: &Place,
) -> FileError {
    let root_place = || root.place();
    let index = |s: &str| -> Option<usize> {
        let a = s.find('[')?;
        let b = s[a..].find(']')? + a;
        s[a + 1..b].parse().ok().filter(|i: &usize| *i < legs.len())
    };
    let field_place = |argument: &str| -> Place {
        if let Some(rest) = argument.strip_prefix("legs[") {
            if let (Some(i), Some((_, f))) = (index(argument), rest.split_once('.')) {
                return legs[i].of(f);
            }
        }
        if let Some(f) = argument.strip_prefix("platform.") {
            return platform
                .iter()
                .find(|(k, _)| *k == f)
                .map_or_else(root_place, |(_, p)| p.clone());
        }
        if argument.starts_with("gravity") {
            return gravity.clone();
        }
        for field in ["base", "platform"] {
            if argument.starts_with(&format!("{field}[")) {
                if let Some(i) = index(argument) {
                    return legs[i].of(field);
                }
            }
        }
        root.place()
    };
    match e {
        ModelError::NonFinite { argument, value } => {
            field_place(argument).error(format!("must be finite, got {value}"))
        }
        ModelError::OutOfDomain {
            argument,
            value,
            limit,
        } => field_place(argument).error(format!(
            "{value:e} is outside the accepted domain |value| <= {limit:e}"
        )),
        ModelError::TooSmall {
            argument,
            value,
            min,
        } => {
            let what = if argument.ends_with("rail_direction") {
                "its length "
            } else {
                ""
            };
            field_place(argument).error(format!(
                "{what}{value:e} is below the accepted minimum {min:e}"
            ))
        }
        ModelError::NotPositive { argument, value } => {
            let what = if argument.ends_with("rail_direction") {
                "must have a non-zero length"
            } else {
                "must be > 0"
            };
            field_place(argument).error(format!("{what}, got {value}"))
        }
        ModelError::Negative { argument, value } => {
            field_place(argument).error(format!("must be >= 0, got {value}"))
        }
        ModelError::CoincidentAnchors {
            argument,
            i,
            j,
            distance,
        } if *j < legs.len() => legs[*j].of(argument).error(format!(
            "coincides with leg[{i}].{argument} (distance {distance:e}): the {argument} joints \
             must be distinct"
        )),
        ModelError::InvalidWorkingMode { leg, kind, value } if *leg < legs.len() => legs[*leg]
            .of("working_mode")
            .error(format!("must be +1 or -1 (an {kind} leg), got {value}")),
        ModelError::InvalidRange {
            leg,
            kind,
            min,
            max,
        } if *leg < legs.len() => {
            let need = match *kind {
                "RPR" => "0 <= min < max",
                "RRR" => "min < max and max - min <= 2π",
                _ => "min < max",
            };
            legs[*leg]
                .of("range")
                .error(format!("need {need}, got [{min}, {max}]"))
        }
        other => root.place().error(other.to_string()),
    }
}

/// Read a mechanism from the file's top-level table.
fn mechanism_from_table(t: &Table<'_, '_>) -> Result<Mechanism, FileError> {
    match t.get("rpr3_robot") {
        Some(v) => {
            let n = v.count(&t.key("rpr3_robot"))?;
            if n != ROBOT_FORMAT {
                return Err(t.place_of("rpr3_robot").error(format!(
                    "format version {n}; this rpr3 reads version {ROBOT_FORMAT}"
                )));
            }
        }
        None => {
            return Err(t.place().error(format!(
                "missing key `rpr3_robot` (the format version, {ROBOT_FORMAT}): is this a robot file?"
            )));
        }
    }
    let mut inertia = MechanismInertia {
        platform: PlatformParameters::default(),
        legs: [LegInertia::default(); 3],
        gravity: Vec2::zeros(),
    };
    if let Some(g) = t.numbers::<2>("gravity")? {
        inertia.gravity = Vec2::new(g[0], g[1]);
    }
    let mut platform_places = Vec::new();
    if let Some(p) = t.table("platform")? {
        if let Some(m) = p.number("mass")? {
            inertia.platform.mass = m;
        }
        if let Some(i) = p.number("inertia")? {
            inertia.platform.inertia = i;
        }
        platform_places = vec![
            ("mass", p.place_of("mass")),
            ("inertia", p.place_of("inertia")),
        ];
        p.finish()?;
    }
    let legs_item = t.get("leg").ok_or_else(|| {
        t.place()
            .error("missing the three [[leg]] tables (the joints of each leg)")
    })?;
    let items = legs_item.array(&t.key("leg"))?;
    if items.len() != 3 {
        return Err(Place {
            key: t.key("leg"),
            line: items.get(3).map_or(legs_item.line, |l| l.line),
        }
        .error(format!(
            "a planar 3-DOF parallel mechanism has exactly 3 legs: found {} [[leg]] tables",
            items.len()
        )));
    }
    let mut legs = Vec::with_capacity(3);
    let mut places = Vec::with_capacity(3);
    for (i, item) in items.iter().enumerate() {
        let key = format!("{}[{i}]", t.key("leg"));
        let lt = item.table(&key)?;
        let (leg, leg_inertia, p) = read_leg(&lt)?;
        lt.finish()?;
        legs.push(leg);
        inertia.legs[i] = leg_inertia;
        places.push(p);
    }
    let legs: [Leg; 3] = [legs[0], legs[1], legs[2]];
    let gravity = t.place_of("gravity");
    Mechanism::new(legs)
        .and_then(|m| m.with_inertia(inertia))
        .map_err(|e| model_error(&e, &places, t, &platform_places, &gravity))
}

/// A leg's mass and friction keys ([`read_inertia`]'s), every one written. An RPR leg's
/// cylinder and piston are written as the 3-RPR's bars (`cylinder_length = 2·com`), with the
/// override keys only where the link is not that bar (so a 3-RPR's file stays a 3-RPR robot
/// file).
fn write_inertia(s: &mut String, kind: &LegKind, l: &LegInertia) {
    let mut key =
        |k: &str, v: f64, what: &str| s.push_str(&format!("{k} = {}  # {what}\n", num(v)));
    let link =
        |key: &mut dyn FnMut(&str, f64, &str), prefix: &str, link: &LinkInertia, what: &str| {
            key(
                &format!("{prefix}_mass"),
                link.mass,
                &format!("{what}'s mass [mass]"),
            );
            key(
                &format!("{prefix}_com"),
                link.com,
                &format!("{what}'s centre of mass along it [length]"),
            );
            key(
                &format!("{prefix}_inertia"),
                link.inertia,
                &format!("{what}'s inertia about its centre of mass [mass length^2]"),
            );
        };
    let passive = match kind {
        LegKind::Rpr => {
            for (prefix, link, what) in [
                ("cylinder", &l.proximal, "cylinder, from B"),
                ("piston", &l.distal, "piston, from the platform joint"),
            ] {
                let length = 2.0 * link.com;
                key(
                    &format!("{prefix}_length"),
                    length,
                    &format!("the slender {what} [length]"),
                );
                key(
                    &format!("{prefix}_mass"),
                    link.mass,
                    &format!("the {prefix}'s mass [mass]"),
                );
                if LinkInertia::bar(link.mass, length) != *link {
                    key(
                        &format!("{prefix}_com"),
                        link.com,
                        &format!("the {prefix}'s centre of mass [length]"),
                    );
                    key(
                        &format!("{prefix}_inertia"),
                        link.inertia,
                        &format!("the {prefix}'s inertia about its centre of mass [mass length^2]"),
                    );
                }
            }
            "base_damping"
        }
        LegKind::Rrr { .. } => {
            link(
                &mut key,
                "proximal",
                &l.proximal,
                "the proximal link (from B)",
            );
            link(
                &mut key,
                "distal",
                &l.distal,
                "the distal link (from the elbow)",
            );
            "elbow_damping"
        }
        LegKind::Prr { .. } => {
            key(
                "slider_mass",
                l.proximal.mass,
                "the slider carriage's mass [mass]",
            );
            link(
                &mut key,
                "distal",
                &l.distal,
                "the distal link (from the slider joint)",
            );
            "slider_joint_damping"
        }
    };
    key(
        "actuator_damping",
        l.actuator_damping,
        "viscous, actuated joint [effort/rate]",
    );
    key(
        passive,
        l.passive_damping,
        "viscous, the leg's other passive joint [torque/(rad/s)]",
    );
    key(
        "platform_damping",
        l.platform_damping,
        "viscous, platform revolute [torque/(rad/s)]",
    );
}

impl Mechanism {
    /// Read a robot file's text as a member of the family (the format is in
    /// [`crate::files::mechanism`]); a 3-RPR robot file reads as an all-RPR mechanism.
    ///
    /// ```
    /// use rpr3_core::{Mechanism, Robot};
    /// let m = Mechanism::reference_rrr();
    /// assert_eq!(Mechanism::from_toml(&m.to_toml()).unwrap(), m);
    /// let r = Robot::reference();
    /// assert_eq!(Mechanism::from_toml(&r.to_toml()).unwrap(), Mechanism::from_robot(&r));
    /// let bad = m.to_toml().replacen("distal_length = 35.0", "distal_length = -1.0", 1);
    /// let e = Mechanism::from_toml(&bad).unwrap_err();
    /// assert_eq!(e.key(), Some("leg[0].distal_length"));
    /// ```
    pub fn from_toml(text: &str) -> Result<Mechanism, FileError> {
        let doc = Doc::parse(text)?;
        let root = doc.root();
        let m = mechanism_from_table(&root)?;
        root.finish()?;
        Ok(m)
    }

    /// Read a robot file as a member of the family; errors name the file, the key and the
    /// line.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Mechanism, FileError> {
        let path = path.as_ref();
        Self::from_toml(&read_text(path)?).map_err(|e| e.in_file(path))
    }

    /// The robot file's text: every key of each leg's kind, every number written so that
    /// [`Mechanism::from_toml`] gives this mechanism back exactly (shortest round-trip decimal
    /// form), with each key's meaning and unit in a comment. An all-RPR mechanism's file is a
    /// 3-RPR robot file too ([`Robot::from_toml`](crate::Robot::from_toml) reads it, the
    /// dynamic parameters at their defaults).
    pub fn to_toml(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "# rpr3 robot file: a planar 3-DOF parallel mechanism, {} (per leg: its kind\n\
             # RPR, RRR or PRR, base joint, platform joint, link lengths, working mode and\n\
             # the range of its actuated coordinate). Units: any consistent length unit;\n\
             # angles in radians.\n",
            self.architecture()
        ));
        s.push_str(&format!("rpr3_robot = {ROBOT_FORMAT}\n"));
        let inertia = self.inertia();
        s.push_str(&format!(
            "gravity = {}  # in the base plane [length/s^2]\n\n[platform]\n",
            nums(&[inertia.gravity.x, inertia.gravity.y])
        ));
        s.push_str(&format!(
            "mass = {}  # at the platform frame's origin [mass]\n",
            num(inertia.platform.mass)
        ));
        s.push_str(&format!(
            "inertia = {}  # about the platform frame's origin [mass length^2]\n",
            num(inertia.platform.inertia)
        ));
        for (i, l) in self.legs().iter().enumerate() {
            let n = i + 1;
            s.push_str(&format!("\n[[leg]]  # leg[{i}]\n"));
            s.push_str(&format!("kind = \"{}\"\n", l.kind.name()));
            s.push_str(&format!(
                "base = {}  # base joint B_{n}, base frame [length]\n",
                nums(&[l.base.x, l.base.y])
            ));
            s.push_str(&format!(
                "platform = {}  # platform joint P_{n}, platform frame [length]\n",
                nums(&[l.platform.x, l.platform.y])
            ));
            let range = nums(&[l.range.min, l.range.max]);
            match l.kind {
                LegKind::Rpr => {
                    s.push_str(&format!(
                        "stroke = {range}  # min, max leg length q_{n} [length]\n"
                    ));
                }
                LegKind::Rrr {
                    proximal_length,
                    distal_length,
                } => {
                    s.push_str(&format!(
                        "proximal_length = {}  # a_{n}, B_{n} to the elbow E_{n} [length]\n",
                        num(proximal_length)
                    ));
                    s.push_str(&format!(
                        "distal_length = {}  # b_{n}, E_{n} to the platform joint C_{n} [length]\n",
                        num(distal_length)
                    ));
                    s.push_str(&format!(
                        "working_mode = {}  # sign of the z of (E_{n} - B_{n}) x (C_{n} - E_{n})\n",
                        l.working_mode
                    ));
                    s.push_str(&format!(
                        "angle_range = {range}  # min, max base angle theta_{n} from the base x axis [rad]\n"
                    ));
                }
                LegKind::Prr {
                    rail_direction,
                    distal_length,
                } => {
                    s.push_str(&format!(
                        "rail_direction = {}  # unit d_{n}, slider S_{n} = B_{n} + s_{n} d_{n}, base frame\n",
                        nums(&[rail_direction.x, rail_direction.y])
                    ));
                    s.push_str(&format!(
                        "rail_range = {range}  # min, max slider position s_{n} [length]\n"
                    ));
                    s.push_str(&format!(
                        "distal_length = {}  # b_{n}, S_{n} to the platform joint C_{n} [length]\n",
                        num(distal_length)
                    ));
                    s.push_str(&format!(
                        "working_mode = {}  # sign of (C_{n} - S_{n}).d_{n}\n",
                        l.working_mode
                    ));
                }
            }
            write_inertia(&mut s, &l.kind, &inertia.legs[i]);
        }
        s
    }

    /// Write [`Mechanism::to_toml`] to a file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), FileError> {
        write_text(path.as_ref(), &self.to_toml())
    }
}
