//! Reading a log back: the signals as columns, the events, the metadata; a truncated file
//! (a run killed half-way) gives back every finished chunk.

use super::LogError;
use super::channels::{CHANNELS, EVENTS, Payload, SIGNALS, channel_of};
use super::signals::Kind;
use crate::math::Vec3;
use foxglove::messages::Log;
use mcap::read::Options;
use std::collections::BTreeMap;
use std::path::Path;

/// One signal: `rows × width` numbers, row-major (a row per step). A value a step did not
/// have, or had non-finite, is NaN; booleans are 0 and 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// Numbers per step: 1 (a scalar), 3 (a pose, a value per leg), 6 (a planar vector per leg).
    pub width: usize,
    /// The values, `rows × width`.
    pub values: Vec<f64>,
}

impl Signal {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.values.len() / self.width
    }
    /// Row `k`.
    pub fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.width..(k + 1) * self.width]
    }
}

/// Severity of an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventLevel {
    /// Debug.
    Debug,
    /// Information (a state left, the normal end).
    Info,
    /// Warning (near a singularity, a leg outside its stroke, a force limit, a non-finite value).
    Warning,
    /// Error (an abnormal end).
    Error,
}

impl EventLevel {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            EventLevel::Debug => "debug",
            EventLevel::Info => "info",
            EventLevel::Warning => "warning",
            EventLevel::Error => "error",
        }
    }
}

/// An event read back from `/rpr/events`.
#[derive(Debug, Clone, PartialEq)]
pub struct LogEvent {
    /// Time (s).
    pub t: f64,
    /// Severity.
    pub level: EventLevel,
    /// Text.
    pub message: String,
}

/// A log read back.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LogData {
    /// The signals by name (`t`, `pose`, `leg_lengths`, … — the names of
    /// [`Trajectory`](crate::Trajectory)'s fields where they exist), one row per step.
    pub signals: BTreeMap<String, Signal>,
    /// The events, in time order.
    pub events: Vec<LogEvent>,
    /// The metadata records (`rpr3`: the robot, the length scale; `rpr3.run`: steps, outcome).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages per topic.
    pub topics: BTreeMap<String, u64>,
    /// Whether the file is whole: summary, footer and end magic present, every chunk intact.
    pub complete: bool,
    /// Why reading stopped before the end of the data (a file cut short), if it did.
    pub stopped: Option<String>,
}

impl LogData {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.t().len()
    }
    /// Whether no step was read.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Time of each step.
    pub fn t(&self) -> &[f64] {
        self.signals.get("t").map(|s| &s.values[..]).unwrap_or(&[])
    }
    /// A signal by name.
    pub fn get(&self, name: &str) -> Option<&Signal> {
        self.signals.get(name)
    }
    /// A signal of width 3 as vectors.
    pub fn vec3(&self, name: &str) -> Option<Vec<Vec3>> {
        let s = self.signals.get(name).filter(|s| s.width == 3)?;
        Some(
            s.values
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2]))
                .collect(),
        )
    }
    /// A signal of width 1.
    pub fn scalars(&self, name: &str) -> Option<&[f64]> {
        self.signals
            .get(name)
            .filter(|s| s.width == 1)
            .map(|s| &s.values[..])
    }
}

fn number(v: Option<&serde_json::Value>) -> f64 {
    v.and_then(|v| v.as_f64()).unwrap_or(f64::NAN)
}

fn flag(v: Option<&serde_json::Value>) -> f64 {
    match v.and_then(|v| v.as_bool()) {
        Some(true) => 1.0,
        Some(false) => 0.0,
        None => f64::NAN,
    }
}

/// Append the numbers of `v` in the shape of `kind` to `out` (NaN where missing).
fn extract(out: &mut Vec<f64>, kind: Kind, v: Option<&serde_json::Value>) {
    let idx = |i: usize| v.and_then(|v| v.get(i));
    match kind {
        Kind::Scalar => out.push(number(v)),
        Kind::Flag => out.push(flag(v)),
        Kind::Triple => out.extend((0..3).map(|i| number(idx(i)))),
        Kind::Flags => out.extend((0..3).map(|i| flag(idx(i)))),
        Kind::Pose => out.extend(
            ["x", "y", "phi"]
                .iter()
                .map(|k| number(v.and_then(|v| v.get(*k)))),
        ),
        Kind::Pairs => {
            for i in 0..3 {
                out.push(number(idx(i).and_then(|p| p.get("x"))));
                out.push(number(idx(i).and_then(|p| p.get("y"))));
            }
        }
    }
}

/// An error unless `buf` starts with the MCAP magic.
pub(crate) fn check_magic(buf: &[u8]) -> Result<(), LogError> {
    if buf.len() < mcap::MAGIC.len() || &buf[..mcap::MAGIC.len()] != mcap::MAGIC {
        return Err(LogError::Format(if buf.is_empty() {
            "an empty file is not an MCAP file".into()
        } else {
            "not an MCAP file (no magic)".into()
        }));
    }
    Ok(())
}

/// The largest ratio of a chunk's uncompressed to compressed size accepted (lz4 reaches about
/// 255; rpr3's logs about 3 to 5, and 80 with zstd when every step is the same): a damaged
/// size field must not make the reader allocate more.
const MAX_CHUNK_RATIO: u64 = 1024;

/// The length of the prefix of `buf` (an MCAP file) whose chunks declare sane sizes, and why
/// it stops short of the data's end, if it does. Walks the records (opcode, length, body) of the
/// data section without decompressing; stops at the data end record.
pub(crate) fn sane_prefix(buf: &[u8]) -> (usize, Option<String>) {
    const CHUNK: u8 = 0x06;
    const DATA_END: u8 = 0x0F;
    let mut pos = mcap::MAGIC.len();
    let u64_at = |at: usize| -> Option<u64> {
        buf.get(at..at.checked_add(8)?)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
    };
    while pos < buf.len() {
        let (Some(&op), Some(len)) = (buf.get(pos), u64_at(pos + 1)) else {
            return (buf.len(), None); // a cut-off record: the reader stops there itself
        };
        if op == DATA_END {
            return (buf.len(), None);
        }
        let body = pos + 9;
        let Some(end) = usize::try_from(len).ok().and_then(|l| body.checked_add(l)) else {
            return (buf.len(), None);
        };
        if op == CHUNK && end <= buf.len() {
            let uncompressed = u64_at(body + 16).unwrap_or(0);
            let compressed = len.saturating_sub(40);
            if uncompressed > MAX_CHUNK_RATIO.saturating_mul(compressed) + (1 << 16)
                || uncompressed > 1 << 32
            {
                return (
                    pos,
                    Some(format!(
                        "the chunk at byte {pos} claims {uncompressed} uncompressed bytes from {compressed}: damaged"
                    )),
                );
            }
        }
        pos = end;
    }
    (buf.len(), None)
}

/// Read the log at `path` (see [`read_log_bytes`]).
pub fn read_log(path: impl AsRef<Path>) -> Result<LogData, LogError> {
    read_log_bytes(&std::fs::read(path)?)
}

/// Read a log from its bytes: every signal message in file order (a `/rpr/platform` message
/// opens a step), the events, the metadata. A file cut short (no summary) is read up to its
/// last intact chunk and flagged `complete = false`, with the reason in `stopped`; a damaged
/// file that claims to be whole is an error.
pub fn read_log_bytes(buf: &[u8]) -> Result<LogData, LogError> {
    check_magic(buf)?;
    let mut data = LogData {
        complete: matches!(mcap::Summary::read(buf), Ok(Some(_))),
        ..Default::default()
    };
    for rec in mcap::read::LinearReader::new_with_options(buf, Options::IgnoreEndMagic.into())? {
        match rec {
            Ok(mcap::records::Record::Metadata(m)) => {
                data.metadata.insert(m.name, m.metadata);
            }
            Ok(_) => {}
            Err(_) => break,
        }
    }
    if !data.metadata.contains_key("rpr3") {
        return Err(LogError::Format(
            "no rpr3 metadata record: not written by rpr3".into(),
        ));
    }
    let (sane, damage) = sane_prefix(buf);
    if let Some(d) = damage {
        if data.complete {
            return Err(LogError::Format(format!(
                "damaged data in a complete file: {d}"
            )));
        }
        data.stopped = Some(d);
    }
    let buf = &buf[..sane];
    let mut columns: BTreeMap<&'static str, (usize, Vec<f64>)> = BTreeMap::new();
    let mut rows = 0usize;
    for m in Messages::new(buf) {
        let m = match m {
            Ok(m) => m,
            Err(e) if data.complete => {
                return Err(LogError::Format(format!(
                    "damaged data in a complete file: {e}"
                )));
            }
            Err(e) => {
                data.stopped = Some(e.to_string());
                break;
            }
        };
        let topic = m.channel.topic.as_str();
        *data.topics.entry(topic.to_string()).or_insert(0) += 1;
        let Some(c) = channel_of(topic) else {
            continue;
        };
        if c == EVENTS {
            if let Ok(log) = <Log as prost::Message>::decode(&m.data[..]) {
                let level = match log.level {
                    1 => EventLevel::Debug,
                    3 => EventLevel::Warning,
                    4 | 5 => EventLevel::Error,
                    _ => EventLevel::Info,
                };
                data.events.push(LogEvent {
                    t: m.log_time as f64 * 1e-9,
                    level,
                    message: log.message,
                });
            }
            continue;
        }
        let Payload::Signal(table) = CHANNELS[c].payload else {
            continue;
        };
        let Ok(value) = serde_json::from_slice::<serde_json::Value>(&m.data) else {
            continue;
        };
        if c == SIGNALS {
            rows += 1;
        } else if rows == 0 {
            continue;
        }
        let row = rows - 1;
        let flagged = |key: &str| {
            value
                .get("nonfinite")
                .and_then(|v| v.as_array())
                .is_some_and(|a| a.iter().any(|k| k.as_str() == Some(key)))
        };
        for field in table.fields {
            let w = field.kind.width();
            if !columns.contains_key(field.signal)
                && value.get(field.key).is_none()
                && !flagged(field.key)
                && field.signal != "t"
            {
                continue; // a signal appears once a step has it
            }
            let (_, col) = columns
                .entry(field.signal)
                .or_insert_with(|| (w, Vec::new()));
            if col.len() > row * w {
                continue; // a second message for the same step: keep the first
            }
            col.resize(row * w, f64::NAN);
            if field.signal == "t" && value.get("t").is_none() {
                col.push(m.log_time as f64 * 1e-9);
            } else {
                extract(col, field.kind, value.get(field.key));
            }
        }
    }
    for (name, (w, mut col)) in columns {
        col.resize(rows * w, f64::NAN);
        data.signals.insert(
            name.to_string(),
            Signal {
                width: w,
                values: col,
            },
        );
    }
    Ok(data)
}

/// The largest record accepted (inside a chunk too): a damaged length field must not make the
/// reader allocate more. rpr3's largest records (a schema, a chunk) are well below it.
const RECORD_LIMIT: usize = 64 << 20;

/// A channel as a log declares it.
#[derive(Debug)]
pub(crate) struct ChannelInfo {
    pub topic: String,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
    /// `(name, encoding, data)`.
    pub schema: Option<(String, String, Vec<u8>)>,
}

/// A message read linearly.
#[derive(Debug)]
pub(crate) struct RawMessage {
    pub channel: std::sync::Arc<ChannelInfo>,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// Every message of an MCAP file in file order, chunks decompressed and their CRCs checked,
/// every record (inside chunks too) at most [`RECORD_LIMIT`] bytes; ends at the first damaged
/// record with its error. Also gathers the header and the metadata records on the way.
pub(crate) struct Messages<'a> {
    buf: &'a [u8],
    reader: mcap::sans_io::LinearReader,
    schemas: std::collections::HashMap<u16, (String, String, Vec<u8>)>,
    channels: std::collections::HashMap<u16, std::sync::Arc<ChannelInfo>>,
    /// The header's `(profile, library)`.
    pub header: Option<(String, String)>,
    /// The metadata records so far.
    pub metadata: Vec<mcap::records::Metadata>,
    failed: bool,
}

impl<'a> Messages<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        let options = mcap::sans_io::LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(RECORD_LIMIT);
        Self {
            buf,
            reader: mcap::sans_io::LinearReader::new_with_options(options),
            schemas: Default::default(),
            channels: Default::default(),
            header: None,
            metadata: Vec::new(),
            failed: false,
        }
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<RawMessage, mcap::McapError>;

    fn next(&mut self) -> Option<Self::Item> {
        use mcap::records::Record;
        if self.failed {
            return None;
        }
        while let Some(event) = self.reader.next_event() {
            let record = match event {
                Ok(mcap::sans_io::LinearReadEvent::ReadRequest(need)) => {
                    let len = need.min(self.buf.len());
                    self.reader.insert(len).copy_from_slice(&self.buf[..len]);
                    self.reader.notify_read(len);
                    self.buf = &self.buf[len..];
                    continue;
                }
                Ok(mcap::sans_io::LinearReadEvent::Record { data, opcode }) => {
                    mcap::parse_record(opcode, data).map(|r| r.into_owned())
                }
                Err(e) => Err(e),
            };
            match record {
                Err(e) => {
                    self.failed = true;
                    return Some(Err(e));
                }
                Ok(Record::Header(h)) => self.header = Some((h.profile, h.library)),
                Ok(Record::Metadata(m)) => self.metadata.push(m),
                Ok(Record::Schema { header, data }) => {
                    self.schemas
                        .insert(header.id, (header.name, header.encoding, data.into_owned()));
                }
                Ok(Record::Channel(c)) => {
                    let schema = self.schemas.get(&c.schema_id).cloned();
                    self.channels.entry(c.id).or_insert_with(|| {
                        std::sync::Arc::new(ChannelInfo {
                            topic: c.topic,
                            message_encoding: c.message_encoding,
                            metadata: c.metadata,
                            schema,
                        })
                    });
                }
                Ok(Record::Message { header, data }) => {
                    let Some(channel) = self.channels.get(&header.channel_id).cloned() else {
                        self.failed = true;
                        return Some(Err(mcap::McapError::UnknownChannel(
                            header.sequence,
                            header.channel_id,
                        )));
                    };
                    return Some(Ok(RawMessage {
                        channel,
                        sequence: header.sequence,
                        log_time: header.log_time,
                        publish_time: header.publish_time,
                        data: data.into_owned(),
                    }));
                }
                Ok(Record::DataEnd(_)) => return None,
                Ok(_) => {}
            }
        }
        None
    }
}
