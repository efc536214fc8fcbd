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
//! records are parsed and checked in `scan/parse.rs`. The files of
//! `scan/` use each other one way: `cursor.rs` (bounds-checked reads) and
//! `flip.rs` (one flipped bit) at the bottom, `model.rs` (what a scan
//! finds: [`Region`], [`Part`], [`Status`], [`Scan`], the framing sizes),
//! `parse.rs`, `walk.rs`, and this file, the driver, on top.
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

use std::ops::Range;

mod cursor;
mod flip;
mod model;
mod parse;
mod walk;
pub use flip::{Flip, locate_flip};
pub use model::{
    DATA_END_LEN, DataCrc, FoundAttachment, FoundChunk, Guess, Keep, MAGIC_LEN, MessageIndexPrint,
    Part, RECORD_PREFIX_LEN, Region, Scan, Status, Summary,
};
pub use parse::open_chunk;

/// Bytes of a damaged region's start that may hold a located flipped bit.
const FRAMING_CANDIDATES: u64 = 64;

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

#[cfg(test)]
mod tests;
