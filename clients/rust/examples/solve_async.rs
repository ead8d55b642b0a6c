//! The same two arms from async code: a batch of loads of 5, 10 and 20 kg, and `info`.
//!
//! `cargo run --example solve_async -- [ENDPOINT]` (default tcp/127.0.0.1:7447). The client
//! needs no particular executor; this example uses tokio, as Zenoh's own examples do.
use allocsvc_client::{Arm, Client, Load, SolveRequest};

#[tokio::main]
async fn main() -> allocsvc_client::Result<()> {
    let endpoint = std::env::args().nth(1);
    let client = Client::connect(endpoint.as_deref().unwrap_or("tcp/127.0.0.1:7447")).await?;
    let info = client.info().await?;
    println!(
        "{} {} on {} serves {:?}",
        info.name, info.version, info.instance_id, info.keys
    );
    let arms = vec![
        Arm::at("left", [0.3, 0.0, 0.0]),
        Arm::at("right", [-0.3, 0.0, 0.0]),
    ];
    let requests: Vec<SolveRequest> = [5.0, 10.0, 20.0]
        .into_iter()
        .map(|mass| {
            SolveRequest::new(
                Load::new(mass, [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]),
                arms.clone(),
            )
        })
        .collect();
    for (request, item) in requests.iter().zip(client.solve_batch(&requests).await?) {
        match item {
            Ok(reply) => println!(
                "{} kg: left lifts {:.3} N",
                request.load.mass.unwrap_or_default(),
                reply.arms[0].force[2]
            ),
            Err(error) => println!("refused: {} {}", error.code, error.message),
        }
    }
    client.close()
}
