//! The client against a live service, blocking and async: `ALLOCSVC_CONNECT` names its endpoint
//! (tests/clients sets it; without it these tests fail, they are not skipped).

use std::time::{Duration, Instant};

use allocsvc_client::{Arm, Client, ClientConfig, Cost, Error, Load, SolveRequest, Wait};

fn config(retries: u32) -> ClientConfig {
    let endpoint = std::env::var("ALLOCSVC_CONNECT").expect("ALLOCSVC_CONNECT names a service");
    let mut config = ClientConfig::new(&endpoint);
    config.retries = retries;
    config
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("a tokio runtime")
}

/// The paper's 6-D example: two arms at the CoM, C_1 = I, C_2 = 2 I.
fn paper_example() -> SolveRequest {
    let mut a = Arm::at("a", [0.0; 3]);
    a.cost = Some(Cost::Weight(1.0));
    let mut b = Arm::at("b", [0.0; 3]);
    b.cost = Some(Cost::Weight(2.0));
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    SolveRequest::new(Load::new(10.0, identity), vec![a, b])
}

const INVALID_KEYS: [(&str, &str); 3] = [
    ("a//b", "empty chunks"),
    ("allocsvc/solve?x=1", "forbidden characters"),
    ("allocsvc/", "trailing slashes"),
];

fn assert_refused_at_once(key: &str, rule: &str, started: Instant, result: Result<(), Error>) {
    match result {
        Err(Error::InvalidArgument(message)) => {
            assert!(message.contains(rule) && message.contains(key), "{message}");
            assert!(
                !message.contains(".rs:") && !message.contains(".cargo"),
                "{message}"
            );
        }
        other => panic!("{key}: expected InvalidArgument, got {other:?}"),
    }
    // With 4 retries a retried failure sleeps 0.1 + 0.2 + 0.4 + 0.8 s.
    assert!(
        started.elapsed() < Duration::from_millis(1500),
        "{key}: as if retried"
    );
}

#[test]
fn blocking_invalid_keys_are_refused_at_once() {
    let client = Client::open(config(4)).wait().expect("open");
    for (key, rule) in INVALID_KEYS {
        let started = Instant::now();
        let result = client.query_raw(key, b"{}").wait().map(drop);
        assert_refused_at_once(key, rule, started, result);
    }
}

#[test]
fn async_solve_and_invalid_keys() {
    runtime().block_on(async {
        let client = Client::open(config(4)).await.expect("open");
        let reply = client.solve(&paper_example()).await.expect("solve");
        assert!((reply.arms[0].force[2] - 98.1 * 2.0 / 3.0).abs() < 1e-9);
        assert!((reply.arms[1].force[2] - 98.1 / 3.0).abs() < 1e-9);
        for (key, rule) in INVALID_KEYS {
            let started = Instant::now();
            let result = client.query_raw(key, b"{}").await.map(drop);
            assert_refused_at_once(key, rule, started, result);
        }
        match client
            .query_json("solve", &serde_json::json!({"load": {}}))
            .await
        {
            Err(Error::Service(body)) => assert_eq!(body.code.as_str(), "invalid_request"),
            other => panic!("expected invalid_request, got {other:?}"),
        }
        assert!(!client.alive_instances().await.expect("alive").is_empty());
        client.close().expect("close");
    });
}

#[test]
fn async_open_says_what_is_wrong_with_an_endpoint() {
    runtime().block_on(async {
        match Client::connect("foo").await {
            Err(Error::InvalidArgument(message)) => {
                assert!(
                    message.contains("expected <protocol>/<address>"),
                    "{message}"
                );
            }
            other => panic!("expected InvalidArgument, got {:?}", other.map(drop)),
        }
    });
}
