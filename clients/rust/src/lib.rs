//! Rust client for allocsvc, the optimal force-distribution service (wire contract v1).
//!
//! ```no_run
//! use allocsvc_client::{Arm, Client, Load, SolveRequest};
//! let client = Client::connect("tcp/127.0.0.1:7447")?;
//! let request = SolveRequest {
//!     load: Load { mass: Some(10.0), inertia: Some([[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]), ..Default::default() },
//!     arms: vec![Arm::at("left", [0.3, 0.0, 0.0]), Arm::at("right", [-0.3, 0.0, 0.0])],
//!     ..Default::default()
//! };
//! let reply = client.solve(&request)?;
//! println!("{} takes {:?} N", reply.arms[0].name, reply.arms[0].force);
//! # Ok::<(), allocsvc_client::Error>(())
//! ```

pub mod client;
pub mod error;
pub mod types;
pub mod vectors;

pub use client::{Answer, Client, ClientConfig, DEFAULT_ENDPOINT, DEFAULT_PREFIX};
pub use error::{Error, Result};
pub use types::*;
