//! `allocsvc-vectors [--connect EP] [--prefix P] [--dir schemas/vectors] [--label rust] [-v]`
//!
//! Runs the shared vectors against a live service and prints one line per failed case, then
//! `<label>: N passed, M failed` (`, K skipped` for keys the service does not serve). Exit 0
//! only if none failed (and at least one ran). `--connect` defaults to `$ALLOCSVC_CONNECT`.

use std::process::ExitCode;
use std::time::Instant;

#[cfg(test)]
mod live_tests;
mod vectors;

use allocsvc_client::{Client, ClientConfig, Wait, DEFAULT_ENDPOINT};
use vectors::Outcome;

fn main() -> ExitCode {
    let mut connect: Option<String> = std::env::var("ALLOCSVC_CONNECT").ok();
    let mut prefix = std::env::var("ALLOCSVC_PREFIX").unwrap_or_else(|_| "allocsvc".into());
    let mut dir = vectors::default_dir();
    let mut label = "rust".to_owned();
    let mut verbose = false;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--connect" => connect = args.next(),
            "--prefix" => prefix = args.next().unwrap_or_default(),
            "--dir" => dir = args.next().map(Into::into),
            "--label" => label = args.next().unwrap_or_default(),
            "-v" | "--verbose" => verbose = true,
            _ => {
                eprintln!("usage: allocsvc-vectors [--connect EP] [--prefix P] [--dir D] [-v]");
                return ExitCode::from(2);
            }
        }
    }
    let Some(dir) = dir else {
        eprintln!("allocsvc-vectors: no schemas/vectors found; pass --dir or ALLOCSVC_VECTORS");
        return ExitCode::from(2);
    };
    let cases = match vectors::load_cases(&dir) {
        Ok(cases) => cases,
        Err(e) => {
            eprintln!("allocsvc-vectors: {e}");
            return ExitCode::from(2);
        }
    };
    let mut config = ClientConfig::new(connect.as_deref().unwrap_or(DEFAULT_ENDPOINT));
    config.prefix = prefix;
    let client = match Client::open(config).wait() {
        Ok(client) => client,
        Err(e) => {
            eprintln!("allocsvc-vectors: {e}");
            println!("{label}: 0 passed, {} failed", cases.len());
            return ExitCode::FAILURE;
        }
    };
    let started = Instant::now();
    let summary = vectors::run(&client, &cases, |case, outcome| match outcome {
        Outcome::Passed if verbose => println!("PASS {} {}", case.id(), case.description),
        Outcome::Failed(why) => println!("FAIL {} {}: {why}", case.id(), case.description),
        Outcome::Skipped(why) if verbose => println!("SKIP {}: {why}", case.id()),
        _ => {}
    });
    eprintln!(
        "allocsvc-vectors: {} cases in {:.2} s",
        cases.len(),
        started.elapsed().as_secs_f64()
    );
    println!("{label}: {}", summary.line());
    if summary.failed == 0 && summary.passed > 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
