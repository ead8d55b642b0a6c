//! The README's Rust example: `cargo run --release --example solve -- tcp/127.0.0.1:7447`.
use allocsvc_client::{Arm, Client, Load, SolveRequest};

fn main() -> Result<(), allocsvc_client::Error> {
    let endpoint = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "tcp/127.0.0.1:7447".into());
    let client = Client::connect(&endpoint)?;
    let load = Load {
        mass: Some(10.0),
        inertia: Some([[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]),
        ..Default::default()
    };
    let request = SolveRequest {
        load,
        arms: vec![
            Arm::at("left", [0.3, 0.0, 0.0]),
            Arm::at("right", [-0.3, 0.0, 0.0]),
        ],
        ..Default::default()
    };
    let reply = client.solve(&request)?;
    for arm in &reply.arms {
        println!(
            "{} force {:?} N torque {:?} N m",
            arm.name, arm.force, arm.torque
        );
    }
    Ok(())
}
