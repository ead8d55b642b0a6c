//! `Client`: one Zenoh session in client mode, queries with a timeout and retries.
//!
//! Query routing (docs/design.md §4 keys, scale-out in README): every query is sent with
//! `QueryTarget::BestMatching` — the service declares its queryables `complete`, so Zenoh routes
//! each query to ONE instance (the nearest complete one) rather than to all of them — and with
//! `ConsolidationMode::None`, so the first reply is handed over the moment it arrives instead of
//! being held until every replier has finished (`Latest`). The client takes the first reply and
//! drops the rest. A query that times out or finds no instance is retried (every operation is a
//! pure function of its payload, so a retry is safe); an error reply from the service is final.

use std::time::{Duration, Instant};

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;
use zenoh::bytes::Encoding;
use zenoh::query::{ConsolidationMode, QueryTarget};
use zenoh::{Session, Wait};

use crate::error::{Error, Result};
use crate::types::{
    DecomposeReply, DecomposeRequest, ErrorBody, ErrorReply, InfoReply, SolveReply, SolveRequest,
};

/// The service's default key prefix.
pub const DEFAULT_PREFIX: &str = "allocsvc";
/// The service's default listen endpoint.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// How a `Client` connects and queries.
#[derive(Debug, Clone)]
pub struct ClientConfig {
    /// Zenoh endpoints to connect to (a service's `--listen`, or a router), e.g.
    /// `tcp/127.0.0.1:7447`.
    pub connect: Vec<String>,
    /// Key prefix of the service (`<prefix>/solve` …).
    pub prefix: String,
    /// Time one attempt of a query may take [s].
    pub timeout: Duration,
    /// Further attempts after a timeout or a missing service (0: try once).
    pub retries: u32,
    /// Pause before the first retry, doubled for each next one.
    pub backoff: Duration,
    /// Attempts to open the session when the endpoint is not reachable yet.
    pub open_attempts: u32,
}

impl Default for ClientConfig {
    fn default() -> Self {
        ClientConfig {
            connect: vec![DEFAULT_ENDPOINT.to_owned()],
            prefix: DEFAULT_PREFIX.to_owned(),
            timeout: Duration::from_secs(10),
            retries: 2,
            backoff: Duration::from_millis(100),
            open_attempts: 3,
        }
    }
}

impl ClientConfig {
    /// The defaults, connecting to `endpoint`.
    pub fn new(endpoint: &str) -> Self {
        ClientConfig {
            connect: vec![endpoint.to_owned()],
            ..Default::default()
        }
    }
}

/// The outcome of one query that reached the service: the reply's bytes, or its error reply.
pub type Answer = std::result::Result<Vec<u8>, ErrorBody>;

/// A connection to allocsvc.
pub struct Client {
    session: Session,
    config: ClientConfig,
}

/// Zenoh's error text on one line, without the Rust source location it appends (" at /…rs:N.").
fn zenoh_text(error: impl std::fmt::Display) -> String {
    let text = error.to_string();
    let cut = match text.rfind(" at /") {
        Some(i) if text[i..].contains(".rs:") => &text[..i],
        _ => &text,
    };
    cut.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn transport(context: &str, error: impl std::fmt::Display) -> Error {
    Error::Transport(format!("{context}: {}", zenoh_text(error)))
}

impl Client {
    /// Open a client-mode session to `config.connect`.
    pub fn open(config: ClientConfig) -> Result<Client> {
        if config.connect.is_empty() {
            return Err(Error::InvalidArgument("no endpoint to connect to".into()));
        }
        let mut zconfig = zenoh::Config::default();
        let endpoints = serde_json::to_string(&config.connect).expect("strings serialise");
        for (key, value) in [
            ("mode", "\"client\""),
            ("connect/endpoints", endpoints.as_str()),
            ("scouting/multicast/enabled", "false"),
        ] {
            zconfig
                .insert_json5(key, value)
                .map_err(|e| Error::InvalidArgument(format!("{key} = {value}: {e}")))?;
        }
        let mut last = String::new();
        for attempt in 0..config.open_attempts.max(1) {
            if attempt > 0 {
                std::thread::sleep(config.backoff * 2u32.pow(attempt - 1));
            }
            match zenoh::open(zconfig.clone()).wait() {
                Ok(session) => return Ok(Client { session, config }),
                Err(e) => last = zenoh_text(e),
            }
        }
        Err(Error::Transport(format!(
            "cannot connect to {}: {last}",
            config.connect.join(", ")
        )))
    }

    /// Open with the defaults, connecting to `endpoint`.
    pub fn connect(endpoint: &str) -> Result<Client> {
        Client::open(ClientConfig::new(endpoint))
    }

    /// The configuration this client was opened with.
    pub fn config(&self) -> &ClientConfig {
        &self.config
    }

    /// The full key for `key`: `<prefix>/<key>`, or `key` itself when it holds a `/`.
    pub fn full_key(&self, key: &str) -> String {
        if key.contains('/') {
            key.to_owned()
        } else {
            format!("{}/{}", self.config.prefix, key)
        }
    }

    /// Send `payload` (JSON bytes, sent as they are) to `key`, with retries.
    ///
    /// `Ok(Ok(bytes))`: the reply; `Ok(Err(body))`: the service's error reply; `Err(_)`: no
    /// answer (timeout, no service, transport failure) after every retry.
    pub fn query_raw(&self, key: &str, payload: &[u8]) -> Result<Answer> {
        let key = self.full_key(key);
        let mut attempt = 0;
        loop {
            match self.attempt(&key, payload) {
                Err(Error::Timeout(_) | Error::NoService(_) | Error::Transport(_))
                    if attempt < self.config.retries =>
                {
                    std::thread::sleep(self.config.backoff * 2u32.pow(attempt));
                    attempt += 1;
                }
                other => return other,
            }
        }
    }

    fn attempt(&self, key: &str, payload: &[u8]) -> Result<Answer> {
        let started = Instant::now();
        let replies = self
            .session
            .get(key)
            .payload(payload.to_vec())
            .encoding(Encoding::APPLICATION_JSON)
            .target(QueryTarget::BestMatching)
            .consolidation(ConsolidationMode::None)
            .timeout(self.config.timeout)
            .wait()
            .map_err(|e| {
                if e.to_string().contains("key expr") || e.to_string().contains("KeyExpr") {
                    Error::InvalidArgument(format!("{key}: {e}"))
                } else {
                    transport(&format!("query {key}"), e)
                }
            })?;
        let mut timed_out = false;
        let mut other: Option<String> = None;
        // The channel ends when the query is final (every replier done, or the timeout).
        while let Ok(reply) = replies.recv() {
            match reply.result() {
                Ok(sample) => return Ok(Ok(sample.payload().to_bytes().into_owned())),
                Err(err) => {
                    let bytes = err.payload().to_bytes();
                    if let Ok(ErrorReply { error }) = serde_json::from_slice::<ErrorReply>(&bytes) {
                        return Ok(Err(error));
                    }
                    let text = String::from_utf8_lossy(&bytes).into_owned();
                    // Zenoh's own error reply on a timeout (the session's or a router's).
                    if text == "Timeout" {
                        timed_out = true;
                    } else {
                        other = Some(text);
                    }
                }
            }
        }
        let waited = started.elapsed().as_secs_f64();
        if let Some(text) = other {
            Err(Error::BadReply(format!(
                "{key}: error reply that is not allocsvc's: {text}"
            )))
        } else if timed_out || started.elapsed() >= self.config.timeout {
            Err(Error::Timeout(format!(
                "{key}: no reply within {waited:.3} s"
            )))
        } else {
            Err(Error::NoService(format!(
                "{key}: no allocsvc instance answered"
            )))
        }
    }

    /// Send a JSON value and parse the reply as JSON; an error reply becomes `Error::Service`.
    pub fn query_json(&self, key: &str, request: &Value) -> Result<Value> {
        self.query_typed(key, request)
    }

    fn query_typed<Q: Serialize, R: DeserializeOwned>(&self, key: &str, request: &Q) -> Result<R> {
        let payload = serde_json::to_vec(request)
            .map_err(|e| Error::InvalidArgument(format!("request does not serialise: {e}")))?;
        match self.query_raw(key, &payload)? {
            Ok(bytes) => serde_json::from_slice(&bytes)
                .map_err(|e| Error::BadReply(format!("{}: {e}", self.full_key(key)))),
            Err(body) => Err(Error::Service(body)),
        }
    }

    /// Optimal force distribution for one problem.
    pub fn solve(&self, request: &SolveRequest) -> Result<SolveReply> {
        self.query_typed("solve", request)
    }

    /// A batch: one result per request, in order (one bad item never fails the others).
    pub fn solve_batch(
        &self,
        requests: &[SolveRequest],
    ) -> Result<Vec<std::result::Result<SolveReply, ErrorBody>>> {
        let items: Vec<Value> = self.query_typed("solve", &requests)?;
        items
            .into_iter()
            .map(
                |item| match serde_json::from_value::<ErrorReply>(item.clone()) {
                    Ok(ErrorReply { error }) => Ok(Err(error)),
                    Err(_) => serde_json::from_value::<SolveReply>(item)
                        .map(Ok)
                        .map_err(|e| Error::BadReply(format!("batch item: {e}"))),
                },
            )
            .collect()
    }

    /// Co-/counter-active split of measured wrenches.
    pub fn decompose(&self, request: &DecomposeRequest) -> Result<DecomposeReply> {
        self.query_typed("decompose", request)
    }

    /// Version, schema version, solvers, limits of the instance that answers.
    pub fn info(&self) -> Result<InfoReply> {
        self.query_typed("info", &serde_json::json!({}))
    }

    /// Instance ids of the live service instances (their liveliness tokens
    /// `<prefix>/alive/<instance-id>`).
    pub fn alive_instances(&self) -> Result<Vec<String>> {
        let pattern = format!("{}/alive/*", self.config.prefix);
        let replies = self
            .session
            .liveliness()
            .get(&pattern)
            .timeout(self.config.timeout)
            .wait()
            .map_err(|e| transport("liveliness get", e))?;
        let mut ids = Vec::new();
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result() {
                if let Some(id) = sample.key_expr().as_str().rsplit('/').next() {
                    ids.push(id.to_owned());
                }
            }
        }
        ids.sort();
        ids.dedup();
        Ok(ids)
    }

    /// Close the session (also done on drop).
    pub fn close(self) -> Result<()> {
        self.session
            .close()
            .wait()
            .map_err(|e| transport("close", e))
    }
}
