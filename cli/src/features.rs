//! Parts of the command left out of a build by its cargo features (issue 22: the first build
//! needs neither the trainer's candle nor the chat client's HTTP stack).

/// The error of a command whose part is not in this build: what is missing and how to get it.
// Its caller is `signbot train` in a build without the trainer.
#[cfg_attr(feature = "train", allow(dead_code))]
pub(crate) fn not_built(what: &str, feature: &str) -> String {
    format!(
        "{what} is not in this build of signbot: rebuild with the cargo feature `{feature}` \
         (cargo build --release -p signbot-cli --features {feature})"
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_the_feature_and_the_command_to_rebuild() {
        let message = super::not_built("`signbot train`", "train");
        assert!(
            message.starts_with("`signbot train` is not in this build"),
            "{message}"
        );
        assert!(
            message.contains("cargo build --release -p signbot-cli --features train"),
            "{message}"
        );
    }
}
