//! The host side of the ABI: loading a plugin library, checking it, and wrapping its tables back
//! into the ordinary traits ([`PhysicsBackend`], [`World`], [`Translator`], ...), so code that uses
//! a plugin cannot tell it from a statically linked implementation.

use std::ffi::c_void;
use std::fmt;
use std::mem::{offset_of, size_of};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use libloading::Library;

use super::abi::*;
use super::guest::{clip_from_view, view_of_clip};
use super::PluginError;
use signbot_core::cerebral::{
    Cerebral, CerebralError, Generator, Responder, Translator, Utterance,
};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::motion::SmplxClip;
use signbot_core::sim::{
    Command, DynamicsParams, PhysicsBackend, Pose, RobotState, SimError, World, WorldDims,
    WorldSpec,
};

/// Reads function `$field` of the table `$owner.vtable` (a world's or a cerebral stack's).
///
/// Through the raw pointer, not a reference: a table of an older ABI minor is shorter than this
/// host's struct, and a `&` to it would claim bytes past its end (undefined behaviour even when
/// they are never read). Callers name only fields within the table's `struct_size`: those of the
/// minimum checked when the table was accepted, others after checking `has`.
macro_rules! slot {
    ($owner:expr, $field:ident) => {{
        let table = $owner.vtable;
        // SAFETY: the table is static data of the loaded library, which `$owner` keeps loaded,
        // and the field lies within its `struct_size` (see above).
        unsafe { (*table).$field }
    }};
}

/// The kind of a plugin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PluginKind {
    /// A physics backend.
    Backend,
    /// One or more embodiments.
    Embodiment,
    /// A cerebral stack.
    Cerebral,
}

impl PluginKind {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Backend => "backend",
            Self::Embodiment => "embodiment",
            Self::Cerebral => "cerebral",
        }
    }

    fn from_code(code: u32) -> Option<Self> {
        match code {
            SB_KIND_BACKEND => Some(Self::Backend),
            SB_KIND_EMBODIMENT => Some(Self::Embodiment),
            SB_KIND_CEREBRAL => Some(Self::Cerebral),
            _ => None,
        }
    }
}

impl fmt::Display for PluginKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What a plugin's descriptor says about it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PluginInfo {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: PluginKind,
    /// Plugin version.
    pub version: String,
    /// The signbot SDK version it was built with.
    pub sdk_version: String,
    /// ABI major.
    pub abi_major: u32,
    /// ABI minor.
    pub abi_minor: u32,
    /// The library file.
    pub path: PathBuf,
}

/// A loaded plugin library. Everything made from it keeps the library loaded.
pub struct Plugin {
    library: Arc<Library>,
    info: PluginInfo,
    vtable: *const c_void,
}

// SAFETY: `vtable` points at immutable static data inside the library, which `library` keeps
// loaded; the plugin's functions are required by the ABI to be callable from any thread.
unsafe impl Send for Plugin {}
// SAFETY: as above; `Plugin` has no interior mutability.
unsafe impl Sync for Plugin {}

impl fmt::Debug for Plugin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Plugin")
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

/// Reads a string of the descriptor.
///
/// # Safety
/// `s` points at `s.len` readable bytes that live as long as the library.
unsafe fn descriptor_str(path: &Path, field: &str, s: SbStr) -> Result<String, PluginError> {
    if s.len == 0 {
        return Ok(String::new());
    }
    if s.ptr.is_null() {
        return Err(PluginError::BadDescriptor {
            path: path.to_owned(),
            detail: format!("{field} is a null pointer with length {}", s.len),
        });
    }
    // SAFETY: guaranteed by the caller.
    let bytes = unsafe { std::slice::from_raw_parts(s.ptr, s.len) };
    String::from_utf8(bytes.to_vec()).map_err(|_| PluginError::BadDescriptor {
        path: path.to_owned(),
        detail: format!("{field} is not UTF-8"),
    })
}

impl Plugin {
    /// Loads a plugin library and checks its descriptor (magic, ABI major, sizes, kind) before
    /// calling anything else in it.
    ///
    /// Before the dynamic loader sees the file, it must be a regular file and, on Linux, a
    /// complete ELF shared object for this machine: a foreign file is
    /// [`PluginError::NotALibrary`], one shorter than its headers say is
    /// [`PluginError::Truncated`] (loading it would end the process with SIGBUS).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, PluginError> {
        let path = path.as_ref();
        let path = std::fs::canonicalize(path).map_err(|source| PluginError::Io {
            path: path.to_owned(),
            source,
        })?;
        // A truncated or foreign file would crash the dynamic loader (SIGBUS): check it first.
        check_library_file(&path)?;
        // SAFETY: loading a library runs its initializers. Plugins are native code the user
        // chose to load; that trust is inherent to any native plugin system.
        let library = unsafe { Library::new(&path) }.map_err(|e| PluginError::NotALibrary {
            path: path.clone(),
            message: e.to_string(),
        })?;
        // SAFETY: the entry symbol's type is fixed by the ABI (`SbEntryFn`).
        let entry: SbEntryFn = match unsafe { library.get::<SbEntryFn>(ENTRY_SYMBOL) } {
            Ok(symbol) => *symbol,
            Err(_) => return Err(PluginError::MissingEntry { path }),
        };
        // SAFETY: the entry function takes nothing and returns a pointer to static data.
        let desc = unsafe { entry() };
        if desc.is_null() {
            return Err(PluginError::BadDescriptor {
                path,
                detail: "the entry function returned a null descriptor".into(),
            });
        }
        // Every ABI version starts with magic, major, minor and struct_size: read those first.
        // SAFETY: `desc` is non-null and, for any signbot plugin, points at a descriptor whose
        // first 24 bytes are these fields; unaligned reads tolerate a hostile pointer's alignment.
        let (magic, major, minor, struct_size) = unsafe {
            let base = desc as *const u8;
            (
                (base as *const u64).read_unaligned(),
                (base.add(8) as *const u32).read_unaligned(),
                (base.add(12) as *const u32).read_unaligned(),
                (base.add(16) as *const usize).read_unaligned(),
            )
        };
        if magic != SB_MAGIC {
            return Err(PluginError::BadMagic {
                path,
                found: magic,
                expected: SB_MAGIC,
            });
        }
        if major != SB_ABI_MAJOR {
            return Err(PluginError::AbiMismatch {
                path,
                plugin_major: major,
                plugin_minor: minor,
                host_major: SB_ABI_MAJOR,
                host_minor: SB_ABI_MINOR,
            });
        }
        if struct_size < size_of::<SbDescriptor>() {
            return Err(PluginError::BadDescriptor {
                path,
                detail: format!(
                    "descriptor is {struct_size} bytes, ABI {SB_ABI_MAJOR}.0 needs {}",
                    size_of::<SbDescriptor>()
                ),
            });
        }
        // SAFETY: the magic, major version and size say this is a full v1 descriptor.
        let d = unsafe { &*desc };
        let kind = PluginKind::from_code(d.kind).ok_or_else(|| PluginError::BadDescriptor {
            path: path.clone(),
            detail: format!("unknown plugin kind {}", d.kind),
        })?;
        // SAFETY: the descriptor's strings are static data of the library.
        let (name, version, sdk_version) = unsafe {
            (
                descriptor_str(&path, "name", d.name)?,
                descriptor_str(&path, "version", d.version)?,
                descriptor_str(&path, "sdk_version", d.sdk_version)?,
            )
        };
        if name.is_empty() {
            return Err(PluginError::BadDescriptor {
                path,
                detail: "the plugin has an empty name".into(),
            });
        }
        if d.vtable.is_null() {
            return Err(PluginError::BadDescriptor {
                path,
                detail: "the function table is a null pointer".into(),
            });
        }
        let needed = match kind {
            PluginKind::Backend => offset_of!(SbBackendVTable, create_world) + size_of::<usize>(),
            PluginKind::Embodiment => offset_of!(SbEmbodimentVTable, get) + size_of::<usize>(),
            PluginKind::Cerebral => offset_of!(SbCerebralVTable, create) + size_of::<usize>(),
        };
        // SAFETY: every table starts with its struct_size.
        let table_size = unsafe { (d.vtable as *const usize).read_unaligned() };
        if table_size < needed {
            return Err(PluginError::BadDescriptor {
                path,
                detail: format!(
                    "the {kind} table is {table_size} bytes, at least {needed} are needed"
                ),
            });
        }
        Ok(Self {
            info: PluginInfo {
                name,
                kind,
                version,
                sdk_version,
                abi_major: major,
                abi_minor: minor,
                path,
            },
            vtable: d.vtable,
            library: Arc::new(library),
        })
    }

    /// The descriptor's contents.
    pub fn info(&self) -> &PluginInfo {
        &self.info
    }

    fn expect_kind(&self, kind: PluginKind) -> Result<(), PluginError> {
        if self.info.kind == kind {
            Ok(())
        } else {
            Err(PluginError::WrongKind {
                name: self.info.name.clone(),
                path: self.info.path.clone(),
                expected: kind.name(),
                found: self.info.kind.name(),
            })
        }
    }

    /// The backend of a backend plugin.
    pub fn backend(&self) -> Result<DynBackend, PluginError> {
        self.expect_kind(PluginKind::Backend)?;
        Ok(DynBackend {
            name: self.info.name.clone(),
            vtable: self.vtable as *const SbBackendVTable,
            library: Arc::clone(&self.library),
        })
    }

    /// The embodiments of an embodiment plugin, resolved (manifests checked against their URDFs).
    pub fn embodiments(&self) -> Result<Vec<EmbodimentSpec>, PluginError> {
        self.expect_kind(PluginKind::Embodiment)?;
        let vt = self.vtable as *const SbEmbodimentVTable;
        let call_err = |message: String| PluginError::Call {
            plugin: self.info.name.clone(),
            message,
        };
        // SAFETY: the table was checked to hold `count` and `get`; the library is loaded.
        let count = unsafe { ((*vt).count)() };
        let mut out = Vec::with_capacity(count);
        for i in 0..count {
            let mut source = SbEmbodimentSource {
                name: SbStr::borrow(""),
                manifest_path: SbStr::borrow(""),
                manifest: SbStr::borrow(""),
                urdf: SbStr::borrow(""),
            };
            // SAFETY: `source` and the error buffer are valid for the call.
            call(|err| unsafe { ((*vt).get)(i, &mut source, err) })
                .map_err(|f| call_err(f.message))?;
            // SAFETY: the plugin's strings live as long as the library, which is loaded.
            let text = |field: &str, s: SbStr| unsafe { descriptor_str(&self.info.path, field, s) };
            let manifest_path = text("manifest_path", source.manifest_path)?;
            let manifest = text("manifest", source.manifest)?;
            let urdf = text("urdf", source.urdf)?;
            let spec = EmbodimentSpec::from_sources(&manifest, &manifest_path, &urdf).map_err(
                |source| PluginError::Embodiment {
                    plugin: self.info.name.clone(),
                    source: Box::new(source),
                },
            )?;
            out.push(spec);
        }
        Ok(out)
    }

    /// A cerebral stack from a cerebral plugin, configured by `config`.
    pub fn cerebral(&self, config: &serde_json::Value) -> Result<Cerebral, PluginError> {
        self.expect_kind(PluginKind::Cerebral)?;
        let vt = self.vtable as *const SbCerebralVTable;
        let json = config.to_string();
        let mut handle = SbCerebralHandle {
            ctx: std::ptr::null_mut(),
            vtable: std::ptr::null(),
        };
        // SAFETY: the table holds `create`; `handle` and the error buffer are valid.
        call(|err| unsafe { ((*vt).create)(SbStr::borrow(&json), &mut handle, err) }).map_err(
            |f| PluginError::Call {
                plugin: self.info.name.clone(),
                message: f.message,
            },
        )?;
        let instance = CerebralInstance::new(self, handle)?;
        let shared = Arc::new(Mutex::new(instance));
        Ok(Cerebral {
            translator: Box::new(DynCerebralPart(Arc::clone(&shared))),
            responder: Box::new(DynCerebralPart(Arc::clone(&shared))),
            generator: Box::new(DynCerebralPart(shared)),
        })
    }
}

/// A failure reported across the ABI.
#[derive(Debug)]
struct Failure {
    kind: u32,
    message: String,
    value: f64,
}

const ERROR_CAPACITY: usize = 4096;

/// Calls a plugin function with a fresh error buffer (on the stack, left uninitialized: the
/// hot path of a step must not pay for zeroing it).
fn call(f: impl FnOnce(*mut SbError) -> SbStatus) -> Result<(), Failure> {
    let mut buf = [std::mem::MaybeUninit::<u8>::uninit(); ERROR_CAPACITY];
    let mut err = SbError {
        kind: SB_ERR_FAILED,
        message: buf.as_mut_ptr() as *mut u8,
        capacity: ERROR_CAPACITY,
        len: 0,
        value: 0.0,
    };
    if f(&mut err) == SB_OK {
        return Ok(());
    }
    let len = err.len.min(ERROR_CAPACITY);
    // SAFETY: the plugin wrote `len` (≤ capacity) bytes at the start of `buf`.
    let bytes = unsafe { std::slice::from_raw_parts(buf.as_ptr() as *const u8, len) };
    let message = String::from_utf8_lossy(bytes).into_owned();
    Err(Failure {
        kind: err.kind,
        message: if message.is_empty() {
            "the plugin reported an error without a message".into()
        } else {
            message
        },
        value: err.value,
    })
}

impl Failure {
    fn into_sim(self, backend: &str) -> SimError {
        match self.kind {
            SB_ERR_INVALID_SPEC => SimError::InvalidSpec {
                detail: self.message,
            },
            SB_ERR_INVALID_INPUT => {
                let (what, detail) = match self.message.split_once(": ") {
                    Some((w, d)) => (w.to_owned(), d.to_owned()),
                    None => ("input".to_owned(), self.message),
                };
                SimError::InvalidInput { what, detail }
            }
            SB_ERR_DIVERGED => SimError::Diverged {
                time: self.value,
                detail: self.message,
            },
            SB_ERR_UNSUPPORTED => SimError::Unsupported {
                backend: backend.to_owned(),
                what: self.message,
            },
            _ => SimError::Backend {
                backend: backend.to_owned(),
                message: self.message,
            },
        }
    }

    fn into_cerebral(self, plugin: &str) -> CerebralError {
        match self.kind {
            SB_ERR_INVALID_INPUT => CerebralError::InvalidInput {
                detail: self.message,
            },
            SB_ERR_UNSUPPORTED => CerebralError::Unsupported {
                detail: self.message,
            },
            _ => CerebralError::Failed {
                component: plugin.to_owned(),
                message: self.message,
            },
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Backends

/// A physics backend loaded from a plugin.
pub struct DynBackend {
    name: String,
    vtable: *const SbBackendVTable,
    library: Arc<Library>,
}

// SAFETY: the table is immutable static data of the library, kept loaded by `library`.
unsafe impl Send for DynBackend {}
// SAFETY: as above.
unsafe impl Sync for DynBackend {}

impl fmt::Debug for DynBackend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DynBackend")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl PhysicsBackend for DynBackend {
    fn name(&self) -> &str {
        &self.name
    }

    fn create_world(&self, spec: &WorldSpec) -> Result<Box<dyn World>, SimError> {
        // DoFs driven kinematically are reduced on this side of the ABI: the plugin gets the
        // reduced spec with none left, so one built against an older core (whose spec has no
        // such field and would drop it) simulates the reduced model too.
        if let Some(world) = signbot_core::sim::kinematic_joints::create_world(self, spec)? {
            return Ok(world);
        }
        let json = serde_json::to_string(spec).map_err(|e| SimError::InvalidSpec {
            detail: format!("cannot serialize the world spec: {e}"),
        })?;
        let mut handle = SbWorldHandle {
            ctx: std::ptr::null_mut(),
            vtable: std::ptr::null(),
        };
        // SAFETY: the table was checked to hold `create_world`; arguments are valid for the call.
        call(|err| unsafe {
            ((*self.vtable).create_world)(SbStr::borrow(&json), &mut handle, err)
        })
        .map_err(|f| f.into_sim(&self.name))?;
        DynWorld::new(self.name.clone(), handle, Arc::clone(&self.library))
            .map(|w| Box::new(w) as Box<dyn World>)
    }
}

/// A world made by a plugin backend.
pub struct DynWorld {
    backend: String,
    ctx: *mut c_void,
    vtable: *const SbWorldVTable,
    table_size: usize,
    dims: WorldDims,
    state: RobotState,
    // Last: dropped after the world is destroyed.
    _library: Arc<Library>,
}

// SAFETY: a plugin world is owned by exactly one `DynWorld` and called only through `&mut self`
// (or `&self` for pure reads); Rust plugins wrap `World: Send` objects, and the ABI requires C
// plugins' worlds to be movable between threads.
unsafe impl Send for DynWorld {}

impl fmt::Debug for DynWorld {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DynWorld")
            .field("backend", &self.backend)
            .field("dims", &self.dims)
            .finish_non_exhaustive()
    }
}

/// Minimum world table: everything through `read_state`.
const WORLD_TABLE_MIN: usize = offset_of!(SbWorldVTable, read_state) + size_of::<usize>();

impl DynWorld {
    fn new(
        backend: String,
        handle: SbWorldHandle,
        library: Arc<Library>,
    ) -> Result<Self, SimError> {
        let bad = |detail: String| SimError::Backend {
            backend: backend.clone(),
            message: detail,
        };
        if handle.ctx.is_null() || handle.vtable.is_null() {
            return Err(bad("create_world returned a null world".into()));
        }
        // SAFETY: the table starts with its struct_size.
        let table_size = unsafe { (*handle.vtable).struct_size };
        if table_size < WORLD_TABLE_MIN {
            // Without `destroy` we cannot even free it: only do so when the table reaches it.
            if table_size >= offset_of!(SbWorldVTable, destroy) + size_of::<usize>() {
                // SAFETY: the table holds `destroy` and `ctx` is the plugin's live world.
                unsafe { ((*handle.vtable).destroy)(handle.ctx) };
            }
            return Err(bad(format!(
                "the world table is {table_size} bytes, at least {WORLD_TABLE_MIN} are needed"
            )));
        }
        let mut dims = SbWorldDims::default();
        // SAFETY: the table holds `dims`; `dims` is valid for the call.
        let status = unsafe { ((*handle.vtable).dims)(handle.ctx, &mut dims) };
        let mut world = Self {
            state: RobotState::zeros(dims.nq, dims.nv, dims.dof, dims.contacts),
            dims: WorldDims {
                nq: dims.nq,
                nv: dims.nv,
                dof: dims.dof,
                contacts: dims.contacts,
                links: dims.links,
            },
            table_size,
            ctx: handle.ctx,
            vtable: handle.vtable,
            backend,
            _library: library,
        };
        if status != SB_OK {
            return Err(world.fail("the world could not report its sizes"));
        }
        world.refresh()?;
        Ok(world)
    }

    fn fail(&self, message: &str) -> SimError {
        SimError::Backend {
            backend: self.backend.clone(),
            message: message.into(),
        }
    }

    fn has(&self, end_of_field: usize) -> bool {
        self.table_size >= end_of_field + size_of::<usize>()
    }

    fn unsupported(&self, what: &str) -> SimError {
        SimError::Unsupported {
            backend: self.backend.clone(),
            what: format!("{what} (the plugin's ABI table predates it)"),
        }
    }

    /// Copies the plugin's state into `self.state`.
    fn refresh(&mut self) -> Result<(), SimError> {
        let s = &mut self.state;
        let mut buffers = SbStateBuffers {
            time: 0.0,
            q: s.q.as_mut_ptr(),
            v: s.v.as_mut_ptr(),
            tau: s.tau.as_mut_ptr(),
            base_position: [0.0; 3],
            base_orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            base_linear_velocity: [0.0; 3],
            base_angular_velocity: [0.0; 3],
            imu_angular_velocity: [0.0; 3],
            imu_linear_acceleration: [0.0; 3],
            imu_projected_gravity: [0.0, 0.0, -1.0],
            contact_forces: s.contact_forces.as_mut_ptr() as *mut f64,
        };
        let (ctx, read) = (self.ctx, slot!(self, read_state));
        // SAFETY: the buffers have the sizes the world reported in `dims`.
        call(|err| unsafe { read(ctx, &mut buffers, err) })
            .map_err(|f| f.into_sim(&self.backend))?;
        let s = &mut self.state;
        s.time = buffers.time;
        s.base_position = buffers.base_position;
        s.base_orientation_xyzw = buffers.base_orientation_xyzw;
        s.base_linear_velocity = buffers.base_linear_velocity;
        s.base_angular_velocity = buffers.base_angular_velocity;
        s.imu.angular_velocity = buffers.imu_angular_velocity;
        s.imu.linear_acceleration = buffers.imu_linear_acceleration;
        s.imu.projected_gravity = buffers.imu_projected_gravity;
        Ok(())
    }

    fn checked(&self, what: &'static str, values: &[f64], n: usize) -> Result<(), SimError> {
        signbot_core::sim::check_input(what, values, n)
    }
}

impl Drop for DynWorld {
    fn drop(&mut self) {
        let (ctx, destroy) = (self.ctx, slot!(self, destroy));
        // SAFETY: `ctx` is the plugin's live world, destroyed exactly once, before the library
        // handle is released.
        unsafe { destroy(ctx) };
    }
}

impl World for DynWorld {
    fn dims(&self) -> WorldDims {
        self.dims
    }

    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        self.checked("reset q", q, self.dims.nq)?;
        self.checked("reset v", v, self.dims.nv)?;
        let (ctx, f) = (self.ctx, slot!(self, reset));
        // SAFETY: q and v have the lengths passed.
        call(|err| unsafe { f(ctx, q.as_ptr(), q.len(), v.as_ptr(), v.len(), err) })
            .map_err(|e| e.into_sim(&self.backend))?;
        self.refresh()
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), SimError> {
        let ctx = self.ctx;
        let result = match command {
            Command::Pd {
                targets,
                feedforward,
            } => {
                self.checked("pd targets", targets, self.dims.dof)?;
                if let Some(ff) = feedforward {
                    self.checked("feed-forward torques", ff, self.dims.dof)?;
                }
                let f = slot!(self, command_pd);
                let ff = feedforward.map_or(std::ptr::null(), <[f64]>::as_ptr);
                // SAFETY: targets (and ff when non-null) have `targets.len()` values.
                call(|err| unsafe { f(ctx, targets.as_ptr(), ff, targets.len(), err) })
            }
            Command::Torque(tau) => {
                self.checked("torques", tau, self.dims.dof)?;
                let f = slot!(self, command_torque);
                // SAFETY: tau has the length passed.
                call(|err| unsafe { f(ctx, tau.as_ptr(), tau.len(), err) })
            }
        };
        result.map_err(|e| e.into_sim(&self.backend))
    }

    fn step(&mut self) -> Result<(), SimError> {
        let (ctx, f) = (self.ctx, slot!(self, step));
        // SAFETY: plain call on the live world.
        call(|err| unsafe { f(ctx, err) }).map_err(|e| e.into_sim(&self.backend))?;
        self.refresh()
    }

    fn state(&self) -> &RobotState {
        &self.state
    }

    fn push(&mut self, delta: [f64; 3]) -> Result<(), SimError> {
        if !self.has(offset_of!(SbWorldVTable, push)) {
            return Err(self.unsupported("push"));
        }
        self.checked("push", &delta, 3)?;
        let (ctx, f) = (self.ctx, slot!(self, push));
        // SAFETY: `delta` is valid for the call.
        call(|err| unsafe { f(ctx, &delta, err) }).map_err(|e| e.into_sim(&self.backend))?;
        self.refresh()
    }

    fn set_dynamics(&mut self, params: &DynamicsParams) -> Result<(), SimError> {
        if !self.has(offset_of!(SbWorldVTable, set_dynamics)) {
            return Err(self.unsupported("set_dynamics"));
        }
        let json = serde_json::to_string(params).map_err(|e| SimError::InvalidInput {
            what: "dynamics parameters".into(),
            detail: e.to_string(),
        })?;
        let (ctx, f) = (self.ctx, slot!(self, set_dynamics));
        // SAFETY: the JSON string is valid for the call.
        call(|err| unsafe { f(ctx, SbStr::borrow(&json), err) })
            .map_err(|e| e.into_sim(&self.backend))
    }

    fn link_poses(&self, out: &mut [Pose]) -> Result<(), SimError> {
        if !self.has(offset_of!(SbWorldVTable, link_poses)) {
            return Err(self.unsupported("link_poses"));
        }
        if out.len() != self.dims.links {
            return Err(SimError::InvalidInput {
                what: "link pose buffer".into(),
                detail: format!(
                    "has {} entries, the world has {} links",
                    out.len(),
                    self.dims.links
                ),
            });
        }
        let (ctx, f) = (self.ctx, slot!(self, link_poses));
        // `Pose` and `SbPose` are both #[repr(C)] {[f64; 3], [f64; 4]}.
        let ptr = out.as_mut_ptr() as *mut SbPose;
        // SAFETY: `out` has `out.len()` poses of the same layout as SbPose.
        call(|err| unsafe { f(ctx, ptr, out.len(), err) }).map_err(|e| e.into_sim(&self.backend))
    }
}

// ---------------------------------------------------------------------------------------------
// Cerebral

struct CerebralInstance {
    plugin: String,
    ctx: *mut c_void,
    vtable: *const SbCerebralInstanceVTable,
    table_size: usize,
    _library: Arc<Library>,
}

// SAFETY: the instance is only used under its Mutex; Rust plugins wrap `Send` components.
unsafe impl Send for CerebralInstance {}

impl CerebralInstance {
    fn new(plugin: &Plugin, handle: SbCerebralHandle) -> Result<Self, PluginError> {
        if handle.ctx.is_null() || handle.vtable.is_null() {
            return Err(PluginError::Call {
                plugin: plugin.info.name.clone(),
                message: "create returned a null stack".into(),
            });
        }
        // SAFETY: the table starts with its struct_size.
        let table_size = unsafe { (*handle.vtable).struct_size };
        Ok(Self {
            plugin: plugin.info.name.clone(),
            ctx: handle.ctx,
            vtable: handle.vtable,
            table_size,
            _library: Arc::clone(&plugin.library),
        })
    }

    fn has(&self, end_of_field: usize) -> bool {
        self.table_size >= end_of_field + size_of::<usize>()
    }

    fn unsupported(&self, what: &str) -> CerebralError {
        CerebralError::Unsupported {
            detail: format!("plugin '{}' has no {what}", self.plugin),
        }
    }

    fn take_string(&self, out: SbOwnedStr) -> String {
        // SAFETY: the plugin's text lives until `release`.
        let text = unsafe { descriptor_str(Path::new(""), "text", out.text) }
            .unwrap_or_else(|_| String::from("<the plugin returned text that is not UTF-8>"));
        if let Some(release) = out.release {
            // SAFETY: released once, by the plugin's own function.
            unsafe { release(out.ctx) };
        }
        text
    }
}

impl Drop for CerebralInstance {
    fn drop(&mut self) {
        if self.has(offset_of!(SbCerebralInstanceVTable, destroy)) {
            let (ctx, destroy) = (self.ctx, slot!(self, destroy));
            // SAFETY: destroyed once, before the library handle is released.
            unsafe { destroy(ctx) };
        }
    }
}

fn empty_owned_str() -> SbOwnedStr {
    SbOwnedStr {
        text: SbStr {
            ptr: std::ptr::null(),
            len: 0,
        },
        ctx: std::ptr::null_mut(),
        release: None,
    }
}

/// One part of a plugin's cerebral stack (the three share the plugin's instance).
struct DynCerebralPart(Arc<Mutex<CerebralInstance>>);

impl fmt::Debug for DynCerebralPart {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = self.0.lock().map(|i| i.plugin.clone()).unwrap_or_default();
        f.debug_tuple("DynCerebralPart").field(&name).finish()
    }
}

impl DynCerebralPart {
    fn with<T>(
        &self,
        f: impl FnOnce(&CerebralInstance) -> Result<T, CerebralError>,
    ) -> Result<T, CerebralError> {
        let guard = self.0.lock().map_err(|_| CerebralError::Failed {
            component: "cerebral plugin".into(),
            message: "an earlier call panicked while holding the stack".into(),
        })?;
        f(&guard)
    }
}

impl Translator for DynCerebralPart {
    fn translate(&mut self, clip: &SmplxClip) -> Result<String, CerebralError> {
        clip.validate().map_err(|e| CerebralError::InvalidInput {
            detail: e.to_string(),
        })?;
        self.with(|inst| {
            if !inst.has(offset_of!(SbCerebralInstanceVTable, translate)) {
                return Err(inst.unsupported("translator"));
            }
            let view = view_of_clip(clip);
            let mut out = empty_owned_str();
            let (ctx, f) = (inst.ctx, slot!(inst, translate));
            // SAFETY: the view borrows `clip`, alive for the call; `out` is valid.
            call(|err| unsafe { f(ctx, &view, &mut out, err) })
                .map_err(|e| e.into_cerebral(&inst.plugin))?;
            Ok(inst.take_string(out))
        })
    }
}

impl Responder for DynCerebralPart {
    fn respond(&mut self, conversation: &[Utterance]) -> Result<String, CerebralError> {
        let json =
            serde_json::to_string(conversation).map_err(|e| CerebralError::InvalidInput {
                detail: e.to_string(),
            })?;
        self.with(|inst| {
            if !inst.has(offset_of!(SbCerebralInstanceVTable, respond)) {
                return Err(inst.unsupported("responder"));
            }
            let mut out = empty_owned_str();
            let (ctx, f) = (inst.ctx, slot!(inst, respond));
            // SAFETY: the JSON string is valid for the call; `out` is valid.
            call(|err| unsafe { f(ctx, SbStr::borrow(&json), &mut out, err) })
                .map_err(|e| e.into_cerebral(&inst.plugin))?;
            Ok(inst.take_string(out))
        })
    }
}

impl Generator for DynCerebralPart {
    fn generate(&mut self, text: &str) -> Result<SmplxClip, CerebralError> {
        self.with(|inst| {
            if !inst.has(offset_of!(SbCerebralInstanceVTable, generate)) {
                return Err(inst.unsupported("generator"));
            }
            let mut out = SbOwnedClip {
                clip: view_of_clip(&SmplxClip {
                    fps: 0.0,
                    poses: Vec::new(),
                    trans: Vec::new(),
                    betas: Vec::new(),
                    flat_hand_mean: false,
                    text: None,
                }),
                ctx: std::ptr::null_mut(),
                release: None,
            };
            let (ctx, f) = (inst.ctx, slot!(inst, generate));
            // SAFETY: the text is valid for the call; `out` is valid.
            call(|err| unsafe { f(ctx, SbStr::borrow(text), &mut out, err) })
                .map_err(|e| e.into_cerebral(&inst.plugin))?;
            // SAFETY: the plugin's arrays live until `release` and have the stated lengths.
            let clip = unsafe { clip_from_view(&out.clip) };
            if let Some(release) = out.release {
                // SAFETY: released once, by the plugin's own function.
                unsafe { release(out.ctx) };
            }
            let clip = clip.map_err(|detail| CerebralError::Failed {
                component: inst.plugin.clone(),
                message: format!("generated clip: {detail}"),
            })?;
            clip.validate().map_err(|e| CerebralError::Failed {
                component: inst.plugin.clone(),
                message: format!("generated clip: {e}"),
            })?;
            Ok(clip)
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Checking the file before the dynamic loader maps it

/// Checks, before `dlopen`, that `path` is a regular, complete shared library for this machine.
///
/// The dynamic loader maps a library's segments as its headers describe them; a segment that
/// lies past the end of a truncated file is mapped anyway, and the first touch of it kills the
/// process with SIGBUS, before any error could be returned. So the headers are read here (with
/// small bounded reads, never the whole file) and checked against the file's length. On Linux
/// the file must be an ELF shared object (`ET_DYN`) of this host's class, byte order and
/// machine; elsewhere only the regular-file and non-empty checks apply.
fn check_library_file(path: &Path) -> Result<(), PluginError> {
    let not_a_library = |message: String| PluginError::NotALibrary {
        path: path.to_owned(),
        message,
    };
    let io = |source: std::io::Error| PluginError::Io {
        path: path.to_owned(),
        source,
    };
    // The metadata first: opening a FIFO or a device could block or have effects.
    let meta = std::fs::metadata(path).map_err(io)?;
    if let Some(what) = signbot_core::limits::non_regular_kind(&meta) {
        return Err(not_a_library(format!("it is {what}")));
    }
    if meta.len() == 0 {
        return Err(not_a_library("the file is empty (0 bytes)".into()));
    }
    #[cfg(target_os = "linux")]
    {
        let file = std::fs::File::open(path).map_err(io)?;
        // The length of the file opened, which may have changed since the metadata was read.
        let size = file.metadata().map_err(io)?.len();
        elf::check(path, &file, size)?;
    }
    Ok(())
}

/// The few ELF header fields the check needs (the ELF gABI; `<elf.h>`).
#[cfg(target_os = "linux")]
mod elf {
    use std::fs::File;
    use std::os::unix::fs::FileExt;
    use std::path::Path;

    use crate::PluginError;

    const MAGIC: [u8; 4] = [0x7f, b'E', b'L', b'F'];
    const CLASS_32: u8 = 1;
    const CLASS_64: u8 = 2;
    const DATA_LE: u8 = 1;
    const DATA_BE: u8 = 2;
    const ET_DYN: u16 = 3;
    const PT_NULL: u32 = 0;
    const PT_LOAD: u32 = 1;
    const SHT_NULL: u32 = 0;
    const SHT_NOBITS: u32 = 8;
    /// `e_phnum` saying the real count is in section 0's `sh_info`.
    const PN_XNUM: u16 = 0xffff;
    /// More header entries than any real library has: refuse rather than read megabytes.
    const MAX_ENTRIES: u64 = 1 << 16;

    /// This host's class, byte order and machine.
    const HOST_CLASS: u8 = if cfg!(target_pointer_width = "64") {
        CLASS_64
    } else {
        CLASS_32
    };
    const HOST_DATA: u8 = if cfg!(target_endian = "little") {
        DATA_LE
    } else {
        DATA_BE
    };
    const HOST_MACHINE: Option<u16> = if cfg!(target_arch = "x86_64") {
        Some(62)
    } else if cfg!(target_arch = "aarch64") {
        Some(183)
    } else if cfg!(target_arch = "x86") {
        Some(3)
    } else if cfg!(target_arch = "arm") {
        Some(40)
    } else if cfg!(any(target_arch = "riscv64", target_arch = "riscv32")) {
        Some(243)
    } else if cfg!(target_arch = "powerpc64") {
        Some(21)
    } else if cfg!(target_arch = "powerpc") {
        Some(20)
    } else if cfg!(target_arch = "s390x") {
        Some(22)
    } else if cfg!(target_arch = "loongarch64") {
        Some(258)
    } else if cfg!(any(target_arch = "mips", target_arch = "mips64")) {
        Some(8)
    } else {
        // Unknown to this table: the dynamic loader checks the machine itself.
        None
    };

    fn machine_name(machine: u16) -> &'static str {
        match machine {
            3 => "x86",
            8 => "mips",
            20 => "powerpc",
            21 => "powerpc64",
            22 => "s390x",
            40 => "arm",
            62 => "x86_64",
            183 => "aarch64",
            243 => "riscv",
            258 => "loongarch",
            _ => "another machine",
        }
    }

    /// Reads fields of the file's headers: bounded reads at given offsets, in the file's byte
    /// order and class.
    struct Reader<'a> {
        path: &'a Path,
        file: &'a File,
        size: u64,
        big_endian: bool,
        is_64: bool,
    }

    impl Reader<'_> {
        fn truncated(&self, what: String, end: u64) -> PluginError {
            PluginError::Truncated {
                path: self.path.to_owned(),
                what,
                end,
                size: self.size,
            }
        }

        fn malformed(&self, detail: String) -> PluginError {
            PluginError::NotALibrary {
                path: self.path.to_owned(),
                message: format!("malformed ELF file: {detail}"),
            }
        }

        /// `len` bytes at `offset`; the caller has checked they lie within the file.
        fn bytes(&self, offset: u64, len: usize) -> Result<Vec<u8>, PluginError> {
            let mut buf = vec![0; len];
            self.file
                .read_exact_at(&mut buf, offset)
                .map_err(|source| PluginError::Io {
                    path: self.path.to_owned(),
                    source,
                })?;
            Ok(buf)
        }

        fn u16(&self, b: &[u8], at: usize) -> u16 {
            let a = [b[at], b[at + 1]];
            if self.big_endian {
                u16::from_be_bytes(a)
            } else {
                u16::from_le_bytes(a)
            }
        }

        fn u32(&self, b: &[u8], at: usize) -> u32 {
            let a = [b[at], b[at + 1], b[at + 2], b[at + 3]];
            if self.big_endian {
                u32::from_be_bytes(a)
            } else {
                u32::from_le_bytes(a)
            }
        }

        fn u64(&self, b: &[u8], at: usize) -> u64 {
            let mut a = [0; 8];
            a.copy_from_slice(&b[at..at + 8]);
            if self.big_endian {
                u64::from_be_bytes(a)
            } else {
                u64::from_le_bytes(a)
            }
        }

        /// A word: 8 bytes in a 64-bit file, 4 in a 32-bit one.
        fn word(&self, b: &[u8], at: usize) -> u64 {
            if self.is_64 {
                self.u64(b, at)
            } else {
                u64::from(self.u32(b, at))
            }
        }

        /// The size of a section header.
        fn sh_min(&self) -> u16 {
            if self.is_64 {
                64
            } else {
                40
            }
        }

        /// The offset of `sh_size` in a section header.
        fn sh_size_at(&self) -> usize {
            if self.is_64 {
                32
            } else {
                20
            }
        }

        /// The end of `what`, `offset + len`, checked against the file's length.
        fn within(
            &self,
            what: impl Fn() -> String,
            offset: u64,
            len: u64,
        ) -> Result<u64, PluginError> {
            match offset.checked_add(len) {
                Some(end) if end <= self.size => Ok(end),
                Some(end) => Err(self.truncated(what(), end)),
                None => Err(self.malformed(format!(
                    "{} has an impossible offset {offset} and length {len}",
                    what()
                ))),
            }
        }

        /// Reads a table of `count` entries of `entsize` bytes (at least `min_entsize`) at
        /// `offset`, after checking it lies within the file.
        fn table(
            &self,
            what: &str,
            offset: u64,
            count: u64,
            entsize: u16,
            min_entsize: u16,
        ) -> Result<Vec<u8>, PluginError> {
            if count == 0 {
                return Ok(Vec::new());
            }
            if entsize < min_entsize {
                return Err(self.malformed(format!(
                    "its {what} entries are {entsize} bytes, at least {min_entsize} are needed"
                )));
            }
            if count > MAX_ENTRIES {
                return Err(self.malformed(format!("its {what} claims {count} entries")));
            }
            let len = count * u64::from(entsize);
            self.within(|| what.to_owned(), offset, len)?;
            self.bytes(offset, len as usize)
        }
    }

    /// The ELF checks of [`super::check_library_file`]: identification, header, then every
    /// program and section header against the file's length.
    pub(super) fn check(path: &Path, file: &File, size: u64) -> Result<(), PluginError> {
        let not_a_library = |message: String| PluginError::NotALibrary {
            path: path.to_owned(),
            message,
        };
        let mut r = Reader {
            path,
            file,
            size,
            big_endian: false,
            is_64: true,
        };
        let ident = r.bytes(0, size.min(16) as usize)?;
        let head = &ident[..ident.len().min(4)];
        if head != &MAGIC[..head.len()] {
            let shown: Vec<String> = head.iter().map(|b| format!("{b:02x}")).collect();
            return Err(not_a_library(format!(
                "not an ELF file (it starts with bytes {}; an ELF file starts with 7f 45 4c 46)",
                shown.join(" ")
            )));
        }
        if size < 16 {
            return Err(r.truncated("the ELF identification".into(), 16));
        }
        let (class, data) = (ident[4], ident[5]);
        match class {
            CLASS_32 | CLASS_64 => {}
            other => return Err(r.malformed(format!("unknown ELF class {other}"))),
        }
        match data {
            DATA_LE | DATA_BE => {}
            other => return Err(r.malformed(format!("unknown ELF byte order {other}"))),
        }
        let bits = |c: u8| if c == CLASS_64 { 64 } else { 32 };
        if class != HOST_CLASS {
            return Err(not_a_library(format!(
                "a {}-bit ELF file, this host loads {}-bit libraries",
                bits(class),
                bits(HOST_CLASS)
            )));
        }
        let order = |d: u8| if d == DATA_LE { "little" } else { "big" };
        if data != HOST_DATA {
            return Err(not_a_library(format!(
                "a {}-endian ELF file, this host is {}-endian",
                order(data),
                order(HOST_DATA)
            )));
        }
        r.big_endian = data == DATA_BE;
        r.is_64 = class == CLASS_64;
        let ehsize: u64 = if r.is_64 { 64 } else { 52 };
        r.within(|| "the ELF header".into(), 0, ehsize)?;
        let h = r.bytes(0, ehsize as usize)?;
        let e_type = r.u16(&h, 16);
        if e_type != ET_DYN {
            let what = match e_type {
                1 => "a relocatable object file (.o)",
                2 => "an executable",
                4 => "a core dump",
                _ => "an ELF file of an unknown type",
            };
            return Err(not_a_library(format!(
                "{what} (ELF type {e_type}), not a shared library"
            )));
        }
        let machine = r.u16(&h, 18);
        if let Some(host) = HOST_MACHINE {
            if machine != host {
                return Err(not_a_library(format!(
                    "built for {} (ELF machine {machine}), this host is {} (ELF machine {host})",
                    machine_name(machine),
                    machine_name(host)
                )));
            }
        }
        // Offsets of e_phoff, e_shoff, e_phentsize, e_phnum, e_shentsize, e_shnum, e_shstrndx.
        let (phoff, shoff, at16) = if r.is_64 {
            (r.u64(&h, 32), r.u64(&h, 40), 54)
        } else {
            (u64::from(r.u32(&h, 28)), u64::from(r.u32(&h, 32)), 42)
        };
        let mut t = Tables {
            phoff,
            phentsize: r.u16(&h, at16),
            phnum: u64::from(r.u16(&h, at16 + 2)),
            shoff,
            shentsize: r.u16(&h, at16 + 4),
            shnum: u64::from(r.u16(&h, at16 + 6)),
            shstrndx: r.u16(&h, at16 + 8),
        };
        // Extended numbering: the real counts sit in section 0.
        if t.shoff != 0 && (t.shnum == 0 || t.phnum == u64::from(PN_XNUM)) {
            let first = r.table("section header table", t.shoff, 1, t.shentsize, r.sh_min())?;
            if t.shnum == 0 {
                t.shnum = r.word(&first, r.sh_size_at());
            }
            if t.phnum == u64::from(PN_XNUM) {
                t.phnum = u64::from(r.u32(&first, if r.is_64 { 44 } else { 28 }));
            }
        }
        check_segments(&r, &t)?;
        check_sections(&r, &t)
    }

    /// Where the header tables are, from the ELF header.
    struct Tables {
        phoff: u64,
        phentsize: u16,
        phnum: u64,
        shoff: u64,
        shentsize: u16,
        shnum: u64,
        shstrndx: u16,
    }

    /// Program headers: every segment the loader may map must lie within the file.
    fn check_segments(r: &Reader<'_>, t: &Tables) -> Result<(), PluginError> {
        let ph_min = if r.is_64 { 56 } else { 32 };
        let phs = r.table(
            "program header table",
            t.phoff,
            t.phnum,
            t.phentsize,
            ph_min,
        )?;
        let mut loads = 0;
        for (i, ph) in phs.chunks_exact(usize::from(t.phentsize)).enumerate() {
            let p_type = r.u32(ph, 0);
            let (p_offset, p_filesz) = if r.is_64 {
                (r.u64(ph, 8), r.u64(ph, 32))
            } else {
                (u64::from(r.u32(ph, 4)), u64::from(r.u32(ph, 16)))
            };
            if p_type == PT_NULL {
                continue;
            }
            if p_type == PT_LOAD {
                loads += 1;
            }
            let kind = if p_type == PT_LOAD {
                " (PT_LOAD)".to_owned()
            } else {
                format!(" (type {p_type:#x})")
            };
            r.within(|| format!("segment {i}{kind}"), p_offset, p_filesz)?;
        }
        if loads == 0 {
            return Err(r.malformed("it has no loadable segment".into()));
        }
        Ok(())
    }

    /// Section headers: the table itself, then every section with contents in the file.
    fn check_sections(r: &Reader<'_>, t: &Tables) -> Result<(), PluginError> {
        if t.shoff == 0 {
            return Ok(());
        }
        let shs = r.table(
            "section header table",
            t.shoff,
            t.shnum,
            t.shentsize,
            r.sh_min(),
        )?;
        let offset_at = if r.is_64 { 24 } else { 16 };
        // (sh_name, sh_type, sh_offset, sh_size) of each section.
        let sections: Vec<(u32, u32, u64, u64)> = shs
            .chunks_exact(usize::from(t.shentsize))
            .map(|sh| {
                (
                    r.u32(sh, 0),
                    r.u32(sh, 4),
                    r.word(sh, offset_at),
                    r.word(sh, r.sh_size_at()),
                )
            })
            .collect();
        // The section names, when the name table itself is whole and small.
        let names = sections
            .get(usize::from(t.shstrndx))
            .filter(|&&(_, ty, off, len)| {
                ty != SHT_NOBITS
                    && len <= 1 << 20
                    && off.checked_add(len).is_some_and(|e| e <= r.size)
            })
            .and_then(|&(_, _, off, len)| r.bytes(off, len as usize).ok());
        let name_of = |name_at: u32| -> Option<String> {
            let table = names.as_deref()?;
            let rest = table.get(name_at as usize..)?;
            let end = rest.iter().position(|&b| b == 0)?;
            std::str::from_utf8(&rest[..end]).ok().map(str::to_owned)
        };
        for (i, &(name_at, sh_type, offset, len)) in sections.iter().enumerate() {
            if sh_type == SHT_NULL || sh_type == SHT_NOBITS {
                continue;
            }
            let what = || match name_of(name_at) {
                Some(name) if !name.is_empty() => format!("section {i} ({name})"),
                _ => format!("section {i}"),
            };
            r.within(what, offset, len)?;
        }
        Ok(())
    }
}
