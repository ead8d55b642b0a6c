//! Two arms share a 10 kg box: each arm's wrench, blocking.
//!
//! `cargo run --example solve -- [ENDPOINT]` (default tcp/127.0.0.1:7447, a running
//! `allocsvc serve`).
use allocsvc_client::{Arm, Client, Load, SolveRequest, Wait};

fn main() -> allocsvc_client::Result<()> {
    let endpoint = std::env::args().nth(1);
    let client = Client::connect(endpoint.as_deref().unwrap_or("tcp/127.0.0.1:7447")).wait()?;
    let load = Load::new(10.0, [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]);
    let arms = vec![
        Arm::at("left", [0.3, 0.0, 0.0]),
        Arm::at("right", [-0.3, 0.0, 0.0]),
    ];
    let reply = client.solve(&SolveRequest::new(load, arms)).wait()?;
    for arm in &reply.arms {
        println!(
            "{} force {:?} N torque {:?} N m",
            arm.name, arm.force, arm.torque
        );
    }
    println!("status {} by {}", reply.status, reply.method);
    client.close()
}
