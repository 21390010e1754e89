//! Strict query-string parsing: percent-decoding, repeated keys, and a 400
//! for any parameter an endpoint does not know (a typo must not be ignored).

use super::error::ApiError;
use super::limits;

/// A request's decoded query parameters, consumed by name.
#[derive(Debug, Default)]
pub struct Params {
    pairs: Vec<(String, String)>,
}

/// Decodes one `application/x-www-form-urlencoded` component (`+` is a space).
fn decode(s: &str) -> Result<String, ApiError> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'+' => out.push(b' '),
            b'%' => {
                // Two hex digits exactly: `from_str_radix` alone takes `+1`.
                let hex = b
                    .get(i + 1..i + 3)
                    .filter(|h| h.iter().all(u8::is_ascii_hexdigit))
                    .and_then(|h| std::str::from_utf8(h).ok())
                    .and_then(|h| u8::from_str_radix(h, 16).ok())
                    .ok_or_else(|| {
                        ApiError::bad_request(format!("bad percent-escape in query at byte {i}"))
                    })?;
                out.push(hex);
                i += 2;
            }
            c => out.push(c),
        }
        i += 1;
    }
    String::from_utf8(out).map_err(|_| ApiError::bad_request("query is not UTF-8"))
}

impl Params {
    /// Parses a raw query string (`None`: no parameters).
    pub fn parse(raw: Option<&str>) -> Result<Params, ApiError> {
        let raw = raw.unwrap_or("");
        if raw.len() > limits::MAX_QUERY_STRING {
            return Err(ApiError::bad_request(format!(
                "query string is {} bytes; at most {}",
                raw.len(),
                limits::MAX_QUERY_STRING
            )));
        }
        let mut pairs = Vec::new();
        for part in raw.split('&').filter(|p| !p.is_empty()) {
            let (k, v) = part.split_once('=').unwrap_or((part, ""));
            pairs.push((decode(k)?, decode(v)?));
        }
        Ok(Params { pairs })
    }

    /// Every value of `key`, removed.
    pub fn all(&mut self, key: &str) -> Vec<String> {
        let (mine, rest): (Vec<_>, Vec<_>) = std::mem::take(&mut self.pairs)
            .into_iter()
            .partition(|(k, _)| k == key);
        self.pairs = rest;
        mine.into_iter().map(|(_, v)| v).collect()
    }

    /// The one value of `key`, removed; a repeated key is a 400.
    pub fn one(&mut self, key: &str) -> Result<Option<String>, ApiError> {
        let mut v = self.all(key);
        if v.len() > 1 {
            return Err(ApiError::bad_request(format!(
                "`{key}` is given {} times",
                v.len()
            )));
        }
        Ok(v.pop())
    }

    /// `key` parsed by `parse`, with `what` naming the expected value in the 400.
    pub fn parsed<T>(
        &mut self,
        key: &str,
        what: &str,
        parse: impl Fn(&str) -> Option<T>,
    ) -> Result<Option<T>, ApiError> {
        match self.one(key)? {
            None => Ok(None),
            Some(v) => parse(&v).map(Some).ok_or_else(|| {
                ApiError::bad_request(format!("`{key}`: expected {what}, got `{v}`"))
            }),
        }
    }

    /// A boolean flag: `1`, `true`, `yes` or empty (present) / `0`, `false`, `no`.
    pub fn flag(&mut self, key: &str) -> Result<bool, ApiError> {
        Ok(self
            .parsed(key, "1 or 0", |v| match v {
                "" | "1" | "true" | "yes" => Some(true),
                "0" | "false" | "no" => Some(false),
                _ => None,
            })?
            .unwrap_or(false))
    }

    /// Fails with a 400 naming the first parameter nobody asked for.
    pub fn finish(self) -> Result<(), ApiError> {
        match self.pairs.first() {
            None => Ok(()),
            Some((k, _)) => Err(ApiError::bad_request(format!("unknown parameter `{k}`"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_plus_and_escapes_and_rejects_bad_ones() {
        let mut p = Params::parse(Some("q=left+arm%20kick&in=a&in=b&x")).unwrap();
        assert_eq!(p.one("q").unwrap().as_deref(), Some("left arm kick"));
        assert_eq!(p.all("in"), vec!["a", "b"]);
        assert!(p.flag("x").unwrap());
        p.finish().unwrap();
        assert!(Params::parse(Some("q=%zz")).is_err());
        assert!(Params::parse(Some("q=%ff")).is_err());
        assert!(Params::parse(Some("q=%4")).is_err());
        assert!(Params::parse(Some("q=%+1")).is_err());
        assert!(Params::parse(Some("q=%-1")).is_err());
        let p = Params::parse(Some("typo=1")).unwrap();
        assert!(p.finish().unwrap_err().message.contains("typo"));
        let mut p = Params::parse(Some("top=1&top=2")).unwrap();
        assert!(p.one("top").is_err());
    }
}
