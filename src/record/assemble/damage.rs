//! Stage 7 of [`super::assemble`]: every damaged part of the file, in file
//! order (the regions that are damaged, inconsistent or not used, a
//! corrected bit, the data-section CRC, the summary, a cut).

use super::state::Assembly;
use crate::record::damage::{Damage, PartName};
use crate::record::scan::{DATA_END_LEN, DataCrc, Scan, Status};

impl Assembly<'_> {
    /// Stage 7: every damaged part, in file order.
    pub(super) fn list_damage(&mut self) {
        self.region_damage();
        self.damage.extend(flip_damage(self.s));
        self.damage.extend(data_crc_damage(self.s));
        self.summary_damage();
        self.summary_and_header_damage();
        if self.s.data_end.is_none() {
            self.damage.push(cut_damage(self.s.len));
        }
        self.damage.sort_by_key(|d| (d.offset, d.len));
    }

    /// Every region that is damaged, inconsistent or not used.
    fn region_damage(&mut self) {
        let s = self.s;
        for (i, r) in s.regions.iter().enumerate() {
            let message = match (&r.status, self.rejected.get(&i)) {
                (_, Some(m)) => m.clone(),
                (Status::Damaged(m) | Status::Inconsistent(m), None) => m.clone(),
                _ => continue,
            };
            self.damage.push(Damage {
                part: PartName::of(s, r),
                offset: r.offset,
                len: r.len,
                lost: vec![],
                message,
                corrected: false,
            });
        }
    }

    /// A file with a data end record but no intact summary.
    fn summary_damage(&mut self) {
        let s = self.s;
        let Some(de) = s.data_end else {
            return;
        };
        if s.summary.is_some() || self.damage.iter().any(|d| d.part == PartName::Summary) {
            return;
        }
        let start = de + DATA_END_LEN as u64;
        self.damage.push(Damage {
            part: PartName::Summary,
            offset: start,
            len: s.len - start.min(s.len),
            lost: vec![],
            message: s
                .summary_problem
                .clone()
                .unwrap_or_else(|| "the summary and footer are missing".into()),
            corrected: false,
        });
    }
}

/// The flipped bit the scan located and undid, as a corrected damage.
fn flip_damage(s: &Scan) -> Option<Damage> {
    let f = s.corrected?;
    Some(Damage {
        part: PartName::at(s, f.offset),
        offset: f.offset,
        len: 1,
        lost: vec![],
        message: format!(
            "bit {} of byte {} was flipped; located with the data-section CRC and undone \
             while reading",
            f.bit, f.offset
        ),
        corrected: true,
    })
}

/// A data-section CRC that does not match although every chunk and
/// attachment is intact: the stored CRC (one byte off) or the bytes only
/// it covers are damaged.
fn data_crc_damage(s: &Scan) -> Option<Damage> {
    let (DataCrc::Mismatch { stored, computed }, Some(de)) = (&s.data_crc, s.data_end) else {
        return None;
    };
    let elsewhere = s
        .regions
        .iter()
        .any(|r| r.offset < de && !matches!(r.status, Status::Intact | Status::Unchecked));
    if elsewhere {
        return None;
    }
    let single = (0..4).any(|i| (stored ^ computed) & !(0xffu32 << (8 * i)) == 0);
    Some(if single {
        Damage {
            part: PartName::DataEnd,
            offset: de,
            len: DATA_END_LEN as u64,
            lost: vec![],
            message: format!(
                "the data-section CRC it stores ({stored:08x}) is one byte off the CRC of \
                 the data section ({computed:08x}): the stored CRC itself is damaged; every \
                 chunk and attachment is intact"
            ),
            corrected: false,
        }
    } else {
        Damage {
            part: PartName::DataSection,
            offset: 0,
            len: de,
            lost: vec![],
            message: format!(
                "the data-section CRC does not match (stored {stored:08x}, computed \
                 {computed:08x}): bytes that no other CRC covers (the header, the metadata, \
                 a chunk's header or the stored CRC) are damaged; every chunk and attachment \
                 is intact"
            ),
            corrected: false,
        }
    })
}

/// A file of `len` bytes that ends before its data end record.
fn cut_damage(len: u64) -> Damage {
    Damage {
        part: PartName::EndOfFile,
        offset: len,
        len: 0,
        lost: vec![],
        message: format!("the file ends at byte {len}, before its data end record: it was cut"),
        corrected: false,
    }
}
