//! `allocsvc-query [--connect EP]... [--prefix P] [--timeout-ms N] [--retries N] KEY < request.json`
//!
//! Sends stdin, byte for byte, to `<prefix>/KEY` and prints the reply JSON on stdout (exit 0), or
//! the error JSON `{"error": {"code", "message", ...}}` on stdout with a non-zero exit:
//! 1 the service's error reply, 2 usage or an invalid argument (a KEY that is not a key
//! expression, an endpoint that is not one), 3 no answer (timeout, no service), 4 transport or a
//! reply that is not the contract's JSON. `--connect` defaults to `$ALLOCSVC_CONNECT`, then
//! tcp/127.0.0.1:7447.

use std::io::{Read, Write};
use std::process::ExitCode;
use std::time::Duration;

use allocsvc_client::{Client, ClientConfig, Error, Wait, DEFAULT_ENDPOINT};

const USAGE: &str = "usage: allocsvc-query [--connect EP]... [--prefix P] [--timeout-ms N] \
                     [--retries N] KEY < request.json";

fn usage(message: &str) -> ExitCode {
    eprintln!("allocsvc-query: {message}\n{USAGE}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let mut config = ClientConfig::default();
    config.connect.clear();
    let mut key: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f.to_owned(), Some(v.to_owned())),
            _ => (arg.clone(), None),
        };
        let mut value = |name: &str| {
            inline
                .clone()
                .or_else(|| args.next())
                .ok_or(name.to_owned())
        };
        match flag.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                return ExitCode::SUCCESS;
            }
            "--connect" | "-e" => match value("--connect") {
                Ok(v) => config.connect.push(v),
                Err(n) => return usage(&format!("{n} needs a value")),
            },
            "--prefix" => match value("--prefix") {
                Ok(v) => config.prefix = v.trim_matches('/').to_owned(),
                Err(n) => return usage(&format!("{n} needs a value")),
            },
            "--timeout-ms" => match value("--timeout-ms").map(|v| v.parse::<u64>()) {
                Ok(Ok(ms)) if ms > 0 => config.timeout = Duration::from_millis(ms),
                _ => return usage("--timeout-ms needs a positive integer"),
            },
            "--retries" => match value("--retries").map(|v| v.parse::<u32>()) {
                Ok(Ok(n)) => config.retries = n,
                _ => return usage("--retries needs an integer >= 0"),
            },
            other if other.starts_with('-') && other.len() > 1 => {
                return usage(&format!("unknown option {other}"))
            }
            _ if key.is_none() => key = Some(arg),
            _ => return usage("exactly one KEY"),
        }
    }
    let Some(key) = key else {
        return usage("KEY is missing (solve, decompose, info, ...)");
    };
    if config.connect.is_empty() {
        config.connect.push(
            std::env::var("ALLOCSVC_CONNECT").unwrap_or_else(|_| DEFAULT_ENDPOINT.to_owned()),
        );
    }
    let mut payload = Vec::new();
    if let Err(e) = std::io::stdin().read_to_end(&mut payload) {
        return usage(&format!("cannot read stdin: {e}"));
    }
    let result = Client::open(config)
        .wait()
        .and_then(|client| client.query_raw(&key, &payload).wait());
    let mut out = std::io::stdout().lock();
    let code = match result {
        Ok(Ok(reply)) => {
            let _ = out.write_all(&reply);
            0
        }
        Ok(Err(body)) => {
            let _ = out.write_all(Error::Service(body).to_json().to_string().as_bytes());
            1
        }
        Err(e) => {
            eprintln!("allocsvc-query: {e}");
            let _ = out.write_all(e.to_json().to_string().as_bytes());
            match e {
                Error::Service(_) => 1,
                Error::InvalidArgument(_) => 2,
                Error::Timeout(_) | Error::NoService(_) => 3,
                _ => 4,
            }
        }
    };
    let _ = out.write_all(b"\n");
    let _ = out.flush();
    ExitCode::from(code)
}
