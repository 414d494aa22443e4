use super::*;
use crate::testutil::{h1_waving, hand_episode};

#[test]
fn base64_matches_the_standard_alphabet_and_padding() {
    assert_eq!(base64(b""), "");
    assert_eq!(base64(b"f"), "Zg==");
    assert_eq!(base64(b"fo"), "Zm8=");
    assert_eq!(base64(b"foo"), "Zm9v");
    assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
}

#[test]
fn stored_ticks_are_capped_in_rate_and_count() {
    // 50 Hz is kept whole; 1 kHz drops to 60 Hz; the last tick is always kept.
    let t50: Vec<f64> = (1..=100).map(|i| f64::from(i) * 0.02).collect();
    assert_eq!(stored_ticks(&t50), (0..100).collect::<Vec<_>>());
    let t1k: Vec<f64> = (1..=1000).map(|i| f64::from(i) * 0.001).collect();
    let kept = stored_ticks(&t1k);
    assert_eq!(*kept.last().unwrap(), 999);
    assert!((55..=62).contains(&kept.len()), "{}", kept.len());
    let long: Vec<f64> = (0..10_000).map(|i| f64::from(i) * 0.02).collect();
    let kept = stored_ticks(&long);
    assert_eq!(kept.len(), MAX_STORED_TICKS);
    assert_eq!((kept[0], *kept.last().unwrap()), (0, 9999));
}

/// Decodes the page's JSON data.
fn page_data(page: &EpisodePage) -> Value {
    let html = page.html();
    let start = html.find("id=\"episode-data\">").unwrap() + "id=\"episode-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

fn decode_int16(s: &str) -> Vec<i16> {
    const ALPHABET: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut bytes = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let mut n = 0u32;
        let mut valid = 0;
        for &c in chunk {
            n <<= 6;
            if c != b'=' {
                n |= ALPHABET.iter().position(|&a| a == c).unwrap() as u32;
                valid += 1;
            }
        }
        let b = n.to_be_bytes();
        bytes.extend_from_slice(&b[1..valid]);
    }
    bytes
        .chunks_exact(2)
        .map(|b| i16::from_le_bytes([b[0], b[1]]))
        .collect()
}

#[test]
fn the_page_holds_forward_kinematics_of_every_stored_tick() {
    let (spec, tr) = h1_waving(1.0);
    let options = PageOptions {
        text: Some("hello </script> <!-- & <b>".into()),
        glosses: vec![GlossSpan {
            start: 0.0,
            end: 0.5,
            gloss: "HELLO".into(),
        }],
        ..PageOptions::default()
    };
    let page = EpisodePage::new(&spec, &tr, &options).unwrap();
    let html = page.html();
    // One closing </script> per script element: the text did not close one.
    assert_eq!(html.matches("</script>").count(), 4);
    assert_eq!(html.matches("<script").count(), 4);
    let data = page_data(&page);
    assert_eq!(data["text"], "hello </script> <!-- & <b>");
    assert!(!html.contains("<!--"));
    assert_eq!(data["glosses"][0]["gloss"], "HELLO");
    let frames = tr.time.len();
    assert_eq!(page.stored_ticks(), frames);
    assert_eq!(data["times"].as_array().unwrap().len(), frames);
    let links = data["links"].as_array().unwrap();
    assert_eq!(links.len(), page.links().len());
    assert!(page.links().iter().any(|l| l.arm));
    // The decoded pose of a right-arm link at the last tick is forward kinematics' pose,
    // within the quantization step.
    let model = spec.model();
    let l = page
        .links()
        .iter()
        .position(|l| l.name.contains("right_elbow"))
        .unwrap();
    let link = model.link_id(&page.links()[l].name).unwrap();
    let poses = decode_int16(data["poses"].as_str().unwrap());
    assert_eq!(poses.len(), frames * links.len() * 7);
    let step = data["step"].as_f64().unwrap();
    let tick = frames - 1;
    let mut q = vec![0.0; model.nq()];
    q[..3].copy_from_slice(&tr.base_position[3 * tick..3 * tick + 3]);
    q[3..7].copy_from_slice(&tr.base_orientation_xyzw[4 * tick..4 * tick + 4]);
    let dof = model.dof();
    q[model.q_offset()..].copy_from_slice(&tr.q[dof * tick..dof * (tick + 1)]);
    let mut d = model.data();
    forward_kinematics(model, &mut d, &q).unwrap();
    let expected = link_pose(model, &d, link);
    let o = 7 * (tick * links.len() + l);
    for i in 0..3 {
        let got = f64::from(poses[o + i]) * step;
        assert!((got - expected.translation[i]).abs() <= step, "{i}: {got}");
    }
    let qe = quaternion(&expected.rotation);
    for i in 0..4 {
        let got = f64::from(poses[o + 3 + i]) / 32767.0;
        assert!((got - qe[i]).abs() < 1e-4, "{i}: {got} {}", qe[i]);
    }
    // The arm moved between the first and the last tick; the ghost leads it.
    let o0 = 7 * l;
    assert!((0..3).any(|i| (poses[o0 + i] - poses[o + i]).abs() > 10));
    let ghost = decode_int16(data["ghost"].as_str().unwrap());
    assert_ne!(ghost[o..o + 3], poses[o..o + 3]);
    // Three panels (keypoints, joints, base), one value per stored tick.
    let plots = data["plots"].as_array().unwrap();
    assert_eq!(plots.len(), 3);
    for p in plots {
        for s in p["series"].as_array().unwrap() {
            assert_eq!(s["values"].as_array().unwrap().len(), frames);
        }
    }
}

#[test]
fn hand_links_are_found_and_coloured_apart() {
    let (spec, tr) = hand_episode(0.5);
    let page = EpisodePage::new(&spec, &tr, &PageOptions::default()).unwrap();
    let hands: Vec<_> = page.links().iter().filter(|l| l.hand).collect();
    // Every link of the Linker hand is the hand: the palm and the fingers.
    assert_eq!(hands.len(), page.links().len());
    assert!(hands.len() > 10);
    assert_eq!(page.skipped_meshes(), 0);
}

#[test]
fn bad_input_is_an_error_and_writes_nothing() {
    let (spec, good) = h1_waving(0.3);
    let (hand_spec, _) = hand_episode(0.1);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("episode.html");
    let mut nan = good.clone();
    nan.q[5] = f64::NAN;
    let e = write_episode_page(&spec, &nan, &PageOptions::default(), &out).unwrap_err();
    assert!(matches!(e, VizError::NotFinite { array: "q", .. }), "{e}");
    let e = write_episode_page(&hand_spec, &good, &PageOptions::default(), &out).unwrap_err();
    assert!(matches!(e, VizError::WrongEmbodiment { .. }), "{e}");
    let mut short = good.clone();
    short.base_position.pop();
    assert!(write_episode_page(&spec, &short, &PageOptions::default(), &out).is_err());
    let bad_gloss = PageOptions {
        glosses: vec![GlossSpan {
            start: 1.0,
            end: 0.0,
            gloss: "X".into(),
        }],
        ..PageOptions::default()
    };
    assert!(write_episode_page(&spec, &good, &bad_gloss, &out).is_err());
    assert!(!out.exists());
    // A folder is no output file; nothing is left beside it.
    let e = write_episode_page(&spec, &good, &PageOptions::default(), dir.path()).unwrap_err();
    assert!(matches!(e, VizError::Io { .. }), "{e}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // A good one is written whole.
    let page = write_episode_page(&spec, &good, &PageOptions::default(), &out).unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), page.html());
}
