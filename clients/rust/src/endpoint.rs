//! Endpoints checked before Zenoh sees them, and Zenoh's error texts made fit for users.

use crate::error::{Error, Result};

/// The protocols this build of the client speaks (the crate enables Zenoh's TCP transport only).
const PROTOCOLS: &[&str] = &["tcp"];

/// `Ok(())` if `endpoint` is `<protocol>/<host>:<port>[?<metadata>][#<config>]` with a protocol
/// this client speaks; otherwise `InvalidArgument` saying what is wrong, in words.
pub(crate) fn check_endpoint(endpoint: &str) -> Result<()> {
    let invalid = |why: String| {
        Err(Error::InvalidArgument(format!(
            "endpoint {endpoint:?}: {why}"
        )))
    };
    let Some((protocol, rest)) = endpoint.split_once('/') else {
        return invalid("expected <protocol>/<address>, e.g. tcp/127.0.0.1:7447".into());
    };
    if !PROTOCOLS.contains(&protocol) {
        return invalid(format!(
            "protocol {protocol:?} is not built into this client (it speaks {})",
            PROTOCOLS.join(", ")
        ));
    }
    let address = rest.split(['?', '#']).next().unwrap_or_default();
    let Some((host, port)) = address.rsplit_once(':') else {
        return invalid("expected <host>:<port> after the protocol".into());
    };
    if host.is_empty() || host == "[]" {
        return invalid("the host is empty".into());
    }
    if port.parse::<u16>().is_err() {
        return invalid(format!("port {port:?} is not a number from 0 to 65535"));
    }
    Ok(())
}

/// Zenoh's error text on one line, without the Rust source locations it appends
/// (" at /…/src/x.rs:N.").
pub(crate) fn zenoh_text(error: impl std::fmt::Display) -> String {
    let text = error.to_string();
    let mut kept = String::with_capacity(text.len());
    let mut rest = text.as_str();
    while let Some(i) = rest.find(" at /") {
        kept.push_str(&rest[..i]);
        let tail = &rest[i + 5..];
        // The location runs to the first whitespace; keep it if it is not a source path.
        let end = tail.find(char::is_whitespace).unwrap_or(tail.len());
        let location = &tail[..end];
        if !location.contains(".rs:") {
            kept.push_str(&rest[i..i + 5 + end]);
        }
        rest = &tail[end..];
    }
    kept.push_str(rest);
    kept.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_checked_in_words() {
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        assert!(check_endpoint("tcp/[::1]:7447?rel=1").is_ok());
        assert!(check_endpoint("tcp/localhost:0").is_ok());
        for (endpoint, says) in [
            ("foo", "expected <protocol>/<address>"),
            (
                "udp/1.2.3.4:5",
                "protocol \"udp\" is not built into this client",
            ),
            ("tcp/127.0.0.1", "expected <host>:<port>"),
            ("tcp/:7447", "the host is empty"),
            ("tcp/h:99999", "port \"99999\""),
        ] {
            let message = check_endpoint(endpoint).unwrap_err().to_string();
            assert!(
                message.starts_with("invalid argument: endpoint"),
                "{message}"
            );
            assert!(message.contains(says), "{endpoint}: {message}");
        }
    }

    #[test]
    fn source_locations_are_cut() {
        let text = "Invalid Key Expr `a//b`: empty chunks at /root/.cargo/registry/src/x/zenoh-keyexpr-1.10.2/src/key_expr/borrowed.rs:771.";
        assert_eq!(zenoh_text(text), "Invalid Key Expr `a//b`: empty chunks");
        assert_eq!(zenoh_text("a\n  b at /home"), "a b at /home");
    }
}
