//! The channel table: every MCAP topic a log (and the live view) has, its schema and its
//! encoding — the one place a topic name is written. The logger, the reader, the live server and
//! the repair all follow it; a channel's number is its index here.

use super::signals::{self, SignalTopic};
use foxglove::Encode;
use foxglove::messages::{FrameTransforms, Log, SceneUpdate};

/// What a channel carries.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Payload {
    /// `foxglove.FrameTransforms` (protobuf).
    Transforms,
    /// `foxglove.SceneUpdate` (protobuf).
    Scene,
    /// `foxglove.Log` (protobuf): the events.
    Events,
    /// A signal topic: JSON with its JSON Schema.
    Signal(&'static SignalTopic),
}

/// One channel: its topic and what it carries.
#[derive(Debug)]
pub(crate) struct Channel {
    /// The topic.
    pub topic: &'static str,
    /// What it carries.
    pub payload: Payload,
}

/// `/tf`: `world → base`, `base → platform`, every step.
pub(crate) const TF: usize = 0;
/// `/scene/base`: the fixed base, once.
pub(crate) const SCENE_BASE: usize = 1;
/// `/scene/mechanism`: the legs, the platform, the reference outline, every step.
pub(crate) const SCENE_MECHANISM: usize = 2;
/// `/rpr/events`: the events.
pub(crate) const EVENTS: usize = 3;
/// The first signal channel; the signal channels follow in the order a step writes them
/// (`/rpr/platform` first: it opens a step for the reader).
pub(crate) const SIGNALS: usize = 4;

const fn channel(topic: &'static str, payload: Payload) -> Channel {
    Channel { topic, payload }
}

const fn signal(topic: &'static str, table: &'static SignalTopic) -> Channel {
    channel(topic, Payload::Signal(table))
}

/// Every channel, by number.
pub(crate) const CHANNELS: &[Channel] = &[
    channel("/tf", Payload::Transforms),
    channel("/scene/base", Payload::Scene),
    channel("/scene/mechanism", Payload::Scene),
    channel("/rpr/events", Payload::Events),
    signal("/rpr/platform", &signals::PLATFORM),
    signal("/rpr/reference", &signals::REFERENCE),
    signal("/rpr/legs", &signals::LEGS),
    signal("/rpr/error", &signals::ERROR),
    signal("/rpr/jacobian", &signals::JACOBIAN),
    signal("/rpr/dynamics", &signals::DYNAMICS),
    signal("/rpr/limits", &signals::LIMITS),
];

/// The signal channels: `(channel number, topic, its table)`, in step order.
pub(crate) fn signal_topics() -> impl Iterator<Item = (usize, &'static str, &'static SignalTopic)> {
    CHANNELS
        .iter()
        .enumerate()
        .filter_map(|(c, ch)| match ch.payload {
            Payload::Signal(t) => Some((c, ch.topic, t)),
            _ => None,
        })
}

/// The channel of a topic.
pub(crate) fn channel_of(topic: &str) -> Option<usize> {
    CHANNELS.iter().position(|c| c.topic == topic)
}

/// A channel's schema: `(name, encoding, data)`, and its message encoding.
pub(crate) struct Described {
    pub topic: &'static str,
    pub schema_name: String,
    pub schema_encoding: &'static str,
    pub schema: Vec<u8>,
    pub message_encoding: &'static str,
}

/// The schema and encodings of channel `c`.
pub(crate) fn describe(c: usize) -> Described {
    fn proto<T: Encode>(topic: &'static str) -> Described {
        let s = T::get_schema().expect("foxglove's well-known types carry their schema");
        Described {
            topic,
            schema_name: s.name,
            schema_encoding: "protobuf",
            schema: s.data.into_owned(),
            message_encoding: "protobuf",
        }
    }
    let ch = &CHANNELS[c];
    match ch.payload {
        Payload::Transforms => proto::<FrameTransforms>(ch.topic),
        Payload::Scene => proto::<SceneUpdate>(ch.topic),
        Payload::Events => proto::<Log>(ch.topic),
        Payload::Signal(t) => Described {
            topic: ch.topic,
            schema_name: t.schema.to_string(),
            schema_encoding: "jsonschema",
            schema: signals::json_schema(t).into_bytes(),
            message_encoding: "json",
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_consistent() {
        let names: Vec<_> = CHANNELS.iter().map(|c| c.topic).collect();
        let mut unique = names.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "topics are unique");
        assert!(matches!(CHANNELS[TF].payload, Payload::Transforms));
        assert!(matches!(CHANNELS[SCENE_BASE].payload, Payload::Scene));
        assert!(matches!(CHANNELS[SCENE_MECHANISM].payload, Payload::Scene));
        assert!(matches!(CHANNELS[EVENTS].payload, Payload::Events));
        let signals: Vec<_> = signal_topics().map(|(c, _, _)| c).collect();
        assert_eq!(signals, (SIGNALS..CHANNELS.len()).collect::<Vec<_>>());
        // The first signal topic opens a step: it has the time.
        let (_, _, first) = signal_topics().next().unwrap();
        assert!(first.fields.iter().any(|f| f.key == "t"));
        for (c, topic) in names.iter().enumerate() {
            assert_eq!(channel_of(topic), Some(c));
            assert_eq!(describe(c).topic, *topic);
        }
        assert!(
            CHANNELS.len() < u8::MAX as usize,
            "a channel number fits a batch entry"
        );
    }
}
