//! Rust client for allocsvc, the optimal force-distribution service (wire contract v1).
//!
//! Every operation returns a [`Pending`] that is resolved as Zenoh's own builders are:
//! `.wait()` blocks the calling thread, `.await` suspends the task (any executor).
//!
//! ```no_run
//! use allocsvc_client::{Arm, Client, Load, SolveRequest, Wait};
//!
//! let client = Client::connect("tcp/127.0.0.1:7447").wait()?;
//! let load = Load::new(10.0, [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]);
//! let arms = vec![Arm::at("left", [0.3, 0.0, 0.0]), Arm::at("right", [-0.3, 0.0, 0.0])];
//! let reply = client.solve(&SolveRequest::new(load, arms)).wait()?;
//! println!("{} takes {:?} N ({})", reply.arms[0].name, reply.arms[0].force, reply.status);
//! # Ok::<(), allocsvc_client::Error>(())
//! ```
//!
//! The same from async code:
//!
//! ```no_run
//! # async fn run(request: allocsvc_client::SolveRequest) -> allocsvc_client::Result<()> {
//! use allocsvc_client::Client;
//!
//! let client = Client::connect("tcp/127.0.0.1:7447").await?;
//! let reply = client.solve(&request).await?;
//! # Ok(()) }
//! ```
//!
//! Errors: [`Error::Service`] carries the service's error reply (code, message, JSON Pointer);
//! the other variants are the client's own (timeout, no service, transport, a reply that is not
//! the contract's, an invalid argument such as a key that is not a key expression). Only a
//! timeout, a missing service and a transport failure are retried.
#![warn(missing_docs)]

mod client;
mod columnar;
mod endpoint;
mod error;
mod npz;
mod sleep;
mod types;

pub use client::{
    Answer, Client, ClientConfig, Opening, Pending, DEFAULT_ENDPOINT, DEFAULT_PREFIX,
};
pub use columnar::{ColumnarAnswer, ColumnarProblems, NPZ_ENCODING};
pub use error::{Error, Result};
pub use types::*;
/// Resolves a [`Pending`] or an [`Opening`] on the calling thread (Zenoh's trait).
pub use zenoh::Wait;
