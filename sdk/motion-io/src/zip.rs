//! A minimal zip reader for `.npz` archives: the central directory (with zip64), stored and
//! deflated members, CRC-32 checked. No encryption, no multi-disk archives.
//!
//! Zip bombs are bounded ([`signbot_core::limits::max_input_bytes`]): a member whose declared
//! size is over the limit is refused before it is inflated, inflating stops at the declared size
//! (and so at the limit) whatever the data holds, and the members read from one archive may not
//! add up to more than the limit either.

use std::borrow::Cow;
use std::cell::Cell;
use std::path::Path;

use signbot_core::limits::{max_input_bytes, MAX_INPUT_ENV};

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
    /// Bound on one member and on all members read, decompressed \[bytes\].
    limit: u64,
    /// Bytes of the members read so far, decompressed.
    read_so_far: Cell<u64>,
}

impl<'a> ZipArchive<'a> {
    /// Reads the central directory; members are bounded by [`max_input_bytes`].
    pub(crate) fn open(data: &'a [u8], file: &'a Path) -> Result<Self, MotionError> {
        Self::open_with_limit(data, file, max_input_bytes())
    }

    /// [`ZipArchive::open`] with an explicit bound on the decompressed members \[bytes\].
    pub(crate) fn open_with_limit(
        data: &'a [u8],
        file: &'a Path,
        limit: u64,
    ) -> Result<Self, MotionError> {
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
            limit,
            read_so_far: Cell::new(0),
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
        // Refused by its declared size before anything is inflated, alone and with the members
        // read before it.
        let hint = format!("set {MAX_INPUT_ENV} to a larger size in MiB to accept it");
        if e.uncompressed > self.limit {
            return Err(MotionError::over_limit(
                self.file,
                what,
                format!(
                    "decompresses to {} bytes, over the limit of {} bytes ({hint})",
                    e.uncompressed, self.limit
                ),
            ));
        }
        let total = self.read_so_far.get().saturating_add(e.uncompressed);
        if total > self.limit {
            return Err(MotionError::over_limit(
                self.file,
                what,
                format!(
                    "brings the archive's decompressed members to {total} bytes, over the limit \
                     of {} bytes ({hint})",
                    self.limit
                ),
            ));
        }
        self.read_so_far.set(total);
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
                // At most the declared size (≤ the limit): the data may hold more.
                let limit = usize::try_from(e.uncompressed).unwrap_or(usize::MAX);
                let out = miniz_oxide::inflate::decompress_to_vec_with_limit(raw, limit).map_err(
                    |err| {
                        let detail =
                            if err.status == miniz_oxide::inflate::TINFLStatus::HasMoreOutput {
                                format!(
                                    "inflates to more than the {} bytes the directory says",
                                    e.uncompressed
                                )
                            } else {
                                format!("deflate: {err}")
                            };
                        MotionError::malformed(self.file, &what, detail)
                    },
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A zip archive of deflated members `(name, contents, declared uncompressed size)`.
    fn zip(members: &[(&str, &[u8], u32)]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut central = Vec::new();
        for &(name, contents, declared) in members {
            let data = miniz_oxide::deflate::compress_to_vec(contents, 6);
            let crc = crc32(contents);
            let offset = out.len() as u32;
            let fields = |v: &mut Vec<u8>| {
                v.extend_from_slice(&[20, 0, 0, 0, 8, 0, 0, 0, 0, 0]);
                v.extend_from_slice(&crc.to_le_bytes());
                v.extend_from_slice(&(data.len() as u32).to_le_bytes());
                v.extend_from_slice(&declared.to_le_bytes());
                v.extend_from_slice(&(name.len() as u16).to_le_bytes());
                v.extend_from_slice(&0u16.to_le_bytes());
            };
            out.extend_from_slice(&LOCAL.to_le_bytes());
            fields(&mut out);
            out.extend_from_slice(name.as_bytes());
            out.extend_from_slice(&data);
            central.extend_from_slice(&CENTRAL.to_le_bytes());
            central.extend_from_slice(&[20, 0]);
            fields(&mut central);
            // Comment length, disk, internal and external attributes.
            central.extend_from_slice(&[0; 10]);
            central.extend_from_slice(&offset.to_le_bytes());
            central.extend_from_slice(name.as_bytes());
        }
        let cd_offset = out.len() as u32;
        out.extend_from_slice(&central);
        out.extend_from_slice(&EOCD.to_le_bytes());
        out.extend_from_slice(&[0; 4]);
        let n = (members.len() as u16).to_le_bytes();
        out.extend_from_slice(&[n[0], n[1], n[0], n[1]]);
        out.extend_from_slice(&(central.len() as u32).to_le_bytes());
        out.extend_from_slice(&cd_offset.to_le_bytes());
        out.extend_from_slice(&[0, 0]);
        out
    }

    fn f() -> &'static Path {
        Path::new("t.npz")
    }

    #[test]
    fn a_member_declared_over_the_limit_is_refused_before_inflating() {
        // 64 KiB of zeros deflate to a few hundred bytes (a zip bomb in small).
        let zeros = vec![0u8; 64 << 10];
        let z = zip(&[("poses.npy", &zeros, zeros.len() as u32)]);
        assert!(z.len() < 1024);
        // Within the limit, it reads.
        let a = ZipArchive::open_with_limit(&z, f(), 64 << 10).unwrap();
        assert_eq!(a.read("poses.npy").unwrap().unwrap().as_ref(), &zeros[..]);
        let a = ZipArchive::open_with_limit(&z, f(), 4096).unwrap();
        let e = a.read("poses.npy").unwrap_err();
        assert!(matches!(e, MotionError::OverLimit { .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.contains("65536 bytes") && msg.contains("4096"), "{msg}");
        assert!(msg.contains(MAX_INPUT_ENV), "{msg}");
    }

    #[test]
    fn members_adding_up_to_more_than_the_limit_are_refused() {
        let z = zip(&[("a.npy", &[0; 600], 600), ("b.npy", &[0; 600], 600)]);
        let a = ZipArchive::open_with_limit(&z, f(), 1000).unwrap();
        assert!(a.read("a.npy").unwrap().is_some());
        let e = a.read("b.npy").unwrap_err();
        assert!(matches!(e, MotionError::OverLimit { .. }), "{e}");
        assert!(e.to_string().contains("1200 bytes"), "{e}");
    }

    #[test]
    fn inflating_stops_at_the_declared_size_whatever_the_data_holds() {
        // The directory says 100 bytes; the data inflates to 64 KiB.
        let z = zip(&[("poses.npy", &vec![0u8; 64 << 10], 100)]);
        let a = ZipArchive::open_with_limit(&z, f(), 1 << 20).unwrap();
        let e = a.read("poses.npy").unwrap_err();
        assert!(
            e.to_string()
                .contains("inflates to more than the 100 bytes the directory says"),
            "{e}"
        );
    }
}
