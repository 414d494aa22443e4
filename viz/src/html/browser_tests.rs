//! The episode page in a real browser: headless Chromium opens pages of H1, W1 and the Linker
//! hand, and its screenshots are checked.
//!
//! Chromium is found as `$SIGNBOT_CHROMIUM`, else `chromium`, `chromium-headless-shell`,
//! `chromium-browser` or `google-chrome` on `PATH`. Without one the tests are skipped, unless
//! `SIGNBOT_REQUIRE_BROWSER=1` (the test command sets it), which makes them fail.
//! Screenshots are kept in `target/tmp/episode_viewer/` for a look.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use signbot::control::episode::Trajectory;
use signbot::embodiment::{EmbodimentSpec, JointGroup};
use signbot::kinematics::forward_kinematics;

use super::{EpisodePage, GlossSpan, PageOptions};

const WIDTH: u32 = 1280;
const HEIGHT: u32 = 900;

fn find_chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("SIGNBOT_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in [
            "chromium",
            "chromium-headless-shell",
            "chromium-browser",
            "google-chrome",
        ] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Chromium, or `None` (the test is skipped) when there is none and none is required.
fn chromium() -> Option<PathBuf> {
    let found = find_chromium();
    if found.is_none() {
        assert!(
            std::env::var("SIGNBOT_REQUIRE_BROWSER").as_deref() != Ok("1"),
            "SIGNBOT_REQUIRE_BROWSER=1 but no Chromium found (install the Debian package \
             `chromium`, or set SIGNBOT_CHROMIUM)"
        );
        eprintln!("skipped: no Chromium (set SIGNBOT_REQUIRE_BROWSER=1 to fail instead)");
    }
    found
}

fn out_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/tmp/episode_viewer");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs headless Chromium on `url` with `extra` arguments and returns its stdout; a fresh
/// profile, no network services; killed after two minutes.
fn run_chromium(chromium: &Path, url: &str, extra: &[String]) -> String {
    let profile = tempfile::tempdir().unwrap();
    let mut child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            // WebGL without a GPU: ANGLE on SwiftShader.
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--force-device-scale-factor=1",
            "--virtual-time-budget=3000",
            &format!("--window-size={WIDTH},{HEIGHT}"),
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting chromium");
    // Read stdout on a thread so a large DOM cannot block the browser.
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut s).unwrap();
        s
    });
    let mut stderr = child.stderr.take().unwrap();
    let err_reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr, &mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish in 120 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = reader.join().unwrap();
    let err = err_reader.join().unwrap();
    assert!(
        status.success(),
        "chromium failed on {url}: {status}\n{err}"
    );
    out
}

/// The page's DOM after its scripts ran: checks that the first frame was drawn and no script
/// error was reported.
fn check_dom(chromium: &Path, page: &Path, fragment: &str) {
    let url = format!("file://{}#{fragment}", page.display());
    let dom = run_chromium(chromium, &url, &["--dump-dom".into()]);
    assert!(
        dom.contains("<div id=\"errors\" hidden=\"\"></div>"),
        "script error on {url}:\n{}",
        dom.lines()
            .filter(|l| l.contains("errors"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert!(
        dom.contains("<body data-status=\"ready\""),
        "the page did not get ready: {}",
        &dom[..dom.len().min(2000)]
    );
}

#[derive(Debug)]
struct Shot {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Shot {
    fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Pixels of the 3-D view (the top 55 % of the page) within 4 of one of `colours`.
    fn mask(&self, colours: &[[u8; 3]]) -> Vec<bool> {
        let rows = self.height * 55 / 100;
        (0..rows * self.width)
            .map(|i| {
                let p = self.pixel(i % self.width, i / self.width);
                colours
                    .iter()
                    .any(|c| (0..3).all(|k| p[k].abs_diff(c[k]) <= 4))
            })
            .collect()
    }
}

fn screenshot(chromium: &Path, page: &Path, fragment: &str, name: &str) -> Shot {
    let png_path = out_dir().join(format!("{name}.png"));
    let _ = std::fs::remove_file(&png_path);
    let url = format!("file://{}#{fragment}", page.display());
    run_chromium(
        chromium,
        &url,
        &[format!("--screenshot={}", png_path.display())],
    );
    let bytes = std::fs::read(&png_path).expect("chromium wrote no screenshot");
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let channels = info.color_type.samples();
    let rgb = buf
        .chunks_exact(channels)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    Shot {
        width: info.width as usize,
        height: info.height as usize,
        rgb,
    }
}

/// `seconds` at 50 Hz of `spec` at its default pose, the right arm's DoFs swinging to 60 % of
/// their range and the right fingers closing, the reference leading by 0.1 s; keypoints from
/// forward kinematics.
fn signing(spec: &EmbodimentSpec, seconds: f64) -> Trajectory {
    let model = spec.model();
    let (off, dof) = (model.q_offset(), model.dof());
    let groups = spec.group_of_dof();
    let limits: Vec<(f64, f64)> = model
        .dof_joints()
        .iter()
        .map(|&j| {
            let l = &model.joints()[j].limits;
            (l.lower.max(-2.0), l.upper.min(2.0))
        })
        .collect();
    let pose = |t: f64| -> Vec<f64> {
        let s = 0.5 - 0.5 * (std::f64::consts::PI * t / seconds).cos();
        let mut q = vec![0.0; model.nq()];
        if model.is_floating() {
            q[2] = spec.spawn_height();
            q[6] = 1.0;
        }
        let mut joints = spec.default_pose().to_vec();
        for (i, g) in groups.iter().enumerate() {
            let (lo, hi) = limits[i];
            let target = match g {
                JointGroup::RightArm | JointGroup::RightWrist => {
                    // Toward the end of the range farther from the default.
                    if hi - joints[i] > joints[i] - lo {
                        joints[i] + 0.6 * (hi - joints[i])
                    } else {
                        joints[i] - 0.6 * (joints[i] - lo)
                    }
                }
                JointGroup::RightHand => lo + 0.8 * (hi - lo),
                _ => joints[i],
            };
            joints[i] += s * (target - joints[i]);
        }
        q[off..].copy_from_slice(&joints);
        q
    };
    let keypoints = |q: &[f64], out: &mut Vec<f64>| {
        let mut data = model.data();
        forward_kinematics(model, &mut data, q).unwrap();
        for k in spec.keypoints() {
            out.extend_from_slice(k.position(model, &data).as_slice());
        }
    };
    let mut tr = Trajectory {
        dof_names: model.dof_names().map(str::to_owned).collect(),
        keypoint_names: spec.keypoints().iter().map(|k| k.name.clone()).collect(),
        ..Trajectory::default()
    };
    let ticks = (seconds * 50.0).round() as usize;
    for tick in 1..=ticks {
        let t = tick as f64 * 0.02;
        let (q, r) = (pose(t), pose((t + 0.1).min(seconds)));
        tr.time.push(t);
        tr.q.extend_from_slice(&q[off..off + dof]);
        tr.q_reference.extend_from_slice(&r[off..off + dof]);
        if model.is_floating() {
            tr.base_position.extend_from_slice(&q[..3]);
            tr.base_orientation_xyzw.extend_from_slice(&q[3..7]);
        } else {
            tr.base_position.extend_from_slice(&[0.0; 3]);
            tr.base_orientation_xyzw
                .extend_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        }
        keypoints(&q, &mut tr.keypoints);
        keypoints(&r, &mut tr.reference_keypoints);
    }
    tr
}

/// Writes the page of `spec` signing for two seconds, opens it at 0.1 s and 1.9 s and in the
/// hand close-up, and checks the screenshots.
fn check_robot(spec: &EmbodimentSpec, name: &str) {
    let Some(chromium) = chromium() else { return };
    let trajectory = signing(spec, 2.0);
    let options = PageOptions {
        text: Some("thank you".into()),
        glosses: vec![GlossSpan {
            start: 0.0,
            end: 2.0,
            gloss: "THANK-YOU".into(),
        }],
        ..PageOptions::default()
    };
    let page = EpisodePage::new(spec, &trajectory, &options).unwrap();
    let path = out_dir().join(format!("{name}.html"));
    page.write(&path).unwrap();
    let colours: Vec<[u8; 3]> = page.links().iter().map(|l| l.colour).collect();
    let arm: Vec<[u8; 3]> = page
        .links()
        .iter()
        .filter(|l| l.arm)
        .map(|l| l.colour)
        .collect();
    let hand: Vec<[u8; 3]> = page
        .links()
        .iter()
        .filter(|l| l.hand)
        .map(|l| l.colour)
        .collect();
    // The close-up shows the right hand (the one that moves).
    let right_hand: Vec<[u8; 3]> = page
        .links()
        .iter()
        .filter(|l| l.hand && l.side != Some(signbot::side::Side::Left))
        .map(|l| l.colour)
        .collect();
    assert!(!hand.is_empty(), "{name} has no hand link");

    // The lit page (as a user sees it) runs without error; so do the test's flat pages.
    check_dom(&chromium, &path, "t=1.0&play=0");
    let _ = screenshot(
        &chromium,
        &path,
        "t=1.0&play=0&view=signer",
        &format!("{name}_lit"),
    );
    let fragment = |t: f64, view: &str| format!("t={t}&play=0&flat=1&ghost=0&rings=0&view={view}");
    check_dom(&chromium, &path, &fragment(0.1, "hand"));

    let view = "front";
    let a = screenshot(
        &chromium,
        &path,
        &fragment(0.1, view),
        &format!("{name}_start"),
    );
    let b = screenshot(
        &chromium,
        &path,
        &fragment(1.9, view),
        &format!("{name}_end"),
    );
    assert_eq!((a.width, a.height), (WIDTH as usize, HEIGHT as usize));
    let (ma, mb) = (a.mask(&colours), b.mask(&colours));
    let drawn = ma.iter().filter(|&&m| m).count();
    let total = ma.len();
    assert!(
        drawn > total / 200,
        "{name}: {drawn} of {total} pixels in link colours"
    );
    // The moving links (the arm, else the fingers) are where they were not.
    let moving = if arm.is_empty() { &hand } else { &arm };
    let (pa, pb) = (a.mask(moving), b.mask(moving));
    let moved = pa.iter().zip(&pb).filter(|(x, y)| x != y).count();
    assert!(
        moved > total / 500,
        "{name}: {moved} pixels of the moving links changed"
    );
    assert!(mb.iter().filter(|&&m| m).count() > total / 200);

    // The hand close-up shows the hand: its colour over a tenth of the view.
    let h = screenshot(
        &chromium,
        &path,
        &fragment(1.0, "hand"),
        &format!("{name}_hand"),
    );
    let hand_pixels = h.mask(&right_hand).iter().filter(|&&m| m).count();
    assert!(
        hand_pixels > total / 10,
        "{name}: {hand_pixels} of {total} pixels of the hand in the close-up"
    );
}

#[test]
fn h1_page_in_a_browser() {
    check_robot(&signbot_embodiment_h1::spec().unwrap(), "h1");
}

#[test]
fn w1_page_in_a_browser() {
    check_robot(&signbot_embodiment_w1::spec().unwrap(), "w1");
}

#[test]
fn linker_hand_page_in_a_browser() {
    check_robot(
        &signbot_embodiment_linker_hand::right().unwrap(),
        "linker_hand",
    );
}

/// Ten seconds of H1 at 50 Hz: the page stays under 4 MB and draws its first frame in a
/// browser within 30 s on a loaded machine (size and time printed: `--nocapture`).
#[test]
fn a_ten_second_h1_page_is_small_and_loads() {
    let spec = signbot_embodiment_h1::spec().unwrap();
    let trajectory = signing(&spec, 10.0);
    let page = EpisodePage::new(&spec, &trajectory, &PageOptions::default()).unwrap();
    let bytes = page.html().len();
    assert!(bytes < 4_000_000, "{bytes} bytes");
    assert_eq!(page.stored_ticks(), 500);
    let Some(chromium) = chromium() else { return };
    let path = out_dir().join("h1_10s.html");
    page.write(&path).unwrap();
    let url = format!("file://{}#play=0", path.display());
    let started = Instant::now();
    let dom = run_chromium(&chromium, &url, &["--dump-dom".into()]);
    let wall = started.elapsed();
    let ready = dom
        .split("data-ready-ms=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .and_then(|s| s.parse::<f64>().ok())
        .expect("the page reported no load time");
    eprintln!(
        "10 s H1 page: {:.2} MB, first frame {ready} ms after navigation ({:.1} s with the \
         browser's start)",
        bytes as f64 / 1e6,
        wall.as_secs_f64()
    );
    assert!(ready < 30_000.0, "{ready} ms");
}

/// A page with a script error is reported as one (the check above can fail).
#[test]
fn a_broken_page_is_seen_as_broken() {
    let Some(chromium) = chromium() else { return };
    let (spec, tr) = crate::testutil::hand_episode(0.2);
    let page = EpisodePage::new(&spec, &tr, &PageOptions::default()).unwrap();
    // Truncate the pose data: the viewer refuses it.
    let html = page.html();
    let key = "\"poses\":\"";
    let at = html.find(key).unwrap() + key.len();
    let broken = format!("{}{}", &html[..at], &html[at + 8..]);
    let path = out_dir().join("broken.html");
    std::fs::write(&path, broken).unwrap();
    let result = std::panic::catch_unwind(|| check_dom(&chromium, &path, "play=0"));
    assert!(result.is_err(), "a broken page passed the check");
}

/// The Linker hand with every visual box drawn as a mesh instead: a real robot description's
/// unit cube (example-robot-data's `box.stl`, ASCII STL) scaled to each box, found through
/// `package://` and the manifest's `package_path`.
fn linker_hand_with_meshes(dir: &Path, mesh_present: bool) -> EmbodimentSpec {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let hand = root.join("embodiments/linker_hand");
    std::fs::create_dir_all(dir.join("cube_pkg/meshes")).unwrap();
    if mesh_present {
        std::fs::copy(
            root.join("sdk/mesh-io/tests/fixtures/example-robot-data/simple_humanoid_box.stl"),
            dir.join("cube_pkg/meshes/box.stl"),
        )
        .unwrap();
    }
    let urdf = std::fs::read_to_string(hand.join("linker_hand_right.urdf")).unwrap();
    // Only the visuals' boxes: `<box size="a b c"/>` → the unit cube scaled by a b c.
    let mut out = String::new();
    let mut rest = urdf.as_str();
    while let Some(v) = rest.find("<visual>") {
        let end = v + rest[v..].find("</visual>").unwrap();
        out.push_str(&rest[..v]);
        let visual = &rest[v..end];
        out.push_str(&match visual.find("<box size=\"") {
            Some(b) => {
                let size_start = b + "<box size=\"".len();
                let size_end = size_start + visual[size_start..].find('"').unwrap();
                let close = size_end + visual[size_end..].find("/>").unwrap() + 2;
                format!(
                    "{}<mesh filename=\"package://cube_pkg/meshes/box.stl\" scale=\"{}\"/>{}",
                    &visual[..b],
                    &visual[size_start..size_end],
                    &visual[close..]
                )
            }
            None => visual.to_string(),
        });
        rest = &rest[end..];
    }
    out.push_str(rest);
    assert!(
        out.contains("package://cube_pkg"),
        "the palm has a visual box"
    );
    std::fs::write(dir.join("hand.urdf"), out).unwrap();
    let manifest = std::fs::read_to_string(hand.join("linker_hand.toml"))
        .unwrap()
        .replace(
            "urdf = \"linker_hand_right.urdf\"",
            "urdf = \"hand.urdf\"\npackage_path = [\".\"]",
        );
    std::fs::write(dir.join("hand.toml"), manifest).unwrap();
    EmbodimentSpec::from_manifest_file(dir.join("hand.toml")).unwrap()
}

#[test]
fn mesh_shapes_are_embedded_and_drawn() {
    let dir = out_dir().join("mesh_hand");
    let spec = linker_hand_with_meshes(&dir, true);
    let trajectory = signing(&spec, 2.0);
    let page = EpisodePage::new(&spec, &trajectory, &PageOptions::default()).unwrap();
    assert_eq!(page.skipped_meshes(), 0);
    let html = page.html();
    let start = html.find("id=\"episode-data\">").unwrap() + "id=\"episode-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    // The palm's box, now a mesh: one file embedded.
    assert_eq!(data["meshes"].as_array().unwrap().len(), 1);
    assert_eq!(html.matches("\"kind\":\"mesh\"").count(), 1);
    // In the browser: drawn, moving, the hand in close-up (the palm is a mesh now).
    check_robot(&spec, "linker_hand_mesh");
}

#[test]
fn a_missing_mesh_is_left_out_and_named() {
    let dir = out_dir().join("mesh_hand_missing");
    let spec = linker_hand_with_meshes(&dir, false);
    let trajectory = signing(&spec, 0.5);
    let page = EpisodePage::new(&spec, &trajectory, &PageOptions::default()).unwrap();
    assert!(page.skipped_meshes() > 0);
    assert!(
        page.html().contains("box.stl does not exist"),
        "the note names the file"
    );
}
