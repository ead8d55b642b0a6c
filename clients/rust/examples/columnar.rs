//! A columnar batch end to end: K two-arm problems in one `.npz`, solved by the service.
//!
//! `cargo run --release --example columnar -- [ENDPOINT] [K] [ROUNDS]` (defaults
//! tcp/127.0.0.1:7447, 100000, 7). Prints one JSON line: K, the payload's size and the wall
//! time of each round [s] (after one unmeasured call), so a benchmark can read it.
use std::time::Instant;

use allocsvc_client::{Client, ColumnarProblems, Wait};

/// K problems with two arms, the same for every run: grapples either side of the CoM, a payload
/// of 1–11 kg hanging from them, costs in [1, 2).
fn problems(count: usize) -> ColumnarProblems {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut uniform = move || {
        // xorshift64*: a fixed sequence, no dependency
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut columns = ColumnarProblems::new(
        2,
        Vec::with_capacity(count * 6),
        Vec::with_capacity(count * 3),
        Vec::with_capacity(count * 6),
    );
    columns.cost_diagonal = Some(Vec::with_capacity(count * 12));
    let costs = columns.cost_diagonal.as_mut().expect("costs");
    for _ in 0..count {
        let half_span = 0.2 + 0.3 * uniform();
        columns
            .grapple_positions
            .extend([half_span, 0.0, 0.0, -half_span, 0.0, 0.0]);
        columns
            .com
            .extend([0.1 * uniform() - 0.05, 0.1 * uniform() - 0.05, 0.0]);
        let weight = 9.81 * (1.0 + 10.0 * uniform());
        columns
            .required_wrench
            .extend([0.0, 0.0, weight, 0.0, 0.0, 0.0]);
        costs.extend((0..12).map(|_| 1.0 + uniform()));
    }
    columns
}

fn main() -> allocsvc_client::Result<()> {
    let mut args = std::env::args().skip(1);
    let endpoint = args
        .next()
        .unwrap_or_else(|| "tcp/127.0.0.1:7447".to_owned());
    let count: usize = args.next().map_or(100_000, |k| k.parse().expect("K"));
    let rounds: usize = args.next().map_or(7, |r| r.parse().expect("ROUNDS"));
    let mut config = allocsvc_client::ClientConfig::new(&endpoint);
    config.timeout = std::time::Duration::from_secs(120);
    let client = Client::open(config).wait()?;
    let columns = problems(count);
    let payload_bytes = columns
        .to_npz()
        .map_err(allocsvc_client::Error::InvalidArgument)?
        .len();
    client.solve_columnar(&columns).wait()?; // the first call may meet the kernel's warm-up
    let mut seconds = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let started = Instant::now();
        let answer = client.solve_columnar(&columns).wait()?;
        seconds.push(started.elapsed().as_secs_f64());
        assert_eq!(answer.status.len(), count);
        assert!(
            answer.status.iter().all(|&s| s == 0),
            "not every problem optimal"
        );
    }
    let listed: Vec<String> = seconds.iter().map(|s| format!("{s:.6}")).collect();
    println!(
        "{{\"problems\": {count}, \"arms\": 2, \"payload_bytes\": {payload_bytes}, \"seconds\": [{}]}}",
        listed.join(", ")
    );
    client.close()
}
