//! Locating one flipped bit by the data-section CRC's syndrome (for
//! [`super::scan`]: see its module doc, "One flipped bit where no other CRC
//! looks").

use std::borrow::Cow;
use std::ops::Range;

/// A single flipped bit that [`scan`](super::scan) located and undid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Flip {
    /// Byte offset in the file.
    pub offset: u64,
    /// Bit within the byte (0 = least significant).
    pub bit: u8,
}

/// The CRC-32 (IEEE, reflected) byte table.
fn crc_table() -> [u32; 256] {
    let mut t = [0u32; 256];
    for (i, e) in t.iter_mut().enumerate() {
        let mut c = i as u32;
        for _ in 0..8 {
            c = if c & 1 == 1 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
        *e = c;
    }
    t
}

/// The one bit among `candidates` (byte ranges below `len`) whose flip
/// changes the CRC-32 of `bytes[..len]` by `syndrome`, if exactly one does.
///
/// For two messages of equal length, `crc(a) ^ crc(b)` is the CRC register
/// (zero start, no final xor) of `a ^ b`; for a single bit `j` at byte `k`
/// that is `Z^(len-1-k)(T[1 << j])`, with `Z` one zero byte's step.
pub fn locate_flip(
    bytes: &[u8],
    len: usize,
    syndrome: u32,
    candidates: &[Range<u64>],
) -> Option<Flip> {
    if syndrome == 0 || len == 0 || len > bytes.len() {
        return None;
    }
    let t = crc_table();
    let mut ranges: Vec<Range<u64>> = candidates
        .iter()
        .filter(|r| r.start < r.end && r.start < len as u64)
        .cloned()
        .collect();
    ranges.sort_by_key(|r| r.start);
    let lowest = ranges.first()?.start as usize;
    // ranges[..open] start at or before k (k only decreases).
    let mut open = ranges.len();
    let mut v: [u32; 8] = std::array::from_fn(|j| t[1 << j]);
    let mut found = None;
    let mut k = len - 1;
    loop {
        while open > 0 && ranges[open - 1].start > k as u64 {
            open -= 1;
        }
        if open > 0
            && ranges[..open]
                .iter()
                .rev()
                .take(2)
                .any(|r| r.contains(&(k as u64)))
        {
            for (j, &s) in v.iter().enumerate() {
                if s == syndrome {
                    if found.is_some() {
                        return None; // two bits explain it: ambiguous
                    }
                    found = Some(Flip {
                        offset: k as u64,
                        bit: j as u8,
                    });
                }
            }
        }
        if k == lowest {
            break;
        }
        for s in &mut v {
            *s = (*s >> 8) ^ t[(*s & 0xff) as usize];
        }
        k -= 1;
    }
    found
}

/// `part`, the file's bytes from offset `start`, with `flip` undone when it
/// lies in them.
pub(super) fn undo_flip(part: &[u8], start: u64, flip: Option<Flip>) -> Cow<'_, [u8]> {
    let mut out = Cow::Borrowed(part);
    if let Some(f) = flip.filter(|f| (start..start + part.len() as u64).contains(&f.offset)) {
        out.to_mut()[(f.offset - start) as usize] ^= 1 << f.bit;
    }
    out
}
