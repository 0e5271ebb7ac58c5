//! MAVLink endpoint strings in the words pymavlink and rust-mavlink use (pure parsing):
//!
//! * `udpin:HOST:PORT` — bind HOST:PORT and answer the autopilot that sends to it (PX4 SITL's
//!   onboard link sends to UDP 14540: `udpin:0.0.0.0:14540`, the default);
//! * `udpout:HOST:PORT` — send to HOST:PORT from an ephemeral port, and hear the answers there;
//! * `serial:/dev/ttyX:BAUD` — a UART (a companion on PX4's TELEM2: `serial:/dev/ttyS1:921600`).

use std::net::SocketAddr;
use std::str::FromStr;

/// The endpoint words this parser knows, for error messages.
pub const EXPECTED: &str =
    "udpin:HOST:PORT (e.g. udpin:0.0.0.0:14540), udpout:HOST:PORT or serial:/dev/ttyX:BAUD";

/// A string that is not an endpoint.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("bad MAVLink endpoint {input:?}: {reason} (expected {EXPECTED})")]
pub struct EndpointError {
    /// The string given.
    pub input: String,
    /// What is wrong with it.
    pub reason: String,
}

/// A parsed endpoint.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// Bind this address; the peer is the autopilot that sends to it.
    UdpIn(SocketAddr),
    /// Send to this `host:port` (resolved when opened) from an ephemeral port.
    UdpOut(String),
    /// A serial device at a line rate (`serial:/dev/ttyX:BAUD`).
    Serial {
        /// The device.
        path: String,
        /// The line rate, bit/s.
        baud: u32,
    },
}

impl FromStr for Endpoint {
    type Err = EndpointError;

    fn from_str(s: &str) -> Result<Self, EndpointError> {
        let bad = |reason: String| EndpointError {
            input: s.to_string(),
            reason,
        };
        let (scheme, rest) = s.split_once(':').ok_or_else(|| bad("no scheme".into()))?;
        match scheme {
            "udpin" => rest
                .parse::<SocketAddr>()
                .map(Endpoint::UdpIn)
                .map_err(|_| bad(format!("{rest:?} is not an IP address and port"))),
            "udpout" => match rest.rsplit_once(':') {
                Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => {
                    Ok(Endpoint::UdpOut(rest.to_string()))
                }
                _ => Err(bad(format!("{rest:?} is not HOST:PORT"))),
            },
            "serial" => {
                let (path, baud) = rest
                    .rsplit_once(':')
                    .ok_or_else(|| bad(format!("{rest:?} has no :BAUD")))?;
                let baud: u32 = baud
                    .parse()
                    .map_err(|_| bad(format!("baud {baud:?} is not a number")))?;
                if path.is_empty() {
                    return Err(bad("empty device path".into()));
                }
                if !(1_200..=4_000_000).contains(&baud) {
                    return Err(bad(format!("baud {baud} is outside [1200, 4000000]")));
                }
                Ok(Endpoint::Serial {
                    path: path.to_string(),
                    baud,
                })
            }
            "udp-listen" | "udp" | "udpbcast" | "tcp" | "tcpin" => Err(bad(format!(
                "{scheme:?} is not supported (the old udp-listen:/udp: words are now udpin:/udpout:)"
            ))),
            other => Err(bad(format!("unknown scheme {other:?}"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_words_parse() {
        assert_eq!(
            "udpin:0.0.0.0:14540".parse::<Endpoint>().unwrap(),
            Endpoint::UdpIn(([0, 0, 0, 0], 14540).into())
        );
        assert_eq!(
            "udpout:localhost:14580".parse::<Endpoint>().unwrap(),
            Endpoint::UdpOut("localhost:14580".into())
        );
        assert_eq!(
            "serial:/dev/ttyS1:921600".parse::<Endpoint>().unwrap(),
            Endpoint::Serial {
                path: "/dev/ttyS1".into(),
                baud: 921_600
            }
        );
    }

    #[test]
    fn bad_strings_say_what_is_wrong() {
        for (bad, why) in [
            ("udpin:0.0.0.0", "not an IP address and port"),
            ("udpout:host", "not HOST:PORT"),
            ("udpout::5", "not HOST:PORT"),
            ("serial:/dev/ttyS1", "no :BAUD"),
            ("serial:/dev/ttyS1:fast", "not a number"),
            ("serial::921600", "empty device path"),
            ("serial:/dev/ttyS1:5", "outside"),
            ("udp-listen:0.0.0.0:14540", "now udpin:/udpout:"),
            ("udp:1.2.3.4:5", "now udpin:/udpout:"),
            ("14540", "no scheme"),
            ("ftp:x", "unknown scheme"),
        ] {
            let e = bad.parse::<Endpoint>().unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains(why), "{bad}: {e}");
        }
    }
}
