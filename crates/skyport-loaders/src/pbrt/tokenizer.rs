//! The pbrt-v4 scene-file tokenizer (pbrt-v4 `Tokenizer`, file-format documentation "Scene
//! file format"): byte-oriented, with line numbers.
//!
//! Tokens are `[`, `]`, double-quoted strings (with the escapes `\b \f \n \r \t \\ \' \"`; a
//! newline before the closing quote is an error) and bare words (directive names, numbers,
//! `true`/`false`): maximal runs of bytes that are not white space, quotes, brackets or `#`.
//! `#` starts a comment that runs to the end of the line.

use std::path::Path;
use std::sync::Arc;

use skyport::SceneError;

/// What a token is.
#[derive(Clone, Debug, PartialEq)]
pub enum TokenKind {
    /// `[`
    Open,
    /// `]`
    Close,
    /// A quoted string, escapes resolved.
    Str(String),
    /// A bare word: a directive name, a number or `true` / `false`.
    Word(String),
}

/// A token and the 1-based line it starts on.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    /// The token.
    pub kind: TokenKind,
    /// Line of its first byte.
    pub line: u32,
}

impl Token {
    /// The token as it would be written, for messages.
    pub fn describe(&self) -> String {
        match &self.kind {
            TokenKind::Open => "'['".into(),
            TokenKind::Close => "']'".into(),
            TokenKind::Str(s) => format!("\"{}\"", truncate(s)),
            TokenKind::Word(w) => format!("'{}'", truncate(w)),
        }
    }
}

fn truncate(s: &str) -> String {
    if s.chars().count() > 40 {
        format!("{}...", s.chars().take(40).collect::<String>())
    } else {
        s.to_string()
    }
}

/// Splits the bytes of one file into tokens.
pub struct Tokenizer<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: u32,
    file: Arc<Path>,
    peeked: Option<Token>,
}

impl<'a> Tokenizer<'a> {
    /// A tokenizer over `bytes`, the contents of `file` (named in errors).
    pub fn new(bytes: &'a [u8], file: Arc<Path>) -> Self {
        Self { bytes, pos: 0, line: 1, file, peeked: None }
    }

    /// The file being read.
    pub fn file(&self) -> &Arc<Path> {
        &self.file
    }

    /// The current line (of the last token read, or of the end of the file).
    pub fn line(&self) -> u32 {
        self.peeked.as_ref().map_or(self.line, |t| t.line)
    }

    /// An error at `line` of this file.
    pub fn error(&self, line: u32, message: impl Into<String>) -> SceneError {
        SceneError::new(&*self.file, Some(line), message)
    }

    /// The next token without consuming it.
    pub fn peek(&mut self) -> Result<Option<&Token>, SceneError> {
        if self.peeked.is_none() {
            self.peeked = self.scan()?;
        }
        Ok(self.peeked.as_ref())
    }

    /// The next token, `None` at the end of the file.
    #[allow(clippy::should_implement_trait)] // fallible, so not an `Iterator`
    pub fn next(&mut self) -> Result<Option<Token>, SceneError> {
        match self.peeked.take() {
            Some(t) => Ok(Some(t)),
            None => self.scan(),
        }
    }

    fn scan(&mut self) -> Result<Option<Token>, SceneError> {
        loop {
            let Some(&c) = self.bytes.get(self.pos) else { return Ok(None) };
            match c {
                b'\n' => {
                    self.line += 1;
                    self.pos += 1;
                }
                b' ' | b'\t' | b'\r' | 0x0b | 0x0c => self.pos += 1,
                b'#' => {
                    while self.bytes.get(self.pos).is_some_and(|&b| b != b'\n') {
                        self.pos += 1;
                    }
                }
                b'[' | b']' => {
                    self.pos += 1;
                    let kind = if c == b'[' { TokenKind::Open } else { TokenKind::Close };
                    return Ok(Some(Token { kind, line: self.line }));
                }
                b'"' => return self.string().map(Some),
                _ => return self.word().map(Some),
            }
        }
    }

    fn string(&mut self) -> Result<Token, SceneError> {
        let line = self.line;
        self.pos += 1; // opening quote
        let mut out = Vec::new();
        loop {
            let Some(&c) = self.bytes.get(self.pos) else {
                return Err(self.error(line, "unterminated string: the file ends before the closing quote"));
            };
            self.pos += 1;
            match c {
                b'"' => break,
                b'\n' => return Err(self.error(line, "unterminated string: a new line before the closing quote")),
                b'\\' => {
                    let Some(&e) = self.bytes.get(self.pos) else {
                        return Err(self.error(line, "unterminated string: the file ends after a backslash"));
                    };
                    self.pos += 1;
                    out.push(match e {
                        b'b' => 0x08,
                        b'f' => 0x0c,
                        b'n' => b'\n',
                        b'r' => b'\r',
                        b't' => b'\t',
                        b'\\' => b'\\',
                        b'\'' => b'\'',
                        b'"' => b'"',
                        b'\n' => return Err(self.error(line, "unterminated string: a new line before the closing quote")),
                        other => {
                            return Err(self.error(
                                line,
                                format!("unknown escape sequence '\\{}' in a string", char::from(other).escape_default()),
                            ))
                        }
                    });
                }
                other => out.push(other),
            }
        }
        let s = String::from_utf8(out).map_err(|_| self.error(line, "string is not valid UTF-8"))?;
        Ok(Token { kind: TokenKind::Str(s), line })
    }

    fn word(&mut self) -> Result<Token, SceneError> {
        let start = self.pos;
        while let Some(&c) = self.bytes.get(self.pos) {
            if c.is_ascii_whitespace() || matches!(c, b'"' | b'[' | b']' | b'#' | 0x0b) {
                break;
            }
            self.pos += 1;
        }
        let text = std::str::from_utf8(&self.bytes[start..self.pos])
            .map_err(|_| self.error(self.line, "unexpected bytes that are not UTF-8 text (is this a pbrt scene file?)"))?;
        Ok(Token { kind: TokenKind::Word(text.to_string()), line: self.line })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tokens(text: &str) -> Result<Vec<Token>, SceneError> {
        let mut t = Tokenizer::new(text.as_bytes(), Arc::from(Path::new("t.pbrt")));
        let mut out = Vec::new();
        while let Some(tok) = t.next()? {
            out.push(tok);
        }
        Ok(out)
    }

    #[test]
    fn splits_words_strings_brackets_and_comments() {
        let toks = tokens("Shape \"sphere\"# comment\n  \"float radius\" [2.5]\n").unwrap();
        let kinds: Vec<_> = toks.iter().map(|t| (t.kind.clone(), t.line)).collect();
        assert_eq!(
            kinds,
            vec![
                (TokenKind::Word("Shape".into()), 1),
                (TokenKind::Str("sphere".into()), 1),
                (TokenKind::Str("float radius".into()), 2),
                (TokenKind::Open, 2),
                (TokenKind::Word("2.5".into()), 2),
                (TokenKind::Close, 2),
            ]
        );
    }

    #[test]
    fn resolves_escapes() {
        let toks = tokens(r#""a\"b\\c\td\n\'""#).unwrap();
        assert_eq!(toks[0].kind, TokenKind::Str("a\"b\\c\td\n'".into()));
    }

    #[test]
    fn reports_bad_strings_with_their_line() {
        for (text, want) in [("\n\"abc", "ends before"), ("\n\"ab\ncd\"", "new line"), ("\n\"a\\q\"", "escape")] {
            let e = tokens(text).unwrap_err();
            assert_eq!(e.0.line, Some(2), "{text:?}");
            assert!(e.0.message.contains(want), "{text:?}: {e}");
        }
    }
}
