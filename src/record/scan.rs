//! A walk over a recording's bytes that keeps every intact record, checks
//! every CRC, and finds its way past damage.
//!
//! [`scan`] knows MCAP, and of cgrail only what bounds its work (the caps
//! of [`super::caps`], the metadata names of [`super::schema`]), not the
//! records' meaning: it splits a file into [`Region`]s
//! (the leading magic, the header, metadata records, attachments, chunks,
//! the data end record, the summary, the footer, the trailing magic, and
//! unreadable bytes), says for each whether it is intact, has no CRC of its
//! own, or is damaged, and hands back the content of the intact ones.
//! [`super::reader`] turns that into a [`super::Recording`], and
//! [`super::damage`] names each region.
//!
//! [`scan`] keeps every intact chunk's records; [`scan_keeping`] with
//! [`Keep::Definitions`] checks every chunk just as well but keeps only its
//! schema and channel records, and [`open_chunk`] decompresses one chunk
//! again from the file's bytes when its messages are wanted (the reader's
//! [`super::index::Index`], which streams a recording's trials).
//!
//! One pass over the file is a `Walk` (`scan/walk.rs`): its fields carry
//! where the walk is, and each kind of record is one short method; the
//! records are parsed and checked in `scan/parse.rs`.
//!
//! # Design
//!
//! - **Nothing unchecked is used.** A chunk is used only when it
//!   decompresses to exactly its stated size and the CRC of that matches;
//!   an attachment only when its CRC matches. The header and metadata
//!   records have no CRC of their own (MCAP gives them none); they are
//!   parsed strictly (every length must add up to the record's length) and
//!   are checked, with everything else, by the data-section CRC in the
//!   data end record. A record must never claim more bytes than the file
//!   holds.
//! - **Resynchronising after damage.** When the summary and footer are
//!   intact (the footer's summary CRC matches), the summary's chunk,
//!   attachment and metadata indexes say exactly where every record of the
//!   data section starts, and the walk continues at the next of them.
//!   Otherwise it scans forward byte by byte for the next offset at which a
//!   chunk or attachment starts whose CRC checks (or, before the first
//!   chunk, a strictly parsed cgrail metadata record). Unchecked bytes are
//!   never a reason to accept a record: an opcode and a length only make an
//!   offset worth checking.
//! - **One flipped bit where no other CRC looks.** When every chunk and
//!   attachment is intact but the data-section CRC does not match, the
//!   damage lies in bytes that only that CRC covers (the header, the
//!   metadata, a chunk's or attachment's framing). CRC-32 is linear, so the
//!   difference between the stored and the computed CRC is the syndrome of
//!   the error; a single flipped bit among those few kB has a unique
//!   syndrome. [`scan`] looks for it, and if exactly one bit explains the
//!   difference and flipping it back leaves every region intact, it
//!   returns the scan of the corrected bytes with [`Scan::corrected`] set.
//!   (A CRC-32 tells single bits apart within about 11 kB; the candidates
//!   are the first few kB of the file and a few dozen bytes per chunk.)
//! - **Bounded work.** Every claim a record makes is held to what cgrail's
//!   writer can write before it costs anything (the largest chunk, the
//!   compression its trial records allow, short header strings: see
//!   [`crate::record::caps`], which derives each cap), and the walk counts
//!   what its failed checks cost. Records cgrail writes never overlap; a
//!   file of records nested inside each other, each claiming the rest of
//!   the file, would make the search for the next intact record cost time
//!   quadratic in the file's size. Once failed checks have cost more than
//!   [`crate::record::caps::failed_work_budget`] (4 times the file's size
//!   and one chunk), the walk stops and [`Scan::refused`] says why: every
//!   reader then refuses the file. So a reader's time is linear in the
//!   file's size, and its memory is the file, what it keeps of it, and at
//!   most one chunk being checked.

use std::borrow::Cow;
use std::ops::Range;

use mcap::records::{self, Record};

mod cursor;
mod flip;
mod parse;
mod walk;
pub use flip::locate_flip;
use flip::undo_flip;
pub use parse::{MessageIndexPrint, open_chunk};

/// Bytes of a damaged region's start that may hold a located flipped bit.
const FRAMING_CANDIDATES: u64 = 64;

/// Bytes of an MCAP record's framing: its opcode and 8-byte length.
pub const RECORD_PREFIX_LEN: usize = 9;

/// Bytes of the MCAP data end record: its framing and the 4-byte
/// data-section CRC.
pub const DATA_END_LEN: usize = RECORD_PREFIX_LEN + DATA_END_BODY_LEN as usize;

/// Bytes of the data end record's body (its length field): the CRC.
const DATA_END_BODY_LEN: u64 = 4;

/// Bytes of the MCAP magic at each end of the file.
pub const MAGIC_LEN: usize = 8;

/// What a region of the file is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Part {
    /// The 8-byte MCAP magic at the start.
    Magic,
    /// The MCAP header record (profile, library).
    Header,
    /// A metadata record, by name.
    Metadata(String),
    /// An attachment, by name.
    Attachment(String),
    /// A chunk of messages.
    Chunk,
    /// A message index record: where each message of one channel lies in
    /// the chunk before it (format 4 on; readers that seek use them).
    MessageIndex {
        /// The channel it indexes.
        channel: u16,
        /// Offset of the intact chunk it follows, if it follows one.
        chunk: Option<u64>,
    },
    /// The data end record (holds the data-section CRC).
    DataEnd,
    /// The summary section (schemas, channels, statistics, indexes).
    Summary,
    /// The footer record.
    Footer,
    /// The 8-byte MCAP magic at the end.
    EndMagic,
    /// Bytes that form no record that checks; `guess` names what the first
    /// byte's opcode (or the position) suggests.
    Unreadable {
        /// E.g. a chunk, or an attachment named `checkpoint-00000100` as read.
        guess: Guess,
    },
}

/// What the first byte of unreadable bytes (its opcode), or where they
/// lie, suggests they were.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Guess {
    /// A chunk's opcode.
    Chunk,
    /// An attachment's opcode, with its name as read (unverified) when it
    /// is short and printable.
    Attachment(Option<String>),
    /// A metadata record's opcode.
    Metadata,
    /// A message index's opcode (after the first chunk or attachment).
    MessageIndex,
    /// The header's opcode, where the header starts.
    Header,
    /// The data end record's opcode.
    DataEnd,
    /// No known opcode, before the first chunk or attachment.
    HeaderOrMetadata,
    /// No known opcode.
    Unknown,
}

impl Guess {
    /// True for bytes where the header or metadata records lie.
    pub fn is_head(&self) -> bool {
        matches!(
            self,
            Guess::Header | Guess::Metadata | Guess::HeaderOrMetadata
        )
    }
}

impl std::fmt::Display for Guess {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Guess::Chunk => write!(f, "chunk"),
            Guess::Attachment(Some(n)) => write!(f, "attachment, named '{n}' as read"),
            Guess::Attachment(None) => write!(f, "attachment"),
            Guess::Metadata => write!(f, "metadata"),
            Guess::MessageIndex => write!(f, "message index"),
            Guess::Header => write!(f, "header"),
            Guess::DataEnd => write!(f, "data end"),
            Guess::HeaderOrMetadata => write!(f, "header or metadata"),
            Guess::Unknown => write!(f, "unknown"),
        }
    }
}

impl std::fmt::Display for Part {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Part::Magic => write!(f, "magic"),
            Part::Header => write!(f, "header"),
            Part::Metadata(n) => write!(f, "metadata '{n}'"),
            Part::Attachment(n) => write!(f, "attachment '{n}'"),
            Part::Chunk => write!(f, "chunk"),
            Part::MessageIndex { channel, .. } => write!(f, "message index (channel {channel})"),
            Part::DataEnd => write!(f, "data end"),
            Part::Summary => write!(f, "summary"),
            Part::Footer => write!(f, "footer"),
            Part::EndMagic => write!(f, "end magic"),
            Part::Unreadable { guess } => write!(f, "unreadable bytes ({guess})"),
        }
    }
}

/// How much a region can be trusted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Status {
    /// Its CRC matches (a message index, which has none: it equals the one
    /// its intact chunk implies).
    Intact,
    /// Parsed strictly, but it has no CRC of its own (header, metadata,
    /// data end, magic): the data-section CRC checks it.
    Unchecked,
    /// Its content is intact (CRC) and used, but a field outside the CRC
    /// disagrees with it (e.g. a chunk's stated trial range).
    Inconsistent(String),
    /// Not used.
    Damaged(String),
}

impl Status {
    /// Intact, unchecked or inconsistent: its content is used.
    pub fn usable(&self) -> bool {
        !matches!(self, Status::Damaged(_))
    }
}

/// A byte range of the file and what it holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Region {
    /// First byte.
    pub offset: u64,
    /// Length in bytes.
    pub len: u64,
    /// What it is.
    pub part: Part,
    /// Whether it checks.
    pub status: Status,
}

impl Region {
    /// The byte range.
    pub fn range(&self) -> Range<u64> {
        self.offset..self.offset + self.len
    }
}

/// An intact attachment.
#[derive(Debug, Clone)]
pub struct FoundAttachment {
    /// Index into [`Scan::regions`].
    pub region: usize,
    /// Its header (name, log time, media type).
    pub header: records::AttachmentHeader,
    /// Its data; empty when the scan keeps [`Keep::Definitions`] (see
    /// [`Scan::attachment_data`]).
    pub data: Vec<u8>,
    /// The byte range of its data in the file.
    pub data_range: Range<u64>,
}

/// An intact chunk's records (schemas, channels, messages).
#[derive(Debug)]
pub struct FoundChunk {
    /// Index into [`Scan::regions`].
    pub region: usize,
    /// Its header.
    pub header: records::ChunkHeader,
    /// The records it holds, in order; only its schema and channel records
    /// when the scan keeps [`Keep::Definitions`].
    pub records: Vec<Record<'static>>,
    /// The message index records that belong after it (MCAP's writer
    /// emits one per channel with messages), to check the ones the file has.
    pub message_indexes: Vec<MessageIndexPrint>,
    /// The log times (trial indices) its CRC-checked messages span, end
    /// exclusive; `None` when it holds no message. Unlike its header's
    /// `message_start_time` and `message_end_time`, which no CRC covers.
    pub holds: Option<Range<u64>>,
}

/// What a scan keeps of each intact chunk's records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Keep {
    /// All of them (schemas, channels, messages).
    Everything,
    /// Only its schema and channel records: its messages are checked as
    /// they are with [`Keep::Everything`] and dropped, so the scan holds at
    /// most one chunk's messages at a time; [`open_chunk`] reads them again.
    /// Nor does it copy the attachments' data ([`Scan::attachment_data`]
    /// reads it from the file's bytes).
    Definitions,
}

/// The summary section, when the footer's CRC of it matches.
#[derive(Debug, Default)]
pub struct Summary {
    /// Its first byte.
    pub start: u64,
    /// Statistics record.
    pub statistics: Option<records::Statistics>,
    /// Schema records: header and data.
    pub schemas: Vec<(records::SchemaHeader, Vec<u8>)>,
    /// Channel records.
    pub channels: Vec<records::Channel>,
    /// Chunk indexes.
    pub chunk_indexes: Vec<records::ChunkIndex>,
    /// Attachment indexes.
    pub attachment_indexes: Vec<records::AttachmentIndex>,
    /// Metadata indexes.
    pub metadata_indexes: Vec<records::MetadataIndex>,
}

/// The data-section CRC check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DataCrc {
    /// The stored CRC equals the CRC of the data section.
    Match,
    /// They differ.
    Mismatch {
        /// Stored in the data end record.
        stored: u32,
        /// Computed from the bytes.
        computed: u32,
    },
    /// No stored CRC to compare with (a cut file), with why.
    Unavailable(String),
}

/// A single flipped bit that [`scan`] located and undid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Flip {
    /// Byte offset in the file.
    pub offset: u64,
    /// Bit within the byte (0 = least significant).
    pub bit: u8,
}

/// The result of [`scan`].
#[derive(Debug)]
pub struct Scan {
    /// File length in bytes.
    pub len: u64,
    /// Which records its chunks hold (the caps they were checked with).
    pub kind: super::caps::Kind,
    /// The whole file, in order, as regions.
    pub regions: Vec<Region>,
    /// The MCAP header record, when readable.
    pub header: Option<records::Header>,
    /// Readable metadata records, in file order, with their region index.
    pub metadata: Vec<(usize, records::Metadata)>,
    /// Intact attachments, in file order.
    pub attachments: Vec<FoundAttachment>,
    /// Intact chunks, in file order.
    pub chunks: Vec<FoundChunk>,
    /// Offset of the data end record, when known.
    pub data_end: Option<u64>,
    /// The data-section CRC check.
    pub data_crc: DataCrc,
    /// The summary section, when its CRC matches.
    pub summary: Option<Summary>,
    /// Why the summary and footer are not usable, when they are not.
    pub summary_problem: Option<String>,
    /// A single flipped bit that was located and undone: every other field
    /// describes the corrected bytes.
    pub corrected: Option<Flip>,
    /// Why the walk gave up on the file (its failed checks cost more than
    /// any file cgrail writes can make them cost): readers refuse it.
    pub refused: Option<String>,
    /// What it kept of the chunks' records.
    pub kept: Keep,
}

impl Scan {
    /// The trials of the chunk at `offset`: what its intact content holds,
    /// else what the intact summary's chunk index says.
    pub fn chunk_trials(&self, offset: u64) -> Option<Range<u64>> {
        self.chunks
            .iter()
            .find(|c| self.regions[c.region].offset == offset)
            .and_then(|c| c.holds.clone())
            .or_else(|| self.indexed_chunk(offset))
    }

    /// The trials the intact summary's chunk index gives the chunk at `offset`.
    pub fn indexed_chunk(&self, offset: u64) -> Option<Range<u64>> {
        let sm = self.summary.as_ref()?;
        sm.chunk_indexes
            .iter()
            .find(|c| c.chunk_start_offset == offset)
            .map(|c| c.message_start_time..c.message_end_time.saturating_add(1))
    }

    /// The trials of the chunk whose message index lies at `offset`, by the
    /// intact summary's chunk indexes.
    pub fn indexed_chunk_of_message_index(&self, offset: u64) -> Option<Range<u64>> {
        let sm = self.summary.as_ref()?;
        sm.chunk_indexes
            .iter()
            .find(|c| c.message_index_offsets.values().any(|&o| o == offset))
            .map(|c| c.message_start_time..c.message_end_time.saturating_add(1))
    }

    /// The name of the attachment the intact summary's index puts at
    /// `offset`, `len` bytes long.
    pub fn indexed_attachment(&self, offset: u64, len: u64) -> Option<&str> {
        let sm = self.summary.as_ref()?;
        sm.attachment_indexes
            .iter()
            .find(|a| a.offset == offset && a.length == len)
            .map(|a| a.name.as_str())
    }

    /// The data of `a`, one of [`Scan::attachments`]: the data kept, or,
    /// when the scan keeps [`Keep::Definitions`], the range of `bytes` (the
    /// file the scan walked) that holds it, with the [`Scan::corrected`]
    /// bit undone.
    pub fn attachment_data<'a>(&self, a: &'a FoundAttachment, bytes: &'a [u8]) -> Cow<'a, [u8]> {
        if self.kept == Keep::Everything {
            return Cow::Borrowed(&a.data);
        }
        let r = a.data_range.start as usize..a.data_range.end as usize;
        undo_flip(
            bytes.get(r).unwrap_or_default(),
            a.data_range.start,
            self.corrected,
        )
    }

    /// The region holding byte `offset`.
    pub fn region_at(&self, offset: u64) -> Option<&Region> {
        self.regions.iter().find(|r| r.range().contains(&offset))
    }

    /// True when every region is intact or unchecked and the data-section
    /// CRC matches: nothing is damaged (a cut file is not intact).
    pub fn is_intact(&self) -> bool {
        self.corrected.is_none()
            && self.data_crc == DataCrc::Match
            && self
                .regions
                .iter()
                .all(|r| matches!(r.status, Status::Intact | Status::Unchecked))
    }
}

/// Walk `bytes` as an MCAP file (see the module doc), keeping every
/// intact chunk's records.
pub fn scan(bytes: &[u8]) -> Scan {
    scan_keeping(bytes, Keep::Everything)
}

/// [`scan`], keeping what `keep` says of the chunks' records.
pub fn scan_keeping(bytes: &[u8], keep: Keep) -> Scan {
    let first = walk::walk(bytes, keep);
    if first.refused.is_some() {
        return first;
    }
    let DataCrc::Mismatch { stored, computed } = first.data_crc else {
        return first;
    };
    // Look for one flipped bit among the bytes no other CRC covers.
    let Some(de) = first.data_end else {
        return first;
    };
    let candidates = unchecked_bytes(&first);
    let Some(flip) = locate_flip(bytes, de as usize, stored ^ computed, &candidates) else {
        return first;
    };
    let mut fixed = bytes.to_vec();
    fixed[flip.offset as usize] ^= 1 << flip.bit;
    let mut second = walk::walk(&fixed, keep);
    let clean = second.data_crc == DataCrc::Match
        && second
            .regions
            .iter()
            .filter(|r| r.offset < de)
            .all(|r| r.status.usable());
    if !clean {
        return first;
    }
    second.corrected = Some(flip);
    second
}

/// The byte ranges of the data section that only the data-section CRC covers.
fn unchecked_bytes(s: &Scan) -> Vec<Range<u64>> {
    let de = s.data_end.unwrap_or(0);
    let mut out = Vec::new();
    for r in s.regions.iter().filter(|r| r.offset < de) {
        let end = r.range().end.min(de);
        let take = match (&r.part, &r.status) {
            (Part::Magic | Part::Header | Part::Metadata(_) | Part::MessageIndex { .. }, _) => {
                r.len
            }
            (Part::Unreadable { .. }, _) => {
                // Before the first chunk or attachment (header, metadata): all of it.
                let head = !s.regions.iter().any(|q| {
                    q.offset < r.offset && matches!(q.part, Part::Chunk | Part::Attachment(_))
                });
                if head { r.len } else { FRAMING_CANDIDATES }
            }
            // Opcode, length and the chunk header fields (the CRC covers
            // only the decompressed records).
            (Part::Chunk, _) => FRAMING_CANDIDATES,
            // Opcode and length (the CRC covers the rest).
            (Part::Attachment(_), _) => 9,
            _ => 0,
        };
        out.push(r.offset..(r.offset + take).min(end));
    }
    out
}

fn region_of(start: usize, end: usize, part: Part, status: Status) -> Region {
    Region {
        offset: start as u64,
        len: (end - start) as u64,
        part,
        status,
    }
}

#[cfg(test)]
mod tests;
