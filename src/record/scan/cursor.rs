//! Bounds-checked little-endian reading of MCAP record bodies (for
//! [`super::parse`]): nothing is allocated from a length that was not
//! checked against the bytes there are.

use crate::record::caps;

pub(super) fn read_u64(b: &[u8], at: usize) -> Option<u64> {
    let s = b.get(at..at.checked_add(8)?)?;
    Some(u64::from_le_bytes(s.try_into().ok()?))
}

pub(super) fn read_u32(b: &[u8], at: usize) -> Option<u32> {
    let s = b.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(s.try_into().ok()?))
}

/// A bounds-checked little-endian cursor (no allocation from unchecked lengths).
pub(super) struct Cur<'a> {
    b: &'a [u8],
    pub(super) p: usize,
}

impl<'a> Cur<'a> {
    pub(super) fn new(b: &'a [u8]) -> Self {
        Cur { b, p: 0 }
    }
    pub(super) fn bytes(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.b.get(self.p..self.p.checked_add(n)?)?;
        self.p += n;
        Some(s)
    }
    pub(super) fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.bytes(4)?.try_into().ok()?))
    }
    pub(super) fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.bytes(8)?.try_into().ok()?))
    }
    pub(super) fn string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        String::from_utf8(self.bytes(n)?.to_vec()).ok()
    }
    /// A string of at most [`caps::MAX_NAME_BYTES`] (longer: `None`, nothing copied).
    pub(super) fn short_string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        if n > caps::MAX_NAME_BYTES {
            return None;
        }
        String::from_utf8(self.bytes(n)?.to_vec()).ok()
    }
    pub(super) fn done(&self) -> bool {
        self.p == self.b.len()
    }
}
