//! The C ABI between the host and a plugin: plain `#[repr(C)]` data and `extern "C"` functions.
//!
//! A plugin library exports one symbol, [`ENTRY_SYMBOL`], of type [`SbEntryFn`]. It returns a
//! static [`SbDescriptor`] whose `vtable` points at the kind's table ([`SbBackendVTable`],
//! [`SbEmbodimentVTable`] or [`SbCerebralVTable`]). Every table begins with its `struct_size`;
//! tables only grow at the end, and the host calls a function only when `struct_size` covers it.
//!
//! Functions return an [`SbStatus`] (0 = ok). On failure they fill the host's [`SbError`]: an error
//! kind, a UTF-8 message copied into the host's buffer, and for some kinds a number (the
//! simulated time of a divergence). Memory a plugin hands out (text, clips) is returned to it
//! through the release function beside it; memory the host passes in stays the host's.
//!
//! This file is the source of the C header `include/signbot_plugin.h` (cbindgen).
// These doc comments are also the C header's (cbindgen copies them): units stay written as
// `[m]`, which rustdoc would read as links.
#![allow(rustdoc::broken_intra_doc_links)]

use std::ffi::c_void;

/// `"SIGNBOT1"` as a big-endian integer: the first field of every descriptor.
///
/// Written as a literal so cbindgen can export it; it equals `u64::from_be_bytes(*b"SIGNBOT1")`
/// (checked by `tests/plugin_header.rs`).
pub const SB_MAGIC: u64 = 0x5349474E424F5431;
/// ABI major version: a plugin of another major is refused before any call.
pub const SB_ABI_MAJOR: u32 = 1;
/// ABI minor version: functions added at the end of the tables.
pub const SB_ABI_MINOR: u32 = 0;
/// The exported entry symbol (NUL-terminated for dlsym).
pub const ENTRY_SYMBOL: &[u8] = b"signbot_plugin_entry\0";

/// Plugin kind: physics backend.
pub const SB_KIND_BACKEND: u32 = 1;
/// Plugin kind: embodiments.
pub const SB_KIND_EMBODIMENT: u32 = 2;
/// Plugin kind: cerebral stack.
pub const SB_KIND_CEREBRAL: u32 = 3;

/// Status: success.
pub const SB_OK: SbStatus = 0;
/// Status: failure; the error buffer says why.
pub const SB_ERROR: SbStatus = 1;

/// Error kind: the spec or configuration is unusable.
pub const SB_ERR_INVALID_SPEC: u32 = 1;
/// Error kind: an input of the wrong size or with non-finite values.
pub const SB_ERR_INVALID_INPUT: u32 = 2;
/// Error kind: the simulation diverged (`SbError::value` = simulated time).
pub const SB_ERR_DIVERGED: u32 = 3;
/// Error kind: the plugin cannot do this.
pub const SB_ERR_UNSUPPORTED: u32 = 4;
/// Error kind: any other failure.
pub const SB_ERR_FAILED: u32 = 5;
/// Error kind: the plugin panicked (the panic message is the message).
pub const SB_ERR_PANIC: u32 = 6;

/// 0 = ok, anything else = error.
pub type SbStatus = i32;

/// A borrowed UTF-8 string: pointer and length in bytes (no NUL needed).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SbStr {
    /// First byte (may be null when `len` is 0).
    pub ptr: *const u8,
    /// Length in bytes.
    pub len: usize,
}

impl SbStr {
    /// A string pointing into `s`; usable in statics.
    pub const fn from_static(s: &'static str) -> Self {
        Self {
            ptr: s.as_ptr(),
            len: s.len(),
        }
    }

    /// A string pointing into `s` for the duration of a call.
    pub fn borrow(s: &str) -> Self {
        Self {
            ptr: s.as_ptr(),
            len: s.len(),
        }
    }
}

/// The error a failing call writes: kind, message into the host's buffer, and a number.
#[repr(C)]
#[derive(Debug)]
pub struct SbError {
    /// One of the `SB_ERR_*` kinds.
    pub kind: u32,
    /// Host-owned buffer for the UTF-8 message.
    pub message: *mut u8,
    /// Capacity of `message` in bytes.
    pub capacity: usize,
    /// Bytes written (the plugin truncates at a character boundary).
    pub len: usize,
    /// Kind-specific number (simulated time for `SB_ERR_DIVERGED`).
    pub value: f64,
}

/// What the entry symbol returns: identity, versions and the kind's table.
#[repr(C)]
#[derive(Debug)]
pub struct SbDescriptor {
    /// [`SB_MAGIC`].
    pub magic: u64,
    /// ABI major the plugin was built against.
    pub abi_major: u32,
    /// ABI minor the plugin was built against.
    pub abi_minor: u32,
    /// `sizeof(SbDescriptor)` as the plugin knows it.
    pub struct_size: usize,
    /// One of the `SB_KIND_*` values.
    pub kind: u32,
    /// Plugin name (unique among loaded plugins).
    pub name: SbStr,
    /// Plugin version.
    pub version: SbStr,
    /// Version of the signbot SDK the plugin was built with.
    pub sdk_version: SbStr,
    /// The kind's table.
    pub vtable: *const c_void,
}

/// The entry symbol's type.
pub type SbEntryFn = unsafe extern "C" fn() -> *const SbDescriptor;

// ---------------------------------------------------------------------------------------------
// Physics backends

/// A world made by a backend: its context and its table.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SbWorldHandle {
    /// The plugin's world (opaque to the host).
    pub ctx: *mut c_void,
    /// The world's functions.
    pub vtable: *const SbWorldVTable,
}

/// A backend's table.
#[repr(C)]
#[derive(Debug)]
pub struct SbBackendVTable {
    /// `sizeof(SbBackendVTable)` as the plugin knows it.
    pub struct_size: usize,
    /// Builds a world from a `WorldSpec` as JSON.
    pub create_world: unsafe extern "C" fn(
        spec_json: SbStr,
        out: *mut SbWorldHandle,
        err: *mut SbError,
    ) -> SbStatus,
}

/// Sizes of a world's state.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct SbWorldDims {
    /// Configuration size.
    pub nq: usize,
    /// Velocity size.
    pub nv: usize,
    /// Actuated DoFs.
    pub dof: usize,
    /// Contact links reported.
    pub contacts: usize,
    /// Links.
    pub links: usize,
}

/// Host buffers a world writes its state into (sizes from [`SbWorldDims`]).
#[repr(C)]
#[derive(Debug)]
pub struct SbStateBuffers {
    /// Simulated time [s].
    pub time: f64,
    /// nq values.
    pub q: *mut f64,
    /// nv values.
    pub v: *mut f64,
    /// dof values.
    pub tau: *mut f64,
    /// Base position [m].
    pub base_position: [f64; 3],
    /// Base orientation, quaternion xyzw.
    pub base_orientation_xyzw: [f64; 4],
    /// Base linear velocity, world frame [m/s].
    pub base_linear_velocity: [f64; 3],
    /// Base angular velocity, world frame [rad/s].
    pub base_angular_velocity: [f64; 3],
    /// IMU angular velocity, base frame [rad/s].
    pub imu_angular_velocity: [f64; 3],
    /// IMU specific force, base frame [m/s²].
    pub imu_linear_acceleration: [f64; 3],
    /// Gravity direction in the base frame.
    pub imu_projected_gravity: [f64; 3],
    /// 3 × contacts values: net contact force per contact link, world frame [N].
    pub contact_forces: *mut f64,
}

/// A world pose: position and quaternion xyzw.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct SbPose {
    /// Position [m].
    pub position: [f64; 3],
    /// Orientation, quaternion xyzw.
    pub orientation_xyzw: [f64; 4],
}

/// A world's table. Lengths passed with each array are checked by the plugin.
#[repr(C)]
#[derive(Debug)]
pub struct SbWorldVTable {
    /// `sizeof(SbWorldVTable)` as the plugin knows it.
    pub struct_size: usize,
    /// Frees the world.
    pub destroy: unsafe extern "C" fn(ctx: *mut c_void),
    /// Writes the state sizes.
    pub dims: unsafe extern "C" fn(ctx: *mut c_void, out: *mut SbWorldDims) -> SbStatus,
    /// Resets to q (nq) and v (nv).
    pub reset: unsafe extern "C" fn(
        ctx: *mut c_void,
        q: *const f64,
        nq: usize,
        v: *const f64,
        nv: usize,
        err: *mut SbError,
    ) -> SbStatus,
    /// PD targets (n = dof) and optional feed-forward torques (null or n values).
    pub command_pd: unsafe extern "C" fn(
        ctx: *mut c_void,
        targets: *const f64,
        feedforward: *const f64,
        n: usize,
        err: *mut SbError,
    ) -> SbStatus,
    /// Raw torques (n = dof).
    pub command_torque: unsafe extern "C" fn(
        ctx: *mut c_void,
        tau: *const f64,
        n: usize,
        err: *mut SbError,
    ) -> SbStatus,
    /// One physics step.
    pub step: unsafe extern "C" fn(ctx: *mut c_void, err: *mut SbError) -> SbStatus,
    /// Copies the state into host buffers.
    pub read_state: unsafe extern "C" fn(
        ctx: *mut c_void,
        out: *mut SbStateBuffers,
        err: *mut SbError,
    ) -> SbStatus,
    /// Changes the base velocity by `delta` (world frame).
    pub push: unsafe extern "C" fn(
        ctx: *mut c_void,
        delta: *const [f64; 3],
        err: *mut SbError,
    ) -> SbStatus,
    /// Applies dynamics parameters given as JSON.
    pub set_dynamics:
        unsafe extern "C" fn(ctx: *mut c_void, params_json: SbStr, err: *mut SbError) -> SbStatus,
    /// Writes the world pose of every link (n = links).
    pub link_poses: unsafe extern "C" fn(
        ctx: *mut c_void,
        out: *mut SbPose,
        n: usize,
        err: *mut SbError,
    ) -> SbStatus,
}

// ---------------------------------------------------------------------------------------------
// Embodiments

/// One embodiment a plugin provides: its manifest and URDF as text (copied by the host).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SbEmbodimentSource {
    /// Embodiment name.
    pub name: SbStr,
    /// Where the manifest came from (for messages).
    pub manifest_path: SbStr,
    /// The manifest (TOML).
    pub manifest: SbStr,
    /// The URDF.
    pub urdf: SbStr,
}

/// An embodiment plugin's table.
#[repr(C)]
#[derive(Debug)]
pub struct SbEmbodimentVTable {
    /// `sizeof(SbEmbodimentVTable)` as the plugin knows it.
    pub struct_size: usize,
    /// Number of embodiments.
    pub count: unsafe extern "C" fn() -> usize,
    /// Writes embodiment `index` (< count).
    pub get: unsafe extern "C" fn(
        index: usize,
        out: *mut SbEmbodimentSource,
        err: *mut SbError,
    ) -> SbStatus,
}

// ---------------------------------------------------------------------------------------------
// Cerebral stack

/// An SMPL-X clip as borrowed arrays (see `signbot_core::motion::SmplxClip`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SbClipView {
    /// Frames per second.
    pub fps: f64,
    /// Number of frames.
    pub frames: usize,
    /// frames × 165 axis-angle values.
    pub poses: *const f64,
    /// frames × 3 root translation.
    pub trans: *const f64,
    /// Shape parameters.
    pub betas: *const f64,
    /// Number of shape parameters.
    pub n_betas: usize,
    /// 1 if hand poses are absolute (flat-hand convention), 0 if relative to the mean hand.
    pub flat_hand_mean: u8,
    /// 1 if `text` holds the clip's text label.
    pub has_text: u8,
    /// The text label.
    pub text: SbStr,
}

/// Text handed out by a plugin; the host copies it and calls `release(ctx)`.
#[repr(C)]
#[derive(Debug)]
pub struct SbOwnedStr {
    /// The text.
    pub text: SbStr,
    /// The plugin's allocation.
    pub ctx: *mut c_void,
    /// Frees `ctx`.
    pub release: Option<unsafe extern "C" fn(ctx: *mut c_void)>,
}

/// A clip handed out by a plugin; the host copies it and calls `release(ctx)`.
#[repr(C)]
#[derive(Debug)]
pub struct SbOwnedClip {
    /// The clip.
    pub clip: SbClipView,
    /// The plugin's allocation.
    pub ctx: *mut c_void,
    /// Frees `ctx`.
    pub release: Option<unsafe extern "C" fn(ctx: *mut c_void)>,
}

/// A cerebral stack made by a plugin.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SbCerebralHandle {
    /// The plugin's stack (opaque to the host).
    pub ctx: *mut c_void,
    /// Its functions.
    pub vtable: *const SbCerebralInstanceVTable,
}

/// A cerebral plugin's table.
#[repr(C)]
#[derive(Debug)]
pub struct SbCerebralVTable {
    /// `sizeof(SbCerebralVTable)` as the plugin knows it.
    pub struct_size: usize,
    /// Builds a stack from a JSON configuration.
    pub create: unsafe extern "C" fn(
        config_json: SbStr,
        out: *mut SbCerebralHandle,
        err: *mut SbError,
    ) -> SbStatus,
}

/// A cerebral stack's functions.
#[repr(C)]
#[derive(Debug)]
pub struct SbCerebralInstanceVTable {
    /// `sizeof(SbCerebralInstanceVTable)` as the plugin knows it.
    pub struct_size: usize,
    /// Frees the stack.
    pub destroy: unsafe extern "C" fn(ctx: *mut c_void),
    /// Signs → text.
    pub translate: unsafe extern "C" fn(
        ctx: *mut c_void,
        clip: *const SbClipView,
        out: *mut SbOwnedStr,
        err: *mut SbError,
    ) -> SbStatus,
    /// Conversation (JSON array of `{speaker, text}`) → reply.
    pub respond: unsafe extern "C" fn(
        ctx: *mut c_void,
        conversation_json: SbStr,
        out: *mut SbOwnedStr,
        err: *mut SbError,
    ) -> SbStatus,
    /// Text → signs.
    pub generate: unsafe extern "C" fn(
        ctx: *mut c_void,
        text: SbStr,
        out: *mut SbOwnedClip,
        err: *mut SbError,
    ) -> SbStatus,
}
