//! The client against a live service, blocking and async: `ALLOCSVC_CONNECT` names its endpoint
//! (tests/clients sets it; without it these tests fail, they are not skipped).

use std::time::{Duration, Instant};

use allocsvc_client::{
    Arm, Client, ClientConfig, ColumnarProblems, Cost, Error, Load, SolveRequest, Wait,
};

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

/// K copies of the paper's example as columnar arrays: both arms at the CoM, C_1 = I,
/// C_2 = 2 I, h = [0, 0, 98.1 k, 1, 0, 0] for problem k (k = 1..K).
fn paper_columns(count: usize) -> ColumnarProblems {
    let mut required_wrench = Vec::new();
    for k in 1..=count {
        required_wrench.extend([0.0, 0.0, 98.1 * k as f64, 1.0, 0.0, 0.0]);
    }
    let costs = [[1.0; 6], [2.0; 6]].concat();
    let mut problems = ColumnarProblems::new(
        2,
        vec![0.0; count * 2 * 3],
        vec![0.0; count * 3],
        required_wrench,
    );
    problems.cost_diagonal = Some(costs.repeat(count));
    problems
}

#[test]
fn columnar_solve_and_refusals() {
    let client = Client::open(config(0)).wait().expect("open");
    let problems = paper_columns(3);
    let answer = client
        .solve_columnar(&problems)
        .wait()
        .expect("columnar solve");
    assert_eq!((answer.arms, answer.status.clone()), (2, vec![0, 0, 0]));
    for k in 0..3 {
        let h = &problems.required_wrench[6 * k..6 * k + 6];
        for (arm, share) in [(0, 2.0 / 3.0), (1, 1.0 / 3.0)] {
            let wrench = &answer.wrenches[12 * k + 6 * arm..12 * k + 6 * arm + 6];
            for (got, want) in wrench.iter().zip(h) {
                assert!(
                    (got - share * want).abs() < 1e-9 * (1.0 + want.abs()),
                    "{wrench:?}"
                );
            }
        }
        assert!(answer.residual[k] < 1e-9, "{:?}", answer.residual);
    }
    let mut zero_cost = problems.clone();
    zero_cost.cost_diagonal.as_mut().expect("costs")[7] = 0.0;
    match client.solve_columnar(&zero_cost).wait() {
        Err(Error::Service(body)) => {
            assert_eq!(body.code.as_str(), "invalid_request");
            assert_eq!(body.path.as_deref(), Some("/cost_diagonal"));
        }
        other => panic!("expected invalid_request, got {other:?}"),
    }
    let mut short = problems;
    short.required_wrench.pop();
    match client.solve_columnar(&short).wait() {
        Err(Error::InvalidArgument(message)) => {
            assert!(message.contains("required_wrench"), "{message}")
        }
        other => panic!("expected InvalidArgument, got {other:?}"),
    }
}
