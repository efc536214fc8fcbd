//! What a scan finds (for [`super::scan`] and its walk): the MCAP framing
//! sizes, the [`Region`]s of a file and what each [`Part`] is and how
//! far it is trusted ([`Status`]), the intact records kept, and the
//! [`Scan`] itself. Only [`super::flip`] (the [`Flip`] a scan may undo) is
//! below it; `parse.rs`, `walk.rs` and the driver `scan.rs` build on it.

use std::borrow::Cow;
use std::ops::Range;

use mcap::records::{self, Record};

use super::flip::{Flip, undo_flip};
use crate::record::caps::Kind;

/// Bytes of an MCAP record's framing: its opcode and 8-byte length.
pub const RECORD_PREFIX_LEN: usize = 9;

/// Bytes of the MCAP data end record: its framing and the 4-byte
/// data-section CRC.
pub const DATA_END_LEN: usize = RECORD_PREFIX_LEN + DATA_END_BODY_LEN as usize;

/// Bytes of the data end record's body (its length field): the CRC.
pub(super) const DATA_END_BODY_LEN: u64 = 4;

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
    /// most one chunk's messages at a time; [`open_chunk`](super::open_chunk) reads them again.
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

/// The result of [`scan`](super::scan).
#[derive(Debug)]
pub struct Scan {
    /// File length in bytes.
    pub len: u64,
    /// Which records its chunks hold (the caps they were checked with).
    pub kind: Kind,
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

/// What identifies a message index record's body: its channel, byte length
/// and CRC-32 (MCAP gives the record no CRC of its own; the one that would
/// be written after an intact chunk is computed from the chunk's records,
/// so comparing the two checks it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MessageIndexPrint {
    /// The channel it indexes.
    pub channel: u16,
    /// Bytes of the record's body.
    pub len: u64,
    /// CRC-32 of the body.
    pub crc: u32,
}

pub(super) fn region_of(start: usize, end: usize, part: Part, status: Status) -> Region {
    Region {
        offset: start as u64,
        len: (end - start) as u64,
        part,
        status,
    }
}
