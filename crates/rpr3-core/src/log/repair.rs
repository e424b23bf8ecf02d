//! Repair of a log cut short (a process killed half-way): its finished chunks rewritten into a
//! complete, indexed MCAP file — summary, chunk and message indexes, statistics, footer — that
//! a seeking reader such as Foxglove's opens.

use super::LogError;
use super::read::{ChannelInfo, Messages, check_magic, sane_prefix};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// What [`repair_log`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RepairReport {
    /// The file was already complete: nothing was written.
    pub already_complete: bool,
    /// Messages kept (every message of every finished chunk).
    pub messages: u64,
    /// Steps kept (`/rpr/platform` messages).
    pub steps: u64,
    /// Chunks of the repaired file.
    pub chunks: u64,
    /// Size of the damaged file.
    pub bytes_in: u64,
    /// Size of the repaired file.
    pub bytes_out: u64,
    /// Why the reading of the damaged file stopped.
    pub stopped: Option<String>,
    /// The repaired file.
    pub path: PathBuf,
}

/// Rewrite the log at `path`, cut short by a crash, into a complete indexed MCAP file holding
/// every message of every finished (whole, CRC-valid) chunk, the schemas, channels and metadata
/// records, plus an `rpr3.repair` metadata record saying what was recovered. Written to
/// `output` (default: `path` itself, through a temporary file renamed over it once whole). A
/// file that is already complete is left as it is (`already_complete`). Errors: the file is
/// not MCAP ([`LogError::Format`]), I/O ([`LogError::Io`]).
///
/// ```
/// use rpr3_core::log::{LogSettings, Logger, read_log, repair_log};
/// use rpr3_core::{Robot, log::Step};
/// let robot = Robot::reference();
/// let path = std::env::temp_dir().join(format!("rpr3-doc-repair-{}.mcap", std::process::id()));
/// let mut log = Logger::create(&path, &robot, &LogSettings { chunk_size: 4096, ..Default::default() })?;
/// for k in 0..200 {
///     log.log_step(&Step { t: k as f64 * 1e-3, pose: robot.home_pose(), ..Default::default() })?;
/// }
/// log.flush()?;
/// std::mem::forget(log); // as if the process died here: no summary, no footer
/// assert!(!read_log(&path)?.complete);
/// let r = repair_log(&path, None)?;
/// assert!(!r.already_complete && r.steps == 200);
/// assert!(read_log(&path)?.complete);
/// std::fs::remove_file(&path).ok();
/// # Ok::<(), rpr3_core::log::LogError>(())
/// ```
pub fn repair_log(path: impl AsRef<Path>, output: Option<&Path>) -> Result<RepairReport, LogError> {
    let path = path.as_ref();
    let buf = std::fs::read(path)?;
    check_magic(&buf)?;
    let target = output.unwrap_or(path).to_path_buf();
    if matches!(mcap::Summary::read(&buf), Ok(Some(_))) && mcap::read::footer(&buf).is_ok() {
        let mut r = RepairReport {
            already_complete: true,
            messages: 0,
            steps: 0,
            chunks: 0,
            bytes_in: buf.len() as u64,
            bytes_out: buf.len() as u64,
            stopped: None,
            path: target.clone(),
        };
        if target != path {
            std::fs::write(&target, &buf)?;
        } else {
            r.path = path.to_path_buf();
        }
        return Ok(r);
    }
    let (sane, damage) = sane_prefix(&buf);
    let bytes_in = buf.len() as u64;
    let mut stopped = damage;
    let buf = &buf[..sane];
    // Every message up to the first damaged record, with the header and the metadata.
    let mut messages = Vec::new();
    let mut reader = Messages::new(buf);
    for m in reader.by_ref() {
        match m {
            Ok(m) => messages.push(m),
            Err(e) => {
                stopped.get_or_insert(e.to_string());
                break;
            }
        }
    }
    let (profile, library) = reader.header.take().unwrap_or_default();
    let metadata = std::mem::take(&mut reader.metadata);
    let tmp = temp_path(&target);
    let result = (|| -> Result<(u64, u64, u64, u64), LogError> {
        let file = BufWriter::with_capacity(1 << 16, File::create(&tmp)?);
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .chunk_size(Some(super::LogSettings::default().chunk_size))
            .profile(profile.clone())
            .library(if library.is_empty() {
                format!("rpr3-core {} (repair)", env!("CARGO_PKG_VERSION"))
            } else {
                library.clone()
            })
            .create(file)?;
        for m in &metadata {
            w.write_metadata(m)?;
        }
        let mut ids: HashMap<*const ChannelInfo, u16> = HashMap::new();
        let mut steps = 0u64;
        for m in &messages {
            let key = std::sync::Arc::as_ptr(&m.channel);
            let id = match ids.get(&key) {
                Some(id) => *id,
                None => {
                    let sid = match &m.channel.schema {
                        Some((name, encoding, data)) => w.add_schema(name, encoding, data)?,
                        None => 0,
                    };
                    let id = w.add_channel(
                        sid,
                        &m.channel.topic,
                        &m.channel.message_encoding,
                        &m.channel.metadata,
                    )?;
                    ids.insert(key, id);
                    id
                }
            };
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: m.sequence,
                    log_time: m.log_time,
                    publish_time: m.publish_time,
                },
                &m.data,
            )?;
            if m.channel.topic == super::channels::CHANNELS[super::channels::SIGNALS].topic {
                steps += 1;
            }
        }
        let mut note = BTreeMap::new();
        note.insert("repaired".to_string(), "true".to_string());
        let messages = messages.len() as u64;
        note.insert("messages".to_string(), messages.to_string());
        note.insert("steps".to_string(), steps.to_string());
        note.insert("bytes_damaged".to_string(), bytes_in.to_string());
        if let Some(s) = &stopped {
            note.insert("stopped".to_string(), s.clone());
        }
        w.write_metadata(&mcap::records::Metadata {
            name: "rpr3.repair".into(),
            metadata: note,
        })?;
        let chunks = w.finish()?.chunk_indexes.len() as u64;
        let mut file = w.into_inner();
        file.flush()?;
        let bytes = file.get_ref().metadata()?.len();
        file.into_inner()
            .map_err(|e| LogError::Io(e.into_error()))?
            .sync_all()?;
        Ok((messages, steps, chunks, bytes))
    })();
    match result {
        Ok((messages, steps, chunks, bytes_out)) => {
            std::fs::rename(&tmp, &target)?;
            Ok(RepairReport {
                already_complete: false,
                messages,
                steps,
                chunks,
                bytes_in,
                bytes_out,
                stopped,
                path: target,
            })
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

fn temp_path(target: &Path) -> PathBuf {
    let mut name = target.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".repair-{}.tmp", std::process::id()));
    target.with_file_name(name)
}
