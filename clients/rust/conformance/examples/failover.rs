//! `failover ENDPOINT N [PAUSE_MS]`: N sequential `info` queries with ids 0..N through one
//! client, PAUSE_MS apart; prints `answered <id> by <instance>` per query, then
//! `failover: answered A of N, wrong ids W, instances I1=n1,I2=n2`. Used by tests/clients to kill
//! an instance mid-run: every query must still get exactly one answer (the client retries a
//! query whose instance vanished; a reply of an abandoned attempt is dropped with its channel).
use std::collections::BTreeMap;
use std::time::Duration;

use allocsvc_client::{Client, ClientConfig, Wait};

fn main() {
    let mut args = std::env::args().skip(1);
    let endpoint = args.next().unwrap_or_else(|| "tcp/127.0.0.1:7447".into());
    let n: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(200);
    let pause = Duration::from_millis(args.next().and_then(|s| s.parse().ok()).unwrap_or(10));
    let mut config = ClientConfig::new(&endpoint);
    config.timeout = Duration::from_secs(5);
    config.retries = 5;
    let client = Client::open(config).wait().expect("connect");
    println!(
        "alive before: {:?}",
        client.alive_instances().wait().unwrap_or_default()
    );
    let (mut answered, mut wrong, mut slowest) = (0u64, 0u64, (0u64, 0.0f64));
    let mut by_instance: BTreeMap<String, u64> = BTreeMap::new();
    for id in 0..n {
        let request = serde_json::json!({ "id": id });
        let started = std::time::Instant::now();
        let result = client.query_json("info", &request).wait();
        let ms = started.elapsed().as_secs_f64() * 1e3;
        if ms > slowest.1 {
            slowest = (id, ms);
        }
        match result {
            Ok(reply) => {
                answered += 1;
                if reply["id"] != serde_json::json!(id) {
                    wrong += 1;
                }
                let instance = reply["instance_id"].as_str().unwrap_or("?").to_owned();
                println!("answered {id} by {instance}");
                *by_instance.entry(instance).or_default() += 1;
            }
            Err(e) => println!("unanswered {id}: {e}"),
        }
        std::thread::sleep(pause);
    }
    println!(
        "alive after: {:?}",
        client.alive_instances().wait().unwrap_or_default()
    );
    let spread: Vec<String> = by_instance
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    println!(
        "failover: answered {answered} of {n}, wrong ids {wrong}, instances {}, slowest {} in {:.1} ms",
        spread.join(","),
        slowest.0,
        slowest.1
    );
    std::process::exit(if answered == n && wrong == 0 { 0 } else { 1 });
}
