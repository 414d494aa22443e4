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
//!
//! Hostile pickles are bounded ([`signbot_core::limits`]): a compressed stream stops inflating at
//! [`max_input_bytes`]; the VM counts every object it creates and every reference it pushes (a
//! `DUP` or memo `GET` costs as much as a new object, and a list holds only what went through
//! the stack) against [`MAX_PICKLE_OBJECTS`], and charges the memory of the arena, the stack,
//! the containers and every byte string, text and array against [`max_input_bytes`]; `MARK`s
//! nest at most [`MAX_NESTING_DEPTH`] deep. A pickle that shares one row between many frames
//! (`[[0.0] * 182] * T`) is accepted, and its values are bounded when they are expanded
//! ([`Pickle::numbers`]).

use std::collections::HashMap;
use std::path::Path;

use signbot_core::limits::{max_input_bytes, MAX_INPUT_ENV, MAX_NESTING_DEPTH, MAX_PICKLE_OBJECTS};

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
    /// Bound on the values [`Pickle::numbers`] expands one object into (the byte limit / 8).
    max_values: usize,
}

/// Decompresses joblib's zlib/gzip streams, then unpickles.
pub(crate) fn load(bytes: &[u8], file: &Path) -> Result<Pickle, MotionError> {
    load_with_limits(bytes, file, max_input_bytes(), MAX_PICKLE_OBJECTS)
}

/// [`load`] with explicit limits: `max_bytes` on the decompressed stream and on the memory the
/// VM allocates, `max_objects` on the objects and references it creates.
fn load_with_limits(
    bytes: &[u8],
    file: &Path,
    max_bytes: u64,
    max_objects: usize,
) -> Result<Pickle, MotionError> {
    let data = decompress(bytes, file, max_bytes)?;
    let bytes: &[u8] = data.as_deref().unwrap_or(bytes);
    let mut heap = Heap {
        objs: Vec::new(),
        budget: bytes.len().saturating_mul(2).saturating_add(1 << 20),
        memory_left: max_bytes,
        max_bytes,
        objects: 0,
        max_objects,
        file,
    };
    let mut c = Cursor::new(bytes, file);
    let root = Vm::new(&mut heap, 0).run(&mut c)?;
    Ok(Pickle {
        objs: heap.objs,
        root,
        max_values: usize::try_from(max_bytes / 8).unwrap_or(usize::MAX),
    })
}

/// How to raise the byte limit, for messages.
fn raise_hint() -> String {
    format!("set {MAX_INPUT_ENV} to a larger size in MiB to accept it")
}

fn decompress(bytes: &[u8], file: &Path, limit: u64) -> Result<Option<Vec<u8>>, MotionError> {
    let max = usize::try_from(limit).unwrap_or(usize::MAX);
    let refuse = |what: &str| {
        Err(MotionError::unsupported(
            file,
            "compression",
            format!(
                "{what} (only zlib and gzip; re-dump with joblib compress=3 or no compression)"
            ),
        ))
    };
    // Inflating stops at the limit, whatever the stream's trailer claims.
    let inflate_err = |e: miniz_oxide::inflate::DecompressError| {
        if e.status == miniz_oxide::inflate::TINFLStatus::HasMoreOutput {
            MotionError::over_limit(
                file,
                "compressed pickle",
                format!(
                    "decompresses to more than the limit of {limit} bytes ({})",
                    raise_hint()
                ),
            )
        } else {
            MotionError::malformed(file, "compressed stream", e.to_string())
        }
    };
    match bytes {
        [0x78, b1, ..] if (0x78u16 * 256 + *b1 as u16).is_multiple_of(31) => {
            miniz_oxide::inflate::decompress_to_vec_zlib_with_limit(bytes, max)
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
            let out = miniz_oxide::inflate::decompress_to_vec_with_limit(body, max)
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
    /// Bytes that the arena, the stack, containers, byte strings, texts and arrays may still
    /// use (of `max_bytes`).
    memory_left: u64,
    max_bytes: u64,
    /// Objects created and references pushed so far (of `max_objects`).
    objects: usize,
    max_objects: usize,
    file: &'f Path,
}

/// Memory of one object in the arena \[bytes\].
const OBJ_BYTES: u64 = std::mem::size_of::<Obj>() as u64;
/// Memory of one reference on the stack or in a container \[bytes\].
const ID_BYTES: u64 = std::mem::size_of::<Id>() as u64;

impl Heap<'_> {
    /// Adds an object to the arena (counted and charged).
    fn push(&mut self, o: Obj) -> Result<Id, MotionError> {
        self.count(1)?;
        self.memory(OBJ_BYTES)?;
        self.objs.push(o);
        Ok(self.objs.len() - 1)
    }

    /// Counts `n` objects or references against the object limit.
    fn count(&mut self, n: usize) -> Result<(), MotionError> {
        self.objects = self.objects.saturating_add(n);
        if self.objects > self.max_objects {
            return Err(MotionError::over_limit(
                self.file,
                "pickle",
                format!(
                    "creates more than {} objects (MAX_PICKLE_OBJECTS; counting every value, \
                     container item and shared reference): not a motion file",
                    self.max_objects
                ),
            ));
        }
        Ok(())
    }

    /// Charges `bytes` of memory against the byte limit.
    fn memory(&mut self, bytes: u64) -> Result<(), MotionError> {
        self.memory_left = self.memory_left.checked_sub(bytes).ok_or_else(|| {
            MotionError::over_limit(
                self.file,
                "pickle",
                format!(
                    "builds objects of more than the limit of {} bytes ({})",
                    self.max_bytes,
                    raise_hint()
                ),
            )
        })?;
        Ok(())
    }

    /// Charges a copy of `bytes` bytes: against the memory limit and against the copy budget
    /// (a pickle may not copy its objects into more than twice its size).
    fn charge(&mut self, bytes: usize) -> Result<(), MotionError> {
        self.memory(bytes as u64)?;
        self.budget = self.budget.checked_sub(bytes).ok_or_else(|| {
            MotionError::over_limit(
                self.file,
                "pickle",
                "references its objects so often that copies outgrow the file",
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

/// Bound on joblib object arrays nested in each other (each a pickle in the stream).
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

    /// Creates an object and pushes it.
    fn push(&mut self, o: Obj) -> Result<(), MotionError> {
        // Counted once, as an object; its slot on the stack (and later in a container) is
        // charged as memory.
        let id = self.heap.push(o)?;
        self.heap.memory(2 * ID_BYTES)?;
        self.stack.push(id);
        Ok(())
    }

    /// Pushes a reference to an existing object (DUP, memo GET): counted like an object, since
    /// it costs memory wherever it ends up (the stack, a list).
    fn push_id(&mut self, id: Id) -> Result<(), MotionError> {
        self.heap.count(1)?;
        self.heap.memory(2 * ID_BYTES)?;
        self.stack.push(id);
        Ok(())
    }

    /// Creates an object holding `bytes` bytes of payload and pushes it.
    fn push_payload(&mut self, o: Obj, bytes: usize) -> Result<(), MotionError> {
        self.heap.memory(bytes as u64)?;
        self.push(o)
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
        self.push_id(id)
    }

    fn memo_put(&mut self, key: u64) -> Result<(), MotionError> {
        let top = self.top()?;
        if self.memo.insert(key, top).is_none() {
            self.heap.count(1)?;
            self.heap.memory(4 * ID_BYTES)?;
        }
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
                b'(' => {
                    if self.marks.len() >= MAX_NESTING_DEPTH {
                        return Err(MotionError::over_limit(
                            self.heap.file,
                            "pickle",
                            format!(
                                "nests more than {MAX_NESTING_DEPTH} MARKs deep \
                                 (MAX_NESTING_DEPTH; opcode at byte {})",
                                self.op_at
                            ),
                        ));
                    }
                    self.marks.push(self.stack.len());
                }
                b'0' => {
                    self.pop()?;
                }
                b'1' => {
                    self.pop_mark()?;
                }
                b'2' => {
                    let top = self.top()?;
                    self.push_id(top)?;
                }
                b'N' => self.push(Obj::None)?,
                0x88 => self.push(Obj::Bool(true))?,
                0x89 => self.push(Obj::Bool(false))?,
                b'I' => {
                    let s = self.text_line(c, "INT")?;
                    let o = match s.as_str() {
                        "00" => Obj::Bool(false),
                        "01" => Obj::Bool(true),
                        s => Obj::Int(s.trim().parse().map_err(|_| self.err("bad INT"))?),
                    };
                    self.push(o)?;
                }
                b'J' => {
                    let v = c.i32("BININT")?;
                    self.push(Obj::Int(v as i64))?;
                }
                b'K' => {
                    let v = c.u8("BININT1")?;
                    self.push(Obj::Int(v as i64))?;
                }
                b'M' => {
                    let v = c.u16("BININT2")?;
                    self.push(Obj::Int(v as i64))?;
                }
                b'L' => {
                    let s = self.text_line(c, "LONG")?;
                    let s = s.trim().trim_end_matches('L');
                    let o = s.parse().map(Obj::Int).unwrap_or(Obj::BigInt);
                    self.push(o)?;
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
                    self.push(o)?;
                }
                b'F' => {
                    let s = self.text_line(c, "FLOAT")?;
                    let v = s.trim().parse().map_err(|_| self.err("bad FLOAT"))?;
                    self.push(Obj::Float(v))?;
                }
                b'G' => {
                    let v = f64::from_be_bytes(c.array("BINFLOAT")?);
                    self.push(Obj::Float(v))?;
                }
                b'S' => {
                    let line = c.line("STRING")?;
                    let b = py_string_literal(line).ok_or_else(|| self.err("bad STRING"))?;
                    let n = b.len();
                    self.push_payload(Obj::Bytes(b), n)?;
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
                    self.push_payload(Obj::Bytes(b.to_vec()), b.len())?;
                }
                b'X' | 0x8c | 0x8d => {
                    let n = match op {
                        b'X' => c.u32("BINUNICODE")? as u64,
                        0x8c => c.u8("SHORT_BINUNICODE")? as u64,
                        _ => c.u64("BINUNICODE8")?,
                    };
                    let b = c.take_u64(n, "str")?;
                    self.push_payload(Obj::Str(String::from_utf8_lossy(b).into_owned()), b.len())?;
                }
                b'V' => {
                    let line = c.line("UNICODE")?;
                    self.push_payload(Obj::Str(raw_unicode_escape(line)), 4 * line.len())?;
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
                b')' => self.push(Obj::Tuple(Vec::new()))?,
                b't' => {
                    let items = self.pop_mark()?;
                    self.push(Obj::Tuple(items))?;
                }
                0x85..=0x87 => {
                    let n = (op - 0x84) as usize;
                    let mut items = Vec::with_capacity(n);
                    for _ in 0..n {
                        items.push(self.pop()?);
                    }
                    items.reverse();
                    self.push(Obj::Tuple(items))?;
                }
                b']' => self.push(Obj::List(Vec::new()))?,
                b'l' => {
                    let items = self.pop_mark()?;
                    self.push(Obj::List(items))?;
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
                b'}' => self.push(Obj::Dict(Vec::new()))?,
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
                        self.push(Obj::Dict(pairs))?;
                    } else {
                        let target = self.top()?;
                        if let Obj::Dict(d) = &mut self.heap.objs[target] {
                            d.extend(pairs);
                        }
                    }
                }
                0x8f => self.push(Obj::Set(Vec::new()))?,
                0x91 => {
                    let items = self.pop_mark()?;
                    self.push(Obj::Set(items))?;
                }
                b'c' => {
                    let module = self.text_line(c, "GLOBAL")?;
                    let name = self.text_line(c, "GLOBAL")?;
                    self.push(Obj::Global { module, name })?;
                }
                0x93 => {
                    let name = self.pop()?;
                    let module = self.pop()?;
                    let (Some(module), Some(name)) = (self.heap.text(module), self.heap.text(name))
                    else {
                        return Err(self.err("STACK_GLOBAL of non-strings"));
                    };
                    self.push(Obj::Global { module, name })?;
                }
                b'R' | 0x81 => {
                    let args = self.pop()?;
                    let callable = self.pop()?;
                    let o = self.call(callable, args)?;
                    self.push(o)?;
                }
                0x92 => {
                    let _kwargs = self.pop()?;
                    let args = self.pop()?;
                    let callable = self.pop()?;
                    let o = self.call(callable, args)?;
                    self.push(o)?;
                }
                b'i' => {
                    let module = self.text_line(c, "INST")?;
                    let name = self.text_line(c, "INST")?;
                    let items = self.pop_mark()?;
                    let class = self.heap.push(Obj::Global { module, name })?;
                    let args = self.heap.push(Obj::Tuple(items))?;
                    let o = self.call(class, args)?;
                    self.push(o)?;
                }
                b'o' => {
                    let mut items = self.pop_mark()?;
                    if items.is_empty() {
                        return Err(self.err("OBJ without a class"));
                    }
                    let class = items.remove(0);
                    let args = self.heap.push(Obj::Tuple(items))?;
                    let o = self.call(class, args)?;
                    self.push(o)?;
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
                self.heap.count(pairs.len())?;
                self.heap.charge(pairs.len() * 16)?;
                Obj::Dict(pairs)
            }
            "list" | "tuple" | "set" | "frozenset" if builtins => {
                let items = arg(0)
                    .and_then(|a| self.heap.items(a))
                    .map(<[Id]>::to_vec)
                    .unwrap_or_default();
                self.heap.count(items.len())?;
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
                    self.heap.memory(n as u64)?;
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

/// Numeric values: (shape, C-order values, whether the type is acceptable as floating point).
pub(crate) type Numbers = (Vec<usize>, Vec<f64>, bool);

/// Cap on nested Python lists converted to arrays.
const MAX_LIST_DEPTH: usize = 8;

/// The state of [`Pickle::flatten`].
struct Flatten {
    shape: Vec<usize>,
    out: Vec<f64>,
    visits: usize,
    cap: usize,
}

/// Why [`Pickle::flatten`] stopped.
enum Stop {
    /// Not a rectangular list of numbers.
    Irregular,
    /// More values (or lists) than the cap.
    TooMany,
}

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
    /// (nested, rectangular) lists or tuples of them (always acceptable; rows may be one list
    /// shared by reference, as `[[0.0] * 182] * T` pickles).
    ///
    /// `Ok(None)` for any other object or a ragged list; an error when the values would be more
    /// than the byte limit allows (8 bytes each), which shared rows can make of a small pickle.
    pub(crate) fn numbers(
        &self,
        id: Id,
        file: &Path,
        key: &str,
    ) -> Result<Option<Numbers>, MotionError> {
        let too_many = |what: String| {
            MotionError::over_limit(
                file,
                format!("`{key}`"),
                format!(
                    "{what}: over the limit of {} values of 8 bytes ({})",
                    self.max_values,
                    raise_hint()
                ),
            )
        };
        Ok(match &self.objs[id] {
            Obj::Array(a) => {
                let n = numel(&a.shape).unwrap_or(usize::MAX);
                if n > self.max_values {
                    return Err(too_many(format!("an array of shape {:?}", a.shape)));
                }
                a.to_f64().map(|v| (a.shape.clone(), v, a.dtype.is_float()))
            }
            Obj::Float(v) => Some((vec![], vec![*v], true)),
            Obj::Int(v) => Some((vec![], vec![*v as f64], true)),
            Obj::List(_) | Obj::Tuple(_) => {
                // The shape along the first items, before anything is expanded: rows shared
                // many times over are refused by their count, not after filling memory.
                let first = self.first_shape(id);
                if numel(&first).is_none_or(|n| n > self.max_values) {
                    return Err(too_many(format!(
                        "a list of shape {}",
                        super::error::tuple(&first)
                    )));
                }
                let mut f = Flatten {
                    shape: Vec::new(),
                    out: Vec::new(),
                    visits: 0,
                    cap: self.max_values,
                };
                match self.flatten(id, 0, &mut f) {
                    Ok(()) => Some((f.shape, f.out, true)),
                    Err(Stop::Irregular) => None,
                    Err(Stop::TooMany) => {
                        return Err(too_many(format!(
                            "a list of shape {} and more",
                            super::error::tuple(&f.shape)
                        )))
                    }
                }
            }
            _ => None,
        })
    }

    /// The lengths of the nested lists along their first items (the shape, if rectangular).
    fn first_shape(&self, mut id: Id) -> Vec<usize> {
        let mut shape = Vec::new();
        while let Obj::List(items) | Obj::Tuple(items) = &self.objs[id] {
            if shape.len() >= MAX_LIST_DEPTH {
                break;
            }
            shape.push(items.len());
            match items.first() {
                Some(&first) => id = first,
                None => break,
            }
        }
        shape
    }

    /// Depth-first over nested lists; every list and number visited counts against `cap`, so
    /// that lists shared many times over cannot make the walk (or its output) unbounded.
    fn flatten(&self, id: Id, depth: usize, f: &mut Flatten) -> Result<(), Stop> {
        f.visits += 1;
        if f.visits > f.cap || f.out.len() >= f.cap {
            return Err(Stop::TooMany);
        }
        let leaf = |v: f64, f: &mut Flatten| {
            if depth == f.shape.len() {
                f.out.push(v);
                Ok(())
            } else {
                Err(Stop::Irregular)
            }
        };
        match &self.objs[id] {
            Obj::Float(v) => leaf(*v, f),
            Obj::Int(v) => leaf(*v as f64, f),
            Obj::List(items) | Obj::Tuple(items) if depth < MAX_LIST_DEPTH => {
                if depth == f.shape.len() {
                    if !f.out.is_empty() {
                        return Err(Stop::Irregular); // a list where an earlier sibling held a number
                    }
                    f.shape.push(items.len());
                } else if f.shape.get(depth) != Some(&items.len()) {
                    return Err(Stop::Irregular); // ragged
                }
                for &i in items {
                    self.flatten(i, depth + 1, f)?;
                }
                Ok(())
            }
            _ => Err(Stop::Irregular),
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
        assert_eq!(
            p.numbers(a, Path::new("t.pkl"), "a").unwrap().unwrap(),
            (vec![2], vec![1.0, 2.5], true)
        );
        let b = p.get(p.root(), "b").unwrap();
        assert_eq!(p.describe(b), "tuple");
        assert!(p.get(p.root(), "c").is_none());
    }

    #[test]
    fn protocol_0_text_opcodes() {
        // (dp0\nS'x'\np1\n(lp2\nF1.5\naI7\nas. == {'x': [1.5, 7]}
        let p = run(b"(dp0\nS'x'\np1\n(lp2\nF1.5\naI7\nas.").unwrap();
        let x = p.get(p.root(), "x").unwrap();
        assert_eq!(
            p.numbers(x, Path::new("t.pkl"), "x").unwrap().unwrap().1,
            vec![1.5, 7.0]
        );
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
        let (shape, values, float) = pk
            .numbers(pk.root(), Path::new("t.pkl"), "x")
            .unwrap()
            .unwrap();
        assert_eq!(
            (shape, values, float),
            (vec![2, 2], vec![1.0, 2.0, 3.0, 4.0], true)
        );
        // One byte short: truncated inside the array data.
        let cut = [&p[..p.len() - 2], b"."].concat();
        assert!(matches!(run(&cut), Err(MotionError::Truncated { .. })));
    }

    #[test]
    fn a_compressed_stream_stops_inflating_at_the_limit() {
        // 64 KiB of zeros in 100-odd bytes of zlib, against a 4 KiB limit.
        let bomb = miniz_oxide::deflate::compress_to_vec_zlib(&[0u8; 64 << 10], 9);
        let e = load_with_limits(&bomb, Path::new("t.pkl"), 4096, 1000).unwrap_err();
        assert!(matches!(e, MotionError::OverLimit { .. }), "{e}");
        assert!(
            e.to_string().contains("more than the limit of 4096 bytes"),
            "{e}"
        );
    }

    #[test]
    fn the_memory_of_created_objects_is_bounded() {
        // One 8 KiB bytes object against a 4 KiB limit.
        let mut p = b"\x80\x04B\x00\x20\x00\x00".to_vec();
        p.extend(std::iter::repeat_n(0u8, 8192));
        p.push(b'.');
        let e = load_with_limits(&p, Path::new("t.pkl"), 4096, 1000).unwrap_err();
        assert!(matches!(e, MotionError::OverLimit { .. }), "{e}");
        assert!(e.to_string().contains("builds objects of more than"), "{e}");
        assert!(load_with_limits(&p, Path::new("t.pkl"), 1 << 20, 1000).is_ok());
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
        assert!(matches!(run(&p), Err(MotionError::OverLimit { .. })));
    }
}
