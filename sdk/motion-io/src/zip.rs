//! A minimal zip reader for `.npz` archives: the central directory (with zip64), stored and
//! deflated members, CRC-32 checked. No encryption, no multi-disk archives.

use std::borrow::Cow;
use std::path::Path;

use super::bytes::{crc32, Cursor};
use super::MotionError;

const EOCD: u32 = 0x0605_4b50;
const ZIP64_EOCD: u32 = 0x0606_4b50;
const ZIP64_LOCATOR: u32 = 0x0706_4b50;
const CENTRAL: u32 = 0x0201_4b50;
const LOCAL: u32 = 0x0403_4b50;

/// One member of the archive.
#[derive(Debug)]
struct Entry {
    name: String,
    method: u16,
    flags: u16,
    crc: u32,
    compressed: u64,
    uncompressed: u64,
    local_offset: u64,
}

/// A zip archive held in memory.
#[derive(Debug)]
pub(crate) struct ZipArchive<'a> {
    data: &'a [u8],
    file: &'a Path,
    entries: Vec<Entry>,
}

impl<'a> ZipArchive<'a> {
    /// Reads the central directory.
    pub(crate) fn open(data: &'a [u8], file: &'a Path) -> Result<Self, MotionError> {
        let not_zip = |detail: &str| MotionError::NotZip {
            file: file.to_path_buf(),
            detail: detail.into(),
        };
        if data.len() < 22 || &data[..2] != b"PK" {
            return Err(not_zip("it does not start with the zip signature `PK`"));
        }
        // The end-of-central-directory record: the last 22 bytes, or earlier when a comment
        // (at most 65 535 bytes) follows it.
        let lowest = data.len().saturating_sub(22 + 0xFFFF);
        let eocd = (lowest..=data.len() - 22)
            .rev()
            .find(|&i| data[i..i + 4] == EOCD.to_le_bytes())
            .ok_or_else(|| not_zip("no end-of-central-directory record (cut short?)"))?;
        let mut c = Cursor::at(data, eocd + 4, file);
        let disk = c.u16("zip disk number")?;
        let cd_disk = c.u16("zip central directory disk")?;
        let _entries_here = c.u16("zip entry count")?;
        let mut count = c.u16("zip entry count")? as u64;
        let mut cd_size = c.u32("zip central directory size")? as u64;
        let mut cd_offset = c.u32("zip central directory offset")? as u64;
        if disk != 0 || cd_disk != 0 {
            return Err(MotionError::unsupported(
                file,
                "zip archive",
                "multi-disk archives",
            ));
        }
        if (count == 0xFFFF || cd_size == 0xFFFF_FFFF || cd_offset == 0xFFFF_FFFF) && eocd >= 20 {
            let mut l = Cursor::at(data, eocd - 20, file);
            if l.u32("zip64 locator")? == ZIP64_LOCATOR {
                let _disk = l.u32("zip64 locator")?;
                let at = l.u64("zip64 locator")?;
                let at = usize::try_from(at).map_err(|_| not_zip("zip64 record out of range"))?;
                let mut z = Cursor::at(data, at, file);
                if z.u32("zip64 end record")? != ZIP64_EOCD {
                    return Err(not_zip("bad zip64 end-of-central-directory signature"));
                }
                z.take(20, "zip64 end record")?;
                let _here = z.u64("zip64 entry count")?;
                count = z.u64("zip64 entry count")?;
                cd_size = z.u64("zip64 central directory size")?;
                cd_offset = z.u64("zip64 central directory offset")?;
            }
        }
        let start = usize::try_from(cd_offset).unwrap_or(usize::MAX);
        if start > data.len() || cd_size > (data.len() - start) as u64 {
            return Err(not_zip("the central directory lies outside the file"));
        }
        let mut c = Cursor::at(data, start, file);
        let mut entries = Vec::new();
        for _ in 0..count {
            if c.u32("zip central directory entry")? != CENTRAL {
                return Err(not_zip("bad central directory entry signature"));
            }
            c.take(4, "zip central directory entry")?;
            let flags = c.u16("zip entry flags")?;
            let method = c.u16("zip entry method")?;
            c.take(4, "zip entry time")?;
            let crc = c.u32("zip entry crc")?;
            let mut compressed = c.u32("zip entry size")? as u64;
            let mut uncompressed = c.u32("zip entry size")? as u64;
            let name_len = c.u16("zip entry name length")? as usize;
            let extra_len = c.u16("zip entry extra length")? as usize;
            let comment_len = c.u16("zip entry comment length")? as usize;
            c.take(8, "zip central directory entry")?;
            let mut local_offset = c.u32("zip entry offset")? as u64;
            let name = String::from_utf8_lossy(c.take(name_len, "zip entry name")?).into_owned();
            let extra = c.take(extra_len, "zip entry extra field")?;
            c.take(comment_len, "zip entry comment")?;
            // The zip64 extra field holds, in this order, the fields that overflowed.
            let mut e = Cursor::new(extra, file);
            while e.remaining() >= 4 {
                let id = e.u16("zip extra field")?;
                let len = e.u16("zip extra field")? as usize;
                let body = e.take(len, "zip extra field")?;
                if id == 1 {
                    let mut b = Cursor::new(body, file);
                    for field in [&mut uncompressed, &mut compressed, &mut local_offset] {
                        if *field == 0xFFFF_FFFF {
                            *field = b.u64("zip64 extra field")?;
                        }
                    }
                }
            }
            entries.push(Entry {
                name,
                method,
                flags,
                crc,
                compressed,
                uncompressed,
                local_offset,
            });
        }
        Ok(Self {
            data,
            file,
            entries,
        })
    }

    /// The member names.
    pub(crate) fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|e| e.name.as_str())
    }

    /// The contents of the member `name`, if present.
    pub(crate) fn read(&self, name: &str) -> Result<Option<Cow<'a, [u8]>>, MotionError> {
        let Some(e) = self.entries.iter().rev().find(|e| e.name == name) else {
            return Ok(None);
        };
        let what = format!("zip member `{name}`");
        if e.flags & 1 != 0 {
            return Err(MotionError::unsupported(self.file, what, "it is encrypted"));
        }
        let at = usize::try_from(e.local_offset).unwrap_or(usize::MAX);
        let mut c = Cursor::at(self.data, at, self.file);
        if c.u32(&what)? != LOCAL {
            return Err(MotionError::NotZip {
                file: self.file.to_path_buf(),
                detail: format!("bad local header signature for `{name}`"),
            });
        }
        c.take(22, &what)?;
        let name_len = c.u16(&what)? as usize;
        let extra_len = c.u16(&what)? as usize;
        c.take(name_len + extra_len, &what)?;
        let raw = c.take_u64(e.compressed, &what)?;
        let out: Cow<'a, [u8]> = match e.method {
            0 => {
                if e.compressed != e.uncompressed {
                    return Err(MotionError::malformed(
                        self.file,
                        what,
                        "a stored member whose sizes differ",
                    ));
                }
                Cow::Borrowed(raw)
            }
            8 => {
                let limit = usize::try_from(e.uncompressed).unwrap_or(usize::MAX);
                let out = miniz_oxide::inflate::decompress_to_vec_with_limit(raw, limit).map_err(
                    |err| MotionError::malformed(self.file, &what, format!("deflate: {err}")),
                )?;
                if out.len() as u64 != e.uncompressed {
                    return Err(MotionError::malformed(
                        self.file,
                        what,
                        format!(
                            "inflates to {} bytes, the directory says {}",
                            out.len(),
                            e.uncompressed
                        ),
                    ));
                }
                Cow::Owned(out)
            }
            m => {
                return Err(MotionError::unsupported(
                    self.file,
                    what,
                    format!("compression method {m} (only stored and deflate)"),
                ))
            }
        };
        let crc = crc32(&out);
        if crc != e.crc {
            return Err(MotionError::malformed(
                self.file,
                what,
                format!("CRC-32 is {crc:08x}, the directory says {:08x}", e.crc),
            ));
        }
        Ok(Some(out))
    }
}
