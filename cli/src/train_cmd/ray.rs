//! `signbot train --ray`: the rollout workers as Ray actors. The learner (this process) listens
//! on TCP, starts the Ray driver `python -m signbot.ray.train_workers` (which joins or starts
//! the cluster and runs one actor per worker, each connecting back here), and trains over a
//! `RemoteVecEnv` of the workers. The driver's stdin is a pipe the learner holds: when the run
//! ends (or this process dies) it closes, and the driver stops its actors and Ray.

use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener, ToSocketAddrs, UdpSocket};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use signbot::embodiment::EmbodimentSpec;
use signbot::motion::RobotReference;
use signbot_ppo::remote_env::{
    session_token, EmbodimentSource, RemoteEnvSpec, RemoteOptions, RemoteVecEnv,
};
use signbot_ppo::sim_env::SimEnvConfig;
use signbot_ppo::PpoError;

use super::TrainArgs;

/// The module the driver runs.
const DRIVER: &str = "signbot.ray.train_workers";
/// How long the driver may take to stop its actors and Ray once told to.
const STOP_GRACE: Duration = Duration::from_secs(20);

/// What `--ray` checks before any work: the split, the robot and backend the workers can load,
/// the timeout, and a Python that imports ray and signbot.
pub(super) fn precheck(args: &TrainArgs, address: &str) -> Result<(), String> {
    let workers = args.ray_workers as usize;
    if args.envs == 0 || !args.envs.is_multiple_of(workers) {
        return Err(format!(
            "--envs {} is not divisible by --ray-workers {workers}: each worker holds the same \
             number of environments (try --envs {})",
            args.envs,
            workers * args.envs.div_ceil(workers).max(1)
        ));
    }
    if address.trim().is_empty() {
        return Err("--ray needs an address: auto, HEAD:6379 or ray://HEAD:10001".into());
    }
    if !(args.ray_timeout.is_finite() && args.ray_timeout > 0.0 && args.ray_timeout <= 86_400.0) {
        return Err(format!(
            "--ray-timeout {}: must be a number of seconds in (0, 86400]",
            args.ray_timeout
        ));
    }
    if !matches!(args.backend.as_str(), "rapier" | "mujoco" | "reference")
        && !Path::new(&args.backend).is_file()
    {
        return Err(format!(
            "--backend {} with --ray: the workers load rapier, mujoco, reference or a plugin \
             library by path (present on every node), not plugins found by name",
            args.backend
        ));
    }
    check_python(&args.python)
}

/// Runs `python -c "import ray, signbot, signbot.ray.train_workers"`.
fn check_python(python: &str) -> Result<(), String> {
    let out = Command::new(python)
        .args(["-c", &format!("import ray, signbot, {DRIVER}")])
        .stdin(Stdio::null())
        .output()
        .map_err(|e| {
            format!("cannot run the Python interpreter `{python}` (--python) for --ray: {e}")
        })?;
    if out.status.success() {
        return Ok(());
    }
    let stderr = String::from_utf8_lossy(&out.stderr);
    let last = stderr
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("no message");
    Err(format!(
        "`{python}` cannot import ray and signbot ({last}): install both into it \
         (pip install ray signbot-*.whl, the wheel built from python/) or give --python an \
         interpreter that has them"
    ))
}

/// Where the learner's robot comes from, as the workers will load it.
fn embodiment_source(args: &TrainArgs, spec: &EmbodimentSpec) -> Result<EmbodimentSource, String> {
    let path = Path::new(&args.embodiment);
    if path.exists() || args.embodiment.ends_with(".toml") {
        let manifest =
            signbot::limits::read_to_string_bounded(path, signbot::limits::MAX_TEXT_BYTES)
                .map_err(|e| e.to_string())?;
        let absolute = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        return Ok(EmbodimentSource::Manifest {
            path: absolute.display().to_string(),
            manifest,
            urdf: spec.urdf().to_owned(),
        });
    }
    if crate::builtin::find(&args.embodiment).is_some() {
        return Ok(EmbodimentSource::Builtin {
            name: args.embodiment.clone(),
        });
    }
    Err(format!(
        "--embodiment {} with --ray: the workers load built-in embodiments and manifest files, \
         not embodiments from plugins",
        args.embodiment
    ))
}

/// This machine's address on the route towards `host` (no packet is sent: a UDP socket's
/// `connect` only picks the route).
fn route_ip(host: &str) -> Option<IpAddr> {
    let target = (host, 6379).to_socket_addrs().ok()?.next()?;
    let any: SocketAddr = if target.is_ipv4() {
        (Ipv4Addr::UNSPECIFIED, 0).into()
    } else {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    };
    let socket = UdpSocket::bind(any).ok()?;
    socket.connect(target).ok()?;
    Some(socket.local_addr().ok()?.ip())
}

/// The host part of a Ray address (`HOST:PORT`, `ray://HOST:PORT`, `HOST`).
fn ray_host(address: &str) -> &str {
    let a = address.strip_prefix("ray://").unwrap_or(address);
    let a = a.split('/').next().unwrap_or(a);
    if let Some(rest) = a.strip_prefix('[') {
        return rest.split(']').next().unwrap_or(rest);
    }
    match a.rsplit_once(':') {
        Some((host, port)) if port.parse::<u16>().is_ok() => host,
        _ => a,
    }
}

/// The listener and the address the workers are told to connect to.
fn listen(address: &str, listen: Option<&str>) -> Result<(TcpListener, String), String> {
    let (bind, advertise): (String, Option<IpAddr>) = match listen {
        Some(l) => {
            let addr = l
                .to_socket_addrs()
                .ok()
                .and_then(|mut a| a.next())
                .ok_or_else(|| format!("--ray-listen {l}: not a HOST:PORT"))?;
            (
                l.to_owned(),
                (!addr.ip().is_unspecified()).then_some(addr.ip()),
            )
        }
        None if address == "auto" => ("127.0.0.1:0".into(), Some(Ipv4Addr::LOCALHOST.into())),
        None => ("0.0.0.0:0".into(), None),
    };
    let listener = TcpListener::bind(&bind)
        .map_err(|e| format!("cannot listen on {bind} for the workers: {e}"))?;
    let port = listener
        .local_addr()
        .map_err(|e| format!("listening on {bind}: {e}"))?
        .port();
    let ip = match advertise {
        Some(ip) => ip,
        None => route_ip(ray_host(address)).ok_or_else(|| {
            format!(
                "cannot find this machine's address towards the Ray head of {address}: give \
                 --ray-listen HOST:PORT with an address the nodes reach"
            )
        })?,
    };
    Ok((listener, SocketAddr::new(ip, port).to_string()))
}

/// The Ray driver process; stopped (stdin closed, then killed after a grace period) when
/// dropped.
#[derive(Debug)]
pub(super) struct Driver {
    child: Child,
    stdin: Option<ChildStdin>,
    status: Option<ExitStatus>,
}

impl Driver {
    /// Closes the driver's stdin (its signal to stop) and waits for it, killing it after
    /// [`STOP_GRACE`].
    fn stop(&mut self) -> Option<ExitStatus> {
        if self.status.is_some() {
            return self.status;
        }
        drop(self.stdin.take());
        let deadline = Instant::now() + STOP_GRACE;
        loop {
            match self.child.try_wait() {
                Ok(Some(status)) => {
                    self.status = Some(status);
                    return self.status;
                }
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(100));
                }
                _ => {
                    let _ = self.child.kill();
                    self.status = self.child.wait().ok();
                    return self.status;
                }
            }
        }
    }

    /// After a run: the driver must have ended well.
    pub(super) fn finish(mut self) -> Result<(), String> {
        match self.stop() {
            Some(s) if s.success() => Ok(()),
            Some(s) => Err(format!(
                "the Ray driver ({DRIVER}) exited with {s} after training (its messages are above)"
            )),
            None => Err(format!("the Ray driver ({DRIVER}) could not be waited for")),
        }
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The driver's stdout is this process's stderr: stdout carries only `--json`'s report.
fn driver_stdout() -> Stdio {
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        if let Ok(fd) = std::io::stderr().as_fd().try_clone_to_owned() {
            return Stdio::from(fd);
        }
    }
    Stdio::null()
}

/// Starts the driver and accepts its workers: the environments of the run, and the driver to
/// [`Driver::finish`] after it.
pub(super) fn start(
    args: &TrainArgs,
    address: &str,
    spec: &EmbodimentSpec,
    motions: &[RobotReference],
    config: &SimEnvConfig,
) -> Result<(RemoteVecEnv, Driver), String> {
    let remote = RemoteEnvSpec {
        embodiment: embodiment_source(args, spec)?,
        backend: args.backend.clone(),
        config: config.clone(),
    };
    let (listener, learner) = listen(address, args.ray_listen.as_deref())?;
    let token = session_token();
    let workers = args.ray_workers as usize;
    let timeout = Duration::from_secs_f64(args.ray_timeout);
    let child = Command::new(&args.python)
        .args(["-m", DRIVER, "--address", address, "--learner", &learner])
        .arg("--workers")
        .arg(workers.to_string())
        .arg("--cpus-per-worker")
        .arg(args.ray_cpus_per_worker.to_string())
        .arg("--connect-timeout")
        .arg(args.ray_timeout.to_string())
        .env("SIGNBOT_RAY_TOKEN", token.to_string())
        .stdin(Stdio::piped())
        .stdout(driver_stdout())
        .spawn()
        .map_err(|e| format!("cannot start the Ray driver with `{}`: {e}", args.python))?;
    let mut driver = Driver {
        stdin: None,
        child,
        status: None,
    };
    driver.stdin = driver.child.stdin.take();
    let options = RemoteOptions {
        workers,
        token,
        connect_timeout: timeout,
        reply_timeout: timeout,
    };
    let mut watch = || match driver.child.try_wait() {
        Ok(None) => Ok(()),
        Ok(Some(status)) => Err(PpoError::Remote {
            detail: format!(
                "the Ray driver ({DRIVER}) exited with {status} before all {workers} workers \
                 connected to {learner} (its messages are above)"
            ),
        }),
        Err(e) => Err(PpoError::Remote {
            detail: format!("the Ray driver: {e}"),
        }),
    };
    let env = RemoteVecEnv::accept(&listener, &remote, spec, motions, &options, &mut watch)
        .map_err(|e| e.to_string())?;
    Ok((env, driver))
}

#[cfg(test)]
mod tests {
    use super::ray_host;

    #[test]
    fn the_host_of_a_ray_address() {
        assert_eq!(ray_host("10.0.0.5:6379"), "10.0.0.5");
        assert_eq!(ray_host("ray://head.local:10001"), "head.local");
        assert_eq!(ray_host("head"), "head");
        assert_eq!(ray_host("[::1]:6379"), "::1");
    }
}
