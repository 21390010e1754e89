//! `buyofu serve`: the web page and HTTP API over one database (read-only
//! unless `--allow-writes`).

use crate::UsageError;
use buyofu::server::{ServeOptions, bind};
use clap::Args;
use std::io::Write;
use std::net::{SocketAddr, ToSocketAddrs};
use std::path::Path;

/// `buyofu serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Address to listen on; port 0 picks a free port; an address other than
    /// loopback needs --public [default: 127.0.0.1:7878].
    #[arg(long, default_value = "127.0.0.1:7878")]
    pub addr: String,
    /// Open the page in the desktop's browser once listening [default: off].
    #[arg(long)]
    pub open: bool,
    /// Print `{"url": ...}` as the first stdout line once listening [default: off].
    #[arg(long)]
    pub json: bool,
    /// Take label and training writes from the page (and from whoever holds the
    /// token printed at start) [default: off: read-only].
    #[arg(long)]
    pub allow_writes: bool,
    /// Serve a non-loopback --addr; every API request then needs the token [default: off].
    #[arg(long)]
    pub public: bool,
    /// Longest time one request may take, 100 to 600000 ms [default: 10000].
    #[arg(long, default_value = "10000", value_parser = parse_timeout)]
    pub timeout_ms: u64,
}

fn parse_timeout(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(v) if (100..=600_000).contains(&v) => Ok(v),
        _ => Err(format!("expected a time from 100 to 600000 ms, got `{s}`")),
    }
}

fn resolve(addr: &str) -> Result<SocketAddr, UsageError> {
    let bad = |why: String| UsageError(format!("--addr `{addr}`: {why}"));
    let mut all = addr
        .to_socket_addrs()
        .map_err(|e| bad(format!("expected HOST:PORT such as 127.0.0.1:7878 ({e})")))?;
    all.next()
        .ok_or_else(|| bad("resolves to no address".into()))
}

pub fn serve(db: &Path, a: ServeArgs) -> anyhow::Result<()> {
    let addr = resolve(&a.addr)?;
    if !addr.ip().is_loopback() && !a.public {
        return Err(UsageError(format!(
            "--addr {addr} is not a loopback address: pass --public to serve it (every API request then needs the token printed at start)"
        ))
        .into());
    }
    let mut opts = ServeOptions::new(db.to_path_buf(), addr);
    opts.request_timeout = std::time::Duration::from_millis(a.timeout_ms);
    opts.allow_writes = a.allow_writes;
    opts.public = a.public;
    let bound = bind(&opts)?;
    let local = bound.local_addr()?;
    // The address bound, so the port is the one picked for port 0.
    if !local.ip().is_loopback() {
        eprintln!(
            "buyofu serve: warning: listening on {local}, which is not loopback: anyone who can reach it and holds the token can read{} {}",
            if a.allow_writes { " and write" } else { "" },
            db.display()
        );
    }
    let host = match local.ip() {
        ip if ip.is_unspecified() && ip.is_ipv4() => "127.0.0.1".to_string(),
        ip if ip.is_unspecified() => "[::1]".to_string(),
        std::net::IpAddr::V6(ip) => format!("[{ip}]"),
        ip => ip.to_string(),
    };
    let url = format!("http://{host}:{}", local.port());
    let token = bound.token().map(str::to_string);
    // The page reads the token from the fragment, which no browser sends to
    // a server or puts in a Referer.
    let page = match &token {
        Some(t) => format!("{url}/#token={t}"),
        None => url.clone(),
    };
    let mut out = std::io::stdout().lock();
    if a.json {
        let line = match &token {
            Some(t) => serde_json::json!({ "url": url, "token": t }),
            None => serde_json::json!({ "url": url }),
        };
        writeln!(out, "{line}")?;
    } else {
        writeln!(
            out,
            "buyofu serve: {page} (database {}, {}); Ctrl-C stops",
            db.display(),
            if a.allow_writes {
                "labels and training from the page"
            } else {
                "read-only"
            }
        )?;
    }
    out.flush()?;
    drop(out);
    if a.open {
        let opener = if cfg!(target_os = "macos") {
            "open"
        } else {
            "xdg-open"
        };
        if let Err(e) = std::process::Command::new(opener)
            .arg(&page)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
        {
            eprintln!("buyofu serve: could not start {opener} ({e}); open {page} yourself");
        }
    }
    bound.run()?;
    Ok(())
}
