//! Rollouts on remote workers (issue 24: `signbot train --ray`): [`RemoteVecEnv`], a
//! [`VecEnv`] whose environments live in other processes or machines, and [`serve_worker`], the
//! loop those workers run. Both ends of the protocol live in this file.
//!
//! # Layout and determinism
//! W workers each hold a [`SimVecEnv`] of E environments; worker w's are environments
//! w·E .. (w+1)·E of the whole ([`SimEnvConfig::first_env`]): the seeds and motions of one local
//! `SimVecEnv` of W·E. The learner — the ordinary [`Trainer`](crate::Trainer) over a
//! `RemoteVecEnv` — still samples every action, and gathers the workers' replies in worker
//! order, so a run is bit-identical to the local run with W·E environments for the same seed
//! and binaries, whichever worker connects first or runs where. Timings are not.
//!
//! # Protocol
//! One TCP connection per worker; the learner listens, the worker connects. Every frame is a
//! little-endian `u32` length, then that many bytes: a kind byte and its payload. Floats are
//! little-endian `f32`, exactly as the environment wrote them.
//!
//! 1. worker → learner, `Hello`: magic `SBRW`, [`PROTOCOL_VERSION`] (`u32`), the session token
//!    (`u64`, given to the worker by whoever started it: a connection without it is not one of
//!    this run's and is dropped), the crate version (a length byte and UTF-8).
//! 2. learner → worker, `Spec`: JSON of what to build — the embodiment (a built-in name, or a
//!    manifest and its URDF as text), the backend, the [`SimEnvConfig`] of this worker's
//!    environments (`num_envs` = E, `first_env` = w·E), the number of motions; then one `Motion`
//!    frame per motion (signbot's binary robot-reference encoding: exact `f64`s).
//! 3. worker → learner, `Ready`: JSON of its sizes and the fingerprint of its embodiment (a
//!    worker whose build has a different robot of that name is refused).
//! 4. learner → worker: `Reset` → `Observations` (E × observation size); `Step` (E × action
//!    size) → `Transition` (observations, E rewards, E flag bytes: bit 0 done, bit 1 time-out);
//!    `Close` ends the session.
//!
//! Any reply may instead be `Error` (a UTF-8 message, at most 64 KiB), after which the worker
//! stops. Every frame's length is checked, before anything is read into memory, against what
//! its place in the protocol allows (a reply must have exactly the size the handshake fixed), so
//! a peer never makes the other allocate what it claims. Connecting, the handshake and every
//! reply have timeouts, so a dead or silent worker is an error naming it
//! ([`PpoError::Worker`]), never a hang; a worker process that dies closes its connection,
//! which the learner sees at once.
//!
//! The connection is neither authenticated nor encrypted: the learner's port must be reachable
//! from the workers' nodes, on a trusted network only.

use std::collections::hash_map::RandomState;
use std::hash::{BuildHasher, Hasher};
use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::path::Path;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use signbot::embodiment::EmbodimentSpec;
use signbot::motion::io::{reference_from_bytes, reference_to_binary};
use signbot::motion::RobotReference;
use signbot::sim::PhysicsBackend;

use crate::sim_env::{SimEnvConfig, SimVecEnv};
use crate::{PpoError, VecEnv};

/// The protocol's version: both ends must speak the same.
pub const PROTOCOL_VERSION: u32 = 1;

const MAGIC: [u8; 4] = *b"SBRW";

const HELLO: u8 = 1;
const SPEC: u8 = 2;
const MOTION: u8 = 3;
const READY: u8 = 4;
const RESET: u8 = 5;
const OBSERVATIONS: u8 = 6;
const STEP: u8 = 7;
const TRANSITION: u8 = 8;
const CLOSE: u8 = 9;
const ERROR: u8 = 10;

/// Longest `Hello` (kind, magic, version, token, a 255-byte version string).
const MAX_HELLO: usize = 1 + 4 + 4 + 8 + 1 + 255;
/// Longest `Error` message and `Ready` reply.
const MAX_MESSAGE: usize = 64 << 10;
/// Longest `Spec`: a manifest and a URDF of at most `MAX_TEXT_BYTES` each, JSON-escaped.
const MAX_SPEC: usize = 4 * signbot::limits::MAX_TEXT_BYTES as usize + (1 << 20);
/// Most motions a spec may announce.
const MAX_MOTIONS: usize = 1 << 16;
/// How long a connected peer may take to send its `Hello`.
const HELLO_TIMEOUT: Duration = Duration::from_secs(10);

/// Where a worker's robot comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EmbodimentSource {
    /// A built-in embodiment of the worker's build, by name (checked against the learner's by
    /// fingerprint).
    Builtin {
        /// The name.
        name: String,
    },
    /// A manifest and its URDF as text. Mesh files the URDF names are looked up on the worker,
    /// relative to `path` (a shared file system, or the same files on every node).
    Manifest {
        /// The manifest's path on the learner.
        path: String,
        /// The manifest's text.
        manifest: String,
        /// The URDF's text.
        urdf: String,
    },
}

/// What the workers build together: [`RemoteVecEnv::accept`] gives worker w its share.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RemoteEnvSpec {
    /// The robot.
    pub embodiment: EmbodimentSource,
    /// The physics backend, as the worker's build names it (`rapier`, `mujoco`, …).
    pub backend: String,
    /// The whole layout: `num_envs` is the total W·E (`first_env` is set per worker).
    pub config: SimEnvConfig,
}

/// What worker w is sent (step 2 of the protocol).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct WorkerSpec {
    worker: usize,
    workers: usize,
    embodiment: EmbodimentSource,
    backend: String,
    config: SimEnvConfig,
    motions: usize,
}

/// What a worker reports once its environments are built (step 3).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct WorkerReady {
    /// Its environments.
    pub num_envs: usize,
    /// Size of one observation.
    pub observation_size: usize,
    /// Size of one action.
    pub action_size: usize,
    /// [`embodiment_fingerprint`] of the robot it built.
    pub fingerprint: u64,
    /// Its physics backend's name.
    pub backend: String,
    /// The worker's crate version.
    pub version: String,
}

/// How the learner waits for its workers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RemoteOptions {
    /// Workers to wait for (W ≥ 1); the environments are split evenly between them.
    pub workers: usize,
    /// The session token the workers must present (see [`session_token`]).
    pub token: u64,
    /// How long all W workers may take to connect.
    pub connect_timeout: Duration,
    /// How long one reply may take: building the environments (`Ready`), a reset, a step.
    pub reply_timeout: Duration,
}

/// A fresh random session token (from the OS's randomness, as std's hash maps seed theirs).
pub fn session_token() -> u64 {
    let mut h = RandomState::new().build_hasher();
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    h.write_u32(std::process::id());
    h.finish()
}

/// FNV-1a: a hash that is the same in every process and build (unlike std's `DefaultHasher`).
#[derive(Debug)]
struct Fnv(u64);

impl Fnv {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
        // A separator: ("ab", "c") and ("a", "bc") differ.
        self.0 = (self.0 ^ 0xff).wrapping_mul(0x0100_0000_01b3);
    }
}

/// A fingerprint of what a robot simulates as: name, URDF, default pose, gains, keypoints,
/// rates, groups. Two builds whose built-in robot of one name differs disagree on it.
pub fn embodiment_fingerprint(spec: &EmbodimentSpec) -> u64 {
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    h.write(spec.name().as_bytes());
    h.write(spec.urdf().as_bytes());
    // Debug of vectors and plain structs is deterministic (no hash maps among these).
    let rest = format!(
        "{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}",
        spec.spawn_height(),
        spec.lower_body(),
        spec.rates(),
        spec.group_of_dof(),
        spec.default_pose(),
        spec.pd_gains(),
        spec.keypoints(),
        spec.contact_links(),
        spec.kinematic_joints(),
    );
    h.write(rest.as_bytes());
    h.0
}

// ---------------------------------------------------------------------------------------------
// Frames.

fn send(stream: &mut TcpStream, kind: u8, payload: &[u8]) -> io::Result<()> {
    let len = u32::try_from(payload.len() + 1)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "frame over 4 GiB"))?;
    let mut buf = Vec::with_capacity(5 + payload.len());
    buf.extend_from_slice(&len.to_le_bytes());
    buf.push(kind);
    buf.extend_from_slice(payload);
    stream.write_all(&buf)
}

/// Why a frame could not be read.
#[derive(Debug)]
enum RecvError {
    Io(io::Error),
    /// The peer announced a frame longer than its place allows.
    TooLong {
        len: usize,
        limit: usize,
    },
    Empty,
}

impl RecvError {
    fn describe(&self, timeout: Option<Duration>) -> String {
        match self {
            Self::Io(e) if matches!(e.kind(), io::ErrorKind::UnexpectedEof) => {
                "closed the connection (the process died or was stopped)".into()
            }
            Self::Io(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                match timeout {
                    Some(t) => format!("no answer within {} s", t.as_secs_f64()),
                    None => "no answer in time".into(),
                }
            }
            Self::Io(e) => format!("connection failed: {e}"),
            Self::TooLong { len, limit } => format!(
                "sent a frame of {len} bytes where at most {limit} are allowed (not this protocol, or a broken peer)"
            ),
            Self::Empty => "sent an empty frame".into(),
        }
    }
}

/// Reads one frame of at most `limit` bytes (kind included): (kind, payload).
fn recv(stream: &mut TcpStream, limit: usize) -> Result<(u8, Vec<u8>), RecvError> {
    let mut head = [0u8; 4];
    stream.read_exact(&mut head).map_err(RecvError::Io)?;
    let len = u32::from_le_bytes(head) as usize;
    if len == 0 {
        return Err(RecvError::Empty);
    }
    if len > limit {
        return Err(RecvError::TooLong { len, limit });
    }
    let mut body = vec![0u8; len];
    stream.read_exact(&mut body).map_err(RecvError::Io)?;
    let payload = body.split_off(1);
    Ok((body[0], payload))
}

fn f32s_to_bytes(values: &[f32], out: &mut Vec<u8>) {
    out.reserve(values.len() * 4);
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// `out.len() × 4` bytes into `out` (the caller checked the length).
fn bytes_to_f32s(bytes: &[u8], out: &mut [f32]) {
    for (v, b) in out.iter_mut().zip(bytes.chunks_exact(4)) {
        *v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    }
}

fn message_of(payload: &[u8]) -> String {
    String::from_utf8_lossy(payload).into_owned()
}

/// Bytes of E values of `width` f32s, checked to fit a frame.
fn frame_bytes(envs: usize, width: usize, extra_per_env: usize) -> Option<usize> {
    let n = envs.checked_mul(width)?.checked_mul(4)?;
    let n = n
        .checked_add(envs.checked_mul(extra_per_env)?)?
        .checked_add(1)?;
    (n <= u32::MAX as usize).then_some(n)
}

// ---------------------------------------------------------------------------------------------
// The learner's side.

#[derive(Debug)]
struct Connection {
    stream: TcpStream,
    peer: String,
}

/// Environments on remote workers, as one [`VecEnv`] (see the [module docs](self)).
#[derive(Debug)]
pub struct RemoteVecEnv {
    workers: Vec<Connection>,
    envs_per_worker: usize,
    observation_size: usize,
    action_size: usize,
    reply_timeout: Duration,
    ready: Vec<WorkerReady>,
    buf: Vec<u8>,
}

impl RemoteVecEnv {
    /// Accepts `options.workers` workers on `listener` (its address is what they connect to),
    /// sends worker w (in the order they connect) environments w·E .. (w+1)·E of `spec` with
    /// every motion, and waits until all are ready. `embodiment` is the learner's robot (the
    /// workers' must have its fingerprint). `watch` is called about every 50 ms while waiting
    /// for connections: an error from it (e.g. the process that starts the workers exited)
    /// ends the wait.
    pub fn accept(
        listener: &TcpListener,
        spec: &RemoteEnvSpec,
        embodiment: &EmbodimentSpec,
        motions: &[RobotReference],
        options: &RemoteOptions,
        watch: &mut dyn FnMut() -> Result<(), PpoError>,
    ) -> Result<Self, PpoError> {
        let w_count = options.workers;
        let total = spec.config.num_envs;
        if w_count == 0 || total == 0 || !total.is_multiple_of(w_count) {
            return Err(PpoError::config(
                "num_envs",
                total,
                &format!("must be a positive multiple of the {w_count} workers"),
            ));
        }
        if motions.is_empty() || motions.len() > MAX_MOTIONS {
            return Err(PpoError::config(
                "motions",
                motions.len(),
                &format!("must be 1 to {MAX_MOTIONS}"),
            ));
        }
        let per = total / w_count;
        let encoded: Vec<Vec<u8>> = motions
            .iter()
            .enumerate()
            .map(|(i, m)| {
                reference_to_binary(m).map_err(|e| PpoError::Remote {
                    detail: format!("motion {i} cannot be sent: {e}"),
                })
            })
            .collect::<Result<_, _>>()?;
        let local = listener
            .local_addr()
            .map_or_else(|_| "?".into(), |a| a.to_string());
        listener
            .set_nonblocking(true)
            .map_err(|e| PpoError::Remote {
                detail: format!("listening on {local}: {e}"),
            })?;
        let deadline = Instant::now() + options.connect_timeout;
        let mut workers: Vec<Connection> = Vec::with_capacity(w_count);
        let mut refused: Vec<String> = Vec::new();
        while workers.len() < w_count {
            match listener.accept() {
                Ok((stream, peer)) => {
                    let w = workers.len();
                    match hello(stream, peer, options.token)? {
                        Ok(mut conn) => {
                            let mut config = spec.config.clone();
                            config.num_envs = per;
                            config.first_env = w * per;
                            let ws = WorkerSpec {
                                worker: w,
                                workers: w_count,
                                embodiment: spec.embodiment.clone(),
                                backend: spec.backend.clone(),
                                config,
                                motions: encoded.len(),
                            };
                            send_spec(&mut conn, w, &ws, &encoded)?;
                            workers.push(conn);
                        }
                        Err(why) => refused.push(why),
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    watch()?;
                    if Instant::now() >= deadline {
                        let note = if refused.is_empty() {
                            String::new()
                        } else {
                            format!(
                                "; {} connection(s) refused: {}",
                                refused.len(),
                                refused.join("; ")
                            )
                        };
                        return Err(PpoError::Remote {
                            detail: format!(
                                "{} of {w_count} rollout workers connected to {local} within {} s{note}",
                                workers.len(),
                                options.connect_timeout.as_secs_f64()
                            ),
                        });
                    }
                    std::thread::sleep(Duration::from_millis(50));
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => {
                    return Err(PpoError::Remote {
                        detail: format!("accepting on {local}: {e}"),
                    })
                }
            }
        }
        let _ = listener.set_nonblocking(false);
        let mut ready: Vec<WorkerReady> = Vec::with_capacity(w_count);
        for (w, conn) in workers.iter_mut().enumerate() {
            let r = read_ready(
                w,
                conn,
                options.reply_timeout,
                per,
                embodiment,
                ready.first(),
            )?;
            ready.push(r);
        }
        Ok(Self {
            observation_size: ready[0].observation_size,
            action_size: ready[0].action_size,
            workers,
            envs_per_worker: per,
            reply_timeout: options.reply_timeout,
            ready,
            buf: Vec::new(),
        })
    }

    /// The workers, in worker order: their addresses and what they reported.
    pub fn workers(&self) -> impl Iterator<Item = (&str, &WorkerReady)> {
        self.workers
            .iter()
            .map(|c| c.peer.as_str())
            .zip(&self.ready)
    }

    /// Environments per worker (E).
    pub fn envs_per_worker(&self) -> usize {
        self.envs_per_worker
    }

    /// Ends the session: every worker is sent `close` (their loops return) and disconnected.
    /// Dropping the environment does the same, ignoring errors.
    pub fn close(mut self) -> Result<(), PpoError> {
        let mut first = None;
        for (w, conn) in self.workers.iter_mut().enumerate() {
            if let Err(e) = send(&mut conn.stream, CLOSE, &[]) {
                first.get_or_insert(worker_error(w, &conn.peer, format!("sending close: {e}")));
            }
            let _ = conn.stream.shutdown(Shutdown::Both);
        }
        self.workers.clear();
        first.map_or(Ok(()), Err)
    }

    fn fail(&self, w: usize, detail: impl Into<String>) -> PpoError {
        worker_error(w, &self.workers[w].peer, detail)
    }

    fn check_len(&self, what: &str, got: usize, per_env: usize) -> Result<(), PpoError> {
        let expected = self.num_envs() * per_env;
        if got == expected {
            Ok(())
        } else {
            Err(PpoError::Size {
                what: format!("remote {what}"),
                expected,
                got,
            })
        }
    }
}

/// Step 2 of the protocol: worker `w`'s spec and the motions.
fn send_spec(
    conn: &mut Connection,
    w: usize,
    spec: &WorkerSpec,
    encoded: &[Vec<u8>],
) -> Result<(), PpoError> {
    let json = serde_json::to_vec(spec).map_err(|e| PpoError::Remote {
        detail: format!("the worker spec does not serialize: {e}"),
    })?;
    send(&mut conn.stream, SPEC, &json)
        .and_then(|()| {
            encoded
                .iter()
                .try_for_each(|m| send(&mut conn.stream, MOTION, m))
        })
        .map_err(|e| worker_error(w, &conn.peer, format!("sending the spec: {e}")))
}

/// Step 3: worker `w`'s `ready`, checked against the learner's robot, the split and worker 0.
fn read_ready(
    w: usize,
    conn: &mut Connection,
    timeout: Duration,
    per: usize,
    embodiment: &EmbodimentSpec,
    first: Option<&WorkerReady>,
) -> Result<WorkerReady, PpoError> {
    let fail = |d: String| worker_error(w, &conn.peer, d);
    set_timeouts(&conn.stream, timeout).map_err(|e| fail(e.to_string()))?;
    let payload = expect(&mut conn.stream, READY, None, timeout)
        .map_err(|d| fail(format!("building its environments: {d}")))?;
    let r: WorkerReady = serde_json::from_slice(&payload)
        .map_err(|e| fail(format!("sent a malformed `ready`: {e}")))?;
    let expected = embodiment_fingerprint(embodiment);
    if r.fingerprint != expected {
        return Err(fail(format!(
            "its robot '{}' differs from the learner's (fingerprint {:016x}, expected {expected:016x}): install the same signbot version on every node",
            embodiment.name(),
            r.fingerprint
        )));
    }
    if r.num_envs != per {
        return Err(fail(format!(
            "built {} environments, asked for {per}",
            r.num_envs
        )));
    }
    if let Some(first) = first {
        if (r.observation_size, r.action_size) != (first.observation_size, first.action_size) {
            return Err(fail(format!(
                "observations of {} and actions of {}, worker 0's are {} and {}",
                r.observation_size, r.action_size, first.observation_size, first.action_size
            )));
        }
    }
    if r.observation_size == 0
        || r.action_size == 0
        || frame_bytes(per, r.observation_size, 5).is_none()
        || frame_bytes(per, r.action_size, 0).is_none()
    {
        return Err(fail(format!(
            "observations of {} and actions of {} for {per} environments do not fit the protocol's frames",
            r.observation_size, r.action_size
        )));
    }
    Ok(r)
}

fn worker_error(worker: usize, peer: &str, detail: impl Into<String>) -> PpoError {
    PpoError::Worker {
        worker,
        peer: peer.to_owned(),
        detail: detail.into(),
    }
}

fn set_timeouts(stream: &TcpStream, t: Duration) -> io::Result<()> {
    // A zero duration means "no timeout" to std: never ask for one.
    let t = Some(t.max(Duration::from_millis(1)));
    stream.set_read_timeout(t)?;
    stream.set_write_timeout(t)
}

/// Reads the `Hello` of a fresh connection. Outer error: fatal (a worker of this session that
/// cannot work with this learner); inner error: not one of this session's workers (dropped).
fn hello(
    mut stream: TcpStream,
    peer: SocketAddr,
    token: u64,
) -> Result<Result<Connection, String>, PpoError> {
    let peer = peer.to_string();
    let setup = stream
        .set_nonblocking(false)
        .and_then(|()| stream.set_nodelay(true))
        .and_then(|()| set_timeouts(&stream, HELLO_TIMEOUT));
    if let Err(e) = setup {
        return Ok(Err(format!("{peer}: {e}")));
    }
    let (kind, p) = match recv(&mut stream, MAX_HELLO) {
        Ok(f) => f,
        Err(e) => return Ok(Err(format!("{peer}: {}", e.describe(Some(HELLO_TIMEOUT))))),
    };
    if kind != HELLO || p.len() < 17 || p[..4] != MAGIC {
        return Ok(Err(format!("{peer}: not a signbot rollout worker")));
    }
    let version = u32::from_le_bytes([p[4], p[5], p[6], p[7]]);
    let mut t = [0u8; 8];
    t.copy_from_slice(&p[8..16]);
    if u64::from_le_bytes(t) != token {
        return Ok(Err(format!(
            "{peer}: a worker of another session (wrong token)"
        )));
    }
    let n = p[16] as usize;
    let crate_version = p.get(17..17 + n).map(message_of).unwrap_or_default();
    if version != PROTOCOL_VERSION {
        let msg = format!(
            "protocol version {version} (signbot {crate_version}), the learner speaks {PROTOCOL_VERSION} (signbot {})",
            env!("CARGO_PKG_VERSION")
        );
        let _ = send(&mut stream, ERROR, msg.as_bytes());
        return Err(PpoError::Remote {
            detail: format!("the rollout worker at {peer} speaks {msg}: install the same signbot version on every node"),
        });
    }
    Ok(Ok(Connection { stream, peer }))
}

/// Reads the reply of kind `kind`, of exactly `exact` bytes (kind included) if given (else at
/// most `MAX_MESSAGE`); an `Error` reply becomes its message.
fn expect(
    stream: &mut TcpStream,
    kind: u8,
    exact: Option<usize>,
    timeout: Duration,
) -> Result<Vec<u8>, String> {
    let limit = exact.unwrap_or(MAX_MESSAGE).max(MAX_MESSAGE + 1);
    let (got, payload) = recv(stream, limit).map_err(|e| e.describe(Some(timeout)))?;
    if got == ERROR {
        return Err(format!("failed: {}", message_of(&payload)));
    }
    let len = payload.len() + 1;
    let size_ok = exact.map_or(len <= MAX_MESSAGE, |n| n == len);
    if got != kind || !size_ok {
        return Err(format!(
            "sent a frame of kind {got} and {len} bytes, expected kind {kind}{}",
            exact.map_or(String::new(), |n| format!(" of {n} bytes"))
        ));
    }
    Ok(payload)
}

impl VecEnv for RemoteVecEnv {
    fn num_envs(&self) -> usize {
        self.workers.len() * self.envs_per_worker
    }

    fn observation_size(&self) -> usize {
        self.observation_size
    }

    fn action_size(&self) -> usize {
        self.action_size
    }

    fn reset(&mut self, obs: &mut [f32]) -> Result<(), PpoError> {
        self.check_len("observations", obs.len(), self.observation_size)?;
        let chunk = self.envs_per_worker * self.observation_size;
        for w in 0..self.workers.len() {
            send(&mut self.workers[w].stream, RESET, &[])
                .map_err(|e| self.fail(w, format!("sending reset: {e}")))?;
        }
        let exact = 1 + chunk * 4;
        for (w, out) in obs.chunks_mut(chunk).enumerate() {
            let p = expect(
                &mut self.workers[w].stream,
                OBSERVATIONS,
                Some(exact),
                self.reply_timeout,
            )
            .map_err(|d| self.fail(w, format!("reset: {d}")))?;
            bytes_to_f32s(&p, out);
        }
        Ok(())
    }

    fn step(
        &mut self,
        actions: &[f32],
        obs: &mut [f32],
        rewards: &mut [f32],
        dones: &mut [bool],
        timeouts: &mut [bool],
    ) -> Result<(), PpoError> {
        let (e, n, m) = (
            self.envs_per_worker,
            self.observation_size,
            self.action_size,
        );
        self.check_len("actions", actions.len(), m)?;
        self.check_len("observations", obs.len(), n)?;
        for (what, len) in [
            ("rewards", rewards.len()),
            ("dones", dones.len()),
            ("timeouts", timeouts.len()),
        ] {
            self.check_len(what, len, 1)?;
        }
        // Every worker gets its actions first, so that they all step at once.
        for (w, a) in actions.chunks(e * m).enumerate() {
            self.buf.clear();
            f32s_to_bytes(a, &mut self.buf);
            send(&mut self.workers[w].stream, STEP, &self.buf)
                .map_err(|x| self.fail(w, format!("sending actions: {x}")))?;
        }
        let exact = 1 + e * n * 4 + e * 4 + e;
        for w in 0..self.workers.len() {
            let p = expect(
                &mut self.workers[w].stream,
                TRANSITION,
                Some(exact),
                self.reply_timeout,
            )
            .map_err(|d| self.fail(w, format!("step: {d}")))?;
            let (o, rest) = p.split_at(e * n * 4);
            let (r, flags) = rest.split_at(e * 4);
            bytes_to_f32s(o, &mut obs[w * e * n..(w + 1) * e * n]);
            bytes_to_f32s(r, &mut rewards[w * e..(w + 1) * e]);
            for (i, &f) in flags.iter().enumerate() {
                if f & !3 != 0 {
                    return Err(self.fail(
                        w,
                        format!("sent flags {f:#x} for environment {}", w * e + i),
                    ));
                }
                dones[w * e + i] = f & 1 != 0;
                timeouts[w * e + i] = f & 2 != 0;
            }
        }
        Ok(())
    }
}

impl Drop for RemoteVecEnv {
    fn drop(&mut self) {
        for conn in &mut self.workers {
            let _ = send(&mut conn.stream, CLOSE, &[]);
            let _ = conn.stream.shutdown(Shutdown::Both);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The worker's side.

/// What a worker's build provides by name: its built-in embodiments and its backends.
pub trait WorkerResolver: Sync {
    /// A built-in embodiment.
    fn embodiment(&self, name: &str) -> Result<EmbodimentSpec, String>;
    /// A physics backend.
    fn backend(&self, name: &str) -> Result<Box<dyn PhysicsBackend>, String>;
}

/// How a worker connects and waits.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WorkerOptions {
    /// How long connecting to the learner and its handshake may take.
    pub connect_timeout: Duration,
    /// How long the worker waits for the learner's next request (the learner's PPO update runs
    /// between rollouts); a learner process that dies closes the connection at once.
    pub idle_timeout: Duration,
    /// Threads stepping the environments (`None`: rayon's global pool, one per core).
    pub threads: Option<usize>,
}

impl Default for WorkerOptions {
    fn default() -> Self {
        Self {
            connect_timeout: Duration::from_secs(60),
            idle_timeout: Duration::from_secs(3600),
            threads: None,
        }
    }
}

/// What a worker did, when its session ended with `close`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct WorkerSummary {
    /// Its index.
    pub worker: usize,
    /// Its first environment's index in the whole layout.
    pub first_env: usize,
    /// Its environments.
    pub num_envs: usize,
    /// Resets served.
    pub resets: u64,
    /// Steps served (of all its environments at once).
    pub steps: u64,
}

fn remote(detail: impl Into<String>) -> PpoError {
    PpoError::Remote {
        detail: detail.into(),
    }
}

/// Runs one rollout worker: connects to the learner at `address` (`host:port`), presents
/// `token`, builds the environments the learner sends with `resolver`, serves resets and steps
/// until the learner sends `close` (→ `Ok`) or something fails (→ `Err`, after telling the
/// learner when the connection still works).
pub fn serve_worker(
    address: &str,
    token: u64,
    resolver: &dyn WorkerResolver,
    options: &WorkerOptions,
) -> Result<WorkerSummary, PpoError> {
    match options.threads {
        // The environments' parallel steps run in this pool (rayon runs a `par_iter` in the
        // pool it is called from): a Ray actor of one CPU steps on one thread.
        Some(threads) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| remote(format!("thread pool of {threads}: {e}")))?
            .install(|| serve(address, token, resolver, options)),
        None => serve(address, token, resolver, options),
    }
}

fn serve(
    address: &str,
    token: u64,
    resolver: &dyn WorkerResolver,
    options: &WorkerOptions,
) -> Result<WorkerSummary, PpoError> {
    let mut stream = connect(address, token, options)?;
    let io = |e: io::Error| remote(format!("learner at {address}: {e}"));
    let recv_err = |e: RecvError, t: Duration| {
        remote(format!("learner at {address}: {}", e.describe(Some(t))))
    };
    let (kind, payload) =
        recv(&mut stream, MAX_SPEC).map_err(|e| recv_err(e, options.connect_timeout))?;
    match kind {
        SPEC => {}
        ERROR => {
            return Err(remote(format!(
                "the learner at {address} refused this worker: {}",
                message_of(&payload)
            )))
        }
        k => {
            return Err(remote(format!(
                "the learner at {address} sent kind {k}, expected a spec"
            )))
        }
    }
    let spec: WorkerSpec = match serde_json::from_slice(&payload) {
        Ok(s) => s,
        Err(e) => return Err(tell(&mut stream, format!("malformed spec: {e}"))),
    };
    if spec.motions == 0 || spec.motions > MAX_MOTIONS {
        return Err(tell(
            &mut stream,
            format!("{} motions; expected 1 to {MAX_MOTIONS}", spec.motions),
        ));
    }
    let motion_limit = usize::try_from(signbot::limits::max_input_bytes())
        .unwrap_or(usize::MAX)
        .min(u32::MAX as usize);
    let mut motions = Vec::with_capacity(spec.motions);
    for i in 0..spec.motions {
        let (kind, payload) =
            recv(&mut stream, motion_limit).map_err(|e| recv_err(e, options.connect_timeout))?;
        if kind != MOTION {
            return Err(tell(
                &mut stream,
                format!("frame of kind {kind} where motion {i} was expected"),
            ));
        }
        match reference_from_bytes(&payload, Path::new(&format!("<motion {i}>"))) {
            Ok(m) => motions.push(m),
            Err(e) => return Err(tell(&mut stream, format!("motion {i}: {e}"))),
        }
    }
    let built = (|| -> Result<(SimVecEnv, u64, String), PpoError> {
        let embodiment = match &spec.embodiment {
            EmbodimentSource::Builtin { name } => resolver.embodiment(name).map_err(remote)?,
            EmbodimentSource::Manifest {
                path,
                manifest,
                urdf,
            } => EmbodimentSpec::from_sources(manifest, path, urdf)
                .map_err(|e| remote(format!("embodiment: {e}")))?,
        };
        let backend = resolver.backend(&spec.backend).map_err(remote)?;
        let env = SimVecEnv::new(&embodiment, backend.as_ref(), &motions, spec.config.clone())?;
        Ok((
            env,
            embodiment_fingerprint(&embodiment),
            backend.name().to_owned(),
        ))
    })();
    let (mut env, fingerprint, backend_name) = match built {
        Ok(b) => b,
        Err(e) => return Err(tell(&mut stream, e.to_string())),
    };
    let (e, n, m) = (env.num_envs(), env.observation_size(), env.action_size());
    let (Some(step_len), Some(_)) = (frame_bytes(e, m, 0), frame_bytes(e, n, 5)) else {
        return Err(tell(
            &mut stream,
            format!("{e} environments of {n} observations and {m} actions do not fit a frame"),
        ));
    };
    let ready = WorkerReady {
        num_envs: e,
        observation_size: n,
        action_size: m,
        fingerprint,
        backend: backend_name,
        version: env!("CARGO_PKG_VERSION").into(),
    };
    let json = serde_json::to_vec(&ready).map_err(|x| remote(x.to_string()))?;
    send(&mut stream, READY, &json).map_err(io)?;
    set_timeouts(&stream, options.idle_timeout).map_err(io)?;
    let summary = WorkerSummary {
        worker: spec.worker,
        first_env: spec.config.first_env,
        num_envs: e,
        resets: 0,
        steps: 0,
    };
    requests(
        &mut stream,
        address,
        &mut env,
        step_len,
        summary,
        options.idle_timeout,
    )
}

/// Step 4: serves resets and steps until `close`.
fn requests(
    stream: &mut TcpStream,
    address: &str,
    env: &mut SimVecEnv,
    step_len: usize,
    mut summary: WorkerSummary,
    idle_timeout: Duration,
) -> Result<WorkerSummary, PpoError> {
    let io = |e: io::Error| remote(format!("learner at {address}: {e}"));
    let (e, n, m) = (env.num_envs(), env.observation_size(), env.action_size());
    let mut obs = vec![0f32; e * n];
    let mut actions = vec![0f32; e * m];
    let mut rewards = vec![0f32; e];
    let mut dones = vec![false; e];
    let mut timeouts = vec![false; e];
    let mut out = Vec::with_capacity(e * n * 4 + e * 5);
    loop {
        let (kind, payload) = match recv(stream, step_len.max(1)) {
            Ok(f) => f,
            Err(RecvError::Io(x)) if x.kind() == io::ErrorKind::UnexpectedEof => {
                return Err(remote(format!(
                    "the learner at {address} closed the connection without `close` (it stopped or failed)"
                )))
            }
            Err(x) => return Err(tell(stream, format!("learner: {}", x.describe(Some(idle_timeout))))),
        };
        out.clear();
        match (kind, payload.len() + 1) {
            (CLOSE, 1) => return Ok(summary),
            (RESET, 1) => {
                if let Err(x) = env.reset(&mut obs) {
                    return Err(tell(stream, x.to_string()));
                }
                summary.resets += 1;
                f32s_to_bytes(&obs, &mut out);
                send(stream, OBSERVATIONS, &out).map_err(io)?;
            }
            (STEP, len) if len == step_len => {
                bytes_to_f32s(&payload, &mut actions);
                let stepped = env.step(&actions, &mut obs, &mut rewards, &mut dones, &mut timeouts);
                if let Err(x) = stepped {
                    return Err(tell(stream, x.to_string()));
                }
                summary.steps += 1;
                f32s_to_bytes(&obs, &mut out);
                f32s_to_bytes(&rewards, &mut out);
                out.extend(
                    dones
                        .iter()
                        .zip(&timeouts)
                        .map(|(&d, &t)| u8::from(d) | (u8::from(t) << 1)),
                );
                send(stream, TRANSITION, &out).map_err(io)?;
            }
            (k, len) => {
                return Err(tell(
                    stream,
                    format!("unexpected request: kind {k} of {len} bytes"),
                ))
            }
        }
    }
}

/// Connects to the learner and says hello (step 1).
fn connect(address: &str, token: u64, options: &WorkerOptions) -> Result<TcpStream, PpoError> {
    let addrs: Vec<SocketAddr> = address
        .to_socket_addrs()
        .map_err(|e| remote(format!("learner address '{address}': {e}")))?
        .collect();
    let mut last = None;
    let mut stream = None;
    for a in &addrs {
        match TcpStream::connect_timeout(a, options.connect_timeout.max(Duration::from_millis(1))) {
            Ok(s) => {
                stream = Some(s);
                break;
            }
            Err(e) => last = Some(e),
        }
    }
    let mut stream = stream.ok_or_else(|| {
        remote(format!(
            "cannot connect to the learner at {address}: {}",
            last.map_or("no address".into(), |e| e.to_string())
        ))
    })?;
    let io = |e: io::Error| remote(format!("learner at {address}: {e}"));
    stream.set_nodelay(true).map_err(io)?;
    set_timeouts(&stream, options.connect_timeout).map_err(io)?;
    let mut hello = Vec::with_capacity(MAX_HELLO);
    hello.extend_from_slice(&MAGIC);
    hello.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    hello.extend_from_slice(&token.to_le_bytes());
    let version = env!("CARGO_PKG_VERSION").as_bytes();
    let version = &version[..version.len().min(255)];
    hello.push(version.len() as u8);
    hello.extend_from_slice(version);
    send(&mut stream, HELLO, &hello).map_err(io)?;
    Ok(stream)
}

/// Tells the learner why this worker stops (best effort) and returns the error.
fn tell(stream: &mut TcpStream, detail: String) -> PpoError {
    let bytes = detail.as_bytes();
    let _ = send(stream, ERROR, &bytes[..bytes.len().min(MAX_MESSAGE - 1)]);
    let _ = stream.shutdown(Shutdown::Write);
    remote(detail)
}

#[cfg(test)]
mod tests {
    use std::net::TcpListener;
    use std::sync::Arc;
    use std::thread::JoinHandle;

    use signbot::sim::reference::ReferenceBackend;

    use super::*;
    use crate::sim_env::random_upper_body_motions;

    const H1: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../embodiments/h1/h1.toml");

    fn h1() -> EmbodimentSpec {
        EmbodimentSpec::from_manifest_file(H1).unwrap()
    }

    /// Core's reference backend (no engine needed) without the ground and contacts it cannot
    /// simulate; its worlds report zero forces on the feet.
    #[derive(Debug)]
    struct Floating;

    #[derive(Debug)]
    struct FloatingWorld {
        inner: Box<dyn World>,
        state: signbot::sim::RobotState,
        feet: usize,
    }

    use signbot::sim::{Command, DynamicsParams, Pose, SimError, World, WorldDims, WorldSpec};

    impl FloatingWorld {
        fn sync(&mut self) {
            self.state.clone_from(self.inner.state());
            self.state.contact_forces.resize(self.feet, [0.0; 3]);
        }
    }

    impl World for FloatingWorld {
        fn dims(&self) -> WorldDims {
            WorldDims {
                contacts: self.feet,
                ..self.inner.dims()
            }
        }
        fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
            self.inner.reset(q, v)?;
            self.sync();
            Ok(())
        }
        fn command(&mut self, command: Command<'_>) -> Result<(), SimError> {
            self.inner.command(command)
        }
        fn step(&mut self) -> Result<(), SimError> {
            self.inner.step()?;
            self.sync();
            Ok(())
        }
        fn state(&self) -> &signbot::sim::RobotState {
            &self.state
        }
        fn push(&mut self, delta: [f64; 3]) -> Result<(), SimError> {
            self.inner.push(delta)?;
            self.sync();
            Ok(())
        }
        fn set_dynamics(&mut self, params: &DynamicsParams) -> Result<(), SimError> {
            self.inner.set_dynamics(params)
        }
        fn link_poses(&self, out: &mut [Pose]) -> Result<(), SimError> {
            self.inner.link_poses(out)
        }
    }

    impl PhysicsBackend for Floating {
        fn name(&self) -> &str {
            "reference"
        }
        fn create_world(&self, spec: &WorldSpec) -> Result<Box<dyn World>, SimError> {
            let feet = spec.contact_links.len();
            let mut spec = spec.clone().without_ground();
            spec.contact_links.clear();
            let inner = ReferenceBackend.create_world(&spec)?;
            let mut world = FloatingWorld {
                state: inner.state().clone(),
                inner,
                feet,
            };
            world.sync();
            Ok(Box::new(world))
        }
    }

    struct Resolver;

    impl WorkerResolver for Resolver {
        fn embodiment(&self, name: &str) -> Result<EmbodimentSpec, String> {
            match name {
                "h1" => EmbodimentSpec::from_manifest_file(H1).map_err(|e| e.to_string()),
                other => Err(format!("no embodiment '{other}'")),
            }
        }
        fn backend(&self, name: &str) -> Result<Box<dyn PhysicsBackend>, String> {
            match name {
                "reference" => Ok(Box::new(Floating)),
                other => Err(format!("no backend '{other}'")),
            }
        }
    }

    /// H1 on the reference backend, 3 short motions, `envs` envs.
    fn setup(envs: usize) -> (EmbodimentSpec, Vec<RobotReference>, RemoteEnvSpec) {
        let spec = h1();
        let motions = random_upper_body_motions(&spec, 3, 2.0, 7).unwrap();
        let mut config = SimEnvConfig::signbot(&spec, envs, 11).unwrap();
        // The reference backend cannot change link masses.
        config.episode.randomization = None;
        let remote = RemoteEnvSpec {
            embodiment: EmbodimentSource::Builtin { name: "h1".into() },
            backend: "reference".into(),
            config,
        };
        (spec, motions, remote)
    }

    fn options(workers: usize, token: u64) -> RemoteOptions {
        RemoteOptions {
            workers,
            token,
            connect_timeout: Duration::from_secs(60),
            reply_timeout: Duration::from_secs(60),
        }
    }

    fn listener() -> (TcpListener, String) {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = l.local_addr().unwrap().to_string();
        (l, addr)
    }

    fn workers(
        addr: &str,
        token: u64,
        count: usize,
    ) -> Vec<JoinHandle<Result<WorkerSummary, PpoError>>> {
        (0..count)
            .map(|_| {
                let addr = addr.to_owned();
                std::thread::spawn(move || {
                    let options = WorkerOptions {
                        threads: Some(1),
                        ..WorkerOptions::default()
                    };
                    serve_worker(&addr, token, &Resolver, &options)
                })
            })
            .collect()
    }

    fn remote_env(
        spec: &EmbodimentSpec,
        motions: &[RobotReference],
        remote: &RemoteEnvSpec,
        count: usize,
    ) -> (
        RemoteVecEnv,
        Vec<JoinHandle<Result<WorkerSummary, PpoError>>>,
    ) {
        let (l, addr) = listener();
        let token = session_token();
        let handles = workers(&addr, token, count);
        let env = RemoteVecEnv::accept(
            &l,
            remote,
            spec,
            motions,
            &options(count, token),
            &mut || Ok(()),
        )
        .unwrap();
        (env, handles)
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn motions_cross_the_wire_bit_for_bit() {
        let (spec, motions, _) = setup(1);
        for m in &motions {
            let back =
                reference_from_bytes(&reference_to_binary(m).unwrap(), Path::new("m")).unwrap();
            assert_eq!(&back, m);
        }
        let c = SimEnvConfig::signbot(&spec, 4, 3).unwrap();
        let back: SimEnvConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn two_workers_step_as_one_local_env() {
        let (spec, motions, remote) = setup(4);
        let mut local = SimVecEnv::new(&spec, &Floating, &motions, remote.config.clone()).unwrap();
        let (mut env, handles) = remote_env(&spec, &motions, &remote, 2);
        assert_eq!(
            (env.num_envs(), env.observation_size(), env.action_size()),
            (4, local.observation_size(), local.action_size())
        );
        let (n, m) = (env.observation_size(), env.action_size());
        let (mut a, mut b) = (vec![0f32; 4 * n], vec![0f32; 4 * n]);
        local.reset(&mut a).unwrap();
        env.reset(&mut b).unwrap();
        assert_eq!(bits(&a), bits(&b));
        let mut rng = rand::rngs::SmallRng::seed_from_u64(5);
        let mut ended = 0;
        for _ in 0..30 {
            use rand::Rng;
            let actions: Vec<f32> = (0..4 * m).map(|_| rng.random_range(-2.0..2.0)).collect();
            let (mut ra, mut rb) = (vec![0f32; 4], vec![0f32; 4]);
            let (mut da, mut db) = (vec![false; 4], vec![false; 4]);
            let (mut ta, mut tb) = (vec![false; 4], vec![false; 4]);
            local
                .step(&actions, &mut a, &mut ra, &mut da, &mut ta)
                .unwrap();
            env.step(&actions, &mut b, &mut rb, &mut db, &mut tb)
                .unwrap();
            assert_eq!(
                (bits(&a), bits(&ra), &da, &ta),
                (bits(&b), bits(&rb), &db, &tb)
            );
            ended += da.iter().filter(|&&d| d).count();
        }
        // Resets happened on the way (the reference backend's robot falls): they match too.
        assert!(ended > 0, "no episode ended in 30 steps");
        env.close().unwrap();
        let mut seen: Vec<usize> = handles
            .into_iter()
            .map(|h| {
                let s = h.join().unwrap().unwrap();
                assert_eq!(
                    (s.first_env, s.num_envs, s.resets, s.steps),
                    (2 * s.worker, 2, 1, 30)
                );
                s.worker
            })
            .collect();
        // Each thread got the index it connected in: both indices, once each.
        seen.sort_unstable();
        assert_eq!(seen, [0, 1]);
    }

    use rand::SeedableRng;

    #[cfg(feature = "train")]
    #[test]
    fn a_trainer_on_two_workers_matches_the_local_trainer() {
        use crate::{ActorInput, IterationStats, Trainer, TrainerConfig};
        use std::ops::ControlFlow;
        let (spec, motions, remote) = setup(4);
        let layout = remote.config.episode.layout.resolve(spec.model()).unwrap();
        let mut config = TrainerConfig {
            seed: 3,
            ..TrainerConfig::default()
        };
        config.network.actor_input = ActorInput::for_layout(&layout).unwrap();
        config.network.critic_inputs = Some(config.network.actor_input.end());
        config.network.frame_encoder = vec![8];
        config.network.history_features = 4;
        config.network.actor_hidden = vec![16];
        config.network.critic_hidden = vec![16];
        config.ppo.steps_per_env = 6;
        config.ppo.epochs = 2;
        config.ppo.minibatches = 2;
        fn train<E: VecEnv>(config: &TrainerConfig, env: E) -> Vec<IterationStats> {
            let mut t = Trainer::new(config.clone(), env).unwrap();
            t.train(2, |_| ControlFlow::Continue(())).unwrap();
            // Timings differ run to run; everything else must not.
            let mut h = t.history().to_vec();
            for s in &mut h {
                s.steps_per_second = 0.0;
                s.collection_seconds = 0.0;
                s.learning_seconds = 0.0;
                s.wall_seconds = 0.0;
            }
            h
        }
        let local = SimVecEnv::new(&spec, &Floating, &motions, remote.config.clone()).unwrap();
        let a = train(&config, local);
        let (env, handles) = remote_env(&spec, &motions, &remote, 2);
        let b = train(&config, env);
        assert_eq!(a, b);
        assert_eq!(b.len(), 2);
        for h in handles {
            // The trainer dropped the env: the workers were sent `close`.
            assert_eq!(h.join().unwrap().unwrap().steps, 12);
        }
    }

    /// A worker speaking the protocol by hand up to `ready`, then doing `then` with its stream.
    fn fake_worker(
        addr: String,
        token: u64,
        ready: WorkerReady,
        then: impl FnOnce(TcpStream) + Send + 'static,
    ) -> JoinHandle<()> {
        std::thread::spawn(move || {
            let mut s = TcpStream::connect(addr).unwrap();
            let mut hello = MAGIC.to_vec();
            hello.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
            hello.extend_from_slice(&token.to_le_bytes());
            hello.push(0);
            send(&mut s, HELLO, &hello).unwrap();
            let (kind, spec) = recv(&mut s, MAX_SPEC).unwrap();
            assert_eq!(kind, SPEC);
            let spec: WorkerSpec = serde_json::from_slice(&spec).unwrap();
            for _ in 0..spec.motions {
                recv(&mut s, 1 << 30).unwrap();
            }
            send(&mut s, READY, &serde_json::to_vec(&ready).unwrap()).unwrap();
            then(s);
        })
    }

    /// A real worker and a fake one (worker 1) that does `then` after `ready`; the learner's
    /// error on reset, and how long it took.
    fn second_worker_fails(
        reply_timeout: Duration,
        then: impl FnOnce(TcpStream) + Send + 'static,
    ) -> (String, Duration) {
        let (spec, motions, remote) = setup(2);
        let local = SimVecEnv::new(
            &spec,
            &Floating,
            &motions,
            SimEnvConfig {
                num_envs: 1,
                ..remote.config.clone()
            },
        )
        .unwrap();
        let ready = WorkerReady {
            num_envs: 1,
            observation_size: local.observation_size(),
            action_size: local.action_size(),
            fingerprint: embodiment_fingerprint(&spec),
            backend: "reference".into(),
            version: String::new(),
        };
        let (l, addr) = listener();
        let token = session_token();
        let good = workers(&addr, token, 1);
        // Worker 0 connects first: wait for it before the fake one connects.
        let mut opts = options(2, token);
        opts.reply_timeout = reply_timeout;
        let (tx, rx) = std::sync::mpsc::channel();
        let fake_addr = addr.clone();
        let _fake = std::thread::spawn(move || {
            rx.recv().unwrap();
            fake_worker(fake_addr, token, ready, then).join().unwrap();
        });
        let tx = Arc::new(std::sync::Mutex::new(Some(tx)));
        let mut watch = {
            let tx = Arc::clone(&tx);
            let started = Instant::now();
            move || {
                if started.elapsed() > Duration::from_millis(300) {
                    if let Some(tx) = tx.lock().unwrap().take() {
                        tx.send(()).unwrap();
                    }
                }
                Ok(())
            }
        };
        let mut env =
            RemoteVecEnv::accept(&l, &remote, &spec, &motions, &opts, &mut watch).unwrap();
        let start = Instant::now();
        let mut obs = vec![0f32; 2 * env.observation_size()];
        let e = env.reset(&mut obs).unwrap_err();
        let took = start.elapsed();
        drop(env);
        // The real worker was sent `close` and returned.
        good.into_iter().for_each(|h| {
            h.join().unwrap().unwrap();
        });
        (e.to_string(), took)
    }

    #[test]
    fn a_worker_that_dies_is_an_error_naming_it() {
        let (e, took) = second_worker_fails(Duration::from_secs(60), drop);
        assert!(
            e.contains("rollout worker 1") && e.contains("closed the connection"),
            "{e}"
        );
        assert!(took < Duration::from_secs(10), "{took:?}");
    }

    #[test]
    fn a_worker_announcing_a_huge_frame_is_refused_unread() {
        let (e, _) = second_worker_fails(Duration::from_secs(60), |mut s| {
            let _ = recv(&mut s, 16);
            // 4 GiB − 1 announced, nothing sent.
            let _ = s.write_all(&u32::MAX.to_le_bytes());
            std::thread::sleep(Duration::from_secs(2));
        });
        assert!(
            e.contains("rollout worker 1") && e.contains("at most"),
            "{e}"
        );
    }

    #[test]
    fn a_worker_answering_with_the_wrong_frame_or_an_error_is_an_error() {
        let (e, _) = second_worker_fails(Duration::from_secs(60), |mut s| {
            let _ = recv(&mut s, 16);
            let _ = send(&mut s, OBSERVATIONS, &[1, 2, 3]);
            std::thread::sleep(Duration::from_secs(2));
        });
        assert!(
            e.contains("rollout worker 1") && e.contains("expected kind"),
            "{e}"
        );
        let (e, _) = second_worker_fails(Duration::from_secs(60), |mut s| {
            let _ = recv(&mut s, 16);
            let _ = send(&mut s, ERROR, b"environment 1: it broke");
        });
        assert!(
            e.contains("rollout worker 1") && e.contains("it broke"),
            "{e}"
        );
    }

    #[test]
    fn a_silent_worker_times_out() {
        let (e, took) = second_worker_fails(Duration::from_millis(500), |s| {
            std::thread::sleep(Duration::from_secs(3));
            drop(s);
        });
        assert!(
            e.contains("rollout worker 1") && e.contains("no answer within 0.5 s"),
            "{e}"
        );
        assert!(took < Duration::from_secs(3), "{took:?}");
    }

    #[test]
    fn strangers_are_refused_and_missing_workers_time_out() {
        let (spec, motions, remote) = setup(2);
        let (l, addr) = listener();
        let stranger = std::thread::spawn(move || {
            let mut s = TcpStream::connect(addr).unwrap();
            s.write_all(b"GET / HTTP/1.1\r\n\r\n").unwrap();
            let mut rest = Vec::new();
            let _ = s.read_to_end(&mut rest);
        });
        let mut opts = options(2, 42);
        opts.connect_timeout = Duration::from_secs(1);
        let start = Instant::now();
        let e = RemoteVecEnv::accept(&l, &remote, &spec, &motions, &opts, &mut || Ok(()))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("0 of 2 rollout workers connected") && e.contains("1 connection(s) refused"),
            "{e}"
        );
        assert!(start.elapsed() < Duration::from_secs(15));
        stranger.join().unwrap();
        // The watcher ends the wait at once.
        let e = RemoteVecEnv::accept(&l, &remote, &spec, &motions, &options(2, 42), &mut || {
            Err(remote_err())
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("the driver exited"), "{e}");
        // Uneven splits are refused before listening.
        let e = RemoteVecEnv::accept(
            &l,
            &remote,
            &spec,
            &motions,
            &options(3, 42),
            &mut || Ok(()),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("num_envs") && e.contains("3 workers"), "{e}");
    }

    fn remote_err() -> PpoError {
        remote("the driver exited")
    }

    #[test]
    fn a_worker_of_another_robot_or_version_is_refused() {
        let (spec, motions, remote) = setup(1);
        let (l, addr) = listener();
        let ready = WorkerReady {
            num_envs: 1,
            observation_size: 10,
            action_size: 2,
            fingerprint: 1,
            backend: "reference".into(),
            version: String::new(),
        };
        let fake = fake_worker(addr.clone(), 9, ready, drop);
        let e = RemoteVecEnv::accept(&l, &remote, &spec, &motions, &options(1, 9), &mut || Ok(()))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rollout worker 0") && e.contains("differs"),
            "{e}"
        );
        fake.join().unwrap();
        let old = std::thread::spawn(move || {
            let mut s = TcpStream::connect(addr).unwrap();
            let mut hello = MAGIC.to_vec();
            hello.extend_from_slice(&(PROTOCOL_VERSION + 1).to_le_bytes());
            hello.extend_from_slice(&9u64.to_le_bytes());
            hello.push(0);
            send(&mut s, HELLO, &hello).unwrap();
            let (kind, msg) = recv(&mut s, MAX_MESSAGE).unwrap();
            (kind, message_of(&msg))
        });
        let e = RemoteVecEnv::accept(&l, &remote, &spec, &motions, &options(1, 9), &mut || Ok(()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("protocol version 2"), "{e}");
        let (kind, msg) = old.join().unwrap();
        assert_eq!(kind, ERROR);
        assert!(msg.contains("protocol version 2"), "{msg}");
    }

    #[test]
    fn a_worker_stops_on_a_broken_or_vanished_learner() {
        let opts = WorkerOptions {
            connect_timeout: Duration::from_secs(5),
            ..WorkerOptions::default()
        };
        // A learner that announces a huge spec.
        let (l, addr) = listener();
        let learner = std::thread::spawn(move || {
            let (mut s, _) = l.accept().unwrap();
            let _ = recv(&mut s, MAX_HELLO);
            let _ = s.write_all(&u32::MAX.to_le_bytes());
            std::thread::sleep(Duration::from_secs(1));
        });
        let e = serve_worker(&addr, 1, &Resolver, &opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at most"), "{e}");
        learner.join().unwrap();
        // A learner that goes away after the handshake.
        let (spec, motions, remote) = setup(1);
        let (l, addr) = listener();
        let handles = workers(&addr, 5, 1);
        let env =
            RemoteVecEnv::accept(&l, &remote, &spec, &motions, &options(1, 5), &mut || Ok(()))
                .unwrap();
        // Gone without `close`: the connection drops.
        let mut env = env;
        let workers = std::mem::take(&mut env.workers);
        drop(workers);
        let e = handles
            .into_iter()
            .next()
            .unwrap()
            .join()
            .unwrap()
            .unwrap_err()
            .to_string();
        assert!(e.contains("closed the connection without `close`"), "{e}");
        // No learner at all.
        let (l, addr) = listener();
        drop(l);
        let e = serve_worker(&addr, 1, &Resolver, &opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot connect to the learner"), "{e}");
    }
}
