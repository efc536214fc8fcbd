//! One pass of [`super::scan`] over a file (no correction): a [`Walk`]
//! whose fields carry where it is, with one short method per record kind.

use std::ops::Range;

use mcap::records::{self, Record, op};

use super::model::{
    DATA_END_BODY_LEN, DATA_END_LEN, DataCrc, FoundAttachment, FoundChunk, Keep, MAGIC_LEN,
    MessageIndexPrint, Part, RECORD_PREFIX_LEN, Scan, Status, region_of,
};
use super::parse::{
    CheckedChunk, Content, Found, Meter, Tail, guess, message_index_status, read_u32, read_u64,
    record_at, resync, tail,
};

/// One pass over the file (no correction): the leading magic, the data
/// section record by record, the summary and footer, the data-section CRC.
pub(super) fn walk(b: &[u8], keep: Keep) -> Scan {
    let mut w = Walk::new(b, keep);
    if !w.magic() {
        return w.s;
    }
    let tail = tail(b);
    if let Ok(t) = &tail {
        w.limit = t.data_end as usize;
        w.starts = t.starts.clone();
    }
    w.data_section();
    match tail {
        Ok(t) => w.summary_section(t),
        Err(why) => w.no_summary(why),
    }
    w.check_data_crc();
    w.s.kind = w.meter.kind;
    w.s
}

/// The state of [`walk`]: the scan so far and where the walk is.
struct Walk<'b> {
    b: &'b [u8],
    keep: Keep,
    s: Scan,
    meter: Meter,
    /// The next byte to read.
    pos: usize,
    /// Where the data section ends (the data end record the summary points
    /// to, else the end of the file).
    limit: usize,
    /// Where the summary's indexes say the data section's records start.
    starts: Vec<u64>,
    /// A chunk or attachment was read: no header or metadata from here on.
    seen_content: bool,
    /// The intact chunk that the records at `pos` follow directly (only
    /// message indexes between), for checking its message indexes.
    after_chunk: Option<usize>,
}

impl<'b> Walk<'b> {
    fn new(b: &'b [u8], keep: Keep) -> Self {
        let s = Scan {
            len: b.len() as u64,
            regions: Vec::new(),
            header: None,
            metadata: Vec::new(),
            attachments: Vec::new(),
            chunks: Vec::new(),
            data_end: None,
            data_crc: DataCrc::Unavailable("the file ends before its data end record".into()),
            summary: None,
            summary_problem: None,
            corrected: None,
            refused: None,
            kept: keep,
            kind: crate::record::caps::Kind::Own,
        };
        Walk {
            b,
            keep,
            s,
            meter: Meter::new(b.len()),
            pos: MAGIC_LEN,
            limit: b.len(),
            starts: Vec::new(),
            seen_content: false,
            after_chunk: None,
        }
    }

    fn push(&mut self, start: usize, end: usize, part: Part, status: Status) {
        self.s.regions.push(region_of(start, end, part, status));
    }

    /// The leading magic; false when the file is shorter than it.
    fn magic(&mut self) -> bool {
        let b = self.b;
        if b.len() < MAGIC_LEN {
            let why = "the file is shorter than the MCAP magic";
            self.push(0, b.len(), Part::Magic, Status::Damaged(why.into()));
            return false;
        }
        let status = if b.starts_with(mcap::MAGIC) {
            Status::Unchecked
        } else {
            Status::Damaged("not the MCAP magic".into())
        };
        self.push(0, MAGIC_LEN, Part::Magic, status);
        true
    }

    /// Every record of the data section, up to its data end record.
    fn data_section(&mut self) {
        while self.pos < self.limit {
            let read = record_at(
                self.b,
                self.pos,
                self.limit,
                !self.seen_content,
                &mut self.meter,
            );
            let done = match read {
                Ok(found) => self.record(found),
                Err(why) => self.unreadable(why),
            };
            if done {
                break;
            }
        }
    }

    /// Keep the record read at `pos`; true at the data end record.
    fn record(&mut self, found: Found) -> bool {
        let (pos, end) = (self.pos, found.end);
        let follows = self.after_chunk.take();
        self.pos = end;
        match found.content {
            Content::Header(h) => {
                self.push(pos, end, Part::Header, Status::Unchecked);
                self.s.header = Some(h);
            }
            Content::Metadata(m) => {
                let part = Part::Metadata(m.name.clone());
                self.push(pos, end, part, Status::Unchecked);
                self.meter.kind =
                    crate::record::caps::Kind::of_metadata(&m).unwrap_or(self.meter.kind);
                self.s.metadata.push((self.s.regions.len() - 1, m));
            }
            Content::Attachment(header, data_range) => {
                self.attachment(pos, end, header, data_range)
            }
            Content::Chunk(c) => self.chunk(pos, end, c),
            Content::MessageIndex(found) => self.message_index(pos, end, found, follows),
            Content::DataEnd => {
                self.push(pos, end, Part::DataEnd, Status::Unchecked);
                self.s.data_end = Some(pos as u64);
                return true;
            }
        }
        false
    }

    fn attachment(
        &mut self,
        pos: usize,
        end: usize,
        header: records::AttachmentHeader,
        data_range: Range<usize>,
    ) {
        self.seen_content = true;
        let region = self.s.regions.len();
        let part = Part::Attachment(header.name.clone());
        self.push(pos, end, part, Status::Intact);
        let data = match self.keep {
            Keep::Everything => self.b[data_range.clone()].to_vec(),
            Keep::Definitions => Vec::new(),
        };
        self.s.attachments.push(FoundAttachment {
            region,
            header,
            data,
            data_range: data_range.start as u64..data_range.end as u64,
        });
    }

    fn chunk(&mut self, pos: usize, end: usize, mut c: CheckedChunk) {
        self.seen_content = true;
        if self.keep == Keep::Definitions {
            c.records.retain(|r| !matches!(r, Record::Message { .. }));
            c.records.shrink_to_fit();
        }
        let status = match c.note {
            Some(n) => Status::Inconsistent(n),
            None => Status::Intact,
        };
        let region = self.s.regions.len();
        self.push(pos, end, Part::Chunk, status);
        self.after_chunk = Some(self.s.chunks.len());
        self.s.chunks.push(FoundChunk {
            region,
            header: c.header,
            records: c.records,
            message_indexes: c.message_indexes,
            holds: c.holds,
        });
    }

    /// A message index, checked against the intact chunk it `follows`.
    fn message_index(
        &mut self,
        pos: usize,
        end: usize,
        found: MessageIndexPrint,
        follows: Option<usize>,
    ) {
        let (chunk, status) = match follows {
            Some(i) => {
                let c = &self.s.chunks[i];
                let status = message_index_status(&found, &c.message_indexes);
                (Some(self.s.regions[c.region].offset), status)
            }
            // After damage: nothing to check it against (the data-section
            // CRC still covers it).
            None => (None, Status::Unchecked),
        };
        let channel = found.channel;
        self.push(pos, end, Part::MessageIndex { channel, chunk }, status);
        self.after_chunk = follows;
    }

    /// No record that checks at `pos` (`why`): unreadable bytes up to the
    /// next record that does; true when the walk gives up on the file.
    fn unreadable(&mut self, why: String) -> bool {
        let (b, pos) = (self.b, self.pos);
        self.after_chunk = None;
        let head = !self.seen_content;
        let next = resync(b, pos + 1, self.limit, &self.starts, head, &mut self.meter);
        let guess = guess(
            b,
            pos,
            pos == MAGIC_LEN || (head && self.s.header.is_some()),
        );
        if self.meter.exhausted() {
            let why = format!(
                "from byte {pos} on, records overlap each other and claim the rest of \
                 the file: checking them would cost more than {} bytes of work (4 \
                 times the file's size and one chunk), which no file cgrail writes \
                 needs, damaged or not; it is not a recording cgrail wrote (crafted, or \
                 another format), so it is refused",
                self.meter.budget
            );
            let part = Part::Unreadable { guess };
            self.push(pos, self.limit, part, Status::Damaged(why.clone()));
            self.s.refused = Some(why);
            self.pos = self.limit;
            return true;
        }
        self.push(pos, next, Part::Unreadable { guess }, Status::Damaged(why));
        self.pos = next;
        false
    }

    /// The intact summary and footer (the data end record where the
    /// summary puts it, if the walk did not reach one), and the end magic.
    fn summary_section(&mut self, t: Tail) {
        let b = self.b;
        let (de, footer) = (t.data_end as usize, t.footer as usize);
        if self.s.data_end.is_none() {
            // The walk stopped where the summary says the data end record is.
            let ok =
                b.get(de) == Some(&op::DATA_END) && read_u64(b, de + 1) == Some(DATA_END_BODY_LEN);
            let status = if ok {
                Status::Unchecked
            } else {
                Status::Damaged("not a data end record".into())
            };
            self.push(de, de + DATA_END_LEN, Part::DataEnd, status);
            self.s.data_end = Some(de as u64);
        }
        self.push(de + DATA_END_LEN, footer, Part::Summary, Status::Intact);
        let end_magic = b.len() - MAGIC_LEN;
        self.push(footer, end_magic, Part::Footer, Status::Intact);
        let status = if b.ends_with(mcap::MAGIC) {
            Status::Unchecked
        } else {
            Status::Damaged("not the MCAP magic".into())
        };
        self.push(end_magic, b.len(), Part::EndMagic, status);
        self.s.summary = Some(t.summary);
    }

    /// No intact summary and footer (`why`): what follows the data end
    /// record, if anything, is a damaged summary.
    fn no_summary(&mut self, why: String) {
        if self.s.data_end.is_none() {
            return;
        }
        let n = self.b.len();
        if self.pos < n {
            self.push(self.pos, n, Part::Summary, Status::Damaged(why.clone()));
            self.s.summary_problem = Some(why);
        } else {
            self.s.summary_problem =
                Some("the file ends after its data end record, without a summary or footer".into());
        }
    }

    /// The data-section CRC the data end record stores, against the bytes.
    fn check_data_crc(&mut self) {
        let Some(de) = self.s.data_end else {
            return;
        };
        let (b, de) = (self.b, de as usize);
        self.s.data_crc = match read_u32(b, de + RECORD_PREFIX_LEN) {
            Some(stored) if stored != 0 => {
                let computed = crc32fast::hash(&b[..de]);
                if stored == computed {
                    DataCrc::Match
                } else {
                    DataCrc::Mismatch { stored, computed }
                }
            }
            Some(_) => DataCrc::Unavailable("the data end record holds no CRC".into()),
            None => DataCrc::Unavailable("the data end record is cut".into()),
        };
    }
}
