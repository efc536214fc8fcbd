//! Part of stage 7 of [`super::assemble`]: what the intact summary and the
//! header say, checked against the data section. The footer's CRC vouches
//! only that the summary is the one written, and when the data-section CRC
//! was computed again over changed bytes it vouches for nothing: a summary
//! whose statistics or indexes disagree with the records they describe, or
//! a header that does not name cgrail's profile, is damage (as `mcap
//! doctor` reports it), which `repair` rebuilds.

use super::state::Assembly;
use crate::record::damage::{Damage, PartName};
use crate::record::scan::{Part, Region, Summary};
use crate::record::schema;

impl Assembly<'_> {
    /// The summary's statistics and indexes against an intact data section,
    /// and the header's profile.
    pub(super) fn summary_and_header_damage(&mut self) {
        self.header_profile();
        let s = self.s;
        let whole = s.data_end.is_some() && !self.data_damaged && self.rejected.is_empty();
        let (Some(sm), Some(r), true) =
            (&s.summary, region(s.regions.iter(), Part::Summary), whole)
        else {
            return;
        };
        let problems = self.summary_problems(sm);
        if problems.is_empty() {
            return;
        }
        self.damage.push(Damage {
            part: PartName::Summary,
            offset: r.offset,
            len: r.len,
            lost: vec![],
            message: format!(
                "its CRC matches, but it does not describe the data section: {}",
                problems.join("; ")
            ),
            corrected: false,
        });
    }

    /// What summary `sm` says that the intact data section does not hold.
    fn summary_problems(&self, sm: &Summary) -> Vec<String> {
        let s = self.s;
        let mut out = Vec::new();
        let mut differ = |what: &str, said: u64, holds: u64| {
            if said != holds {
                out.push(format!(
                    "its statistics count {said} {what}, the file holds {holds}"
                ));
            }
        };
        match &sm.statistics {
            Some(st) => {
                differ("messages", st.message_count, self.count);
                if let Some(n) = self.channel.and_then(|c| st.channel_message_counts.get(&c)) {
                    differ("/trial messages", *n, self.count);
                }
                differ("chunks", st.chunk_count.into(), s.chunks.len() as u64);
                differ(
                    "attachments",
                    st.attachment_count.into(),
                    s.attachments.len() as u64,
                );
                differ(
                    "metadata records",
                    st.metadata_count.into(),
                    s.metadata.len() as u64,
                );
            }
            None => out.push("it has no statistics record".into()),
        }
        let offset = |i: usize| s.regions[i].offset;
        let chunks = s.chunks.iter().map(|c| offset(c.region));
        let indexed = sm.chunk_indexes.iter().map(|c| c.chunk_start_offset);
        index_problems(&mut out, "chunk", chunks, indexed);
        let attachments = s.attachments.iter().map(|a| offset(a.region));
        let indexed = sm.attachment_indexes.iter().map(|a| a.offset);
        index_problems(&mut out, "attachment", attachments, indexed);
        let metadata = s.metadata.iter().map(|(i, _)| offset(*i));
        let indexed = sm.metadata_indexes.iter().map(|m| m.offset);
        index_problems(&mut out, "metadata", metadata, indexed);
        out
    }

    /// A header whose profile is not cgrail's (an export copy is refused
    /// before): no CRC of its own covers it.
    fn header_profile(&mut self) {
        let s = self.s;
        let (Some(h), Some(r)) = (&s.header, region(s.regions.iter(), Part::Header)) else {
            return;
        };
        if h.profile == schema::PROFILE {
            return;
        }
        self.damage.push(Damage {
            part: PartName::Header,
            offset: r.offset,
            len: r.len,
            lost: vec![],
            message: format!(
                "its profile is '{}', not '{}', although its metadata is a cgrail recording's",
                h.profile,
                schema::PROFILE
            ),
            corrected: false,
        });
    }
}

/// The first region that is `part`.
fn region<'a>(mut regions: impl Iterator<Item = &'a Region>, part: Part) -> Option<&'a Region> {
    regions.find(|r| r.part == part)
}

/// The records of a kind (`what`) at offsets `found` that the summary's
/// indexes (at offsets `indexed`) miss, and the indexes of no such record.
fn index_problems(
    out: &mut Vec<String>,
    what: &str,
    found: impl Iterator<Item = u64>,
    indexed: impl Iterator<Item = u64>,
) {
    let found: std::collections::BTreeSet<u64> = found.collect();
    let indexed: std::collections::BTreeSet<u64> = indexed.collect();
    let missing: Vec<String> = found.difference(&indexed).map(u64::to_string).collect();
    if !missing.is_empty() {
        out.push(format!(
            "no {what} index for the {what} record at byte {}",
            missing.join(", ")
        ));
    }
    let stray: Vec<String> = indexed.difference(&found).map(u64::to_string).collect();
    if !stray.is_empty() {
        out.push(format!(
            "{what} indexes point to byte {}, where no such record is",
            stray.join(", ")
        ));
    }
}
