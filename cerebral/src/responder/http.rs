//! The chat responder's HTTP transport: one JSON POST with a bounded answer.
//!
//! It is the only code of the crate that needs an HTTP and TLS stack (ureq, rustls, ring: about a
//! fifth of a first build's crates), so it sits behind the cargo feature `http`. Without it,
//! [`HttpClient::new`] is [`ResponderError::NotBuilt`]: the rest of the chat responder (its
//! configuration, prompt and reply checks) compiles and is tested either way.

use std::time::Duration;

use super::ResponderError;

/// What the server answered: its status, the status's canonical reason and the body's text.
#[derive(Debug)]
pub(super) struct HttpAnswer {
    pub(super) status: u16,
    pub(super) reason: Option<&'static str>,
    pub(super) body: String,
}

impl HttpAnswer {
    pub(super) fn is_success(&self) -> bool {
        (200..300).contains(&self.status)
    }
}

/// The client: one agent for every request of a responder.
pub(super) struct HttpClient {
    url: String,
    timeout: Duration,
    #[cfg(feature = "http")]
    agent: ureq::Agent,
}

impl std::fmt::Debug for HttpClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HttpClient")
            .field("url", &self.url)
            .field("timeout", &self.timeout)
            .finish_non_exhaustive()
    }
}

#[cfg(not(feature = "http"))]
impl HttpClient {
    fn not_built() -> ResponderError {
        ResponderError::NotBuilt {
            component: "the chat-completions responder",
            feature: "http",
        }
    }

    /// Always [`ResponderError::NotBuilt`]: this build has no HTTP stack.
    pub(super) fn new(_url: &str, _timeout: Duration) -> Result<Self, ResponderError> {
        Err(Self::not_built())
    }

    /// Unreachable: no client exists without the feature.
    pub(super) fn post_json(
        &self,
        _body: &str,
        _api_key: Option<&str>,
    ) -> Result<HttpAnswer, ResponderError> {
        Err(Self::not_built())
    }
}

#[cfg(feature = "http")]
impl HttpClient {
    /// A client posting to `url`, each request (connection, TLS, answer) within `timeout`.
    pub(super) fn new(url: &str, timeout: Duration) -> Result<Self, ResponderError> {
        use std::sync::Arc;
        // ring's provider has no post-quantum key exchange (hence its deprecation in rustls); the
        // classical suites it offers are what the chat APIs negotiate, and it builds in a fraction
        // of aws-lc-rs's time.
        #[allow(deprecated)]
        let provider = Arc::new(rustls::crypto::ring::default_provider());
        let mut builder = ureq::Agent::config_builder()
            .timeout_global(Some(timeout))
            .http_status_as_error(false)
            .user_agent(concat!("signbot-cerebral/", env!("CARGO_PKG_VERSION")))
            .tls_config(
                ureq::tls::TlsConfig::builder()
                    .unversioned_rustls_crypto_provider(provider)
                    .build(),
            );
        if super::chat::is_loopback(url) {
            // A local server is never reached through the environment's HTTP proxy.
            builder = builder.proxy(None);
        }
        Ok(Self {
            url: url.to_string(),
            timeout,
            agent: builder.build().into(),
        })
    }

    /// POSTs `body` (JSON) with a bearer `api_key`; the answer's body is read up to
    /// [`signbot::limits::MAX_REPLY_BYTES`].
    pub(super) fn post_json(
        &self,
        body: &str,
        api_key: Option<&str>,
    ) -> Result<HttpAnswer, ResponderError> {
        let mut request = self
            .agent
            .post(&self.url)
            .header("Content-Type", "application/json")
            .header("Accept", "application/json");
        if let Some(key) = api_key {
            request = request.header("Authorization", format!("Bearer {key}"));
        }
        let mut response = request.send(body).map_err(|e| self.error(e))?;
        let status = response.status();
        let bytes = response
            .body_mut()
            .with_config()
            // A chat completion of one sentence is a few kilobytes; the JSON nesting depth is
            // bounded by serde_json (128 levels) when it is parsed.
            .limit(signbot::limits::MAX_REPLY_BYTES)
            .read_to_vec()
            .map_err(|e| self.error(e))?;
        Ok(HttpAnswer {
            status: status.as_u16(),
            reason: status.canonical_reason(),
            body: String::from_utf8_lossy(&bytes).into_owned(),
        })
    }

    fn error(&self, e: ureq::Error) -> ResponderError {
        let url = self.url.clone();
        let timeout = self.timeout;
        match e {
            ureq::Error::Timeout(_) => ResponderError::Timeout { url, timeout },
            ureq::Error::Io(io)
                if matches!(
                    io.kind(),
                    std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock
                ) =>
            {
                ResponderError::Timeout { url, timeout }
            }
            ureq::Error::Io(io) => ResponderError::Network {
                url,
                detail: io.to_string(),
            },
            ureq::Error::HostNotFound => ResponderError::Network {
                url,
                detail: "host not found".into(),
            },
            ureq::Error::BadUri(detail) => ResponderError::InvalidConfig {
                field: "base_url".into(),
                detail,
            },
            e @ (ureq::Error::Protocol(_) | ureq::Error::LargeResponseHeader(..)) => {
                ResponderError::MalformedResponse {
                    url,
                    detail: format!("not an HTTP/1.1 response: {e}"),
                }
            }
            ureq::Error::BodyExceedsLimit(limit) => ResponderError::MalformedResponse {
                url,
                detail: format!("the body is larger than {limit} bytes"),
            },
            other => ResponderError::Network {
                url,
                detail: other.to_string(),
            },
        }
    }
}
