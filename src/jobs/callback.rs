//! Completion callbacks: a JSON POST to the job's `callback_url`.
//!
//! A minimal HTTP/1.1 client over a tokio `TcpStream`: one request per connection
//! (`Connection: close`), success is any 2xx status line, nothing else of the response is
//! read. Plain `http://` only — the service links no TLS stack; a fleet that needs HTTPS
//! can point the callback at a local forwarding proxy. The URL is the tenant's own, so a
//! deployment that must not let tenants reach internal addresses should filter egress.

use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Bytes read while looking for the status line; a real one is far shorter.
const STATUS_LINE_MAX_BYTES: usize = 8 * 1024;

#[derive(Debug, thiserror::Error)]
pub enum CallbackError {
    #[error("callback URL {url:?}: {reason}")]
    InvalidUrl { url: String, reason: &'static str },
    #[error("connecting to {authority}: {source}")]
    Connect {
        authority: String,
        source: std::io::Error,
    },
    #[error("talking to {authority}: {source}")]
    Io {
        authority: String,
        source: std::io::Error,
    },
    #[error("no answer within {0:?}")]
    Timeout(Duration),
    #[error("not an HTTP response: {0:?}")]
    BadResponse(String),
    #[error("answered HTTP {0}")]
    Status(u16),
}

/// The parts of an `http://host[:port]/path?query` URL a request needs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HttpUrl {
    /// `host:port` as written (for the Host header).
    pub authority: String,
    /// Host without IPv6 brackets, for connecting.
    pub host: String,
    pub port: u16,
    /// Path and query, at least `/`.
    pub target: String,
}

impl HttpUrl {
    pub fn parse(url: &str) -> Result<HttpUrl, CallbackError> {
        let invalid = |reason| CallbackError::InvalidUrl {
            url: url.to_owned(),
            reason,
        };
        let rest = url
            .strip_prefix("http://")
            .ok_or_else(|| invalid("only http:// is supported"))?;
        let rest = rest.split('#').next().unwrap_or(rest);
        let split = rest.find(['/', '?']).unwrap_or(rest.len());
        let (authority, target) = rest.split_at(split);
        if authority.is_empty() {
            return Err(invalid("no host"));
        }
        if authority.contains('@') {
            return Err(invalid("user info is not supported"));
        }
        let target = if target.is_empty() {
            "/".to_owned()
        } else if target.starts_with('?') {
            format!("/{target}")
        } else {
            target.to_owned()
        };
        if target.chars().any(|c| c.is_control() || c == ' ') {
            return Err(invalid("spaces or control characters in the path"));
        }
        let (host, port) = if let Some(bracketed) = authority.strip_prefix('[') {
            let (host, after) = bracketed
                .split_once(']')
                .ok_or_else(|| invalid("unclosed [ in IPv6 host"))?;
            let port = match after.strip_prefix(':') {
                Some(port) => port.parse().map_err(|_| invalid("bad port"))?,
                None if after.is_empty() => 80,
                None => return Err(invalid("junk after IPv6 host")),
            };
            (host.to_owned(), port)
        } else {
            match authority.rsplit_once(':') {
                Some((host, port)) => (
                    host.to_owned(),
                    port.parse().map_err(|_| invalid("bad port"))?,
                ),
                None => (authority.to_owned(), 80),
            }
        };
        if host.is_empty() {
            return Err(invalid("no host"));
        }
        Ok(HttpUrl {
            authority: authority.to_owned(),
            host,
            port,
            target,
        })
    }
}

/// POSTs `body` (JSON) to `url`; `Ok(status)` for a 2xx answer, otherwise the reason.
/// The whole exchange, connect included, is bounded by `timeout`.
pub async fn post_json(url: &str, body: &[u8], timeout: Duration) -> Result<u16, CallbackError> {
    let parsed = HttpUrl::parse(url)?;
    match tokio::time::timeout(timeout, exchange(&parsed, body)).await {
        Ok(outcome) => outcome,
        Err(_) => Err(CallbackError::Timeout(timeout)),
    }
}

async fn exchange(url: &HttpUrl, body: &[u8]) -> Result<u16, CallbackError> {
    let io_err = |source| CallbackError::Io {
        authority: url.authority.clone(),
        source,
    };
    let mut stream = TcpStream::connect((url.host.as_str(), url.port))
        .await
        .map_err(|source| CallbackError::Connect {
            authority: url.authority.clone(),
            source,
        })?;
    let head = format!(
        "POST {} HTTP/1.1\r\nHost: {}\r\nUser-Agent: ecoroute/{}\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        url.target,
        url.authority,
        env!("CARGO_PKG_VERSION"),
        body.len()
    );
    stream.write_all(head.as_bytes()).await.map_err(io_err)?;
    stream.write_all(body).await.map_err(io_err)?;
    stream.flush().await.map_err(io_err)?;

    let mut received = Vec::with_capacity(256);
    let mut buf = [0u8; 1024];
    let line_end = loop {
        if let Some(pos) = received.windows(2).position(|w| w == b"\r\n") {
            break pos;
        }
        if received.len() >= STATUS_LINE_MAX_BYTES {
            return Err(CallbackError::BadResponse(
                "status line longer than 8 KiB".into(),
            ));
        }
        let n = stream.read(&mut buf).await.map_err(io_err)?;
        if n == 0 {
            return Err(CallbackError::BadResponse(format!(
                "connection closed after {} bytes",
                received.len()
            )));
        }
        received.extend_from_slice(&buf[..n]);
    };
    let line = String::from_utf8_lossy(&received[..line_end]).into_owned();
    let status = parse_status_line(&line)?;
    if (200..300).contains(&status) {
        Ok(status)
    } else {
        Err(CallbackError::Status(status))
    }
}

fn parse_status_line(line: &str) -> Result<u16, CallbackError> {
    let mut parts = line.splitn(3, ' ');
    let version = parts.next().unwrap_or("");
    let code = parts.next().unwrap_or("");
    if !version.starts_with("HTTP/1.") || code.len() != 3 {
        return Err(CallbackError::BadResponse(line.to_owned()));
    }
    code.parse()
        .map_err(|_| CallbackError::BadResponse(line.to_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::net::TcpListener;

    #[test]
    fn urls_parse_into_connect_and_request_parts() {
        let u = HttpUrl::parse("http://127.0.0.1:9000/hooks/job?x=1").ok();
        assert_eq!(
            u,
            Some(HttpUrl {
                authority: "127.0.0.1:9000".into(),
                host: "127.0.0.1".into(),
                port: 9000,
                target: "/hooks/job?x=1".into(),
            })
        );
        let u = HttpUrl::parse("http://fleet.example").ok();
        assert_eq!(u.map(|u| (u.port, u.target)), Some((80, "/".into())));
        let u = HttpUrl::parse("http://[::1]:81?q").ok();
        assert_eq!(
            u.map(|u| (u.host, u.port, u.target)),
            Some(("::1".into(), 81, "/?q".into()))
        );
        for bad in [
            "https://x/",
            "http://",
            "http://:80/",
            "http://h:port/",
            "http://u@h/",
            "http://[::1/",
            "http://h/a b",
        ] {
            assert!(HttpUrl::parse(bad).is_err(), "{bad} should be refused");
        }
    }

    #[test]
    fn status_lines() {
        assert_eq!(parse_status_line("HTTP/1.1 204 No Content").ok(), Some(204));
        assert_eq!(parse_status_line("HTTP/1.0 500").ok(), Some(500));
        assert!(parse_status_line("SSH-2.0-OpenSSH").is_err());
        assert!(parse_status_line("HTTP/1.1 20 x").is_err());
    }

    /// A one-shot server that answers `status_line` and hands back the request it read.
    async fn serve_once(status_line: &'static str) -> (String, tokio::task::JoinHandle<String>) {
        let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind");
        let addr = listener.local_addr().expect("addr");
        let task = tokio::spawn(async move {
            let (mut sock, _) = listener.accept().await.expect("accept");
            let mut request = Vec::new();
            let mut buf = [0u8; 4096];
            // Read until the body announced by Content-Length is in.
            loop {
                let n = sock.read(&mut buf).await.expect("read");
                if n == 0 {
                    break;
                }
                request.extend_from_slice(&buf[..n]);
                let text = String::from_utf8_lossy(&request).into_owned();
                if let Some((head, body)) = text.split_once("\r\n\r\n") {
                    let len = head
                        .lines()
                        .find_map(|l| l.strip_prefix("Content-Length: "))
                        .and_then(|v| v.trim().parse::<usize>().ok())
                        .unwrap_or(0);
                    if body.len() >= len {
                        break;
                    }
                }
            }
            sock.write_all(format!("{status_line}\r\nContent-Length: 0\r\n\r\n").as_bytes())
                .await
                .expect("write");
            String::from_utf8_lossy(&request).into_owned()
        });
        (format!("http://{addr}/done?job=7"), task)
    }

    #[tokio::test]
    async fn posts_json_and_reads_the_status() {
        let (url, server) = serve_once("HTTP/1.1 202 Accepted").await;
        let body = br#"{"id":"j1","status":"done"}"#;
        let status = post_json(&url, body, Duration::from_secs(5)).await;
        assert_eq!(status.ok(), Some(202));
        let request = server.await.expect("server");
        assert!(
            request.starts_with("POST /done?job=7 HTTP/1.1\r\n"),
            "{request}"
        );
        assert!(request.contains("Content-Type: application/json\r\n"));
        assert!(request.ends_with(r#"{"id":"j1","status":"done"}"#));
    }

    #[tokio::test]
    async fn non_2xx_and_dead_ports_are_errors() {
        let (url, server) = serve_once("HTTP/1.1 503 Service Unavailable").await;
        let outcome = post_json(&url, b"{}", Duration::from_secs(5)).await;
        assert!(
            matches!(outcome, Err(CallbackError::Status(503))),
            "{outcome:?}"
        );
        server.await.expect("server");

        // A port nobody listens on: bind one, note it, close it.
        let port = TcpListener::bind("127.0.0.1:0")
            .await
            .and_then(|l| l.local_addr())
            .map(|a| a.port())
            .expect("port");
        let outcome = post_json(
            &format!("http://127.0.0.1:{port}/"),
            b"{}",
            Duration::from_secs(5),
        )
        .await;
        assert!(
            matches!(outcome, Err(CallbackError::Connect { .. })),
            "{outcome:?}"
        );
    }

    #[tokio::test]
    async fn a_silent_server_times_out() {
        let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind");
        let addr = listener.local_addr().expect("addr");
        let hold = tokio::spawn(async move {
            let (sock, _) = listener.accept().await.expect("accept");
            tokio::time::sleep(Duration::from_secs(2)).await;
            drop(sock);
        });
        let outcome = post_json(
            &format!("http://{addr}/"),
            b"{}",
            Duration::from_millis(200),
        )
        .await;
        assert!(
            matches!(outcome, Err(CallbackError::Timeout(_))),
            "{outcome:?}"
        );
        hold.abort();
    }
}
