//! Reading one MCAP record at an offset, strictly (for [`super::scan`]):
//! every length bounds-checked against what the file holds before anything
//! is allocated, a chunk only when it decompresses to its stated size and
//! its CRC matches, an attachment only when its CRC matches; the summary
//! and footer only when the footer's CRC of them matches; and where the
//! walk should try again after damage.

use std::collections::BTreeMap;

use mcap::records::{self, Record, op};

use super::{MAX_CHUNK_BYTES, Summary};

/// What unreadable bytes at `pos` probably were (for messages only).
pub(super) fn guess(b: &[u8], pos: usize, head: bool) -> String {
    match b.get(pos) {
        Some(&op::CHUNK) => "chunk".into(),
        Some(&op::ATTACHMENT) => {
            // The name as read, unverified: only to say which it was.
            let mut c = Cur::new(&b[pos + 9.min(b.len() - pos)..]);
            let name = c.u64().and_then(|_| c.u64()).and_then(|_| c.string());
            match name {
                Some(n) if n.len() <= 64 && n.chars().all(|c| c.is_ascii_graphic()) => {
                    format!("attachment, named '{n}' as read")
                }
                _ => "attachment".into(),
            }
        }
        Some(&op::METADATA) => "metadata".into(),
        Some(&op::HEADER) if pos == 8 => "header".into(),
        Some(&op::DATA_END) => "data end".into(),
        _ if head => "header or metadata".into(),
        _ => "unknown".into(),
    }
}

/// What a record at a position turned out to be.
pub(super) struct Found {
    pub(super) end: usize,
    pub(super) content: Content,
}

pub(super) enum Content {
    Header(records::Header),
    Metadata(records::Metadata),
    Attachment(records::AttachmentHeader, Vec<u8>),
    Chunk(records::ChunkHeader, Vec<Record<'static>>, Option<String>),
    DataEnd,
}

/// Parse and check the record at `pos`; `head` allows a header and
/// metadata records (only before the first chunk or attachment).
pub(super) fn record_at(b: &[u8], pos: usize, limit: usize, head: bool) -> Result<Found, String> {
    let opcode = *b.get(pos).ok_or("the file ends here")?;
    let rlen = read_u64(b, pos + 1).ok_or("a record's opcode and length are cut off")?;
    let end = (pos as u64 + 9)
        .checked_add(rlen)
        .filter(|&e| e <= limit as u64)
        .ok_or_else(|| {
            format!(
                "a record (opcode 0x{opcode:02x}) claims {rlen} bytes, more than the file holds after it"
            )
        })? as usize;
    let body = &b[pos + 9..end];
    let content = match opcode {
        op::HEADER if pos == 8 => Content::Header(parse_header(body).ok_or("a malformed header")?),
        op::METADATA if head => {
            Content::Metadata(parse_metadata(body).ok_or("a malformed metadata record")?)
        }
        op::ATTACHMENT => {
            let (h, data) = parse_attachment(body)?;
            Content::Attachment(h, data)
        }
        op::CHUNK => {
            let (h, records, note) = open_chunk(body)?;
            Content::Chunk(h, records, note)
        }
        op::DATA_END if rlen == 4 => Content::DataEnd,
        other => {
            return Err(format!(
                "no record cgrail writes here (opcode 0x{other:02x})"
            ));
        }
    };
    Ok(Found { end, content })
}

/// The next offset after damage where the walk should try again.
pub(super) fn resync(b: &[u8], from: usize, limit: usize, starts: &[u64], head: bool) -> usize {
    if !starts.is_empty() {
        // The summary's indexes are CRC-checked: the next record starts there.
        return starts
            .iter()
            .map(|&s| s as usize)
            .find(|&s| s >= from && s <= limit)
            .unwrap_or(limit);
    }
    for q in from..limit {
        let opcode = b[q];
        let plausible = match opcode {
            op::CHUNK | op::ATTACHMENT => true,
            op::METADATA => head,
            _ => false,
        };
        if !plausible {
            continue;
        }
        let Some(rlen) = read_u64(b, q + 1) else {
            break;
        };
        if rlen > (limit - q - 9.min(limit - q)) as u64 {
            continue;
        }
        match record_at(b, q, limit, head) {
            Ok(Found {
                content: Content::Metadata(m),
                ..
            }) if m.name == crate::record::schema::METADATA_NAME
                || m.name == crate::record::schema::PROVENANCE_NAME =>
            {
                return q;
            }
            Ok(Found {
                content: Content::Attachment(..) | Content::Chunk(..),
                ..
            }) => return q,
            _ => {}
        }
    }
    limit
}

/// The summary and footer, when the footer's CRC of them matches.
pub(super) struct Tail {
    /// Offset of the data end record.
    pub(super) data_end: u64,
    /// Offset of the footer record.
    pub(super) footer: u64,
    /// Starts of the data section's records, from the indexes (sorted), and
    /// the data end.
    pub(super) starts: Vec<u64>,
    pub(super) summary: Summary,
}

pub(super) fn tail(b: &[u8]) -> Result<Tail, String> {
    let n = b.len();
    if n < 8 + 13 + 29 + 8 {
        return Err("the file is too short for a summary and footer".into());
    }
    let footer = n - 8 - 29;
    if b[footer] != op::FOOTER || read_u64(b, footer + 1) != Some(20) {
        return Err("no footer record before the end magic".into());
    }
    let summary_start = read_u64(b, footer + 9).ok_or("cut footer")? as usize;
    let crc = read_u32(b, footer + 25).ok_or("cut footer")?;
    if crc == 0 {
        return Err("the footer holds no summary CRC".into());
    }
    if summary_start < 8 + 13 || summary_start > footer {
        return Err(format!(
            "the footer's summary start {summary_start} is outside the file"
        ));
    }
    if crc32fast::hash(&b[summary_start..footer + 25]) != crc {
        return Err("the summary CRC does not match: the summary or footer is damaged".into());
    }
    let mut summary = Summary {
        start: summary_start as u64,
        ..Default::default()
    };
    let mut p = summary_start;
    while p < footer {
        let opcode = b[p];
        let rlen = read_u64(b, p + 1).ok_or("a cut summary record")? as usize;
        let end = (p + 9)
            .checked_add(rlen)
            .filter(|&e| e <= footer)
            .ok_or("a summary record runs past the footer")?;
        let rec = mcap::parse_record(opcode, &b[p + 9..end])
            .map_err(|e| format!("a summary record does not parse: {e}"))?;
        match rec {
            Record::Statistics(st) => summary.statistics = Some(st),
            Record::Schema { header, data } => summary.schemas.push((header, data.into_owned())),
            Record::Channel(c) => summary.channels.push(c),
            Record::ChunkIndex(c) => summary.chunk_indexes.push(c),
            Record::AttachmentIndex(a) => summary.attachment_indexes.push(a),
            Record::MetadataIndex(m) => summary.metadata_indexes.push(m),
            _ => {}
        }
        p = end;
    }
    let data_end = summary_start as u64 - 13;
    let mut starts: Vec<u64> = summary
        .chunk_indexes
        .iter()
        .map(|c| c.chunk_start_offset)
        .chain(summary.attachment_indexes.iter().map(|a| a.offset))
        .chain(summary.metadata_indexes.iter().map(|m| m.offset))
        .filter(|&s| s >= 8 && s < data_end)
        .chain([data_end])
        .collect();
    starts.sort_unstable();
    starts.dedup();
    Ok(Tail {
        data_end,
        footer: footer as u64,
        starts,
        summary,
    })
}

pub(super) fn read_u64(b: &[u8], at: usize) -> Option<u64> {
    let s = b.get(at..at.checked_add(8)?)?;
    Some(u64::from_le_bytes(s.try_into().ok()?))
}

pub(super) fn read_u32(b: &[u8], at: usize) -> Option<u32> {
    let s = b.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(s.try_into().ok()?))
}

/// A bounds-checked little-endian cursor (no allocation from unchecked lengths).
struct Cur<'a> {
    pub(super) b: &'a [u8],
    pub(super) p: usize,
}

impl<'a> Cur<'a> {
    fn new(b: &'a [u8]) -> Self {
        Cur { b, p: 0 }
    }
    fn bytes(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.b.get(self.p..self.p.checked_add(n)?)?;
        self.p += n;
        Some(s)
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.bytes(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.bytes(8)?.try_into().ok()?))
    }
    fn string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        String::from_utf8(self.bytes(n)?.to_vec()).ok()
    }
    fn done(&self) -> bool {
        self.p == self.b.len()
    }
}

fn parse_header(body: &[u8]) -> Option<records::Header> {
    let mut c = Cur::new(body);
    let profile = c.string()?;
    let library = c.string()?;
    c.done().then_some(records::Header { profile, library })
}

fn parse_metadata(body: &[u8]) -> Option<records::Metadata> {
    let mut c = Cur::new(body);
    let name = c.string()?;
    let map_len = c.u32()? as usize;
    let mut m = Cur::new(c.bytes(map_len)?);
    let mut metadata = BTreeMap::new();
    while !m.done() {
        let k = m.string()?;
        let v = m.string()?;
        if metadata.insert(k, v).is_some() {
            return None;
        }
    }
    c.done().then_some(records::Metadata { name, metadata })
}

fn parse_attachment(body: &[u8]) -> Result<(records::AttachmentHeader, Vec<u8>), String> {
    let bad = || "a malformed attachment".to_string();
    let mut c = Cur::new(body);
    let log_time = c.u64().ok_or_else(bad)?;
    let create_time = c.u64().ok_or_else(bad)?;
    let name = c.string().ok_or_else(bad)?;
    let media_type = c.string().ok_or_else(bad)?;
    let n = c.u64().ok_or_else(bad)?;
    let data = c
        .bytes(usize::try_from(n).map_err(|_| bad())?)
        .ok_or_else(bad)?;
    let covered = c.p;
    let crc = c.u32().ok_or_else(bad)?;
    if !c.done() {
        return Err(bad());
    }
    if crc == 0 {
        return Err("an attachment without a CRC".into());
    }
    if crc32fast::hash(&body[..covered]) != crc {
        return Err(format!("the CRC of attachment '{name}' does not match"));
    }
    let header = records::AttachmentHeader {
        log_time,
        create_time,
        name,
        media_type,
    };
    Ok((header, data.to_vec()))
}

type OpenChunk = (records::ChunkHeader, Vec<Record<'static>>, Option<String>);

/// Decompress and check a chunk; the note says which header field disagrees
/// with its (CRC-checked) content.
fn open_chunk(body: &[u8]) -> Result<OpenChunk, String> {
    let bad = || "a malformed chunk header".to_string();
    let mut c = Cur::new(body);
    let message_start_time = c.u64().ok_or_else(bad)?;
    let message_end_time = c.u64().ok_or_else(bad)?;
    let uncompressed_size = c.u64().ok_or_else(bad)?;
    let uncompressed_crc = c.u32().ok_or_else(bad)?;
    let compression = c.string().ok_or_else(bad)?;
    let compressed_size = c.u64().ok_or_else(bad)?;
    let data = c
        .bytes(usize::try_from(compressed_size).map_err(|_| bad())?)
        .ok_or_else(bad)?;
    if !c.done() {
        return Err(bad());
    }
    if uncompressed_crc == 0 {
        return Err("a chunk without a CRC".into());
    }
    if uncompressed_size > MAX_CHUNK_BYTES {
        return Err(format!(
            "a chunk claims {uncompressed_size} uncompressed bytes"
        ));
    }
    let raw = match compression.as_str() {
        "zstd" => {
            use std::io::Read;
            let mut out = Vec::new();
            let d = zstd::stream::read::Decoder::with_buffer(data)
                .map_err(|e| format!("a chunk does not decompress: {e}"))?;
            d.take(uncompressed_size + 1)
                .read_to_end(&mut out)
                .map_err(|e| format!("a chunk does not decompress: {e}"))?;
            out
        }
        "" => data.to_vec(),
        other => return Err(format!("a chunk compressed with unknown '{other}'")),
    };
    if raw.len() as u64 != uncompressed_size {
        return Err(format!(
            "a chunk decompresses to {} bytes, not the {uncompressed_size} it states",
            raw.len()
        ));
    }
    if crc32fast::hash(&raw) != uncompressed_crc {
        return Err("a chunk's CRC does not match".into());
    }
    let mut records = Vec::new();
    let mut p = 0usize;
    let (mut first, mut last) = (None, None);
    while p < raw.len() {
        let opcode = raw[p];
        let rlen = read_u64(&raw, p + 1).ok_or("a chunk's records are cut")? as usize;
        let end = (p + 9)
            .checked_add(rlen)
            .filter(|&e| e <= raw.len())
            .ok_or("a record in a chunk runs past its end")?;
        let rec = mcap::parse_record(opcode, &raw[p + 9..end])
            .map_err(|e| format!("a record in a chunk does not parse: {e}"))?;
        match &rec {
            Record::Message { header, .. } => {
                first.get_or_insert(header.log_time);
                last = Some(header.log_time);
            }
            Record::Schema { .. } | Record::Channel(_) => {}
            _ => return Err("a chunk holds a record cgrail does not write there".into()),
        }
        records.push(rec.into_owned());
        p = end;
    }
    let header = records::ChunkHeader {
        message_start_time,
        message_end_time,
        uncompressed_size,
        uncompressed_crc,
        compression,
        compressed_size,
    };
    let note = match (first, last) {
        (Some(f), Some(l)) if (f, l) != (message_start_time, message_end_time) => Some(format!(
            "its header says messages {message_start_time}..={message_end_time}, it holds {f}..={l}"
        )),
        _ => None,
    };
    Ok((header, records, note))
}
