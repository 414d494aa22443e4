//! A bounds-checked little-endian byte cursor and CRC-32, shared by the binary readers.

use std::path::Path;

use super::MotionError;

/// Reads from a byte slice; every read checks the length and reports a
/// [`MotionError::Truncated`] naming what was being read.
pub(crate) struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
    file: &'a Path,
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(buf: &'a [u8], file: &'a Path) -> Self {
        Self { buf, pos: 0, file }
    }

    pub(crate) fn at(buf: &'a [u8], pos: usize, file: &'a Path) -> Self {
        Self { buf, pos, file }
    }

    pub(crate) fn pos(&self) -> usize {
        self.pos
    }

    pub(crate) fn remaining(&self) -> usize {
        self.buf.len().saturating_sub(self.pos)
    }

    /// The truncation error for `n` bytes of `what` at the current position.
    pub(crate) fn truncated(&self, what: impl Into<String>, n: u64) -> MotionError {
        MotionError::Truncated {
            file: self.file.to_path_buf(),
            what: what.into(),
            offset: self.pos as u64,
            expected: n,
            found: self.remaining() as u64,
        }
    }

    /// The next `n` bytes.
    pub(crate) fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], MotionError> {
        if n > self.remaining() {
            return Err(self.truncated(what, n as u64));
        }
        let out = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    /// The next `n` bytes where `n` comes from the file as a `u64`.
    pub(crate) fn take_u64(&mut self, n: u64, what: &str) -> Result<&'a [u8], MotionError> {
        match usize::try_from(n) {
            Ok(n) => self.take(n, what),
            Err(_) => Err(self.truncated(what, n)),
        }
    }

    pub(crate) fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], MotionError> {
        let mut out = [0; N];
        out.copy_from_slice(self.take(N, what)?);
        Ok(out)
    }

    pub(crate) fn u8(&mut self, what: &str) -> Result<u8, MotionError> {
        Ok(self.array::<1>(what)?[0])
    }

    pub(crate) fn u16(&mut self, what: &str) -> Result<u16, MotionError> {
        Ok(u16::from_le_bytes(self.array(what)?))
    }

    pub(crate) fn u32(&mut self, what: &str) -> Result<u32, MotionError> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    pub(crate) fn i32(&mut self, what: &str) -> Result<i32, MotionError> {
        Ok(i32::from_le_bytes(self.array(what)?))
    }

    pub(crate) fn u64(&mut self, what: &str) -> Result<u64, MotionError> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }

    pub(crate) fn f32(&mut self, what: &str) -> Result<f32, MotionError> {
        Ok(f32::from_le_bytes(self.array(what)?))
    }

    /// Bytes up to (not including) the next `\n`, which is consumed.
    pub(crate) fn line(&mut self, what: &str) -> Result<&'a [u8], MotionError> {
        let rest = &self.buf[self.pos.min(self.buf.len())..];
        match rest.iter().position(|&b| b == b'\n') {
            Some(n) => {
                self.pos += n + 1;
                Ok(&rest[..n])
            }
            None => Err(self.truncated(
                format!("{what} (a line ended by \\n)"),
                rest.len() as u64 + 1,
            )),
        }
    }
}

const CRC_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
};

/// CRC-32 (IEEE 802.3, as zip, gzip and zlib's `crc32` compute it).
pub(crate) fn crc32(data: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in data {
        c = CRC_TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    !c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn reads_past_the_end_are_truncation_errors() {
        let file = Path::new("x.bin");
        let mut c = Cursor::new(&[1, 2, 3], file);
        assert_eq!(c.u16("a").unwrap(), 0x0201);
        match c.u32("the count") {
            Err(MotionError::Truncated {
                what,
                offset: 2,
                expected: 4,
                found: 1,
                ..
            }) => assert_eq!(what, "the count"),
            other => panic!("{other:?}"),
        }
        assert!(c.take_u64(u64::MAX, "big").is_err());
    }
}
