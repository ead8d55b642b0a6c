//! `Client`: one Zenoh session in client mode, queries with a timeout and retries.
//!
//! Every operation returns a [`Pending`] that does nothing until it is resolved, as Zenoh's own
//! builders: `.wait()` blocks the calling thread, `.await` suspends the task (any executor).
//!
//! Query routing: every query is sent with `QueryTarget::BestMatching` — the service declares its
//! queryables `complete`, so Zenoh routes each query to ONE instance (the nearest complete one)
//! rather than to all of them — and with `ConsolidationMode::None`, so the first reply is handed
//! over the moment it arrives instead of being held until every replier has finished (`Latest`).
//! The client takes the first reply and drops the rest. A query that times out or finds no
//! instance is retried (every operation is a pure function of its payload, so a retry is safe);
//! an error reply from the service, an invalid key and a request that cannot be encoded are final.

use std::future::{Future, IntoFuture};
use std::pin::Pin;
use std::time::{Duration, Instant};

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;
use zenoh::bytes::{Encoding, ZBytes};
use zenoh::handlers::FifoChannelHandler;
use zenoh::key_expr::KeyExpr;
use zenoh::query::{ConsolidationMode, QueryTarget, Reply};
use zenoh::{Resolvable, Session, Wait};

use crate::columnar::{ColumnarAnswer, ColumnarProblems, NPZ_ENCODING};
use crate::endpoint::{check_endpoint, zenoh_text};
use crate::error::{Error, Result};
use crate::sleep::sleep;
use crate::types::{
    DecomposeReply, DecomposeRequest, ErrorBody, ErrorReply, InfoReply, SolveReply, SolveRequest,
};

/// The service's default key prefix.
pub const DEFAULT_PREFIX: &str = "allocsvc";
/// The service's default listen endpoint.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// How a [`Client`] connects and queries.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct ClientConfig {
    /// Zenoh endpoints to connect to (a service's `--listen`, or a router), e.g.
    /// `tcp/127.0.0.1:7447`.
    pub connect: Vec<String>,
    /// Key prefix of the service (`<prefix>/solve` …).
    pub prefix: String,
    /// Time one attempt of a query may take.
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
    #[must_use]
    pub fn new(endpoint: &str) -> Self {
        ClientConfig {
            connect: vec![endpoint.to_owned()],
            ..Default::default()
        }
    }

    /// The Zenoh configuration of a client-mode session to `connect`, endpoints checked first.
    fn zenoh_config(&self) -> Result<zenoh::Config> {
        if self.connect.is_empty() {
            return Err(Error::InvalidArgument("no endpoint to connect to".into()));
        }
        for endpoint in &self.connect {
            check_endpoint(endpoint)?;
        }
        let mut config = zenoh::Config::default();
        let endpoints = serde_json::to_string(&self.connect)
            .map_err(|e| Error::InvalidArgument(format!("endpoints: {e}")))?;
        let mut settings = vec![
            ("mode", "\"client\""),
            ("connect/endpoints", endpoints.as_str()),
            ("scouting/multicast/enabled", "false"),
        ];
        if cfg!(feature = "shared-memory") {
            // Zenoh copies a large payload into this pool and sends a reference when the peer
            // is on this host; its default (16 MiB) holds no 10^5-problem columnar batch.
            settings.push((
                "transport/shared_memory/transport_optimization/pool_size",
                SHM_POOL_BYTES,
            ));
        }
        for (key, value) in settings {
            config
                .insert_json5(key, value)
                .map_err(|e| Error::InvalidArgument(format!("{key}: {}", zenoh_text(e))))?;
        }
        Ok(config)
    }

    fn unreachable(&self, last: &str) -> Error {
        let endpoints = self.connect.join(", ");
        if last.is_empty() || last.starts_with("Unable to connect to any of") {
            Error::Transport(format!(
                "cannot connect to {endpoints}: nothing answered there (is the service or a \
                 router listening?)"
            ))
        } else {
            Error::Transport(format!("cannot connect to {endpoints}: {last}"))
        }
    }
}

/// Size of the shared-memory pool Zenoh copies large payloads into (with the `shared-memory`
/// feature) [bytes]: two 10^5-problem columnar batches (21.6 MB each), as JSON5 text.
const SHM_POOL_BYTES: &str = "67108864";

/// The outcome of one query that reached the service: the reply's bytes, or its error reply.
pub type Answer = std::result::Result<Vec<u8>, ErrorBody>;

/// An answer as Zenoh handed it over: the reply's payload not yet copied out (a reply through
/// shared memory is read where it lies), or the service's error reply.
type Received = std::result::Result<ZBytes, ErrorBody>;

/// A connection to allocsvc; share it between threads or tasks (`&Client` is enough).
#[derive(Debug)]
pub struct Client {
    session: Session,
    config: ClientConfig,
}

type BoxFuture<'a, T> = Pin<Box<dyn Future<Output = T> + Send + 'a>>;

/// An operation not yet sent: resolve it with `.wait()` (blocking) or `.await` (async).
#[must_use = "a query does nothing until it is resolved with `.wait()` or `.await`"]
pub struct Pending<'a, T> {
    client: &'a Client,
    job: Job,
    finish: fn(&str, Done) -> Result<T>,
}

/// What a `Pending` sends.
enum Job {
    /// A get on `key` with `payload` (or the error that encoding the request gave).
    Get {
        key: String,
        payload: Result<ZBytes>,
        columnar: bool,
    },
    /// A liveliness get on `<prefix>/alive/*`.
    Alive,
}

/// What a `Job` produced.
enum Done {
    Answer(Received),
    Alive(Vec<String>),
}

impl<T> Resolvable for Pending<'_, T> {
    type To = Result<T>;
}

impl<T> Wait for Pending<'_, T> {
    fn wait(self) -> Result<T> {
        match self.job {
            Job::Get {
                key,
                payload,
                columnar,
            } => {
                let answer = self.client.get_blocking(&key, &payload?, columnar)?;
                (self.finish)(&key, Done::Answer(answer))
            }
            Job::Alive => (self.finish)("", Done::Alive(self.client.alive_blocking()?)),
        }
    }
}

impl<'a, T: Send + 'a> IntoFuture for Pending<'a, T> {
    type Output = Result<T>;
    type IntoFuture = BoxFuture<'a, Result<T>>;

    fn into_future(self) -> Self::IntoFuture {
        Box::pin(async move {
            match self.job {
                Job::Get {
                    key,
                    payload,
                    columnar,
                } => {
                    let answer = self.client.get_async(&key, &payload?, columnar).await?;
                    (self.finish)(&key, Done::Answer(answer))
                }
                Job::Alive => (self.finish)("", Done::Alive(self.client.alive_async().await?)),
            }
        })
    }
}

/// Opening a [`Client`]: resolve it with `.wait()` (blocking) or `.await` (async).
#[must_use = "nothing connects until it is resolved with `.wait()` or `.await`"]
pub struct Opening {
    config: ClientConfig,
}

impl Resolvable for Opening {
    type To = Result<Client>;
}

impl Wait for Opening {
    fn wait(self) -> Result<Client> {
        let zconfig = self.config.zenoh_config()?;
        let mut last = String::new();
        for attempt in 0..self.config.open_attempts.max(1) {
            if attempt > 0 {
                std::thread::sleep(self.config.backoff * 2u32.pow(attempt - 1));
            }
            match zenoh::open(zconfig.clone()).wait() {
                Ok(session) => return Ok(Client::from_parts(session, self.config)),
                Err(e) => last = zenoh_text(e),
            }
        }
        Err(self.config.unreachable(&last))
    }
}

impl IntoFuture for Opening {
    type Output = Result<Client>;
    type IntoFuture = BoxFuture<'static, Result<Client>>;

    fn into_future(self) -> Self::IntoFuture {
        Box::pin(async move {
            let zconfig = self.config.zenoh_config()?;
            let mut last = String::new();
            for attempt in 0..self.config.open_attempts.max(1) {
                if attempt > 0 {
                    sleep(self.config.backoff * 2u32.pow(attempt - 1)).await;
                }
                match zenoh::open(zconfig.clone()).await {
                    Ok(session) => return Ok(Client::from_parts(session, self.config)),
                    Err(e) => last = zenoh_text(e),
                }
            }
            Err(self.config.unreachable(&last))
        })
    }
}

fn transport(context: &str, error: impl std::fmt::Display) -> Error {
    Error::Transport(format!("{context}: {}", zenoh_text(error)))
}

/// Worth another attempt: the service may answer next time (another instance, a late start).
fn retryable(error: &Error) -> bool {
    matches!(
        error,
        Error::Timeout(_) | Error::NoService(_) | Error::Transport(_)
    )
}

/// `key` as a Zenoh key expression, or `InvalidArgument` saying which rule it breaks.
fn key_expr(key: &str) -> Result<KeyExpr<'_>> {
    KeyExpr::try_from(key).map_err(|e| {
        let text = zenoh_text(e);
        // Zenoh says "Invalid Key Expr `k`: <rule>"; keep the rule, name the key once.
        let rule = text
            .split_once("`: ")
            .map_or(text.as_str(), |(_, rule)| rule);
        Error::InvalidArgument(format!("invalid key expression {key:?}: {rule}"))
    })
}

/// What one reply of an attempt means.
enum Step {
    Answer(Received),
    TimedOut,
    Foreign(String),
}

fn step(reply: &Reply) -> Step {
    match reply.result() {
        Ok(sample) => Step::Answer(Ok(sample.payload().clone())),
        Err(err) => {
            let bytes = err.payload().to_bytes();
            if let Ok(ErrorReply { error }) = serde_json::from_slice::<ErrorReply>(&bytes) {
                return Step::Answer(Err(error));
            }
            let text = String::from_utf8_lossy(&bytes).into_owned();
            // Zenoh's own error reply on a timeout (the session's or a router's).
            if text == "Timeout" {
                Step::TimedOut
            } else {
                Step::Foreign(text)
            }
        }
    }
}

/// Reads the replies of one attempt until an answer or the end of the query.
struct Attempt<'k> {
    key: &'k str,
    started: Instant,
    timed_out: bool,
    foreign: Option<String>,
}

impl<'k> Attempt<'k> {
    fn new(key: &'k str) -> Self {
        Attempt {
            key,
            started: Instant::now(),
            timed_out: false,
            foreign: None,
        }
    }

    /// `Some(answer)` when `reply` is the answer; otherwise notes what it says.
    fn take(&mut self, reply: &Reply) -> Option<Received> {
        match step(reply) {
            Step::Answer(answer) => return Some(answer),
            Step::TimedOut => self.timed_out = true,
            Step::Foreign(text) => self.foreign = Some(text),
        }
        None
    }

    /// Why the query ended without an answer.
    fn failure(self, timeout: Duration) -> Error {
        let key = self.key;
        let waited = self.started.elapsed();
        if let Some(text) = self.foreign {
            Error::BadReply(format!("{key}: error reply that is not allocsvc's: {text}"))
        } else if self.timed_out || waited >= timeout {
            Error::Timeout(format!(
                "{key}: no reply within {:.3} s",
                waited.as_secs_f64()
            ))
        } else {
            Error::NoService(format!("{key}: no allocsvc instance answered"))
        }
    }
}

impl Client {
    /// Open a client-mode session to `config.connect`.
    pub fn open(config: ClientConfig) -> Opening {
        Opening { config }
    }

    /// Open with the defaults, connecting to `endpoint`.
    pub fn connect(endpoint: &str) -> Opening {
        Client::open(ClientConfig::new(endpoint))
    }

    fn from_parts(session: Session, config: ClientConfig) -> Client {
        Client { session, config }
    }

    /// The configuration this client was opened with.
    #[must_use]
    pub fn config(&self) -> &ClientConfig {
        &self.config
    }

    /// The full key for `key`: `<prefix>/<key>`, or `key` itself when it holds a `/`.
    #[must_use]
    pub fn full_key(&self, key: &str) -> String {
        if key.contains('/') {
            key.to_owned()
        } else {
            format!("{}/{}", self.config.prefix, key)
        }
    }

    fn pending<T>(
        &self,
        key: &str,
        payload: Result<Vec<u8>>,
        finish: fn(&str, Done) -> Result<T>,
    ) -> Pending<'_, T> {
        Pending {
            client: self,
            job: Job::Get {
                key: self.full_key(key),
                payload: payload.map(ZBytes::from),
                columnar: false,
            },
            finish,
        }
    }

    /// A columnar solve: the K problems of `problems` in one `.npz` (encoding
    /// `application/x-npz`), answered with their wrenches, residuals and status codes
    /// (`schemas/columnar.md`). Arrays that do not make a payload (lengths that disagree with K
    /// and n) are `Error::InvalidArgument`, never sent; a bad array the service refuses is
    /// `Error::Service` with its `path` naming the array.
    pub fn solve_columnar(&self, problems: &ColumnarProblems) -> Pending<'_, ColumnarAnswer> {
        let payload = problems.to_npz().map_err(Error::InvalidArgument);
        let mut pending = self.pending("solve", payload, |key, done| match done {
            Done::Answer(Ok(bytes)) => ColumnarAnswer::from_npz(&bytes.to_bytes())
                .map_err(|e| Error::BadReply(format!("{key}: {e}"))),
            Done::Answer(Err(body)) => Err(Error::Service(body)),
            Done::Alive(_) => unreachable!("a get yields an answer"),
        });
        if let Job::Get { columnar, .. } = &mut pending.job {
            *columnar = true;
        }
        pending
    }

    /// Send `payload` (JSON bytes, sent as they are) to `key`, with retries.
    ///
    /// `Ok(Ok(bytes))`: the reply; `Ok(Err(body))`: the service's error reply; `Err(_)`: no
    /// answer (timeout, no service, transport failure) after every retry, or an invalid key.
    pub fn query_raw(&self, key: &str, payload: &[u8]) -> Pending<'_, Answer> {
        self.pending(key, Ok(payload.to_vec()), |_, done| match done {
            Done::Answer(answer) => Ok(answer.map(|bytes| bytes.to_bytes().into_owned())),
            Done::Alive(_) => unreachable!("a get yields an answer"),
        })
    }

    /// Send a JSON value and parse the reply as JSON; an error reply becomes `Error::Service`.
    pub fn query_json(&self, key: &str, request: &Value) -> Pending<'_, Value> {
        self.typed(key, request)
    }

    fn typed<Q: Serialize + ?Sized, R: DeserializeOwned>(
        &self,
        key: &str,
        request: &Q,
    ) -> Pending<'_, R> {
        let payload = serde_json::to_vec(request)
            .map_err(|e| Error::InvalidArgument(format!("request does not serialise: {e}")));
        self.pending(key, payload, |key, done| match done {
            Done::Answer(Ok(bytes)) => serde_json::from_slice(&bytes.to_bytes())
                .map_err(|e| Error::BadReply(format!("{key}: {e}"))),
            Done::Answer(Err(body)) => Err(Error::Service(body)),
            Done::Alive(_) => unreachable!("a get yields an answer"),
        })
    }

    /// Optimal force distribution for one problem.
    pub fn solve(&self, request: &SolveRequest) -> Pending<'_, SolveReply> {
        self.typed("solve", request)
    }

    /// A batch: one result per request, in order (one bad item never fails the others).
    pub fn solve_batch(
        &self,
        requests: &[SolveRequest],
    ) -> Pending<'_, Vec<std::result::Result<SolveReply, ErrorBody>>> {
        let payload = serde_json::to_vec(requests)
            .map_err(|e| Error::InvalidArgument(format!("batch does not serialise: {e}")));
        self.pending("solve", payload, |key, done| {
            let bytes = match done {
                Done::Answer(Ok(bytes)) => bytes,
                Done::Answer(Err(body)) => return Err(Error::Service(body)),
                Done::Alive(_) => unreachable!("a get yields an answer"),
            };
            let items: Vec<Value> = serde_json::from_slice(&bytes.to_bytes())
                .map_err(|e| Error::BadReply(format!("{key}: {e}")))?;
            items
                .into_iter()
                .map(
                    |item| match serde_json::from_value::<ErrorReply>(item.clone()) {
                        Ok(ErrorReply { error }) => Ok(Err(error)),
                        Err(_) => serde_json::from_value::<SolveReply>(item)
                            .map(Ok)
                            .map_err(|e| Error::BadReply(format!("{key}: batch item: {e}"))),
                    },
                )
                .collect()
        })
    }

    /// Co-/counter-active split of measured wrenches.
    pub fn decompose(&self, request: &DecomposeRequest) -> Pending<'_, DecomposeReply> {
        self.typed("decompose", request)
    }

    /// Version, schema version, solvers, limits of the instance that answers.
    pub fn info(&self) -> Pending<'_, InfoReply> {
        self.typed("info", &serde_json::json!({}))
    }

    /// Instance ids of the live service instances (their liveliness tokens
    /// `<prefix>/alive/<instance-id>`), sorted.
    pub fn alive_instances(&self) -> Pending<'_, Vec<String>> {
        Pending {
            client: self,
            job: Job::Alive,
            finish: |_, done| match done {
                Done::Alive(ids) => Ok(ids),
                Done::Answer(_) => unreachable!("a liveliness get yields ids"),
            },
        }
    }

    /// Close the session (also done on drop).
    ///
    /// # Errors
    ///
    /// `Error::Transport` if Zenoh fails to close the session.
    pub fn close(self) -> Result<()> {
        self.session
            .close()
            .wait()
            .map_err(|e| transport("close", e))
    }

    fn get_request<'a, 'k: 'a>(
        &'a self,
        key: &KeyExpr<'k>,
        payload: &ZBytes,
        columnar: bool,
    ) -> zenoh::session::SessionGetBuilder<'a, 'k, zenoh::handlers::DefaultHandler> {
        let encoding = if columnar {
            Encoding::from(NPZ_ENCODING)
        } else {
            Encoding::APPLICATION_JSON
        };
        self.session
            .get(key.clone())
            .payload(payload.clone()) // shares the bytes (a retry sends them again)
            .encoding(encoding)
            .target(QueryTarget::BestMatching)
            .consolidation(ConsolidationMode::None)
            .timeout(self.config.timeout)
    }

    fn get_blocking(&self, key: &str, payload: &ZBytes, columnar: bool) -> Result<Received> {
        let key_expr = key_expr(key)?;
        let mut attempt = 0;
        loop {
            match self.attempt_blocking(key, &key_expr, payload, columnar) {
                Err(e) if retryable(&e) && attempt < self.config.retries => {
                    std::thread::sleep(self.config.backoff * 2u32.pow(attempt));
                    attempt += 1;
                }
                other => return other,
            }
        }
    }

    async fn get_async(&self, key: &str, payload: &ZBytes, columnar: bool) -> Result<Received> {
        let key_expr = key_expr(key)?;
        let mut attempt = 0;
        loop {
            match self.attempt_async(key, &key_expr, payload, columnar).await {
                Err(e) if retryable(&e) && attempt < self.config.retries => {
                    sleep(self.config.backoff * 2u32.pow(attempt)).await;
                    attempt += 1;
                }
                other => return other,
            }
        }
    }

    fn attempt_blocking(
        &self,
        key: &str,
        key_expr: &KeyExpr<'_>,
        payload: &ZBytes,
        columnar: bool,
    ) -> Result<Received> {
        let mut attempt = Attempt::new(key);
        let replies: FifoChannelHandler<Reply> = self
            .get_request(key_expr, payload, columnar)
            .wait()
            .map_err(|e| transport(&format!("query {key}"), e))?;
        // The channel ends when the query is final (every replier done, or the timeout).
        while let Ok(reply) = replies.recv() {
            if let Some(answer) = attempt.take(&reply) {
                return Ok(answer);
            }
        }
        Err(attempt.failure(self.config.timeout))
    }

    async fn attempt_async(
        &self,
        key: &str,
        key_expr: &KeyExpr<'_>,
        payload: &ZBytes,
        columnar: bool,
    ) -> Result<Received> {
        let mut attempt = Attempt::new(key);
        let replies: FifoChannelHandler<Reply> = self
            .get_request(key_expr, payload, columnar)
            .await
            .map_err(|e| transport(&format!("query {key}"), e))?;
        while let Ok(reply) = replies.recv_async().await {
            if let Some(answer) = attempt.take(&reply) {
                return Ok(answer);
            }
        }
        Err(attempt.failure(self.config.timeout))
    }

    fn liveliness_pattern(&self) -> String {
        format!("{}/alive/*", self.config.prefix)
    }

    fn alive_blocking(&self) -> Result<Vec<String>> {
        let pattern = self.liveliness_pattern();
        let replies = self
            .session
            .liveliness()
            .get(key_expr(&pattern)?)
            .timeout(self.config.timeout)
            .wait()
            .map_err(|e| transport("liveliness get", e))?;
        let mut ids = Vec::new();
        while let Ok(reply) = replies.recv() {
            ids.extend(instance_id(&reply));
        }
        Ok(sorted(ids))
    }

    async fn alive_async(&self) -> Result<Vec<String>> {
        let pattern = self.liveliness_pattern();
        let replies = self
            .session
            .liveliness()
            .get(key_expr(&pattern)?)
            .timeout(self.config.timeout)
            .await
            .map_err(|e| transport("liveliness get", e))?;
        let mut ids = Vec::new();
        while let Ok(reply) = replies.recv_async().await {
            ids.extend(instance_id(&reply));
        }
        Ok(sorted(ids))
    }
}

/// The instance id of a liveliness reply (the last chunk of its key).
fn instance_id(reply: &Reply) -> Option<String> {
    let sample = reply.result().ok()?;
    sample
        .key_expr()
        .as_str()
        .rsplit('/')
        .next()
        .map(str::to_owned)
}

fn sorted(mut ids: Vec<String>) -> Vec<String> {
    ids.sort();
    ids.dedup();
    ids
}
