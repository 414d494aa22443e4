//! The plugin side of the ABI: `extern "C"` functions that wrap the ordinary Rust traits, used by
//! the `export_*!` macros. Every function catches panics and reports them as errors.

use std::any::Any;
use std::ffi::c_void;
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::abi::*;
use signbot_core::cerebral::{Cerebral, CerebralError, Utterance};
use signbot_core::motion::{SmplxClip, POSE_VALUES};
use signbot_core::sim::{
    Command, DynamicsParams, PhysicsBackend, Pose, SimError, World, WorldSpec,
};

/// A descriptor in a `static` (raw pointers are not `Sync` by themselves).
#[derive(Debug)]
pub struct StaticDescriptor(pub SbDescriptor);

// SAFETY: the descriptor is immutable and points only at `'static` data (strings and tables in
// the plugin's own image), so sharing it between threads is sound.
unsafe impl Sync for StaticDescriptor {}

impl StaticDescriptor {
    /// A descriptor of this SDK's ABI version.
    pub const fn new(
        kind: u32,
        name: &'static str,
        version: &'static str,
        vtable: *const c_void,
    ) -> Self {
        Self(SbDescriptor {
            magic: SB_MAGIC,
            abi_major: SB_ABI_MAJOR,
            abi_minor: SB_ABI_MINOR,
            struct_size: std::mem::size_of::<SbDescriptor>(),
            kind,
            name: SbStr::from_static(name),
            version: SbStr::from_static(version),
            sdk_version: SbStr::from_static(env!("CARGO_PKG_VERSION")),
            vtable,
        })
    }
}

/// The embodiment sources of a plugin, in a `static`.
#[derive(Debug)]
pub struct StaticSources(pub &'static [SbEmbodimentSource]);

// SAFETY: the sources are immutable and point only at `'static` strings in the plugin's image.
unsafe impl Sync for StaticSources {}

/// A failure as it crosses: kind, message, number.
type Failure = (u32, String, f64);

fn panic_message(payload: &(dyn Any + Send)) -> String {
    let text = payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".to_owned());
    format!("plugin panicked: {text}")
}

/// Writes `message` into the host's buffer, truncated at a character boundary.
///
/// # Safety
/// `err` is null or points at a valid `SbError` whose `message` has `capacity` writable bytes.
unsafe fn write_error(err: *mut SbError, (kind, message, value): Failure) {
    // SAFETY: the caller guarantees `err` is null or valid.
    let Some(err) = (unsafe { err.as_mut() }) else {
        return;
    };
    err.kind = kind;
    err.value = value;
    let mut n = message.len().min(err.capacity);
    while n > 0 && !message.is_char_boundary(n) {
        n -= 1;
    }
    if !err.message.is_null() {
        // SAFETY: `message` has `capacity` bytes (caller) and n <= capacity; the regions cannot
        // overlap (one is the host's buffer, the other a fresh String).
        unsafe { std::ptr::copy_nonoverlapping(message.as_ptr(), err.message, n) };
        err.len = n;
    } else {
        err.len = 0;
    }
}

/// Runs `f`, turning an error or a panic into a status and the host's error buffer.
///
/// # Safety
/// `err` as for [`write_error`].
unsafe fn guard(err: *mut SbError, f: impl FnOnce() -> Result<(), Failure>) -> SbStatus {
    let failure = match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => return SB_OK,
        Ok(Err(failure)) => failure,
        Err(payload) => (SB_ERR_PANIC, panic_message(payload.as_ref()), 0.0),
    };
    // SAFETY: forwarded from the caller.
    unsafe { write_error(err, failure) };
    SB_ERROR
}

fn sim_failure(e: SimError) -> Failure {
    match e {
        SimError::InvalidSpec { detail } => (SB_ERR_INVALID_SPEC, detail, 0.0),
        SimError::InvalidInput { what, detail } => {
            (SB_ERR_INVALID_INPUT, format!("{what}: {detail}"), 0.0)
        }
        SimError::Diverged { time, detail } => (SB_ERR_DIVERGED, detail, time),
        SimError::Unsupported { what, .. } => (SB_ERR_UNSUPPORTED, what, 0.0),
        SimError::Backend { message, .. } => (SB_ERR_FAILED, message, 0.0),
        // `SimError` is non-exhaustive: a kind added later crosses as a plain failure.
        other => (SB_ERR_FAILED, other.to_string(), 0.0),
    }
}

fn cerebral_failure(e: CerebralError) -> Failure {
    match e {
        CerebralError::InvalidInput { detail } => (SB_ERR_INVALID_INPUT, detail, 0.0),
        CerebralError::Unsupported { detail } => (SB_ERR_UNSUPPORTED, detail, 0.0),
        CerebralError::Failed { component, message } => {
            (SB_ERR_FAILED, format!("{component}: {message}"), 0.0)
        }
        other => (SB_ERR_FAILED, other.to_string(), 0.0),
    }
}

fn input(detail: impl Into<String>) -> Failure {
    (SB_ERR_INVALID_INPUT, detail.into(), 0.0)
}

/// # Safety
/// `s.ptr` points at `s.len` readable bytes (or `s.len` is 0) for the duration of the call.
unsafe fn str_of<'a>(s: SbStr) -> Result<&'a str, Failure> {
    if s.len == 0 {
        return Ok("");
    }
    if s.ptr.is_null() {
        return Err(input("null string"));
    }
    // SAFETY: guaranteed by the caller.
    let bytes = unsafe { std::slice::from_raw_parts(s.ptr, s.len) };
    std::str::from_utf8(bytes).map_err(|e| input(format!("string is not UTF-8: {e}")))
}

/// # Safety
/// `ptr` points at `len` readable f64 values (or `len` is 0).
unsafe fn slice_of<'a>(ptr: *const f64, len: usize) -> Result<&'a [f64], Failure> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(input("null array"));
    }
    // SAFETY: guaranteed by the caller.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

// ---------------------------------------------------------------------------------------------
// Backends

/// Builds a world with the backend `make()` returns and hands it to the host.
///
/// # Safety
/// `spec` is a valid string, `out` and `err` valid pointers (the ABI contract).
pub unsafe fn create_world<B: PhysicsBackend>(
    make: impl FnOnce() -> B,
    spec: SbStr,
    out: *mut SbWorldHandle,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: forwarded from the caller.
    unsafe {
        guard(err, || {
            let json = str_of(spec)?;
            let spec: WorldSpec = serde_json::from_str(json)
                .map_err(|e| (SB_ERR_INVALID_SPEC, format!("world spec JSON: {e}"), 0.0))?;
            let world = make().create_world(&spec).map_err(sim_failure)?;
            let ctx = Box::into_raw(Box::new(world)) as *mut c_void;
            out.write(SbWorldHandle {
                ctx,
                vtable: &WORLD_VTABLE,
            });
            Ok(())
        })
    }
}

/// # Safety
/// `ctx` is a world made by [`create_world`] and not destroyed.
unsafe fn world<'a>(ctx: *mut c_void) -> &'a mut Box<dyn World> {
    // SAFETY: guaranteed by the caller; the host serializes calls on one world.
    unsafe { &mut *(ctx as *mut Box<dyn World>) }
}

unsafe extern "C" fn world_destroy(ctx: *mut c_void) {
    if ctx.is_null() {
        return;
    }
    // A panicking Drop must not unwind into the host.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `ctx` came from `Box::into_raw` in `create_world` and is destroyed once.
        drop(unsafe { Box::from_raw(ctx as *mut Box<dyn World>) });
    }));
}

unsafe extern "C" fn world_dims(ctx: *mut c_void, out: *mut SbWorldDims) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe {
        guard(std::ptr::null_mut(), || {
            let d = world(ctx).dims();
            out.write(SbWorldDims {
                nq: d.nq,
                nv: d.nv,
                dof: d.dof,
                contacts: d.contacts,
                links: d.links,
            });
            Ok(())
        })
    }
}

unsafe extern "C" fn world_reset(
    ctx: *mut c_void,
    q: *const f64,
    nq: usize,
    v: *const f64,
    nv: usize,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe {
        guard(err, || {
            let (q, v) = (slice_of(q, nq)?, slice_of(v, nv)?);
            world(ctx).reset(q, v).map_err(sim_failure)
        })
    }
}

unsafe extern "C" fn world_command_pd(
    ctx: *mut c_void,
    targets: *const f64,
    feedforward: *const f64,
    n: usize,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe {
        guard(err, || {
            let targets = slice_of(targets, n)?;
            let feedforward = if feedforward.is_null() {
                None
            } else {
                Some(slice_of(feedforward, n)?)
            };
            world(ctx)
                .command(Command::Pd {
                    targets,
                    feedforward,
                })
                .map_err(sim_failure)
        })
    }
}

unsafe extern "C" fn world_command_torque(
    ctx: *mut c_void,
    tau: *const f64,
    n: usize,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe {
        guard(err, || {
            let tau = slice_of(tau, n)?;
            world(ctx)
                .command(Command::Torque(tau))
                .map_err(sim_failure)
        })
    }
}

unsafe extern "C" fn world_step(ctx: *mut c_void, err: *mut SbError) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe { guard(err, || world(ctx).step().map_err(sim_failure)) }
}

unsafe extern "C" fn world_read_state(
    ctx: *mut c_void,
    out: *mut SbStateBuffers,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract: `out`'s arrays have the sizes `dims` reports.
    unsafe {
        guard(err, || {
            let s = world(ctx).state();
            let out = &mut *out;
            out.time = s.time;
            let copy = |dst: *mut f64, src: &[f64]| {
                if !src.is_empty() {
                    std::ptr::copy_nonoverlapping(src.as_ptr(), dst, src.len());
                }
            };
            copy(out.q, &s.q);
            copy(out.v, &s.v);
            copy(out.tau, &s.tau);
            for (i, f) in s.contact_forces.iter().enumerate() {
                copy(out.contact_forces.add(3 * i), f);
            }
            out.base_position = s.base_position;
            out.base_orientation_xyzw = s.base_orientation_xyzw;
            out.base_linear_velocity = s.base_linear_velocity;
            out.base_angular_velocity = s.base_angular_velocity;
            out.imu_angular_velocity = s.imu.angular_velocity;
            out.imu_linear_acceleration = s.imu.linear_acceleration;
            out.imu_projected_gravity = s.imu.projected_gravity;
            Ok(())
        })
    }
}

unsafe extern "C" fn world_push(
    ctx: *mut c_void,
    delta: *const [f64; 3],
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe {
        guard(err, || {
            let delta = delta.as_ref().ok_or_else(|| input("null push"))?;
            world(ctx).push(*delta).map_err(sim_failure)
        })
    }
}

unsafe extern "C" fn world_set_dynamics(
    ctx: *mut c_void,
    params: SbStr,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe {
        guard(err, || {
            let params: DynamicsParams = serde_json::from_str(str_of(params)?)
                .map_err(|e| input(format!("dynamics parameters JSON: {e}")))?;
            world(ctx).set_dynamics(&params).map_err(sim_failure)
        })
    }
}

unsafe extern "C" fn world_link_poses(
    ctx: *mut c_void,
    out: *mut SbPose,
    n: usize,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract: `out` has `n` writable poses.
    unsafe {
        guard(err, || {
            let mut poses = vec![
                Pose {
                    position: [0.0; 3],
                    orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
                };
                n
            ];
            world(ctx).link_poses(&mut poses).map_err(sim_failure)?;
            for (i, p) in poses.iter().enumerate() {
                out.add(i).write(SbPose {
                    position: p.position,
                    orientation_xyzw: p.orientation_xyzw,
                });
            }
            Ok(())
        })
    }
}

/// The table of every world a Rust plugin makes.
pub static WORLD_VTABLE: SbWorldVTable = SbWorldVTable {
    struct_size: std::mem::size_of::<SbWorldVTable>(),
    destroy: world_destroy,
    dims: world_dims,
    reset: world_reset,
    command_pd: world_command_pd,
    command_torque: world_command_torque,
    step: world_step,
    read_state: world_read_state,
    push: world_push,
    set_dynamics: world_set_dynamics,
    link_poses: world_link_poses,
};

// ---------------------------------------------------------------------------------------------
// Embodiments

/// Writes source `index` of `sources`.
///
/// # Safety
/// `out` and `err` valid pointers (the ABI contract).
pub unsafe fn embodiment_get(
    sources: &StaticSources,
    index: usize,
    out: *mut SbEmbodimentSource,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: forwarded from the caller.
    unsafe {
        guard(err, || {
            let source = sources
                .0
                .get(index)
                .ok_or_else(|| input(format!("embodiment {index} of {}", sources.0.len())))?;
            out.write(*source);
            Ok(())
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Cerebral

/// Builds a cerebral stack with `make(config)` and hands it to the host.
///
/// # Safety
/// `config` a valid string, `out` and `err` valid pointers (the ABI contract).
pub unsafe fn cerebral_create(
    make: impl FnOnce(&serde_json::Value) -> Result<Cerebral, CerebralError>,
    config: SbStr,
    out: *mut SbCerebralHandle,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: forwarded from the caller.
    unsafe {
        guard(err, || {
            let text = str_of(config)?;
            let config: serde_json::Value = if text.trim().is_empty() {
                serde_json::Value::Null
            } else {
                serde_json::from_str(text).map_err(|e| {
                    (
                        SB_ERR_INVALID_SPEC,
                        format!("cerebral config JSON: {e}"),
                        0.0,
                    )
                })?
            };
            let stack = make(&config).map_err(cerebral_failure)?;
            out.write(SbCerebralHandle {
                ctx: Box::into_raw(Box::new(stack)) as *mut c_void,
                vtable: &CEREBRAL_INSTANCE_VTABLE,
            });
            Ok(())
        })
    }
}

/// # Safety
/// `ctx` is a stack made by [`cerebral_create`] and not destroyed.
unsafe fn stack<'a>(ctx: *mut c_void) -> &'a mut Cerebral {
    // SAFETY: guaranteed by the caller; the host serializes calls on one stack.
    unsafe { &mut *(ctx as *mut Cerebral) }
}

unsafe extern "C" fn cerebral_destroy(ctx: *mut c_void) {
    if ctx.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `ctx` came from `Box::into_raw` in `cerebral_create` and is destroyed once.
        drop(unsafe { Box::from_raw(ctx as *mut Cerebral) });
    }));
}

unsafe extern "C" fn release_string(ctx: *mut c_void) {
    if !ctx.is_null() {
        // SAFETY: `ctx` came from `Box::into_raw(Box<String>)` in `owned_str`, released once.
        drop(unsafe { Box::from_raw(ctx as *mut String) });
    }
}

unsafe extern "C" fn release_clip(ctx: *mut c_void) {
    if !ctx.is_null() {
        // SAFETY: `ctx` came from `Box::into_raw(Box<SmplxClip>)` in `cerebral_generate`.
        drop(unsafe { Box::from_raw(ctx as *mut SmplxClip) });
    }
}

fn owned_str(text: String) -> SbOwnedStr {
    let boxed = Box::new(text);
    let view = SbStr::borrow(&boxed);
    SbOwnedStr {
        text: view,
        ctx: Box::into_raw(boxed) as *mut c_void,
        release: Some(release_string),
    }
}

/// Copies a clip the host lent.
///
/// # Safety
/// The view's arrays have the lengths it states.
pub(crate) unsafe fn clip_from_view(view: &SbClipView) -> Result<SmplxClip, String> {
    // SAFETY: guaranteed by the caller.
    unsafe {
        let poses = slice_of(view.poses, view.frames * POSE_VALUES).map_err(|f| f.1)?;
        let trans = slice_of(view.trans, view.frames * 3).map_err(|f| f.1)?;
        let betas = slice_of(view.betas, view.n_betas).map_err(|f| f.1)?;
        let text = if view.has_text != 0 {
            Some(str_of(view.text).map_err(|f| f.1)?.to_owned())
        } else {
            None
        };
        Ok(SmplxClip {
            fps: view.fps,
            poses: poses.to_vec(),
            trans: trans.to_vec(),
            betas: betas.to_vec(),
            flat_hand_mean: view.flat_hand_mean != 0,
            text,
        })
    }
}

/// A view of a clip (valid while `clip` lives).
pub(crate) fn view_of_clip(clip: &SmplxClip) -> SbClipView {
    SbClipView {
        fps: clip.fps,
        frames: clip.frames(),
        poses: clip.poses.as_ptr(),
        trans: clip.trans.as_ptr(),
        betas: clip.betas.as_ptr(),
        n_betas: clip.betas.len(),
        flat_hand_mean: u8::from(clip.flat_hand_mean),
        has_text: u8::from(clip.text.is_some()),
        text: clip.text.as_deref().map_or(
            SbStr {
                ptr: std::ptr::null(),
                len: 0,
            },
            SbStr::borrow,
        ),
    }
}

unsafe extern "C" fn cerebral_translate(
    ctx: *mut c_void,
    clip: *const SbClipView,
    out: *mut SbOwnedStr,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe {
        guard(err, || {
            let view = clip.as_ref().ok_or_else(|| input("null clip"))?;
            let clip = clip_from_view(view).map_err(input)?;
            clip.validate().map_err(|e| input(e.to_string()))?;
            let text = stack(ctx)
                .translator
                .translate(&clip)
                .map_err(cerebral_failure)?;
            out.write(owned_str(text));
            Ok(())
        })
    }
}

unsafe extern "C" fn cerebral_respond(
    ctx: *mut c_void,
    conversation: SbStr,
    out: *mut SbOwnedStr,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe {
        guard(err, || {
            let turns: Vec<Utterance> = serde_json::from_str(str_of(conversation)?)
                .map_err(|e| input(format!("conversation JSON: {e}")))?;
            let reply = stack(ctx)
                .responder
                .respond(&turns)
                .map_err(cerebral_failure)?;
            out.write(owned_str(reply));
            Ok(())
        })
    }
}

unsafe extern "C" fn cerebral_generate(
    ctx: *mut c_void,
    text: SbStr,
    out: *mut SbOwnedClip,
    err: *mut SbError,
) -> SbStatus {
    // SAFETY: ABI contract.
    unsafe {
        guard(err, || {
            let text = str_of(text)?;
            let clip = Box::new(
                stack(ctx)
                    .generator
                    .generate(text)
                    .map_err(cerebral_failure)?,
            );
            let view = view_of_clip(&clip);
            out.write(SbOwnedClip {
                clip: view,
                ctx: Box::into_raw(clip) as *mut c_void,
                release: Some(release_clip),
            });
            Ok(())
        })
    }
}

/// The table of every cerebral stack a Rust plugin makes.
pub static CEREBRAL_INSTANCE_VTABLE: SbCerebralInstanceVTable = SbCerebralInstanceVTable {
    struct_size: std::mem::size_of::<SbCerebralInstanceVTable>(),
    destroy: cerebral_destroy,
    translate: cerebral_translate,
    respond: cerebral_respond,
    generate: cerebral_generate,
};

// ---------------------------------------------------------------------------------------------
// The export macros

/// Exports a physics backend from a `cdylib`: `export_backend!(name, version, constructor)`,
/// where `constructor` is a `fn() -> B` for a `B: PhysicsBackend`.
///
/// ```ignore
/// signbot_plugin::export_backend!("rapier", env!("CARGO_PKG_VERSION"), RapierBackend::default);
/// ```
#[macro_export]
macro_rules! export_backend {
    ($name:expr, $version:expr, $constructor:expr $(,)?) => {
        unsafe extern "C" fn __signbot_create_world(
            spec: $crate::abi::SbStr,
            out: *mut $crate::abi::SbWorldHandle,
            err: *mut $crate::abi::SbError,
        ) -> $crate::abi::SbStatus {
            // SAFETY: the host keeps the ABI contract for `spec`, `out` and `err`.
            unsafe { $crate::guest::create_world($constructor, spec, out, err) }
        }
        static __SIGNBOT_BACKEND_VTABLE: $crate::abi::SbBackendVTable =
            $crate::abi::SbBackendVTable {
                struct_size: ::std::mem::size_of::<$crate::abi::SbBackendVTable>(),
                create_world: __signbot_create_world,
            };
        static __SIGNBOT_DESCRIPTOR: $crate::guest::StaticDescriptor =
            $crate::guest::StaticDescriptor::new(
                $crate::abi::SB_KIND_BACKEND,
                $name,
                $version,
                &__SIGNBOT_BACKEND_VTABLE as *const $crate::abi::SbBackendVTable
                    as *const ::std::ffi::c_void,
            );
        /// The signbot plugin entry point.
        #[unsafe(no_mangle)]
        pub extern "C" fn signbot_plugin_entry() -> *const $crate::abi::SbDescriptor {
            &__SIGNBOT_DESCRIPTOR.0
        }
    };
}

/// Exports embodiments from a `cdylib`:
/// `export_embodiments!(plugin_name, version, [(name, manifest_path, manifest_text, urdf_text), ...])`.
#[macro_export]
macro_rules! export_embodiments {
    ($name:expr, $version:expr, [$(($ename:expr, $path:expr, $manifest:expr, $urdf:expr)),* $(,)?] $(,)?) => {
        static __SIGNBOT_SOURCES: $crate::guest::StaticSources =
            $crate::guest::StaticSources(&[$($crate::abi::SbEmbodimentSource {
                name: $crate::abi::SbStr::from_static($ename),
                manifest_path: $crate::abi::SbStr::from_static($path),
                manifest: $crate::abi::SbStr::from_static($manifest),
                urdf: $crate::abi::SbStr::from_static($urdf),
            }),*]);
        unsafe extern "C" fn __signbot_count() -> usize {
            __SIGNBOT_SOURCES.0.len()
        }
        unsafe extern "C" fn __signbot_get(
            index: usize,
            out: *mut $crate::abi::SbEmbodimentSource,
            err: *mut $crate::abi::SbError,
        ) -> $crate::abi::SbStatus {
            // SAFETY: the host keeps the ABI contract for `out` and `err`.
            unsafe { $crate::guest::embodiment_get(&__SIGNBOT_SOURCES, index, out, err) }
        }
        static __SIGNBOT_EMBODIMENT_VTABLE: $crate::abi::SbEmbodimentVTable =
            $crate::abi::SbEmbodimentVTable {
                struct_size: ::std::mem::size_of::<$crate::abi::SbEmbodimentVTable>(),
                count: __signbot_count,
                get: __signbot_get,
            };
        static __SIGNBOT_DESCRIPTOR: $crate::guest::StaticDescriptor =
            $crate::guest::StaticDescriptor::new(
                $crate::abi::SB_KIND_EMBODIMENT,
                $name,
                $version,
                &__SIGNBOT_EMBODIMENT_VTABLE as *const $crate::abi::SbEmbodimentVTable
                    as *const ::std::ffi::c_void,
            );
        /// The signbot plugin entry point.
        #[unsafe(no_mangle)]
        pub extern "C" fn signbot_plugin_entry() -> *const $crate::abi::SbDescriptor {
            &__SIGNBOT_DESCRIPTOR.0
        }
    };
}

/// Exports a cerebral stack from a `cdylib`: `export_cerebral!(name, version, create)`, where
/// `create` is a `fn(&serde_json::Value) -> Result<Cerebral, CerebralError>`.
#[macro_export]
macro_rules! export_cerebral {
    ($name:expr, $version:expr, $create:expr $(,)?) => {
        unsafe extern "C" fn __signbot_cerebral_create(
            config: $crate::abi::SbStr,
            out: *mut $crate::abi::SbCerebralHandle,
            err: *mut $crate::abi::SbError,
        ) -> $crate::abi::SbStatus {
            // SAFETY: the host keeps the ABI contract for `config`, `out` and `err`.
            unsafe { $crate::guest::cerebral_create($create, config, out, err) }
        }
        static __SIGNBOT_CEREBRAL_VTABLE: $crate::abi::SbCerebralVTable =
            $crate::abi::SbCerebralVTable {
                struct_size: ::std::mem::size_of::<$crate::abi::SbCerebralVTable>(),
                create: __signbot_cerebral_create,
            };
        static __SIGNBOT_DESCRIPTOR: $crate::guest::StaticDescriptor =
            $crate::guest::StaticDescriptor::new(
                $crate::abi::SB_KIND_CEREBRAL,
                $name,
                $version,
                &__SIGNBOT_CEREBRAL_VTABLE as *const $crate::abi::SbCerebralVTable
                    as *const ::std::ffi::c_void,
            );
        /// The signbot plugin entry point.
        #[unsafe(no_mangle)]
        pub extern "C" fn signbot_plugin_entry() -> *const $crate::abi::SbDescriptor {
            &__SIGNBOT_DESCRIPTOR.0
        }
    };
}
