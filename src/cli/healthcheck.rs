//! `hexguard healthcheck`: probe a running service's `/healthz` (or `/readyz`) over plain
//! HTTP/1.1 with the standard library alone, so a container image needs no curl. Exit 0 on
//! 200, 1 on any other answer or none within the timeout.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::ExitCode;
use std::time::Duration;

use clap::Args;

#[derive(Args)]
pub struct HealthcheckArgs {
    /// The service's address (as `serve --addr`; an unspecified address such as 0.0.0.0 is
    /// probed on loopback).
    #[arg(long, env = "HEXGUARD_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Probe readiness (`/readyz`: 503 while saturated or stopping) instead of liveness.
    #[arg(long)]
    pub ready: bool,
    /// Give up after this long (s, 0.1 to 60).
    #[arg(long, default_value_t = 3.0, value_parser = crate::number_in(0.1, 60.0))]
    pub timeout_s: f64,
}

pub fn run(args: &HealthcheckArgs) -> ExitCode {
    let path = if args.ready { "/readyz" } else { "/healthz" };
    let timeout = Duration::from_secs_f64(args.timeout_s);
    match probe(target(args.addr), path, timeout) {
        Ok(200) => ExitCode::SUCCESS,
        Ok(status) => {
            eprintln!("unhealthy: GET {path} answered {status}");
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("unhealthy: GET {path} on {}: {e}", target(args.addr));
            ExitCode::from(1)
        }
    }
}

/// Where to connect: the bind address, or loopback for a wildcard bind.
fn target(addr: SocketAddr) -> SocketAddr {
    let mut t = addr;
    if addr.ip().is_unspecified() {
        t.set_ip(match addr {
            SocketAddr::V4(_) => std::net::Ipv4Addr::LOCALHOST.into(),
            SocketAddr::V6(_) => std::net::Ipv6Addr::LOCALHOST.into(),
        });
    }
    t
}

/// The status code of `GET path`.
fn probe(addr: SocketAddr, path: &str, timeout: Duration) -> std::io::Result<u16> {
    let mut s = TcpStream::connect_timeout(&addr, timeout)?;
    s.set_read_timeout(Some(timeout))?;
    s.set_write_timeout(Some(timeout))?;
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nUser-Agent: hexguard-healthcheck\r\n\r\n"
    )?;
    let mut head = [0u8; 64];
    let mut n = 0;
    while n < 12 {
        match s.read(&mut head[n..])? {
            0 => break,
            k => n += k,
        }
    }
    status_of(&head[..n]).ok_or_else(|| std::io::Error::other("not an HTTP answer"))
}

/// The code of an `HTTP/1.x NNN` status line.
fn status_of(head: &[u8]) -> Option<u16> {
    let text = std::str::from_utf8(head.get(..12)?).ok()?;
    let code = text.strip_prefix("HTTP/1.")?.get(2..5)?;
    code.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_lines() {
        assert_eq!(status_of(b"HTTP/1.1 200 OK\r\n"), Some(200));
        assert_eq!(status_of(b"HTTP/1.0 503 Service"), Some(503));
        assert_eq!(status_of(b"SSH-2.0-OpenSSH"), None);
        assert_eq!(status_of(b"HTTP/1.1"), None);
    }

    #[test]
    fn wildcard_binds_are_probed_on_loopback() {
        let a: SocketAddr = "0.0.0.0:8080".parse().unwrap();
        assert_eq!(target(a), "127.0.0.1:8080".parse().unwrap());
        let b: SocketAddr = "10.1.2.3:9000".parse().unwrap();
        assert_eq!(target(b), b);
    }
}
