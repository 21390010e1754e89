//! A line/column-tracking tokenizer over bytes, shared by the readers.
//!
//! Tokens are runs of bytes other than ASCII whitespace (space, tab, CR, LF,
//! vertical tab, form feed). Lines end at LF; a CR before it (CRLF) is
//! whitespace. Nothing is assumed to be UTF-8: token text is bytes, decoded
//! lossily only for names and error messages. Lines and columns are 1-based,
//! columns count bytes.

use super::{FormatError, Pos};

/// One token: its bytes and where it starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Token<'a> {
    /// The token's bytes (never empty).
    pub text: &'a [u8],
    /// Where the token starts.
    pub pos: Pos,
}

impl<'a> Token<'a> {
    /// The text, lossily decoded (invalid UTF-8 becomes U+FFFD).
    pub fn lossy(&self) -> String {
        String::from_utf8_lossy(self.text).into_owned()
    }

    /// The text quoted for an error message (shortened beyond 40 bytes).
    pub fn quoted(&self) -> String {
        quote(self.text)
    }

    /// ASCII case-insensitive comparison.
    pub fn is(&self, word: &str) -> bool {
        self.text.eq_ignore_ascii_case(word.as_bytes())
    }
}

/// Quotes bytes for an error message: `` `text` ``, shortened beyond 40 bytes,
/// invalid UTF-8 shown as U+FFFD and control characters escaped.
pub fn quote(text: &[u8]) -> String {
    let cut = text.len().min(40);
    let s = String::from_utf8_lossy(&text[..cut]);
    let more = if cut < text.len() { "..." } else { "" };
    format!("`{}{more}`", s.escape_debug())
}

fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c)
}

/// The tokenizer. It borrows the file's bytes.
#[derive(Debug, Clone)]
pub struct Lexer<'a> {
    bytes: &'a [u8],
    i: usize,
    line: usize,
    line_start: usize,
    file: &'a str,
    max_token_len: usize,
}

impl<'a> Lexer<'a> {
    /// A tokenizer over `bytes`; `file` is used in error messages; tokens longer
    /// than `max_token_len` bytes are an error. A leading UTF-8 byte-order mark
    /// (written by some Windows editors and exporters) is skipped.
    pub fn new(bytes: &'a [u8], file: &'a str, max_token_len: usize) -> Self {
        let bom = if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
            3
        } else {
            0
        };
        Lexer {
            bytes,
            i: bom,
            line: 1,
            line_start: bom,
            file,
            max_token_len,
        }
    }

    /// The file name given at construction.
    pub fn file(&self) -> &'a str {
        self.file
    }

    /// The current position (of the next unread byte).
    pub fn pos(&self) -> Pos {
        Pos {
            line: self.line,
            column: self.i - self.line_start + 1,
        }
    }

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.i
    }

    /// True when every byte has been read.
    pub fn at_eof(&self) -> bool {
        self.i >= self.bytes.len()
    }

    /// Skips spaces, tabs and CRs, but not LF.
    fn skip_inline_space(&mut self) {
        while let Some(&b) = self.bytes.get(self.i) {
            if b != b'\n' && is_space(b) {
                self.i += 1;
            } else {
                break;
            }
        }
    }

    /// The lines left that hold anything but whitespace, counted up to
    /// `max` (one scan, stopping there; nothing consumed): a bound on the rows
    /// a reader can still find, known before any is stored.
    pub fn count_filled_lines(&self, max: usize) -> usize {
        self.rest()
            .split(|&b| b == b'\n')
            .filter(|l| l.iter().any(|&b| !is_space(b)))
            .take(max)
            .count()
    }

    /// Skips all whitespace including line ends.
    pub fn skip_space(&mut self) {
        while let Some(&b) = self.bytes.get(self.i) {
            if !is_space(b) {
                break;
            }
            self.i += 1;
            if b == b'\n' {
                self.line += 1;
                self.line_start = self.i;
            }
        }
    }

    fn take_token(&mut self) -> Result<Option<Token<'a>>, FormatError> {
        let start = self.i;
        let pos = self.pos();
        let rest = &self.bytes[start..];
        let len = rest.iter().position(|&b| is_space(b)).unwrap_or(rest.len());
        if len == 0 {
            return Ok(None);
        }
        if len > self.max_token_len {
            return Err(FormatError::Limit {
                file: self.file.to_string(),
                pos,
                limit: "max_token_len",
                max: self.max_token_len as u64,
                found: len as u64,
            });
        }
        self.i += len;
        Ok(Some(Token {
            text: &rest[..len],
            pos,
        }))
    }

    /// The next token anywhere (crossing line ends), or `None` at end of file.
    pub fn next_token(&mut self) -> Result<Option<Token<'a>>, FormatError> {
        self.skip_space();
        self.take_token()
    }

    /// The next token on the current line, or `None` at the end of the line
    /// (the line end is not consumed).
    pub fn next_in_line(&mut self) -> Result<Option<Token<'a>>, FormatError> {
        self.skip_inline_space();
        self.take_token()
    }

    /// Peeks at the next token anywhere without consuming it.
    pub fn peek(&self) -> Result<Option<Token<'a>>, FormatError> {
        self.clone().next_token()
    }

    /// True if only spaces remain on the current line.
    pub fn line_is_done(&mut self) -> bool {
        self.skip_inline_space();
        matches!(self.bytes.get(self.i), None | Some(b'\n'))
    }

    /// The bytes from the current position to the end of the file, not consumed.
    #[inline]
    pub fn rest(&self) -> &'a [u8] {
        &self.bytes[self.i..]
    }

    /// The bytes from the current position to the end of the line (without
    /// its LF), not consumed.
    #[inline]
    pub fn line_rest(&self) -> &'a [u8] {
        let rest = &self.bytes[self.i..];
        match rest.iter().position(|&b| b == b'\n') {
            Some(k) => &rest[..k],
            None => rest,
        }
    }

    /// Skips `n` bytes of [`Lexer::line_rest`] (`n` at most its length) and
    /// the LF after them, if any: the same as [`Lexer::skip_line`] after
    /// `line_rest`, without scanning the line again.
    #[inline]
    pub fn skip_line_of(&mut self, n: usize) {
        self.i = (self.i + n).min(self.bytes.len());
        if self.bytes.get(self.i) == Some(&b'\n') {
            self.i += 1;
            self.line += 1;
            self.line_start = self.i;
        }
    }

    /// Skips the rest of the current line, including its LF.
    pub fn skip_line(&mut self) {
        let rest = &self.bytes[self.i..];
        match rest.iter().position(|&b| b == b'\n') {
            Some(k) => {
                self.i += k + 1;
                self.line += 1;
                self.line_start = self.i;
            }
            None => self.i = self.bytes.len(),
        }
    }

    /// Skips blank lines and lines whose first non-space byte is `comment`;
    /// afterwards the lexer is at the first token of a line, or at end of file.
    pub fn skip_blank_and_comment_lines(&mut self, comment: Option<u8>) {
        loop {
            self.skip_space();
            match (self.bytes.get(self.i), comment) {
                (Some(&b), Some(c)) if b == c => self.skip_line(),
                _ => return,
            }
        }
    }

    /// Peeks at the first byte of the next token (after any whitespace).
    pub fn peek_byte(&self) -> Option<u8> {
        self.bytes[self.i..].iter().copied().find(|&b| !is_space(b))
    }

    /// Ends the current line: errors if anything but spaces remains on it.
    pub fn expect_line_end(&mut self, what: &str) -> Result<(), FormatError> {
        match self.next_in_line()? {
            None => {
                self.skip_line();
                Ok(())
            }
            Some(t) => Err(self.syntax(t.pos, &format!("end of line after {what}"), t.quoted())),
        }
    }

    /// The next token anywhere, erroring with "expected `what`" at end of file.
    pub fn expect_any(&mut self, what: &str) -> Result<Token<'a>, FormatError> {
        match self.next_token()? {
            Some(t) => Ok(t),
            None => Err(self.syntax(self.pos(), what, "end of file".into())),
        }
    }

    /// The next token on this line, erroring with "expected `what`" at end of line.
    pub fn expect_in_line(&mut self, what: &str) -> Result<Token<'a>, FormatError> {
        match self.next_in_line()? {
            Some(t) => Ok(t),
            None => {
                let found = if self.at_eof() {
                    "end of file"
                } else {
                    "end of line"
                };
                Err(self.syntax(self.pos(), what, found.into()))
            }
        }
    }

    /// The next token anywhere, which must equal `word` (ASCII case-insensitive).
    pub fn expect_word(&mut self, word: &str) -> Result<Token<'a>, FormatError> {
        let t = self.expect_any(&format!("`{word}`"))?;
        if t.is(word) {
            Ok(t)
        } else {
            Err(self.syntax(t.pos, &format!("`{word}`"), t.quoted()))
        }
    }

    /// A syntax error at `pos`.
    pub fn syntax(&self, pos: Pos, expected: &str, found: String) -> FormatError {
        FormatError::Syntax {
            file: self.file.to_string(),
            pos,
            expected: expected.to_string(),
            found,
        }
    }

    /// An "invalid value" error at `pos`.
    pub fn invalid(&self, pos: Pos, expected: &str, found: String) -> FormatError {
        FormatError::Invalid {
            file: self.file.to_string(),
            pos,
            expected: expected.to_string(),
            found,
        }
    }

    /// A limit error at `pos`.
    pub fn limit(&self, pos: Pos, limit: &'static str, max: usize, found: u64) -> FormatError {
        FormatError::Limit {
            file: self.file.to_string(),
            pos,
            limit,
            max: max as u64,
            found,
        }
    }

    /// Parses a token as a finite `f64` of magnitude at most [`MAX_MAGNITUDE`]
    /// (`what` names the value in errors).
    #[inline]
    pub fn number(&self, t: &Token<'_>, what: &str) -> Result<f64, FormatError> {
        match parse_f64(t.text) {
            Some(v) if v.is_finite() && v.abs() <= MAX_MAGNITUDE => Ok(v),
            Some(v) if v.is_finite() => Err(self.invalid(
                t.pos,
                &format!("a {what} of magnitude at most 1e9 (no motion file needs more)"),
                t.quoted(),
            )),
            Some(_) => Err(FormatError::NonFinite {
                file: self.file.to_string(),
                pos: t.pos,
                found: t.quoted(),
            }),
            None => Err(self.syntax(t.pos, &format!("a number ({what})"), t.quoted())),
        }
    }

    /// Parses a token as a non-negative integer (`what` names it in errors).
    pub fn integer(&self, t: &Token<'_>, what: &str) -> Result<u64, FormatError> {
        parse_u64(t.text).ok_or_else(|| {
            self.syntax(
                t.pos,
                &format!("a non-negative integer ({what})"),
                t.quoted(),
            )
        })
    }

    /// The next token anywhere as a finite number.
    pub fn expect_number(&mut self, what: &str) -> Result<f64, FormatError> {
        let t = self.expect_any(&format!("a number ({what})"))?;
        self.number(&t, what)
    }

    /// The next token on this line as a finite number.
    pub fn expect_number_in_line(&mut self, what: &str) -> Result<f64, FormatError> {
        let t = self.expect_in_line(&format!("a number ({what})"))?;
        self.number(&t, what)
    }
}

/// Largest magnitude a reader accepts for any number: 10^9 file units is 1000 km
/// even in millimetres, and a billion degrees is no rotation anyone recorded.
/// Finite but absurd values (`1e300`) would otherwise overflow to infinity in
/// forward kinematics or `f32` features, far from the line that caused them.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// Parses ASCII decimal/scientific notation (`1`, `-2.5`, `.5`, `1e-3`, `+4E2`;
/// also `inf`/`nan`, which callers reject). `None` for anything else.
#[inline]
pub fn parse_f64(text: &[u8]) -> Option<f64> {
    if let Some(v) = parse_f64_fast(text) {
        return Some(v);
    }
    let s = std::str::from_utf8(text).ok()?;
    s.parse::<f64>().ok()
}

/// Powers of ten exactly representable as `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Clinger's fast path for plain decimals (`[+-]digits[.digits]`, no
/// exponent): when the digits form an integer `m <= 2^53` and there are at
/// most 22 fraction digits, `m / 10^k` is one correctly rounded IEEE
/// division, the same value `str::parse` gives. `None` sends anything else
/// to the general parser.
#[inline]
fn parse_f64_fast(text: &[u8]) -> Option<f64> {
    let (neg, body) = match text.first()? {
        b'-' => (true, &text[1..]),
        b'+' => (false, &text[1..]),
        _ => (false, text),
    };
    let n = body.len();
    if n == 0 || n > 20 {
        return None;
    }
    // Integer digits, then an optional `.` and fraction digits; wrapping
    // arithmetic because more than 19 digits are refused below anyway.
    let mut m: u64 = 0;
    let mut i = 0usize;
    while i < n {
        let d = body[i].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        m = m.wrapping_mul(10).wrapping_add(d as u64);
        i += 1;
    }
    let mut digits = i;
    let mut k = 0usize;
    if i < n {
        if body[i] != b'.' {
            return None;
        }
        i += 1;
        let start = i;
        while i < n {
            let d = body[i].wrapping_sub(b'0');
            if d > 9 {
                return None;
            }
            m = m.wrapping_mul(10).wrapping_add(d as u64);
            i += 1;
        }
        k = i - start;
        digits += k;
    }
    // At most 19 digits: `m` did not wrap.
    if digits == 0 || digits > 19 || m > (1u64 << 53) {
        return None;
    }
    let v = m as f64 / *POW10.get(k)?;
    Some(if neg { -v } else { v })
}

/// Parses a non-negative decimal integer (an optional leading `+` is allowed).
pub fn parse_u64(text: &[u8]) -> Option<u64> {
    let digits = text.strip_prefix(b"+").unwrap_or(text);
    if digits.is_empty() || !digits.iter().all(u8::is_ascii_digit) {
        return None;
    }
    let mut v: u64 = 0;
    for &b in digits {
        v = v.checked_mul(10)?.checked_add((b - b'0') as u64)?;
    }
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_and_lines() {
        let src = b"ab  c\r\n\td 1e3\n";
        let mut lx = Lexer::new(src, "f", 100);
        let t = lx.next_token().unwrap().unwrap();
        assert_eq!((t.text, t.pos.line, t.pos.column), (&b"ab"[..], 1, 1));
        let t = lx.next_in_line().unwrap().unwrap();
        assert_eq!((t.text, t.pos.column), (&b"c"[..], 5));
        assert!(lx.next_in_line().unwrap().is_none());
        lx.skip_line();
        let t = lx.next_in_line().unwrap().unwrap();
        assert_eq!((t.text, t.pos.line, t.pos.column), (&b"d"[..], 2, 2));
        assert_eq!(lx.expect_number_in_line("x").unwrap(), 1000.0);
        assert!(lx.next_token().unwrap().is_none());
        assert!(lx.at_eof());
    }

    #[test]
    fn token_limit_and_nonfinite() {
        let mut lx = Lexer::new(b"abcdef", "f", 3);
        assert!(matches!(lx.next_token(), Err(FormatError::Limit { .. })));
        let lx = Lexer::new(b"", "f", 3);
        let t = Token {
            text: b"NaN",
            pos: Pos { line: 1, column: 1 },
        };
        assert!(matches!(
            lx.number(&t, "x"),
            Err(FormatError::NonFinite { .. })
        ));
        assert_eq!(parse_u64(b"12"), Some(12));
        assert_eq!(parse_u64(b"-1"), None);
        assert_eq!(parse_f64(b"1.5e-2"), Some(0.015));
    }

    #[test]
    fn fast_float_path_matches_std() {
        let mut x: u64 = 12345;
        for _ in 0..20000 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let v = ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((x % 9) as i32);
            for t in [
                format!("{v:.6}"),
                format!("{v}"),
                format!("{v:.17}"),
                format!("+{v:.3}"),
            ] {
                let want = t.parse::<f64>().ok();
                assert_eq!(
                    parse_f64(t.as_bytes()).map(f64::to_bits),
                    want.map(f64::to_bits),
                    "{t}"
                );
            }
        }
        for t in [
            "-0.000000",
            "0",
            ".5",
            "5.",
            "-",
            ".",
            "1.2.3",
            "1e3",
            "inf",
            "99999999999999999999.5",
            "12345678901234567890",
            "-1234567890.123456789",
        ] {
            let want = t.parse::<f64>().ok();
            assert_eq!(
                parse_f64(t.as_bytes()).map(f64::to_bits),
                want.map(f64::to_bits),
                "{t}"
            );
        }
        assert_eq!(parse_u64(b"18446744073709551616"), None);
        assert_eq!(parse_u64(b"18446744073709551615"), Some(u64::MAX));
    }
}
