//! A cerebral stack loaded from a plugin library: the three parts cross the ABI (text, a
//! conversation as JSON, SMPL-X clips as arrays) and errors come back typed.

use std::path::PathBuf;

use signbot_core::cerebral::{CerebralError, Speaker, Utterance};
use signbot_plugin::{Plugin, PluginKind};

/// The test plugin, built into this test's target directory.
fn library() -> PathBuf {
    let mut cmd = std::process::Command::new(env!("CARGO"));
    cmd.args(["build", "--quiet", "-p", "signbot-test-plugin-cerebral"]);
    if !cfg!(debug_assertions) {
        cmd.arg("--release");
    }
    assert!(
        cmd.status().expect("cargo runs").success(),
        "building the plugin failed"
    );
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().join(format!(
        "{}signbot_test_plugin_cerebral.{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_EXTENSION
    ))
}

#[test]
fn a_cerebral_plugin_translates_responds_and_generates() {
    let plugin = Plugin::load(library()).unwrap();
    assert_eq!(plugin.info().kind, PluginKind::Cerebral);
    let mut stack = plugin
        .cerebral(&serde_json::json!({"reply": "how can I help?", "frames": 4}))
        .unwrap();

    let conversation = [Utterance {
        speaker: Speaker::User,
        text: "good morning".into(),
    }];
    assert_eq!(
        stack.responder.respond(&conversation).unwrap(),
        "how can I help?"
    );

    let clip = stack.generator.generate("thank you").unwrap();
    assert_eq!(clip.frames(), 4);
    assert_eq!(clip.text.as_deref(), Some("thank you"));
    assert_eq!(clip.betas, vec![0.5; 10]);
    assert!(clip.flat_hand_mean);
    assert_eq!(clip.poses[7], 7e-3, "the arrays cross unchanged");

    // The clip goes back across the ABI and its label is read.
    assert_eq!(stack.translator.translate(&clip).unwrap(), "thank you");
}

#[test]
fn cerebral_errors_cross_with_their_kind() {
    let plugin = Plugin::load(library()).unwrap();
    let mut stack = plugin.cerebral(&serde_json::Value::Null).unwrap();
    match stack.generator.generate("  ") {
        Err(CerebralError::InvalidInput { detail }) => assert!(detail.contains("nothing to sign")),
        other => panic!("{other:?}"),
    }
    let mut unlabelled = stack.generator.generate("x").unwrap();
    unlabelled.text = None;
    assert!(matches!(
        stack.translator.translate(&unlabelled),
        Err(CerebralError::Unsupported { .. })
    ));
    // An invalid clip is refused before it reaches the plugin.
    unlabelled.fps = 0.0;
    assert!(matches!(
        stack.translator.translate(&unlabelled),
        Err(CerebralError::InvalidInput { .. })
    ));
}

#[test]
fn a_stack_keeps_its_library_loaded() {
    let mut stack = {
        let plugin = Plugin::load(library()).unwrap();
        plugin.cerebral(&serde_json::Value::Null).unwrap()
    };
    assert_eq!(stack.responder.respond(&[]).unwrap(), "hello");
}
