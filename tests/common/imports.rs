//! The top-level modules a Rust file names, for the architecture tests of
//! the workspace (`tests/architecture.rs`, and the analysis crate's).
//! Every path through `crate::` or `super::` counts, resolved from the
//! file's own module: `super::super::x` from `a/b.rs` names `x`, from
//! `a/b/c.rs` it stays in `a`. Groups (`crate::{a, b::{c, d}}`) may span
//! lines; comments, strings and characters are not code.

/// Each path of `text` (the file of module `module`, e.g. `["series",
/// "protocol"]` for `src/series/protocol.rs`, `["series"]` for
/// `src/series/mod.rs`) as `(line, top-level module it names)`.
pub fn named_modules(module: &[&str], text: &str) -> Vec<(usize, String)> {
    let tokens = tokens(&code_only(text));
    let ident = |k: usize| match tokens.get(k) {
        Some((_, Token::Ident(s))) => Some(s.as_str()),
        _ => None,
    };
    let is = |k: usize, t: &Token| tokens.get(k).is_some_and(|(_, x)| x == t);
    let mut out = vec![];
    // Inline modules (`mod tests { ... }`): each name and the depth of
    // braces inside it.
    let mut inline: Vec<(String, usize)> = vec![];
    let mut depth = 0;
    let mut k = 0;
    while k < tokens.len() {
        let line = tokens[k].0;
        match &tokens[k].1 {
            Token::Open => depth += 1,
            Token::Close => {
                depth -= 1;
                inline.retain(|(_, d)| *d <= depth);
            }
            Token::Ident(w) if w == "mod" && is(k + 2, &Token::Open) => {
                if let Some(name) = ident(k + 1) {
                    inline.push((name.to_string(), depth + 1));
                }
            }
            Token::Ident(w)
                if (w == "crate" || w == "super")
                    && is(k + 1, &Token::Path)
                    && !(k > 0 && is(k - 1, &Token::Path)) =>
            {
                let mut base: Vec<String> = if w == "crate" {
                    k += 2;
                    vec![]
                } else {
                    let mut here: Vec<String> = module.iter().map(|m| m.to_string()).collect();
                    here.extend(inline.iter().map(|(m, _)| m.clone()));
                    while ident(k) == Some("super") && is(k + 1, &Token::Path) {
                        here.pop();
                        k += 2;
                    }
                    here
                };
                if !base.is_empty() {
                    out.push((line, base.swap_remove(0)));
                    continue;
                }
                // At the crate root: the next segment, or each first
                // segment of a group.
                if let Some(name) = ident(k) {
                    out.push((line, name.to_string()));
                } else if is(k, &Token::Open) {
                    let mut level = 0;
                    while k < tokens.len() {
                        match &tokens[k].1 {
                            Token::Open => level += 1,
                            Token::Close => level -= 1,
                            _ => {}
                        }
                        let starts =
                            level == 1 && matches!(tokens[k].1, Token::Open | Token::Comma);
                        if let (true, Some(name)) = (starts, ident(k + 1)) {
                            out.push((tokens[k + 1].0, name.to_string()));
                        }
                        k += 1;
                        if level == 0 {
                            break;
                        }
                    }
                }
                continue;
            }
            _ => {}
        }
        k += 1;
    }
    out.retain(|(_, m)| m != "self" && m != "*");
    out
}

#[derive(Debug, PartialEq)]
enum Token {
    Ident(String),
    /// `::`
    Path,
    Open,
    Close,
    Comma,
    Other,
}

/// The tokens of `code`, each with its line (from 1).
fn tokens(code: &str) -> Vec<(usize, Token)> {
    let c: Vec<char> = code.chars().collect();
    let mut out = vec![];
    let (mut k, mut line) = (0, 1);
    while k < c.len() {
        let t = match c[k] {
            '\n' => {
                line += 1;
                k += 1;
                continue;
            }
            ch if ch.is_whitespace() => {
                k += 1;
                continue;
            }
            ch if ch.is_alphanumeric() || ch == '_' => {
                let start = k;
                while k < c.len() && (c[k].is_alphanumeric() || c[k] == '_') {
                    k += 1;
                }
                out.push((line, Token::Ident(c[start..k].iter().collect())));
                continue;
            }
            ':' if c.get(k + 1) == Some(&':') => {
                k += 1;
                Token::Path
            }
            '{' => Token::Open,
            '}' => Token::Close,
            ',' => Token::Comma,
            _ => Token::Other,
        };
        out.push((line, t));
        k += 1;
    }
    out
}

/// `text` with its comments, strings and character literals blanked to
/// spaces (newlines kept, so lines keep their numbers).
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut k = 0;
    while k < c.len() {
        let at = |s: &str| s.chars().enumerate().all(|(n, x)| c.get(k + n) == Some(&x));
        let after_ident = k > 0 && (c[k - 1].is_alphanumeric() || c[k - 1] == '_');
        let end = if at("//") {
            (k..c.len()).find(|&n| c[n] == '\n').unwrap_or(c.len())
        } else if at("/*") {
            let (mut n, mut level) = (k, 0);
            while n < c.len() {
                if c[n] == '/' && c.get(n + 1) == Some(&'*') {
                    (level, n) = (level + 1, n + 2);
                } else if c[n] == '*' && c.get(n + 1) == Some(&'/') {
                    (level, n) = (level - 1, n + 2);
                    if level == 0 {
                        break;
                    }
                } else {
                    n += 1;
                }
            }
            n
        } else if c[k] == 'r' && !after_ident && matches!(c.get(k + 1), Some('"' | '#')) {
            // A raw string: `r"..."`, `r#"..."#`.
            let hashes = (k + 1..c.len()).take_while(|&n| c[n] == '#').count();
            let open = k + 1 + hashes;
            if c.get(open) != Some(&'"') {
                k += 1;
                out.push('r');
                continue;
            }
            let close = (open + 1..c.len())
                .find(|&n| c[n] == '"' && (1..=hashes).all(|h| c.get(n + h) == Some(&'#')));
            close.map_or(c.len(), |n| n + 1 + hashes)
        } else if c[k] == '"' {
            let mut n = k + 1;
            while n < c.len() && c[n] != '"' {
                n += if c[n] == '\\' { 2 } else { 1 };
            }
            n + 1
        } else if c[k] == '\'' && c.get(k + 1) == Some(&'\\') {
            (k + 2..c.len())
                .find(|&n| c[n] == '\'')
                .map_or(c.len(), |n| n + 1)
        } else if c[k] == '\'' && c.get(k + 2) == Some(&'\'') {
            k + 3
        } else {
            out.push(c[k]);
            k += 1;
            continue;
        };
        let end = end.min(c.len());
        out.extend(
            c[k..end]
                .iter()
                .map(|&x| if x == '\n' { '\n' } else { ' ' }),
        );
        k = end;
    }
    out
}
