//! Every bound the server puts on a request, in one place.

use std::time::Duration;

/// Longest query text, in bytes (a query is a few words).
pub const MAX_QUERY_BYTES: usize = 512;
/// Largest `top` of a search (the page shows a grid, scripts page with it).
pub const MAX_TOP: usize = 500;
/// Most `in=` collection filters in one search.
pub const MAX_COLLECTIONS: usize = 32;
/// Longest raw query string, in bytes.
pub const MAX_QUERY_STRING: usize = 4096;
/// Largest request body, in bytes: every endpoint is a GET, so a body is
/// either tiny or an abuse.
pub const MAX_BODY_BYTES: usize = 16 * 1024;
/// Default longest time to answer one request.
pub const REQUEST_TIMEOUT: Duration = Duration::from_secs(10);
/// Most frames in one frames payload: a longer motion is sent at a lower rate
/// (every k-th frame, `fps` divided by k).
pub const MAX_FRAMES: usize = 20_000;
/// Highest `fps` a frames request may ask for.
pub const MAX_FPS: f64 = 1000.0;
/// Read-only database connections kept open (requests beyond this wait).
pub const CONNECTIONS: usize = 4;
/// Most async worker threads.
pub const WORKERS: usize = 4;
/// Most search lanes (one per core up to this; see [`super::lanes`]).
pub const LANES: usize = 4;
/// Most word searches queued or running at once; one more is answered 503.
/// At about 2 ms a search on one core, a full queue on two cores waits about
/// a quarter of a second.
pub const MAX_QUEUED_SEARCHES: usize = 256;
