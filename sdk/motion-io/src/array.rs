//! A numpy array as stored in `.npy` files and pickles: dtype, shape, memory order and raw bytes.

/// A numpy dtype reduced to what conversion needs: kind character, item size, byte order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Dtype {
    /// numpy's kind character: `f`, `i`, `u`, `b`, `c`, `U`, `S`, `O`, `V`, `M`, `m`.
    pub(crate) kind: u8,
    /// Bytes per item.
    pub(crate) size: usize,
    /// Big-endian items (`>`).
    pub(crate) big_endian: bool,
    /// A structured dtype (fields); never converted.
    pub(crate) structured: bool,
}

impl Dtype {
    /// Parses a dtype string such as `<f8`, `|u1`, `>i4`, `f8`, `b1`, `?`, `O`, `<U7`.
    pub(crate) fn parse(descr: &str) -> Option<Self> {
        let (big_endian, rest) = match descr.as_bytes().first()? {
            b'<' | b'=' | b'|' => (false, &descr[1..]),
            b'>' | b'!' => (true, &descr[1..]),
            _ => (false, descr),
        };
        let kind = *rest.as_bytes().first()?;
        if !kind.is_ascii() {
            return None;
        }
        let mut digits = &rest[1..];
        // Datetimes carry a unit: `M8[ns]`.
        if matches!(kind, b'M' | b'm') {
            digits = digits.split('[').next().unwrap_or(digits);
        }
        let size: usize = match (kind, digits) {
            (b'?', "") => return Some(Self::simple(b'b', 1, false)),
            (b'O', "") => 8,
            (b'U' | b'S' | b'V', "") => 0,
            (_, d) if !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()) => d.parse().ok()?,
            _ => return None,
        };
        if !b"fiubcUSOVMm".contains(&kind) {
            return None;
        }
        // `U` counts characters of 4 bytes each.
        let size = if kind == b'U' {
            size.checked_mul(4)?
        } else {
            size
        };
        Some(Self::simple(kind, size, big_endian))
    }

    fn simple(kind: u8, size: usize, big_endian: bool) -> Self {
        Self {
            kind,
            size,
            big_endian,
            structured: false,
        }
    }

    /// The numpy-style name, e.g. `<f8`.
    pub(crate) fn name(&self) -> String {
        if self.structured {
            return "structured (fields)".into();
        }
        let order = if self.size <= 1 || matches!(self.kind, b'S' | b'V' | b'O' | b'b') {
            '|'
        } else if self.big_endian {
            '>'
        } else {
            '<'
        };
        let size = if self.kind == b'U' {
            self.size / 4
        } else {
            self.size
        };
        format!("{order}{}{size}", self.kind as char)
    }

    /// float32 or float64.
    pub(crate) fn is_float(&self) -> bool {
        !self.structured && self.kind == b'f' && matches!(self.size, 4 | 8)
    }

    /// A dtype [`RawArray::to_f64`] converts: float32/64, (unsigned) integers of 1–8 bytes, bool.
    pub(crate) fn is_numeric(&self) -> bool {
        !self.structured
            && match self.kind {
                b'f' => matches!(self.size, 4 | 8),
                b'i' | b'u' => matches!(self.size, 1 | 2 | 4 | 8),
                b'b' => self.size == 1,
                _ => false,
            }
    }

    /// Object arrays hold pickled Python objects, not raw bytes.
    pub(crate) fn is_object(&self) -> bool {
        self.kind == b'O'
    }
}

/// Product of a shape, `None` on overflow.
pub(crate) fn numel(shape: &[usize]) -> Option<usize> {
    shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d))
}

/// A numpy array: raw item bytes in C or Fortran order.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RawArray {
    pub(crate) dtype: Dtype,
    pub(crate) shape: Vec<usize>,
    pub(crate) fortran: bool,
    pub(crate) data: Vec<u8>,
}

impl RawArray {
    /// An array whose data length is checked against dtype and shape.
    pub(crate) fn new(
        dtype: Dtype,
        shape: Vec<usize>,
        fortran: bool,
        data: Vec<u8>,
    ) -> Result<Self, String> {
        let n = numel(&shape)
            .and_then(|n| n.checked_mul(dtype.size))
            .ok_or_else(|| format!("shape {shape:?} overflows"))?;
        if n != data.len() {
            return Err(format!(
                "shape {shape:?} of {} needs {n} bytes, the data has {}",
                dtype.name(),
                data.len()
            ));
        }
        Ok(Self {
            dtype,
            shape,
            fortran,
            data,
        })
    }

    /// The values as f64 in C (row-major) order; `None` for a dtype that is not numeric.
    pub(crate) fn to_f64(&self) -> Option<Vec<f64>> {
        let d = &self.dtype;
        if !d.is_numeric() {
            return None;
        }
        let be = d.big_endian;
        let items = self.data.chunks_exact(d.size);
        let values: Vec<f64> = match (d.kind, d.size) {
            (b'f', 4) => items
                .map(|c| f32::from_bits(word(c, be) as u32) as f64)
                .collect(),
            (b'f', _) => items.map(|c| f64::from_bits(word(c, be))).collect(),
            (b'i', n) => items
                .map(|c| {
                    let shift = 64 - 8 * n as u32;
                    (((word(c, be) << shift) as i64) >> shift) as f64
                })
                .collect(),
            (b'u', _) => items.map(|c| word(c, be) as f64).collect(),
            _ => items.map(|c| (c[0] != 0) as u8 as f64).collect(),
        };
        Some(if self.fortran && self.shape.len() > 1 {
            fortran_to_c(&values, &self.shape)
        } else {
            values
        })
    }
}

/// An unsigned integer of 1–8 bytes.
fn word(c: &[u8], big_endian: bool) -> u64 {
    let fold = |a: u64, &b: &u8| (a << 8) | b as u64;
    if big_endian {
        c.iter().fold(0, fold)
    } else {
        c.iter().rev().fold(0, fold)
    }
}

/// Reorders column-major values into row-major order.
fn fortran_to_c(values: &[f64], shape: &[usize]) -> Vec<f64> {
    let mut strides = Vec::with_capacity(shape.len());
    let mut s = 1usize;
    for &d in shape {
        strides.push(s);
        s = s.saturating_mul(d);
    }
    let mut index = vec![0usize; shape.len()];
    let mut out = Vec::with_capacity(values.len());
    for _ in 0..values.len() {
        let at: usize = index.iter().zip(&strides).map(|(i, s)| i * s).sum();
        out.push(values.get(at).copied().unwrap_or(f64::NAN));
        for k in (0..shape.len()).rev() {
            index[k] += 1;
            if index[k] < shape[k] {
                break;
            }
            index[k] = 0;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dtype_strings() {
        let f8 = Dtype::parse("<f8").unwrap();
        assert!(f8.is_float() && !f8.big_endian && f8.name() == "<f8");
        assert!(Dtype::parse(">i4").unwrap().big_endian);
        assert_eq!(Dtype::parse("f4").unwrap().size, 4);
        assert_eq!(Dtype::parse("<U7").unwrap().name(), "<U7");
        assert_eq!(Dtype::parse("|b1").unwrap().name(), "|b1");
        assert!(Dtype::parse("O").unwrap().is_object());
        assert_eq!(Dtype::parse("<M8[ns]").unwrap().size, 8);
        for bad in [
            "",
            "<",
            "<x8",
            "<f",
            "f8x",
            "é8",
            "<é",
            "<f99999999999999999999999",
        ] {
            assert_eq!(Dtype::parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn conversions_cover_byte_order_sign_and_memory_order() {
        let i2 = RawArray::new(
            Dtype::parse(">i2").unwrap(),
            vec![2],
            false,
            vec![0xFF, 0xFE, 0, 7],
        );
        assert_eq!(i2.unwrap().to_f64().unwrap(), vec![-2.0, 7.0]);
        let mut data = Vec::new();
        // Column-major [[0, 1, 2], [3, 4, 5]] is 0, 3, 1, 4, 2, 5.
        for v in [0.0f32, 3.0, 1.0, 4.0, 2.0, 5.0] {
            data.extend_from_slice(&v.to_le_bytes());
        }
        let a = RawArray::new(Dtype::parse("<f4").unwrap(), vec![2, 3], true, data).unwrap();
        assert_eq!(a.to_f64().unwrap(), vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert!(RawArray::new(Dtype::parse("<f8").unwrap(), vec![2], false, vec![0; 15]).is_err());
        let huge = vec![usize::MAX, 2];
        assert!(RawArray::new(Dtype::parse("<f8").unwrap(), huge, false, vec![]).is_err());
    }
}
