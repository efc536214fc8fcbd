//! Reading one MCAP record at an offset, strictly (for [`super::scan`]):
//! every length bounds-checked against what the file holds before anything
//! is allocated, a chunk only when it decompresses to its stated size and
//! its CRC matches, an attachment only when its CRC matches; the summary
//! and footer only when the footer's CRC of them matches; and where the
//! walk should try again after damage. Every claim is held to the caps of
//! [`crate::record::caps`] before it costs anything, and a [`Meter`]
//! counts what failed checks cost.

use std::collections::BTreeMap;
use std::ops::Range;

use mcap::records::{self, Record, op};

use super::cursor::Cur;
pub(super) use super::cursor::{read_u32, read_u64};
use super::flip::{Flip, undo_flip};
use super::model::{DATA_END_LEN, Guess, MAGIC_LEN, MessageIndexPrint, Status, Summary};
use crate::record::caps::{self, Kind};

/// What failed checks have cost a walk (see [`caps::failed_work_budget`]).
pub(super) struct Meter {
    /// Bytes failed checks CRC-checked, parsed, or decompressed inside an
    /// earlier failed record.
    pub(super) spent: u64,
    /// The most they may cost.
    pub(super) budget: u64,
    /// End of the furthest-reaching failed record so far.
    failed_until: usize,
    /// Which records the file's chunks hold (known from its metadata).
    pub(super) kind: caps::Kind,
}

impl Meter {
    pub(super) fn new(len: usize) -> Self {
        Meter {
            spent: 0,
            budget: caps::failed_work_budget(len as u64),
            failed_until: 0,
            kind: caps::Kind::Own,
        }
    }

    /// True once failed checks cost more than the budget.
    pub(super) fn exhausted(&self) -> bool {
        self.spent > self.budget
    }
}

/// What a failed check cost: bytes hashed or parsed, and bytes decompressed.
#[derive(Default)]
struct Cost {
    checked: u64,
    decompressed: u64,
}

/// A failed check: why, and what it cost.
struct Failed {
    why: String,
    cost: Cost,
}

impl From<String> for Failed {
    fn from(why: String) -> Self {
        Failed {
            why,
            cost: Cost::default(),
        }
    }
}

impl From<&str> for Failed {
    fn from(why: &str) -> Self {
        why.to_string().into()
    }
}

/// What unreadable bytes at `pos` probably were (for messages only).
pub(super) fn guess(b: &[u8], pos: usize, head: bool) -> Guess {
    match b.get(pos) {
        Some(&op::CHUNK) => Guess::Chunk,
        Some(&op::ATTACHMENT) => {
            // The name as read, unverified: only to say which it was.
            let mut c = Cur::new(&b[pos + 9.min(b.len() - pos)..]);
            let name = c.u64().and_then(|_| c.u64()).and_then(|_| c.short_string());
            Guess::Attachment(
                name.filter(|n| n.len() <= 64 && n.chars().all(|c| c.is_ascii_graphic())),
            )
        }
        Some(&op::METADATA) => Guess::Metadata,
        Some(&op::MESSAGE_INDEX) if !head => Guess::MessageIndex,
        Some(&op::HEADER) if pos == 8 => Guess::Header,
        Some(&op::DATA_END) => Guess::DataEnd,
        _ if head => Guess::HeaderOrMetadata,
        _ => Guess::Unknown,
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
    /// Its header and the byte range of its data in the file.
    Attachment(records::AttachmentHeader, Range<usize>),
    Chunk(CheckedChunk),
    /// A message index record, strictly parsed: its channel and the
    /// fingerprint of its body, to compare with its chunk's
    /// [`CheckedChunk::message_indexes`].
    MessageIndex(MessageIndexPrint),
    DataEnd,
}

/// An intact chunk, checked and decompressed.
pub(super) struct CheckedChunk {
    pub(super) header: records::ChunkHeader,
    pub(super) records: Vec<Record<'static>>,
    /// Which header field disagrees with the (CRC-checked) content.
    pub(super) note: Option<String>,
    /// The log times its (CRC-checked) messages span, end exclusive.
    pub(super) holds: Option<Range<u64>>,
    /// The message index records MCAP's writer puts after this chunk, one
    /// per channel with messages in it, in channel order.
    pub(super) message_indexes: Vec<MessageIndexPrint>,
}

/// Parse and check the record at `pos`; `head` allows a header and
/// metadata records (only before the first chunk or attachment). A failed
/// check's cost goes to `meter`.
pub(super) fn record_at(
    b: &[u8],
    pos: usize,
    limit: usize,
    head: bool,
    meter: &mut Meter,
) -> Result<Found, String> {
    match check_record(b, pos, limit, head, meter.kind) {
        Ok(f) => Ok(f),
        Err(Failed { why, cost }) => {
            let end = read_u64(b, pos + 1)
                .and_then(|l| usize::try_from(l).ok())
                .and_then(|l| (pos + 9).checked_add(l))
                .map_or(pos, |e| e.min(limit));
            let inside = pos < meter.failed_until;
            meter.spent = meter
                .spent
                .saturating_add(cost.checked)
                .saturating_add(if inside { cost.decompressed } else { 0 });
            meter.failed_until = meter.failed_until.max(end);
            Err(why)
        }
    }
}

fn check_record(
    b: &[u8],
    pos: usize,
    limit: usize,
    head: bool,
    kind: Kind,
) -> Result<Found, Failed> {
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
    let parsed = |why: &str| Failed {
        why: why.to_string(),
        cost: Cost {
            checked: body.len() as u64,
            decompressed: 0,
        },
    };
    let content = match opcode {
        op::HEADER if pos == 8 => Content::Header(parse_header(body).ok_or("a malformed header")?),
        op::METADATA if head => Content::Metadata(
            parse_metadata(body).ok_or_else(|| parsed("a malformed metadata record"))?,
        ),
        op::ATTACHMENT => {
            let (h, data) = parse_attachment(body)?;
            Content::Attachment(h, pos + 9 + data.start..pos + 9 + data.end)
        }
        op::CHUNK => Content::Chunk(check_chunk(body, kind)?),
        op::MESSAGE_INDEX if !head => {
            if rlen > caps::max_message_index_bytes() {
                return Err(format!(
                    "a message index claims {rlen} bytes, more than the {} of the largest \
                     one cgrail writes (1,024 messages)",
                    caps::max_message_index_bytes()
                )
                .into());
            }
            Content::MessageIndex(
                parse_message_index(body).ok_or_else(|| parsed("a malformed message index"))?,
            )
        }
        op::DATA_END if rlen == 4 => Content::DataEnd,
        other => {
            return Err(format!("no record cgrail writes here (opcode 0x{other:02x})").into());
        }
    };
    Ok(Found { end, content })
}

/// The next offset after damage where the walk should try again.
///
/// Stops at `limit` when failed checks have cost `meter` its budget (the
/// caller then refuses the file).
pub(super) fn resync(
    b: &[u8],
    from: usize,
    limit: usize,
    starts: &[u64],
    head: bool,
    meter: &mut Meter,
) -> usize {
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
        if meter.exhausted() {
            break;
        }
        match record_at(b, q, limit, head, meter) {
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

/// Bytes of the MCAP footer record: its framing, the summary's and the
/// summary offsets' start, and the summary CRC.
const FOOTER_LEN: usize = 29;

pub(super) fn tail(b: &[u8]) -> Result<Tail, String> {
    let n = b.len();
    if n < MAGIC_LEN + DATA_END_LEN + FOOTER_LEN + MAGIC_LEN {
        return Err("the file is too short for a summary and footer".into());
    }
    let footer = n - MAGIC_LEN - FOOTER_LEN;
    if b[footer] != op::FOOTER || read_u64(b, footer + 1) != Some(20) {
        return Err("no footer record before the end magic".into());
    }
    let summary_start = read_u64(b, footer + 9).ok_or("cut footer")? as usize;
    let crc = read_u32(b, footer + 25).ok_or("cut footer")?;
    if crc == 0 {
        return Err("the footer holds no summary CRC".into());
    }
    if summary_start < MAGIC_LEN + DATA_END_LEN || summary_start > footer {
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
    let data_end = (summary_start - DATA_END_LEN) as u64;
    let mut starts: Vec<u64> = summary
        .chunk_indexes
        .iter()
        .map(|c| c.chunk_start_offset)
        .chain(summary.attachment_indexes.iter().map(|a| a.offset))
        .chain(summary.metadata_indexes.iter().map(|m| m.offset))
        .chain(
            summary
                .chunk_indexes
                .iter()
                .flat_map(|c| c.message_index_offsets.values().copied()),
        )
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

/// An attachment's header and the byte range of its data in `body`.
fn parse_attachment(body: &[u8]) -> Result<(records::AttachmentHeader, Range<usize>), Failed> {
    let bad = || Failed::from("a malformed attachment");
    let mut c = Cur::new(body);
    let log_time = c.u64().ok_or_else(bad)?;
    let create_time = c.u64().ok_or_else(bad)?;
    let name = c.short_string().ok_or_else(bad)?;
    let media_type = c.short_string().ok_or_else(bad)?;
    let n = c.u64().ok_or_else(bad)?;
    let start = c.p;
    c.bytes(usize::try_from(n).map_err(|_| bad())?)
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
        return Err(Failed {
            why: format!("the CRC of attachment '{name}' does not match"),
            cost: Cost {
                checked: covered as u64,
                decompressed: 0,
            },
        });
    }
    let header = records::AttachmentHeader {
        log_time,
        create_time,
        name,
        media_type,
    };
    Ok((header, start..covered))
}

/// The records of the intact chunk at `range` of a file's `bytes` (a
/// [`super::Region`] of its [`super::Scan`]), checked and decompressed again, with the
/// scan's [`super::Scan::corrected`] bit undone when it lies in the chunk's framing.
/// The error says why they do not check, which cannot happen for the bytes
/// the scan walked.
pub fn open_chunk(
    bytes: &[u8],
    range: Range<u64>,
    corrected: Option<Flip>,
    kind: Kind,
) -> Result<Vec<Record<'static>>, String> {
    let outside = || format!("no chunk at bytes {}..{}", range.start, range.end);
    let start = usize::try_from(range.start).map_err(|_| outside())?;
    let end = usize::try_from(range.end).map_err(|_| outside())?;
    let record = undo_flip(
        bytes.get(start..end).ok_or_else(outside)?,
        range.start,
        corrected,
    );
    let rlen = read_u64(&record, 1).ok_or_else(outside)?;
    if record[0] != op::CHUNK || rlen != range.end - range.start - 9 {
        return Err(outside());
    }
    check_chunk(&record[9..], kind)
        .map(|c| c.records)
        .map_err(|f| f.why)
}

/// Whether a message index record found after an intact chunk is the one
/// that chunk implies.
pub(super) fn message_index_status(
    found: &MessageIndexPrint,
    expected: &[MessageIndexPrint],
) -> Status {
    match expected.iter().find(|e| e.channel == found.channel) {
        Some(e) if e == found => Status::Intact,
        Some(_) => Status::Damaged(format!(
            "the message index of channel {} does not match the chunk before it (whose CRC \
             checks): readers that seek by message indexes would misread that chunk; its \
             trials are intact",
            found.channel
        )),
        None => Status::Damaged(format!(
            "a message index of channel {}, which has no messages in the chunk before it",
            found.channel
        )),
    }
}

/// A message index record's body, strictly parsed: a channel id and whole
/// 16-byte entries that fill it exactly.
fn parse_message_index(body: &[u8]) -> Option<MessageIndexPrint> {
    let mut c = Cur::new(body);
    let channel = u16::from_le_bytes(c.bytes(2)?.try_into().ok()?);
    let n = c.u32()? as usize;
    c.bytes(n)?;
    (c.done() && n.is_multiple_of(16)).then(|| MessageIndexPrint {
        channel,
        len: body.len() as u64,
        crc: crc32fast::hash(body),
    })
}

/// The message index records MCAP's writer emits after a chunk whose
/// uncompressed records are `raw`: for each channel with messages, in
/// channel order, every message's (log time, offset in `raw`) in order.
fn expected_message_indexes(records: &[Record<'_>], starts: &[usize]) -> Vec<MessageIndexPrint> {
    let mut by_channel: BTreeMap<u16, Vec<u8>> = BTreeMap::new();
    for (r, &at) in records.iter().zip(starts) {
        if let Record::Message { header, .. } = r {
            let e = by_channel.entry(header.channel_id).or_default();
            e.extend_from_slice(&header.log_time.to_le_bytes());
            e.extend_from_slice(&(at as u64).to_le_bytes());
        }
    }
    by_channel
        .into_iter()
        .map(|(channel, entries)| {
            let mut h = crc32fast::Hasher::new();
            h.update(&channel.to_le_bytes());
            h.update(&(entries.len() as u32).to_le_bytes());
            h.update(&entries);
            MessageIndexPrint {
                channel,
                len: 6 + entries.len() as u64,
                crc: h.finalize(),
            }
        })
        .collect()
}

/// Decompress and check a chunk; the note says which header field disagrees
/// with its (CRC-checked) content.
fn check_chunk(body: &[u8], kind: Kind) -> Result<CheckedChunk, Failed> {
    let bad = || Failed::from("a malformed chunk header");
    let mut c = Cur::new(body);
    let message_start_time = c.u64().ok_or_else(bad)?;
    let message_end_time = c.u64().ok_or_else(bad)?;
    let uncompressed_size = c.u64().ok_or_else(bad)?;
    let uncompressed_crc = c.u32().ok_or_else(bad)?;
    let compression = c.short_string().ok_or_else(bad)?;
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
    if compression != "zstd" {
        return Err(format!(
            "a chunk compressed with '{compression}': cgrail writes only zstd chunks"
        )
        .into());
    }
    let max = caps::max_chunk_bytes_of(kind);
    if uncompressed_size > max {
        return Err(format!(
            "a chunk claims {uncompressed_size} uncompressed bytes, more than the {max} of \
             the largest chunk cgrail writes ({kind:?} trial records)"
        )
        .into());
    }
    let ratio_max = caps::max_uncompressed_of(kind, compressed_size);
    if uncompressed_size > ratio_max {
        return Err(format!(
            "a chunk of {compressed_size} compressed bytes claims {uncompressed_size} \
             uncompressed bytes, more than cgrail's trial records can compress from \
             (at most {ratio_max})"
        )
        .into());
    }
    let mut raw = Vec::new();
    {
        use std::io::Read;
        let failed = |e: std::io::Error, got: usize| Failed {
            why: format!("a chunk does not decompress: {e}"),
            cost: Cost {
                checked: 0,
                decompressed: got as u64,
            },
        };
        let d = zstd::stream::read::Decoder::with_buffer(data).map_err(|e| failed(e, 0))?;
        let mut d = d.take(uncompressed_size + 1);
        if let Err(e) = d.read_to_end(&mut raw) {
            return Err(failed(e, raw.len()));
        }
    }
    // Decompressing and hashing `raw` cost about as much: counted when the
    // chunk overlaps an earlier failed record (see `caps`).
    let cost = Cost {
        checked: 0,
        decompressed: raw.len() as u64,
    };
    if raw.len() as u64 != uncompressed_size {
        return Err(Failed {
            why: format!(
                "a chunk decompresses to {} bytes, not the {uncompressed_size} it states",
                raw.len()
            ),
            cost,
        });
    }
    if crc32fast::hash(&raw) != uncompressed_crc {
        return Err(Failed {
            why: "a chunk's CRC does not match".into(),
            cost,
        });
    }
    let (records, starts) = chunk_records(&raw).map_err(|why| Failed { why, cost })?;
    let message_indexes = expected_message_indexes(&records, &starts);
    let (first, last) = records
        .iter()
        .filter_map(|r| match r {
            Record::Message { header, .. } => Some(header.log_time),
            _ => None,
        })
        .fold((None, None), |(f, _), t| (f.or(Some(t)), Some(t)));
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
    Ok(CheckedChunk {
        header,
        records,
        note,
        holds: first.zip(last).map(|(f, l)| f..l.saturating_add(1)),
        message_indexes,
    })
}

/// The records of a chunk's (CRC-checked) uncompressed bytes, and where
/// each starts in them.
fn chunk_records(raw: &[u8]) -> Result<(Vec<Record<'static>>, Vec<usize>), String> {
    let mut records = Vec::new();
    let mut starts = Vec::new();
    let mut p = 0usize;
    while p < raw.len() {
        let opcode = raw[p];
        let rlen = read_u64(raw, p + 1).ok_or("a chunk's records are cut")? as usize;
        let end = (p + 9)
            .checked_add(rlen)
            .filter(|&e| e <= raw.len())
            .ok_or("a record in a chunk runs past its end")?;
        let rec = mcap::parse_record(opcode, &raw[p + 9..end])
            .map_err(|e| format!("a record in a chunk does not parse: {e}"))?;
        match &rec {
            Record::Message { .. } | Record::Schema { .. } | Record::Channel(_) => {}
            _ => return Err("a chunk holds a record cgrail does not write there".into()),
        }
        records.push(rec.into_owned());
        starts.push(p);
        p = end;
    }
    Ok((records, starts))
}
