//! A small pickle virtual machine for the pickles numpy and joblib write.
//!
//! It executes the opcodes of protocols 0–5 into an arena of objects (so memo references share
//! objects, as in Python, and nothing recurses on drop) and never runs code: the only callables
//! it knows are those numpy, joblib and Python itself use to rebuild data —
//! `numpy.core.multiarray._reconstruct` (+ `BUILD` with the array state), `numpy.dtype`,
//! `numpy.core.multiarray.scalar`, `numpy.core.numeric._frombuffer` (protocol 5), the
//! `numpy._core` spellings of numpy 2, `_codecs.encode` and `bytearray` (how protocol 2 stores
//! bytes), `collections.OrderedDict`, the builtin containers, and joblib's `NumpyArrayWrapper`,
//! after whose `BUILD` joblib ≥ 0.12 writes the array bytes inline (after a padding byte and
//! padding when the state has `numpy_array_alignment_bytes`). Every other call yields an opaque
//! object that is an error only if a reader asks for its value.
//!
//! joblib's zlib and gzip compression are undone first; bz2, lzma/xz and lz4 are refused, as are
//! out-of-band buffers, persistent ids (e.g. torch tensors) and the extension registry.

use std::collections::HashMap;
use std::path::Path;

use super::array::{numel, Dtype, RawArray};
use super::bytes::{crc32, Cursor};
use super::MotionError;

pub(crate) type Id = usize;

/// A Python object in the arena.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Obj {
    None,
    Bool(bool),
    Int(i64),
    /// An int beyond i64 (its value is never needed).
    BigInt,
    Float(f64),
    Str(String),
    /// bytes, bytearray or a Python 2 str.
    Bytes(Vec<u8>),
    Tuple(Vec<Id>),
    List(Vec<Id>),
    Dict(Vec<(Id, Id)>),
    Set(Vec<Id>),
    Global {
        module: String,
        name: String,
    },
    Dtype(Dtype),
    Array(RawArray),
    /// An ndarray from `_reconstruct` before its `BUILD`.
    PendingArray,
    /// A joblib `NumpyArrayWrapper` before its `BUILD`.
    JoblibWrapper,
    /// An array of Python objects.
    ObjectArray {
        shape: Vec<usize>,
    },
    /// Anything else, by class name.
    Object {
        class: String,
    },
}

/// The result of unpickling: the arena and the root object.
#[derive(Debug)]
pub(crate) struct Pickle {
    objs: Vec<Obj>,
    root: Id,
    input_len: usize,
}

/// Decompresses joblib's zlib/gzip streams, then unpickles.
pub(crate) fn load(bytes: &[u8], file: &Path) -> Result<Pickle, MotionError> {
    let data = decompress(bytes, file)?;
    let bytes: &[u8] = data.as_deref().unwrap_or(bytes);
    let mut heap = Heap {
        objs: Vec::new(),
        budget: bytes.len().saturating_mul(2).saturating_add(1 << 20),
        file,
    };
    let mut c = Cursor::new(bytes, file);
    let root = Vm::new(&mut heap, 0).run(&mut c)?;
    Ok(Pickle {
        objs: heap.objs,
        root,
        input_len: bytes.len(),
    })
}

/// Cap on a decompressed pickle.
const MAX_INFLATED: usize = 1 << 31;

fn decompress(bytes: &[u8], file: &Path) -> Result<Option<Vec<u8>>, MotionError> {
    let refuse = |what: &str| {
        Err(MotionError::unsupported(
            file,
            "compression",
            format!(
                "{what} (only zlib and gzip; re-dump with joblib compress=3 or no compression)"
            ),
        ))
    };
    let inflate_err = |e: miniz_oxide::inflate::DecompressError| {
        MotionError::malformed(file, "compressed stream", e.to_string())
    };
    match bytes {
        [0x78, b1, ..] if (0x78u16 * 256 + *b1 as u16).is_multiple_of(31) => {
            miniz_oxide::inflate::decompress_to_vec_zlib_with_limit(bytes, MAX_INFLATED)
                .map(Some)
                .map_err(inflate_err)
        }
        [0x1f, 0x8b, ..] => {
            let mut c = Cursor::new(bytes, file);
            let head = c.take(10, "gzip header")?;
            if head[2] != 8 {
                return refuse("a gzip method other than deflate");
            }
            let flags = head[3];
            if flags & 4 != 0 {
                let n = c.u16("gzip extra field")? as usize;
                c.take(n, "gzip extra field")?;
            }
            for bit in [8u8, 16] {
                if flags & bit != 0 {
                    c.line_nul("gzip name/comment")?;
                }
            }
            if flags & 2 != 0 {
                c.take(2, "gzip header crc")?;
            }
            let body = c.take(c.remaining(), "gzip body")?;
            let out = miniz_oxide::inflate::decompress_to_vec_with_limit(body, MAX_INFLATED)
                .map_err(inflate_err)?;
            // The trailer: CRC-32 and size of the data (check when present).
            if body.len() >= 8 {
                let t = &body[body.len() - 8..];
                let crc = u32::from_le_bytes([t[0], t[1], t[2], t[3]]);
                let size = u32::from_le_bytes([t[4], t[5], t[6], t[7]]);
                if crc != crc32(&out) || size != out.len() as u32 {
                    return Err(MotionError::malformed(
                        file,
                        "gzip stream",
                        "CRC-32 or size does not match the trailer",
                    ));
                }
            }
            Ok(Some(out))
        }
        [b'P', b'K', 3, 4, ..] | [b'P', b'K', 5, 6, ..] => Err(MotionError::malformed(
            file,
            "pickle",
            "this is a zip archive (an .npz?), not a pickle",
        )),
        [0x93, b'N', b'U', b'M', b'P', b'Y', ..] => Err(MotionError::malformed(
            file,
            "pickle",
            "this is an .npy array, not a pickle",
        )),
        [b'Z', b'F', ..] => refuse("the joblib < 0.10 `ZF` format"),
        [b'B', b'Z', b'h', ..] => refuse("bz2"),
        [0xFD, b'7', b'z', b'X', b'Z', ..] | [0x5D, 0, 0, ..] => refuse("lzma/xz"),
        [0x04, 0x22, 0x4D, 0x18, ..] => refuse("lz4"),
        _ => Ok(None),
    }
}

impl Cursor<'_> {
    /// Bytes up to a NUL, consumed.
    fn line_nul(&mut self, what: &str) -> Result<(), MotionError> {
        while self.u8(what)? != 0 {}
        Ok(())
    }
}

/// The arena, shared by a pickle and the pickles nested in it (joblib object arrays).
struct Heap<'f> {
    objs: Vec<Obj>,
    /// Bytes that copies may still use (a pickle can reference one object many times).
    budget: usize,
    file: &'f Path,
}

impl Heap<'_> {
    fn push(&mut self, o: Obj) -> Id {
        self.objs.push(o);
        self.objs.len() - 1
    }

    fn charge(&mut self, bytes: usize) -> Result<(), MotionError> {
        self.budget = self.budget.checked_sub(bytes).ok_or_else(|| {
            MotionError::malformed(
                self.file,
                "pickle",
                "it references its objects so often that copies outgrow the file",
            )
        })?;
        Ok(())
    }

    fn items(&self, id: Id) -> Option<&[Id]> {
        match &self.objs[id] {
            Obj::Tuple(v) | Obj::List(v) | Obj::Set(v) => Some(v),
            _ => None,
        }
    }

    fn text(&self, id: Id) -> Option<String> {
        match &self.objs[id] {
            Obj::Str(s) => Some(s.clone()),
            Obj::Bytes(b) => Some(b.iter().map(|&c| c as char).collect()),
            _ => None,
        }
    }

    fn int(&self, id: Id) -> Option<i64> {
        match self.objs[id] {
            Obj::Int(i) => Some(i),
            Obj::Bool(b) => Some(b as i64),
            _ => None,
        }
    }

    fn shape(&self, id: Id) -> Option<Vec<usize>> {
        match &self.objs[id] {
            Obj::Int(n) => usize::try_from(*n).ok().map(|n| vec![n]),
            _ => self
                .items(id)?
                .iter()
                .map(|&i| self.int(i).and_then(|n| usize::try_from(n).ok()))
                .collect(),
        }
    }

    fn truthy(&self, id: Id) -> bool {
        match &self.objs[id] {
            Obj::None => false,
            Obj::Bool(b) => *b,
            Obj::Int(i) => *i != 0,
            _ => true,
        }
    }
}

const MAX_NESTING: usize = 4;

struct Vm<'h, 'f> {
    heap: &'h mut Heap<'f>,
    stack: Vec<Id>,
    marks: Vec<usize>,
    memo: HashMap<u64, Id>,
    depth: usize,
    op_at: usize,
}

impl<'h, 'f> Vm<'h, 'f> {
    fn new(heap: &'h mut Heap<'f>, depth: usize) -> Self {
        Self {
            heap,
            stack: Vec::new(),
            marks: Vec::new(),
            memo: HashMap::new(),
            depth,
            op_at: 0,
        }
    }

    fn err(&self, detail: impl std::fmt::Display) -> MotionError {
        MotionError::malformed(
            self.heap.file,
            "pickle",
            format!("{detail} (opcode at byte {})", self.op_at),
        )
    }

    fn push(&mut self, o: Obj) {
        let id = self.heap.push(o);
        self.stack.push(id);
    }

    fn pop(&mut self) -> Result<Id, MotionError> {
        let floor = self.marks.last().copied().unwrap_or(0);
        if self.stack.len() <= floor {
            return Err(self.err("stack underflow"));
        }
        Ok(self.stack.pop().unwrap_or_default())
    }

    fn top(&self) -> Result<Id, MotionError> {
        let floor = self.marks.last().copied().unwrap_or(0);
        match self.stack.last() {
            Some(&id) if self.stack.len() > floor => Ok(id),
            _ => Err(self.err("stack underflow")),
        }
    }

    fn pop_mark(&mut self) -> Result<Vec<Id>, MotionError> {
        let at = self.marks.pop().ok_or_else(|| self.err("no MARK"))?;
        Ok(self.stack.split_off(at.min(self.stack.len())))
    }

    fn text_line(&self, c: &mut Cursor<'_>, what: &str) -> Result<String, MotionError> {
        let line = c.line(what)?;
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        Ok(String::from_utf8_lossy(line).into_owned())
    }

    fn memo_get(&mut self, key: u64) -> Result<(), MotionError> {
        let id = *self
            .memo
            .get(&key)
            .ok_or_else(|| self.err(format!("memo key {key} not defined")))?;
        self.stack.push(id);
        Ok(())
    }

    fn memo_put(&mut self, key: u64) -> Result<(), MotionError> {
        let top = self.top()?;
        self.memo.insert(key, top);
        Ok(())
    }

    /// Runs until STOP; returns the object it leaves.
    // One match arm per pickle opcode, each a few lines: splitting it would scatter the VM.
    #[allow(clippy::too_many_lines)]
    fn run(mut self, c: &mut Cursor<'_>) -> Result<Id, MotionError> {
        loop {
            self.op_at = c.pos();
            let op = c.u8("pickle opcode (no STOP before the end)")?;
            match op {
                0x80 => {
                    c.u8("PROTO")?;
                }
                0x95 => {
                    c.u64("FRAME")?;
                }
                b'.' => return self.pop(),
                b'(' => self.marks.push(self.stack.len()),
                b'0' => {
                    self.pop()?;
                }
                b'1' => {
                    self.pop_mark()?;
                }
                b'2' => {
                    let top = self.top()?;
                    self.stack.push(top);
                }
                b'N' => self.push(Obj::None),
                0x88 => self.push(Obj::Bool(true)),
                0x89 => self.push(Obj::Bool(false)),
                b'I' => {
                    let s = self.text_line(c, "INT")?;
                    let o = match s.as_str() {
                        "00" => Obj::Bool(false),
                        "01" => Obj::Bool(true),
                        s => Obj::Int(s.trim().parse().map_err(|_| self.err("bad INT"))?),
                    };
                    self.push(o);
                }
                b'J' => {
                    let v = c.i32("BININT")?;
                    self.push(Obj::Int(v as i64));
                }
                b'K' => {
                    let v = c.u8("BININT1")?;
                    self.push(Obj::Int(v as i64));
                }
                b'M' => {
                    let v = c.u16("BININT2")?;
                    self.push(Obj::Int(v as i64));
                }
                b'L' => {
                    let s = self.text_line(c, "LONG")?;
                    let s = s.trim().trim_end_matches('L');
                    let o = s.parse().map(Obj::Int).unwrap_or(Obj::BigInt);
                    self.push(o);
                }
                0x8a | 0x8b => {
                    let n = if op == 0x8a {
                        c.u8("LONG1")? as usize
                    } else {
                        usize::try_from(c.i32("LONG4")?).map_err(|_| self.err("LONG4 < 0"))?
                    };
                    let b = c.take(n, "LONG1/LONG4")?;
                    let o = if n == 0 {
                        Obj::Int(0)
                    } else if n <= 8 {
                        let neg = b[n - 1] & 0x80 != 0;
                        let mut w = [if neg { 0xFF } else { 0 }; 8];
                        w[..n].copy_from_slice(b);
                        Obj::Int(i64::from_le_bytes(w))
                    } else {
                        Obj::BigInt
                    };
                    self.push(o);
                }
                b'F' => {
                    let s = self.text_line(c, "FLOAT")?;
                    let v = s.trim().parse().map_err(|_| self.err("bad FLOAT"))?;
                    self.push(Obj::Float(v));
                }
                b'G' => {
                    let v = f64::from_be_bytes(c.array("BINFLOAT")?);
                    self.push(Obj::Float(v));
                }
                b'S' => {
                    let line = c.line("STRING")?;
                    let b = py_string_literal(line).ok_or_else(|| self.err("bad STRING"))?;
                    self.push(Obj::Bytes(b));
                }
                b'T' | b'U' | b'B' | b'C' | 0x8e | 0x96 => {
                    let n = match op {
                        b'T' => {
                            let n = c.i32("BINSTRING")?;
                            u64::try_from(n).map_err(|_| self.err("negative length"))?
                        }
                        b'U' | b'C' => c.u8("SHORT_BINBYTES")? as u64,
                        b'B' => c.u32("BINBYTES")? as u64,
                        _ => c.u64("BINBYTES8/BYTEARRAY8")?,
                    };
                    let b = c.take_u64(n, "bytes")?;
                    self.push(Obj::Bytes(b.to_vec()));
                }
                b'X' | 0x8c | 0x8d => {
                    let n = match op {
                        b'X' => c.u32("BINUNICODE")? as u64,
                        0x8c => c.u8("SHORT_BINUNICODE")? as u64,
                        _ => c.u64("BINUNICODE8")?,
                    };
                    let b = c.take_u64(n, "str")?;
                    self.push(Obj::Str(String::from_utf8_lossy(b).into_owned()));
                }
                b'V' => {
                    let line = c.line("UNICODE")?;
                    self.push(Obj::Str(raw_unicode_escape(line)));
                }
                0x97 => {
                    return Err(MotionError::unsupported(
                        self.heap.file,
                        "pickle",
                        "out-of-band buffers (NEXT_BUFFER)",
                    ))
                }
                0x98 => {
                    self.top()?;
                }
                b')' => self.push(Obj::Tuple(Vec::new())),
                b't' => {
                    let items = self.pop_mark()?;
                    self.push(Obj::Tuple(items));
                }
                0x85..=0x87 => {
                    let n = (op - 0x84) as usize;
                    let mut items = Vec::with_capacity(n);
                    for _ in 0..n {
                        items.push(self.pop()?);
                    }
                    items.reverse();
                    self.push(Obj::Tuple(items));
                }
                b']' => self.push(Obj::List(Vec::new())),
                b'l' => {
                    let items = self.pop_mark()?;
                    self.push(Obj::List(items));
                }
                b'a' | b'e' | 0x90 => {
                    let items = if op == b'a' {
                        vec![self.pop()?]
                    } else {
                        self.pop_mark()?
                    };
                    let target = self.top()?;
                    if let Obj::List(v) | Obj::Set(v) = &mut self.heap.objs[target] {
                        v.extend(items);
                    }
                }
                b'}' => self.push(Obj::Dict(Vec::new())),
                b'd' | b's' | b'u' => {
                    let items = if op == b's' {
                        let v = self.pop()?;
                        let k = self.pop()?;
                        vec![k, v]
                    } else {
                        self.pop_mark()?
                    };
                    if items.len() % 2 != 0 {
                        return Err(self.err("odd number of dict items"));
                    }
                    let pairs = items.chunks_exact(2).map(|p| (p[0], p[1]));
                    if op == b'd' {
                        let pairs = pairs.collect();
                        self.push(Obj::Dict(pairs));
                    } else {
                        let target = self.top()?;
                        if let Obj::Dict(d) = &mut self.heap.objs[target] {
                            d.extend(pairs);
                        }
                    }
                }
                0x8f => self.push(Obj::Set(Vec::new())),
                0x91 => {
                    let items = self.pop_mark()?;
                    self.push(Obj::Set(items));
                }
                b'c' => {
                    let module = self.text_line(c, "GLOBAL")?;
                    let name = self.text_line(c, "GLOBAL")?;
                    self.push(Obj::Global { module, name });
                }
                0x93 => {
                    let name = self.pop()?;
                    let module = self.pop()?;
                    let (Some(module), Some(name)) = (self.heap.text(module), self.heap.text(name))
                    else {
                        return Err(self.err("STACK_GLOBAL of non-strings"));
                    };
                    self.push(Obj::Global { module, name });
                }
                b'R' | 0x81 => {
                    let args = self.pop()?;
                    let callable = self.pop()?;
                    let o = self.call(callable, args)?;
                    self.push(o);
                }
                0x92 => {
                    let _kwargs = self.pop()?;
                    let args = self.pop()?;
                    let callable = self.pop()?;
                    let o = self.call(callable, args)?;
                    self.push(o);
                }
                b'i' => {
                    let module = self.text_line(c, "INST")?;
                    let name = self.text_line(c, "INST")?;
                    let items = self.pop_mark()?;
                    let class = self.heap.push(Obj::Global { module, name });
                    let args = self.heap.push(Obj::Tuple(items));
                    let o = self.call(class, args)?;
                    self.push(o);
                }
                b'o' => {
                    let mut items = self.pop_mark()?;
                    if items.is_empty() {
                        return Err(self.err("OBJ without a class"));
                    }
                    let class = items.remove(0);
                    let args = self.heap.push(Obj::Tuple(items));
                    let o = self.call(class, args)?;
                    self.push(o);
                }
                b'b' => {
                    let state = self.pop()?;
                    let target = self.top()?;
                    self.build(target, state, c)?;
                }
                b'p' => {
                    let s = self.text_line(c, "PUT")?;
                    let key = s.trim().parse().map_err(|_| self.err("bad PUT"))?;
                    self.memo_put(key)?;
                }
                b'q' => {
                    let key = c.u8("BINPUT")? as u64;
                    self.memo_put(key)?;
                }
                b'r' => {
                    let key = c.u32("LONG_BINPUT")? as u64;
                    self.memo_put(key)?;
                }
                0x94 => {
                    let key = self.memo.len() as u64;
                    self.memo_put(key)?;
                }
                b'g' => {
                    let s = self.text_line(c, "GET")?;
                    let key = s.trim().parse().map_err(|_| self.err("bad GET"))?;
                    self.memo_get(key)?;
                }
                b'h' => {
                    let key = c.u8("BINGET")? as u64;
                    self.memo_get(key)?;
                }
                b'j' => {
                    let key = c.u32("LONG_BINGET")? as u64;
                    self.memo_get(key)?;
                }
                0x82..=0x84 => {
                    return Err(MotionError::unsupported(
                        self.heap.file,
                        "pickle",
                        "the extension registry (EXT1/EXT2/EXT4)",
                    ))
                }
                b'P' | b'Q' => {
                    return Err(MotionError::unsupported(
                        self.heap.file,
                        "pickle",
                        "persistent ids (PERSID; e.g. torch tensors)",
                    ))
                }
                other => return Err(self.err(format!("unknown opcode 0x{other:02x}"))),
            }
        }
    }

    /// REDUCE / NEWOBJ / INST / OBJ: builds the objects numpy and joblib use, or an opaque one.
    fn call(&mut self, callable: Id, args: Id) -> Result<Obj, MotionError> {
        let Obj::Global { module, name } = &self.heap.objs[callable] else {
            return Ok(Obj::Object {
                class: "the result of calling a non-class".into(),
            });
        };
        let (module, name) = (module.clone(), name.clone());
        let args: Vec<Id> = self
            .heap
            .items(args)
            .map(<[Id]>::to_vec)
            .unwrap_or_default();
        self.heap.charge(args.len() * 8)?;
        let arg = |i: usize| args.get(i).copied();
        let numpy_core = |m: &str| {
            matches!(
                m,
                "numpy.core.multiarray" | "numpy._core.multiarray" | "numpy.core" | "numpy._core"
            )
        };
        let builtins = matches!(module.as_str(), "builtins" | "__builtin__");
        Ok(match name.as_str() {
            "_reconstruct" if numpy_core(&module) => Obj::PendingArray,
            "dtype" if module == "numpy" => {
                match arg(0)
                    .and_then(|a| self.heap.text(a))
                    .and_then(|s| Dtype::parse(&s))
                {
                    Some(d) => Obj::Dtype(d),
                    None => Obj::Object {
                        class: "numpy.dtype (not understood)".into(),
                    },
                }
            }
            "scalar" if numpy_core(&module) => {
                let scalar = match (arg(0).map(|a| &self.heap.objs[a]), arg(1)) {
                    (Some(Obj::Dtype(d)), Some(b)) if d.is_numeric() => {
                        let bytes = match &self.heap.objs[b] {
                            Obj::Bytes(b) => Some(b.clone()),
                            Obj::Str(s) => latin1(s),
                            _ => None,
                        };
                        bytes
                            .and_then(|b| RawArray::new(d.clone(), vec![], false, b).ok())
                            .and_then(|a| a.to_f64())
                            .map(|v| match d.kind {
                                b'f' => Obj::Float(v[0]),
                                b'b' => Obj::Bool(v[0] != 0.0),
                                _ => Obj::Int(v[0] as i64),
                            })
                    }
                    _ => None,
                };
                scalar.unwrap_or(Obj::Object {
                    class: format!("{module}.scalar"),
                })
            }
            "_frombuffer"
                if matches!(
                    module.as_str(),
                    "numpy.core.numeric" | "numpy._core.numeric"
                ) =>
            {
                let (Some(buf), Some(dt), Some(shape), order) = (arg(0), arg(1), arg(2), arg(3))
                else {
                    return Err(self.err("_frombuffer needs (buffer, dtype, shape, order)"));
                };
                let Obj::Dtype(d) = &self.heap.objs[dt] else {
                    return Err(self.err("_frombuffer without a dtype"));
                };
                let d = d.clone();
                let shape = self
                    .heap
                    .shape(shape)
                    .ok_or_else(|| self.err("_frombuffer shape"))?;
                let fortran = order.and_then(|o| self.heap.text(o)).as_deref() == Some("F");
                let Obj::Bytes(b) = &self.heap.objs[buf] else {
                    return Err(self.err("_frombuffer of a non-buffer"));
                };
                let b = b.clone();
                self.heap.charge(b.len())?;
                Obj::Array(RawArray::new(d, shape, fortran, b).map_err(|e| self.err(e))?)
            }
            "encode" if module == "_codecs" => {
                let s = arg(0).and_then(|a| self.heap.text(a)).unwrap_or_default();
                let enc = arg(1).and_then(|a| self.heap.text(a)).unwrap_or_default();
                self.heap.charge(s.len())?;
                let b = match enc.to_ascii_lowercase().replace('_', "-").as_str() {
                    "latin1" | "latin-1" | "iso-8859-1" => latin1(&s),
                    _ => Some(s.into_bytes()),
                };
                Obj::Bytes(b.ok_or_else(|| self.err("latin-1 text above U+00FF"))?)
            }
            "bytearray" | "bytes" if builtins => match arg(0).map(|a| &self.heap.objs[a]) {
                None => Obj::Bytes(Vec::new()),
                Some(Obj::Bytes(b)) => {
                    let b = b.clone();
                    self.heap.charge(b.len())?;
                    Obj::Bytes(b)
                }
                Some(Obj::Str(s)) => {
                    let s = s.clone();
                    self.heap.charge(s.len())?;
                    Obj::Bytes(latin1(&s).unwrap_or_else(|| s.into_bytes()))
                }
                Some(_) => Obj::Object {
                    class: format!("{module}.{name}"),
                },
            },
            "OrderedDict" | "dict" if module == "collections" || (builtins && name == "dict") => {
                let mut pairs = Vec::new();
                for &p in arg(0).and_then(|a| self.heap.items(a)).unwrap_or(&[]) {
                    if let Some([k, v]) = self.heap.items(p) {
                        pairs.push((*k, *v));
                    }
                }
                self.heap.charge(pairs.len() * 16)?;
                Obj::Dict(pairs)
            }
            "list" | "tuple" | "set" | "frozenset" if builtins => {
                let items = arg(0)
                    .and_then(|a| self.heap.items(a))
                    .map(<[Id]>::to_vec)
                    .unwrap_or_default();
                self.heap.charge(items.len() * 8)?;
                match name.as_str() {
                    "list" => Obj::List(items),
                    "tuple" => Obj::Tuple(items),
                    _ => Obj::Set(items),
                }
            }
            "NumpyArrayWrapper" if module.ends_with("numpy_pickle") => Obj::JoblibWrapper,
            "NDArrayWrapper" | "ZNDArrayWrapper" if module.ends_with("numpy_pickle") => {
                return Err(MotionError::unsupported(
                    self.heap.file,
                    "joblib < 0.10 pickle",
                    "its arrays are stored in separate files next to it",
                ))
            }
            _ => Obj::Object {
                class: format!("{module}.{name}"),
            },
        })
    }

    /// BUILD: fills in arrays (numpy's state tuple, or joblib's wrapper and the inline data
    /// after it) and dtypes (byte order, fields); ignored for other objects.
    fn build(&mut self, target: Id, state: Id, c: &mut Cursor<'_>) -> Result<(), MotionError> {
        match &self.heap.objs[target] {
            Obj::PendingArray => {
                let st = self
                    .heap
                    .items(state)
                    .ok_or_else(|| self.err("ndarray state is not a tuple"))?
                    .to_vec();
                let [shape, dtype, fortran, data] = match st.len() {
                    5 => [st[1], st[2], st[3], st[4]],
                    4 => [st[0], st[1], st[2], st[3]],
                    n => return Err(self.err(format!("ndarray state of {n} items"))),
                };
                let shape = self
                    .heap
                    .shape(shape)
                    .ok_or_else(|| self.err("ndarray shape"))?;
                let Obj::Dtype(d) = &self.heap.objs[dtype] else {
                    return Err(self.err("ndarray state without a dtype"));
                };
                let d = d.clone();
                let fortran = self.heap.truthy(fortran);
                let bytes = match &self.heap.objs[data] {
                    Obj::Bytes(b) => Some(b.clone()),
                    Obj::Str(s) => latin1(s),
                    Obj::List(_) => None,
                    _ => return Err(self.err("ndarray data is neither bytes nor a list")),
                };
                self.heap.objs[target] = match bytes {
                    Some(b) => {
                        self.heap.charge(b.len())?;
                        Obj::Array(RawArray::new(d, shape, fortran, b).map_err(|e| self.err(e))?)
                    }
                    None => Obj::ObjectArray { shape },
                };
            }
            Obj::Dtype(_) => {
                let st = self.heap.items(state).unwrap_or(&[]).to_vec();
                let order = st.get(1).and_then(|&o| self.heap.text(o));
                let fields = st.get(3).is_some_and(|&f| self.heap.objs[f] != Obj::None);
                if let Obj::Dtype(d) = &mut self.heap.objs[target] {
                    d.big_endian = order.as_deref() == Some(">");
                    d.structured |= fields;
                }
            }
            Obj::JoblibWrapper => {
                let Obj::Dict(items) = &self.heap.objs[state] else {
                    return Err(self.err("NumpyArrayWrapper state is not a dict"));
                };
                let items = items.clone();
                let get = |k: &str| {
                    items
                        .iter()
                        .rev()
                        .find(|(key, _)| self.heap.text(*key).as_deref() == Some(k))
                        .map(|&(_, v)| v)
                };
                let shape = get("shape")
                    .and_then(|s| self.heap.shape(s))
                    .ok_or_else(|| self.err("NumpyArrayWrapper without a shape"))?;
                let fortran = get("order").and_then(|o| self.heap.text(o)).as_deref() == Some("F");
                let aligned = get("numpy_array_alignment_bytes")
                    .is_some_and(|a| self.heap.objs[a] != Obj::None);
                let Some(Obj::Dtype(d)) = get("dtype").map(|d| &self.heap.objs[d]) else {
                    return Err(self.err("NumpyArrayWrapper without a dtype"));
                };
                let d = d.clone();
                let array = if d.is_object() {
                    // joblib pickles object arrays as a separate pickle in the stream.
                    if self.depth >= MAX_NESTING {
                        return Err(self.err("object arrays nested too deeply"));
                    }
                    let inner = Vm::new(self.heap, self.depth + 1).run(c)?;
                    self.heap.objs[inner].clone()
                } else {
                    if aligned {
                        let pad = c.u8("joblib array padding length")? as usize;
                        c.take(pad, "joblib array padding")?;
                    }
                    let n = numel(&shape)
                        .and_then(|n| n.checked_mul(d.size))
                        .ok_or_else(|| self.err(format!("array shape {shape:?} overflows")))?;
                    let data = c.take(n, &format!("joblib array data ({shape:?} {})", d.name()))?;
                    Obj::Array(
                        RawArray::new(d, shape, fortran, data.to_vec()).map_err(|e| self.err(e))?,
                    )
                };
                self.heap.objs[target] = array;
            }
            _ => {}
        }
        Ok(())
    }
}

/// Code points ≤ U+00FF as bytes (Python's latin-1 encoding).
fn latin1(s: &str) -> Option<Vec<u8>> {
    s.chars().map(|c| u8::try_from(c as u32).ok()).collect()
}

/// A Python 2 `repr` string literal (`'...'` or `"..."`) as bytes.
fn py_string_literal(line: &[u8]) -> Option<Vec<u8>> {
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    let (&q, rest) = line.split_first()?;
    let body = rest.strip_suffix(&[q])?;
    if q != b'\'' && q != b'"' {
        return None;
    }
    let mut out = Vec::with_capacity(body.len());
    let mut i = 0;
    while i < body.len() {
        let b = body[i];
        i += 1;
        if b != b'\\' {
            out.push(b);
            continue;
        }
        let e = *body.get(i)?;
        i += 1;
        out.push(match e {
            b'n' => b'\n',
            b'r' => b'\r',
            b't' => b'\t',
            b'x' => {
                let h = std::str::from_utf8(body.get(i..i + 2)?).ok()?;
                i += 2;
                u8::from_str_radix(h, 16).ok()?
            }
            b'0'..=b'7' => {
                let mut v = (e - b'0') as u32;
                for _ in 0..2 {
                    match body.get(i) {
                        Some(&d @ b'0'..=b'7') => {
                            v = v * 8 + (d - b'0') as u32;
                            i += 1;
                        }
                        _ => break,
                    }
                }
                u8::try_from(v).ok()?
            }
            other => other,
        });
    }
    Some(out)
}

/// Python's raw-unicode-escape: bytes are latin-1 code points, except `\uXXXX` / `\UXXXXXXXX`.
fn raw_unicode_escape(line: &[u8]) -> String {
    let mut out = String::with_capacity(line.len());
    let mut i = 0;
    while i < line.len() {
        let b = line[i];
        let width = match line.get(i + 1) {
            Some(b'u') if b == b'\\' => 4,
            Some(b'U') if b == b'\\' => 8,
            _ => 0,
        };
        let code = line
            .get(i + 2..i + 2 + width)
            .filter(|_| width > 0)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u32::from_str_radix(h, 16).ok());
        match code {
            Some(code) => {
                out.push(char::from_u32(code).unwrap_or(char::REPLACEMENT_CHARACTER));
                i += 2 + width;
            }
            None => {
                out.push(b as char);
                i += 1;
            }
        }
    }
    out
}

/// Cap on nested Python lists converted to arrays.
const MAX_LIST_DEPTH: usize = 8;

impl Pickle {
    pub(crate) fn root(&self) -> Id {
        self.root
    }

    pub(crate) fn obj(&self, id: Id) -> &Obj {
        &self.objs[id]
    }

    /// The value of `key` in the dict `dict` (the last one, as Python keeps).
    pub(crate) fn get(&self, dict: Id, key: &str) -> Option<Id> {
        let Obj::Dict(items) = &self.objs[dict] else {
            return None;
        };
        items
            .iter()
            .rev()
            .find(|&&(k, _)| match &self.objs[k] {
                Obj::Str(s) => s == key,
                Obj::Bytes(b) => b == key.as_bytes(),
                _ => false,
            })
            .map(|&(_, v)| v)
    }

    /// A short description of an object's type, for errors.
    pub(crate) fn describe(&self, id: Id) -> String {
        match &self.objs[id] {
            Obj::None => "None".into(),
            Obj::Bool(_) => "bool".into(),
            Obj::Int(_) | Obj::BigInt => "int".into(),
            Obj::Float(_) => "float".into(),
            Obj::Str(_) => "str".into(),
            Obj::Bytes(_) => "bytes".into(),
            Obj::Tuple(_) => "tuple".into(),
            Obj::List(_) => "list".into(),
            Obj::Dict(_) => "dict".into(),
            Obj::Set(_) => "set".into(),
            Obj::Global { module, name } => format!("class {module}.{name}"),
            Obj::Dtype(_) => "numpy.dtype".into(),
            Obj::Array(a) => a.dtype.name(),
            Obj::PendingArray | Obj::JoblibWrapper => "an unfinished numpy array".into(),
            Obj::ObjectArray { .. } => "object (|O)".into(),
            Obj::Object { class } => format!("a {class} object"),
        }
    }

    /// A numeric value as (shape, C-order values, whether its type is acceptable as floating
    /// point data): numpy arrays (acceptable when float32/float64), Python floats and ints, and
    /// (nested, rectangular) lists or tuples of them (always acceptable).
    pub(crate) fn numbers(&self, id: Id) -> Option<(Vec<usize>, Vec<f64>, bool)> {
        match &self.objs[id] {
            Obj::Array(a) => Some((a.shape.clone(), a.to_f64()?, a.dtype.is_float())),
            Obj::Float(v) => Some((vec![], vec![*v], true)),
            Obj::Int(v) => Some((vec![], vec![*v as f64], true)),
            Obj::List(_) | Obj::Tuple(_) => {
                let mut shape = Vec::new();
                let mut out = Vec::new();
                let cap = self.input_len.max(1024);
                self.flatten(id, 0, &mut shape, &mut out, cap)?;
                Some((shape, out, true))
            }
            _ => None,
        }
    }

    fn flatten(
        &self,
        id: Id,
        depth: usize,
        shape: &mut Vec<usize>,
        out: &mut Vec<f64>,
        cap: usize,
    ) -> Option<()> {
        if out.len() >= cap {
            return None;
        }
        let leaf = |v: f64, out: &mut Vec<f64>| (depth == shape.len()).then(|| out.push(v));
        match &self.objs[id] {
            Obj::Float(v) => leaf(*v, out),
            Obj::Int(v) => leaf(*v as f64, out),
            Obj::List(items) | Obj::Tuple(items) if depth < MAX_LIST_DEPTH => {
                if depth == shape.len() {
                    if !out.is_empty() {
                        return None; // a list where an earlier sibling held a number
                    }
                    shape.push(items.len());
                } else if shape.get(depth) != Some(&items.len()) {
                    return None; // ragged
                }
                for &i in items {
                    self.flatten(i, depth + 1, shape, out, cap)?;
                }
                Some(())
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(bytes: &[u8]) -> Result<Pickle, MotionError> {
        load(bytes, Path::new("t.pkl"))
    }

    #[test]
    fn small_hand_written_pickles() {
        // {'a': [1, 2.5], b'b': (True, None)} in protocol 2 with memo ops.
        let p = b"\x80\x02}q\x00(X\x01\x00\x00\x00aq\x01]q\x02(K\x01G@\x04\x00\x00\x00\x00\x00\x00eU\x01bq\x03\x88N\x86q\x04u.";
        let p = run(p).unwrap();
        let a = p.get(p.root(), "a").unwrap();
        assert_eq!(p.numbers(a).unwrap(), (vec![2], vec![1.0, 2.5], true));
        let b = p.get(p.root(), "b").unwrap();
        assert_eq!(p.describe(b), "tuple");
        assert!(p.get(p.root(), "c").is_none());
    }

    #[test]
    fn protocol_0_text_opcodes() {
        // (dp0\nS'x'\np1\n(lp2\nF1.5\naI7\nas. == {'x': [1.5, 7]}
        let p = run(b"(dp0\nS'x'\np1\n(lp2\nF1.5\naI7\nas.").unwrap();
        let x = p.get(p.root(), "x").unwrap();
        assert_eq!(p.numbers(x).unwrap().1, vec![1.5, 7.0]);
        assert_eq!(py_string_literal(b"'a\\x41\\101\\n'").unwrap(), b"aAA\n");
        assert_eq!(raw_unicode_escape(b"a\\u00e9\\U0001F600"), "aé😀");
    }

    #[test]
    fn broken_pickles_are_errors() {
        for bad in [
            &b""[..],
            b"\x80\x04",
            b".",
            b"a.",
            b"(u.",
            b"h\x05.",
            b"\x80\x05\x97.",
            b"\xff",
            b"B\xff\xff\xff\x7f",
            b"\x8b\xff\xff\xff\xff.",
            b"(K\x01K\x02K\x03d.",
            b"Q.",
        ] {
            assert!(run(bad).is_err(), "{bad:?}");
        }
    }

    /// joblib before `numpy_array_alignment_bytes` (0.12 – 1.1): the data follows BUILD
    /// directly, without a padding byte; here in Fortran order.
    #[test]
    fn joblib_wrapper_without_alignment() {
        let mut p =
            b"\x80\x04\x8c\x13joblib.numpy_pickle\x8c\x11NumpyArrayWrapper\x93)\x81".to_vec();
        p.extend_from_slice(b"}(\x8c\x05shapeK\x02K\x02\x86\x8c\x05order\x8c\x01F");
        p.extend_from_slice(b"\x8c\x05dtype\x8c\x05numpy\x8c\x05dtype\x93\x8c\x02f4\x89\x88\x87R");
        p.extend_from_slice(b"(K\x03\x8c\x01<NNNJ\xff\xff\xff\xffJ\xff\xff\xff\xffK\x00tbub");
        for v in [1.0f32, 3.0, 2.0, 4.0] {
            p.extend_from_slice(&v.to_le_bytes());
        }
        p.push(b'.');
        let pk = run(&p).unwrap();
        let (shape, values, float) = pk.numbers(pk.root()).unwrap();
        assert_eq!(
            (shape, values, float),
            (vec![2, 2], vec![1.0, 2.0, 3.0, 4.0], true)
        );
        // One byte short: truncated inside the array data.
        let cut = [&p[..p.len() - 2], b"."].concat();
        assert!(matches!(run(&cut), Err(MotionError::Truncated { .. })));
    }

    #[test]
    fn shared_references_are_budgeted() {
        // A 4 KB bytes object turned into a bytearray 100 000 times.
        let mut p = b"\x80\x04B\x00\x10\x00\x00".to_vec();
        p.extend(std::iter::repeat_n(0u8, 4096));
        p.extend_from_slice(b"\x94\x8c\x08builtins\x8c\x09bytearray\x93\x94");
        for _ in 0..100_000 {
            p.extend_from_slice(b"h\x01h\x00\x85R0");
        }
        p.extend_from_slice(b"N.");
        assert!(matches!(run(&p), Err(MotionError::Malformed { .. })));
    }
}
