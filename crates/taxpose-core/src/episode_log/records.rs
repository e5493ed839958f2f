//! Bounds-checked parsing of the few MCAP record bodies we read (schema, channel, message,
//! metadata, statistics, metadata index). The `mcap` crate's record parser allocates string
//! lengths before checking them against the record, so a corrupted length would ask for
//! gigabytes; here every length is checked first.

use std::collections::BTreeMap;

use crate::error::{CoreError, Result};

pub(crate) const OP_FOOTER: u8 = 0x02;
pub(crate) const OP_SCHEMA: u8 = 0x03;
pub(crate) const OP_CHANNEL: u8 = 0x04;
pub(crate) const OP_MESSAGE: u8 = 0x05;
pub(crate) const OP_STATISTICS: u8 = 0x0B;
pub(crate) const OP_METADATA: u8 = 0x0C;
pub(crate) const OP_METADATA_INDEX: u8 = 0x0D;

fn bad(what: &str) -> CoreError {
    CoreError::Log(format!("corrupted MCAP {what} record"))
}

pub(crate) struct Rd<'a> {
    pub b: &'a [u8],
    pub what: &'static str,
}

impl<'a> Rd<'a> {
    pub fn new(b: &'a [u8], what: &'static str) -> Self {
        Self { b, what }
    }
    pub fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if self.b.len() < n {
            return Err(bad(self.what));
        }
        let (h, t) = self.b.split_at(n);
        self.b = t;
        Ok(h)
    }
    pub fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(self.take(2)?.try_into().expect("2")))
    }
    pub fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().expect("4")))
    }
    pub fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8")))
    }
    pub fn str(&mut self) -> Result<&'a str> {
        let n = self.u32()? as usize;
        std::str::from_utf8(self.take(n)?).map_err(|_| bad(self.what))
    }
    pub fn str_map(&mut self) -> Result<BTreeMap<String, String>> {
        let n = self.u32()? as usize;
        let mut m = Rd::new(self.take(n)?, self.what);
        let mut out = BTreeMap::new();
        while !m.b.is_empty() {
            let k = m.str()?.to_owned();
            let v = m.str()?.to_owned();
            if out.insert(k, v).is_some() {
                return Err(bad(self.what));
            }
        }
        Ok(out)
    }
}

pub(crate) struct Channel {
    pub id: u16,
    pub schema_id: u16,
    pub topic: String,
}

pub(crate) fn schema(body: &[u8]) -> Result<(u16, String)> {
    let mut r = Rd::new(body, "schema");
    let id = r.u16()?;
    let name = r.str()?.to_owned();
    if id == 0 {
        return Err(bad("schema"));
    }
    Ok((id, name))
}

pub(crate) fn channel(body: &[u8]) -> Result<Channel> {
    let mut r = Rd::new(body, "channel");
    let id = r.u16()?;
    let schema_id = r.u16()?;
    let topic = r.str()?.to_owned();
    r.str()?; // message encoding
    r.str_map()?;
    Ok(Channel {
        id,
        schema_id,
        topic,
    })
}

/// (channel id, sequence, log time, data)
pub(crate) fn message(body: &[u8]) -> Result<(u16, u32, u64, &[u8])> {
    let mut r = Rd::new(body, "message");
    let ch = r.u16()?;
    let seq = r.u32()?;
    let log_time = r.u64()?;
    r.u64()?; // publish time
    Ok((ch, seq, log_time, r.b))
}

pub(crate) fn metadata(body: &[u8]) -> Result<(String, BTreeMap<String, String>)> {
    let mut r = Rd::new(body, "metadata");
    let name = r.str()?.to_owned();
    let map = r.str_map()?;
    Ok((name, map))
}

pub(crate) struct Statistics {
    pub start: u64,
    pub end: u64,
    pub counts: BTreeMap<u16, u64>,
}

pub(crate) fn statistics(body: &[u8]) -> Result<Statistics> {
    let mut r = Rd::new(body, "statistics");
    r.take(8 + 2 + 4 + 4 + 4 + 4)?;
    let start = r.u64()?;
    let end = r.u64()?;
    let n = r.u32()? as usize;
    let mut m = Rd::new(r.take(n)?, "statistics");
    let mut counts = BTreeMap::new();
    while !m.b.is_empty() {
        let k = m.u16()?;
        counts.insert(k, m.u64()?);
    }
    Ok(Statistics { start, end, counts })
}

/// (offset, length, name)
pub(crate) fn metadata_index(body: &[u8]) -> Result<(u64, u64, String)> {
    let mut r = Rd::new(body, "metadata index");
    let off = r.u64()?;
    let len = r.u64()?;
    Ok((off, len, r.str()?.to_owned()))
}
