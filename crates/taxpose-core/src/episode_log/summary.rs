//! A summary of an episode file from its MCAP summary section and metadata: no chunk is
//! decompressed and no image decoded.

use std::io::{Read, Seek, SeekFrom};

use std::collections::BTreeMap;

use super::records as rec;
use super::schema::{FORMAT_VERSION, METADATA_EPISODE};
use crate::error::{CoreError, Result};

/// What an episode file holds, read without decoding its messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EpisodeSummary {
    pub task: String,
    pub seed: u64,
    pub variation: u32,
    pub success: bool,
    pub sim_version: String,
    pub frames: usize,
    /// Frames of the episode's keyframe events.
    pub keyframes: Vec<usize>,
    /// (topic, schema name, message count), sorted by topic.
    pub channels: Vec<(String, String, u64)>,
    /// File size in bytes.
    pub bytes: u64,
    /// Simulation time span of the messages, in nanoseconds.
    pub start_time_ns: u64,
    pub end_time_ns: u64,
}

fn bad(msg: impl Into<String>) -> CoreError {
    CoreError::Log(msg.into())
}

fn io(e: std::io::Error) -> CoreError {
    CoreError::Io(e.to_string())
}

fn read_at<R: Read + Seek>(r: &mut R, offset: u64, len: u64) -> Result<Vec<u8>> {
    r.seek(SeekFrom::Start(offset)).map_err(io)?;
    let mut buf = vec![0u8; len as usize];
    r.read_exact(&mut buf).map_err(io)?;
    Ok(buf)
}

/// Splits `buf` into (opcode, body) records.
fn records(buf: &[u8]) -> Result<Vec<(u8, &[u8])>> {
    let mut rd = rec::Rd::new(buf, "summary");
    let mut out = Vec::new();
    while !rd.b.is_empty() {
        let op = rd.take(1)?[0];
        let len = usize::try_from(rd.u64()?).map_err(|_| bad("corrupted MCAP summary section"))?;
        out.push((op, rd.take(len)?));
    }
    Ok(out)
}

/// Summary of an episode file read from `r` (a file or a `Cursor` over bytes).
pub fn summarize_reader<R: Read + Seek>(mut r: R) -> Result<EpisodeSummary> {
    const FOOTER_LEN: u64 = 1 + 8 + 8 + 8 + 4;
    const MAGIC_LEN: u64 = 8;
    let size = r.seek(SeekFrom::End(0)).map_err(io)?;
    if size < 2 * MAGIC_LEN + FOOTER_LEN {
        return Err(bad("not an MCAP file (too short)"));
    }
    if read_at(&mut r, 0, MAGIC_LEN)? != mcap::MAGIC {
        return Err(bad("not an MCAP file (bad magic bytes)"));
    }
    let tail = read_at(
        &mut r,
        size - MAGIC_LEN - FOOTER_LEN,
        MAGIC_LEN + FOOTER_LEN,
    )?;
    if tail[FOOTER_LEN as usize..] != *mcap::MAGIC {
        return Err(bad("truncated MCAP file (no end magic)"));
    }
    let mut f = rec::Rd::new(&tail[..FOOTER_LEN as usize], "footer");
    if f.take(1)?[0] != rec::OP_FOOTER || f.u64()? != FOOTER_LEN - 9 {
        return Err(bad("corrupted MCAP file (bad footer)"));
    }
    let summary_start = f.u64()?;
    let footer_at = size - MAGIC_LEN - FOOTER_LEN;
    if summary_start == 0 {
        return Err(bad(
            "the MCAP file has no summary section (was it written to the end?)",
        ));
    }
    if summary_start < MAGIC_LEN || summary_start > footer_at || footer_at - summary_start > 1 << 28
    {
        return Err(bad("corrupted MCAP file (summary section out of range)"));
    }
    let section = read_at(&mut r, summary_start, footer_at - summary_start)?;
    let mut schemas = BTreeMap::new();
    let mut channels = Vec::new();
    let mut stats = None;
    let mut meta_index = None;
    for (op, body) in records(&section)? {
        match op {
            rec::OP_SCHEMA => {
                let (id, name) = rec::schema(body)?;
                schemas.insert(id, name);
            }
            rec::OP_CHANNEL => channels.push(rec::channel(body)?),
            rec::OP_STATISTICS => stats = Some(rec::statistics(body)?),
            rec::OP_METADATA_INDEX => {
                let (off, len, name) = rec::metadata_index(body)?;
                if name == METADATA_EPISODE {
                    meta_index = Some((off, len));
                }
            }
            _ => {}
        }
    }
    let (off, len) = meta_index.ok_or_else(|| {
        bad("not a taxsim episode: the MCAP file has no \"taxsim.episode\" metadata record")
    })?;
    if off.checked_add(len).is_none_or(|end| end > size) || !(9..=1 << 26).contains(&len) {
        return Err(bad("metadata index points outside the file"));
    }
    let buf = read_at(&mut r, off, len)?;
    let meta = match records(&buf)?.as_slice() {
        [(rec::OP_METADATA, body)] => rec::metadata(body)?.1,
        _ => return Err(bad("metadata index does not point at a metadata record")),
    };
    let get = |k: &str| -> Result<&str> {
        meta.get(k)
            .map(String::as_str)
            .ok_or_else(|| bad(format!("taxsim.episode metadata has no {k:?}")))
    };
    fn parse<T: std::str::FromStr>(k: &str, s: &str) -> Result<T> {
        s.parse()
            .map_err(|_| bad(format!("taxsim.episode metadata: bad {k:?} value {s:?}")))
    }
    let version: u32 = parse("format_version", get("format_version")?)?;
    if version != FORMAT_VERSION {
        return Err(bad(format!(
            "episode format version {version} is not supported (this reader knows {FORMAT_VERSION})"
        )));
    }
    let keyframes: Vec<usize> = serde_json::from_str(get("keyframes")?)
        .map_err(|e| bad(format!("taxsim.episode metadata: bad \"keyframes\" ({e})")))?;
    let stats = stats.ok_or_else(|| bad("the MCAP summary has no statistics record"))?;
    let mut channels: Vec<(String, String, u64)> = channels
        .into_iter()
        .map(|c| {
            (
                c.topic,
                schemas.get(&c.schema_id).cloned().unwrap_or_default(),
                stats.counts.get(&c.id).copied().unwrap_or(0),
            )
        })
        .collect();
    channels.sort();
    Ok(EpisodeSummary {
        task: get("task")?.to_owned(),
        seed: parse("seed", get("seed")?)?,
        variation: parse("variation", get("variation")?)?,
        success: parse("success", get("success")?)?,
        sim_version: get("sim_version")?.to_owned(),
        frames: parse("frames", get("frames")?)?,
        keyframes,
        channels,
        bytes: size,
        start_time_ns: stats.start,
        end_time_ns: stats.end,
    })
}
