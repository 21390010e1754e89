//! Who may talk to the server: every request's `Host` must name the server
//! (DNS rebinding), every write must carry the server's token (`Authorization:
//! Bearer TOKEN`) and come from the server's own page (`Origin`, CSRF), and
//! writes are rate-limited. A public server (`--public`, a non-loopback
//! address) needs the token for its API reads too.
//!
//! The token is printed once at start (the `--json` line and the URL the
//! server opens, `/#token=...`: a fragment is never sent to a server nor put
//! in a `Referer`); every response says `Referrer-Policy: no-referrer`. No
//! response carries `Access-Control-Allow-Origin`: another site's page can
//! neither read an answer nor send the token.

use super::error::ApiError;
use axum::extract::{Request, State};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Most writes accepted in any minute.
pub const MAX_WRITES_PER_MINUTE: usize = 1000;

/// The rules of one server.
#[derive(Debug)]
pub struct Guard {
    /// The bound address (its port is the only one a `Host` may name).
    addr: SocketAddr,
    /// The token, when the server takes writes or is public.
    token: Option<String>,
    /// Whether writes exist (`--allow-writes`).
    writes: bool,
    /// Whether API reads need the token too (`--public`).
    public: bool,
    /// When the writes of the last minute were accepted.
    recent: Mutex<VecDeque<Instant>>,
}

/// A random token of 32 bytes from the operating system, as 64 hex digits.
pub fn new_token() -> std::io::Result<String> {
    use std::io::Read;
    let mut bytes = [0u8; 32];
    std::fs::File::open("/dev/urandom")?.read_exact(&mut bytes)?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Equal byte strings, in time that does not depend on where they differ.
fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

impl Guard {
    /// The rules for a server bound to `addr`; `token` is required when
    /// `writes` or `public`.
    pub fn new(addr: SocketAddr, token: Option<String>, writes: bool, public: bool) -> Guard {
        Guard {
            addr,
            token,
            writes,
            public,
            recent: Mutex::new(VecDeque::new()),
        }
    }

    /// The token requests must carry, when there is one.
    pub fn token(&self) -> Option<&str> {
        self.token.as_deref()
    }

    /// Whether `host` (a `Host` header value) names this server: the bound
    /// address, or `localhost`/`127.0.0.1`/`[::1]`, with the bound port. A
    /// server bound to every interface (`0.0.0.0`, `[::]`) answers any IP
    /// address with its port (never a DNS name: that is how rebinding works).
    pub fn host_ok(&self, host: &str) -> bool {
        let host = host.trim().to_ascii_lowercase();
        let port = self.addr.port().to_string();
        let Some((name, p)) = host.rsplit_once(':') else {
            return false;
        };
        if p != port {
            return false;
        }
        if matches!(name, "localhost" | "127.0.0.1" | "[::1]") {
            return true;
        }
        let bare = name.trim_start_matches('[').trim_end_matches(']');
        let Ok(ip) = bare.parse::<std::net::IpAddr>() else {
            return false;
        };
        if name.starts_with('[') != ip.is_ipv6() {
            return false;
        }
        ip == self.addr.ip() || self.addr.ip().is_unspecified()
    }

    /// Whether the request carries the token.
    fn authorised(&self, headers: &HeaderMap) -> bool {
        let Some(token) = &self.token else {
            return false;
        };
        headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .is_some_and(|t| same(t.trim().as_bytes(), token.as_bytes()))
    }

    /// Takes one write from the minute's allowance, or says when to retry.
    fn take_write(&self) -> Result<(), ApiError> {
        let now = Instant::now();
        let mut q = self.recent.lock().unwrap_or_else(|p| p.into_inner());
        while q
            .front()
            .is_some_and(|t| now.duration_since(*t) >= Duration::from_secs(60))
        {
            q.pop_front();
        }
        if q.len() >= MAX_WRITES_PER_MINUTE {
            return Err(ApiError::new(
                StatusCode::TOO_MANY_REQUESTS,
                format!(
                    "more than {MAX_WRITES_PER_MINUTE} writes in a minute; nothing was changed, try again shortly"
                ),
            ));
        }
        q.push_back(now);
        Ok(())
    }

    /// The answer to a request that may not go on, or `None`.
    pub fn refusal(&self, method: &Method, path: &str, headers: &HeaderMap) -> Option<ApiError> {
        // One Host: with two, a proxy and this server could read different ones.
        let mut hosts = headers.get_all(header::HOST).iter();
        let host = hosts.next().and_then(|v| v.to_str().ok());
        let one = hosts.next().is_none();
        let Some(host) = host.filter(|h| one && self.host_ok(h)) else {
            return Some(ApiError::new(
                StatusCode::MISDIRECTED_REQUEST,
                format!(
                    "the request's Host `{}` does not name this server ({}); open the address the server printed",
                    host.unwrap_or(""),
                    self.addr
                ),
            ));
        };
        let write = !matches!(*method, Method::GET | Method::HEAD);
        if write {
            let own = format!("http://{}", host.to_ascii_lowercase());
            let origin = headers.get(header::ORIGIN).and_then(|v| v.to_str().ok());
            if origin.is_some_and(|o| o.to_ascii_lowercase() != own) {
                return Some(ApiError::new(
                    StatusCode::FORBIDDEN,
                    format!(
                        "a write from another site (Origin `{}`) is refused; only this server's own page may write",
                        origin.unwrap_or("")
                    ),
                ));
            }
            let site = headers.get("sec-fetch-site").and_then(|v| v.to_str().ok());
            if site.is_some_and(|s| !matches!(s, "same-origin" | "none")) {
                return Some(ApiError::new(
                    StatusCode::FORBIDDEN,
                    "a write from another site (Sec-Fetch-Site) is refused; only this server's own page may write",
                ));
            }
            if !self.writes {
                return Some(ApiError::new(
                    StatusCode::METHOD_NOT_ALLOWED,
                    "this server is read-only: start it with `buyofu serve --allow-writes` to label and train from the page",
                ));
            }
        }
        let needs_token = write || (self.public && path.starts_with("/api/"));
        if needs_token && !self.authorised(headers) {
            return Some(ApiError::new(
                StatusCode::UNAUTHORIZED,
                "missing or wrong token: send `Authorization: Bearer TOKEN` with the token `buyofu serve` printed (the page reads it from its address, /#token=...)",
            ));
        }
        if write && let Err(e) = self.take_write() {
            return Some(e);
        }
        None
    }
}

/// The middleware: refuses what [`Guard::refusal`] refuses, and marks every
/// answer `Referrer-Policy: no-referrer`.
pub async fn check(State(guard): State<Arc<Guard>>, req: Request, next: Next) -> Response {
    let refused = guard.refusal(req.method(), req.uri().path(), req.headers());
    let mut res = match refused {
        Some(e) => {
            let unauthorised = e.status == StatusCode::UNAUTHORIZED;
            let mut r = e.into_response();
            if unauthorised {
                r.headers_mut()
                    .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
            }
            r
        }
        None => next.run(req).await,
    };
    res.headers_mut().insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hosts() {
        let g = Guard::new("127.0.0.1:7878".parse().unwrap(), None, false, false);
        for ok in [
            "127.0.0.1:7878",
            "localhost:7878",
            "LOCALHOST:7878",
            "[::1]:7878",
        ] {
            assert!(g.host_ok(ok), "{ok}");
        }
        for bad in [
            "127.0.0.1:7879",
            "evil.example:7878",
            "127.0.0.1",
            "10.0.0.1:7878",
            "::1:7878",
            "",
        ] {
            assert!(!g.host_ok(bad), "{bad}");
        }
        let any = Guard::new("0.0.0.0:80".parse().unwrap(), None, false, true);
        assert!(any.host_ok("192.168.1.4:80"));
        assert!(!any.host_ok("rebind.example:80"));
        assert!(same(b"abc", b"abc") && !same(b"abc", b"abd") && !same(b"ab", b"abc"));
    }
}
