//! Round-trip latency of sequential queries:
//! `latency ENDPOINT [N] [KEY]` prints p50/p90/p99/max [ms] of N queries (default 300) of KEY
//! (`info`, or `solve`: a two-arm box, cross-checked as every lone request is by default).
use std::time::Instant;

use allocsvc_client::{Client, Wait};

const SOLVE: &str = r#"{"load": {"mass": 10, "inertia": [[0.1,0,0],[0,0.2,0],[0,0,0.3]]},
  "arms": [{"name": "left", "grapple": {"position": [0.3,0,0]}},
           {"name": "right", "grapple": {"position": [-0.3,0,0]}}]}"#;

fn main() {
    let mut args = std::env::args().skip(1);
    let endpoint = args.next().unwrap_or_else(|| "tcp/127.0.0.1:7447".into());
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(300);
    let key = args.next().unwrap_or_else(|| "solve".into());
    let payload = if key == "info" { "{}" } else { SOLVE };
    let client = Client::connect(&endpoint).wait().expect("connect");
    for _ in 0..20 {
        client
            .query_raw(&key, payload.as_bytes())
            .wait()
            .expect("warm-up")
            .expect("reply");
    }
    let mut ms: Vec<f64> = (0..n)
        .map(|_| {
            let t = Instant::now();
            client
                .query_raw(&key, payload.as_bytes())
                .wait()
                .expect("query")
                .expect("reply");
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| ms[((ms.len() - 1) as f64 * p).round() as usize];
    println!(
        "rust {key}: n={n} p50={:.3} p90={:.3} p99={:.3} max={:.3} ms",
        q(0.5),
        q(0.9),
        q(0.99),
        q(1.0)
    );
}
