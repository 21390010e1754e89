//! The page's assets, compiled into the binary: plain HTML, CSS and
//! JavaScript (Canvas 2D), no CDN and no build step. The Content-Security-Policy
//! sent with the page allows nothing from elsewhere.

/// `GET /`.
pub const INDEX_HTML: &str = include_str!("index.html");
/// `GET /app.js`.
pub const APP_JS: &str = include_str!("app.js");
/// `GET /app.css`.
pub const APP_CSS: &str = include_str!("app.css");
/// The page's Content-Security-Policy: its own origin only.
pub const CSP: &str = "default-src 'self'; img-src 'self' data:; style-src 'self'; script-src 'self'; connect-src 'self'; frame-ancestors 'none'";
