//! The expression grammar shared by transfer functions (in s) and reference
//! signals (in t): text to a tree with byte spans, or an [`Error`] that points
//! at the offending text. It knows no meaning; `tf` and `signal` give it one.
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary | unary)*      a bare juxtaposition multiplies: 2s, (s+1)(s+2)
//! unary   := ('+' | '-') unary | power
//! power   := primary ('^' unary)?                    also '**'; right associative: s^-2
//! primary := number | name | name '(' expr ')' | '(' expr ')'
//! ```

use crate::error::{Error, ErrorKind, Result};

/// Longest text a field accepts; past it the page would stall on parsing alone.
pub const MAX_LEN: usize = 4000;
/// Deepest nesting of parentheses and unary signs; keeps recursion off the stack limit.
const MAX_DEPTH: usize = 100;

#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    Num(f64),
    Name(String),
    Neg(Box<Expr>),
    Add(Box<Expr>, Box<Expr>),
    Sub(Box<Expr>, Box<Expr>),
    Mul(Box<Expr>, Box<Expr>),
    Div(Box<Expr>, Box<Expr>),
    Pow(Box<Expr>, Box<Expr>),
    Call(String, Box<Expr>),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub node: Node,
    /// Byte range in the original text.
    pub span: (usize, usize),
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    End,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    span: (usize, usize),
}

/// Strips a `G1(s) =` style label and returns the rest with its byte offset.
pub fn strip_label<'a>(text: &'a str, var: &str) -> (usize, &'a str) {
    if let Some(eq) = text.find('=') {
        let head = text[..eq].trim();
        let ok_name = |n: &str| {
            !n.is_empty()
                && n.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
                && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        };
        let bare = head
            .strip_suffix(')')
            .and_then(|h| h.split_once('('))
            .map(|(name, arg)| ok_name(name.trim()) && arg.trim() == var);
        if bare == Some(true) || ok_name(head) {
            return (eq + 1, &text[eq + 1..]);
        }
    }
    (0, text)
}

fn lex(text: &str) -> Result<Vec<Token>> {
    let mut out = Vec::new();
    let b = text.as_bytes();
    let mut i = 0;
    while i < text.len() {
        let c = text[i..].chars().next().unwrap_or(' ');
        let w = c.len_utf8();
        let single = |tok: Tok| Token {
            tok,
            span: (i, i + w),
        };
        match c {
            ' ' | '\t' | '\n' | '\r' => {
                i += w;
            }
            '0'..='9' | '.' => {
                let start = i;
                while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                    i += 1;
                }
                // An exponent only when digits follow, so `2e` stays `2` then a name.
                if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                    let mut j = i + 1;
                    if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                        j += 1;
                    }
                    if j < b.len() && b[j].is_ascii_digit() {
                        while j < b.len() && b[j].is_ascii_digit() {
                            j += 1;
                        }
                        i = j;
                    }
                }
                let s = &text[start..i];
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() => out.push(Token { tok: Tok::Num(v), span: (start, i) }),
                    Ok(_) => {
                        return Err(Error::at(
                            ErrorKind::Syntax,
                            (start, i),
                            format!("the number '{s}' is too large for double precision"),
                        ))
                    }
                    Err(_) => {
                        return Err(Error::at(
                            ErrorKind::Syntax,
                            (start, i),
                            format!("'{s}' is not a number: write numbers as 3, 0.01 or 1e-3"),
                        ))
                    }
                }
            }
            'a'..='z' | 'A'..='Z' | '_' => {
                let start = i;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                out.push(Token { tok: Tok::Name(text[start..i].to_string()), span: (start, i) });
            }
            '+' => {
                out.push(single(Tok::Plus));
                i += w;
            }
            // U+2212 is the minus sign that pasting from papers and slides brings in.
            '-' | '\u{2212}' => {
                out.push(single(Tok::Minus));
                i += w;
            }
            '*' if b.get(i + 1) == Some(&b'*') => {
                out.push(Token { tok: Tok::Caret, span: (i, i + 2) });
                i += 2;
            }
            '*' | '\u{00b7}' | '\u{00d7}' => {
                out.push(single(Tok::Star));
                i += w;
            }
            '/' => {
                out.push(single(Tok::Slash));
                i += w;
            }
            '^' => {
                out.push(single(Tok::Caret));
                i += w;
            }
            '(' | '[' => {
                out.push(single(Tok::LParen));
                i += w;
            }
            ')' | ']' => {
                out.push(single(Tok::RParen));
                i += w;
            }
            ',' => {
                return Err(Error::at(
                    ErrorKind::Syntax,
                    (i, i + w),
                    "a comma is not allowed here: write decimals with a point (0.5), and \
                     coefficient lists as a polynomial (s^2 + 3s + 2)",
                ))
            }
            _ => {
                return Err(Error::at(
                    ErrorKind::Syntax,
                    (i, i + w),
                    format!("'{c}' is not part of an expression: use numbers, names, + - * / ^ and parentheses"),
                ))
            }
        }
    }
    out.push(Token {
        tok: Tok::End,
        span: (text.len(), text.len()),
    });
    Ok(out)
}

/// Most factors in one product: a product is a left-leaning chain, and
/// evaluation recurses along it.
const MAX_FACTORS: usize = 100;

fn balanced_sum(mut items: Vec<Expr>) -> Expr {
    if items.len() == 1 {
        return items.pop().expect("one item");
    }
    let right = items.split_off(items.len() / 2);
    let (a, b) = (balanced_sum(items), balanced_sum(right));
    let span = (a.span.0, b.span.1);
    Expr {
        node: Node::Add(Box::new(a), Box::new(b)),
        span,
    }
}

struct Parser<'a> {
    toks: Vec<Token>,
    pos: usize,
    depth: usize,
    /// Names that multiply a following parenthesis instead of calling it: `s(s+1)`.
    variables: &'a [&'a str],
    /// What a term may start with, for messages ("a number, s or '('").
    expected: &'a str,
}

/// Parses `text` (with an optional `G1(s) =` label already stripped by the caller).
pub fn parse(text: &str, variables: &[&str], expected: &str) -> Result<Expr> {
    if text.len() > MAX_LEN {
        return Err(Error::at(
            ErrorKind::Limit,
            (MAX_LEN, text.len()),
            format!("the text is longer than {MAX_LEN} characters: shorten it"),
        ));
    }
    if text.trim().is_empty() {
        return Err(Error::at(
            ErrorKind::Syntax,
            (0, text.len()),
            format!("the field is empty: type {expected}"),
        ));
    }
    let toks = lex(text)?;
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        variables,
        expected,
    };
    let e = p.expr()?;
    let t = p.peek().clone();
    match t.tok {
        Tok::End => Ok(e),
        Tok::RParen => Err(Error::at(
            ErrorKind::Syntax,
            t.span,
            "this ')' has no matching '(': remove it or add a '(' before it",
        )),
        _ => Err(Error::at(
            ErrorKind::Syntax,
            t.span,
            "unexpected text here: an operator may be missing before it",
        )),
    }
}

impl Parser<'_> {
    fn peek(&self) -> &Token {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }
    fn next(&mut self) -> Token {
        let t = self.peek().clone();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }
    fn enter(&mut self, span: (usize, usize)) -> Result<()> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(Error::at(
                ErrorKind::Limit,
                span,
                format!("the expression nests deeper than {MAX_DEPTH} levels: simplify it"),
            ));
        }
        Ok(())
    }

    /// A sum is built as a balanced tree of additions (a − b as a + (−b), the
    /// same number in IEEE arithmetic), so a long sum such as a reference of
    /// many steps nests log₂(n) deep, not n: evaluation recurses on the tree.
    fn expr(&mut self) -> Result<Expr> {
        let mut items = vec![self.term()?];
        loop {
            let op = self.peek().tok.clone();
            if op != Tok::Plus && op != Tok::Minus {
                break;
            }
            let sign = self.next();
            let rhs = self.term()?;
            items.push(if op == Tok::Plus {
                rhs
            } else {
                let span = (sign.span.0, rhs.span.1);
                Expr {
                    node: Node::Neg(Box::new(rhs)),
                    span,
                }
            });
        }
        Ok(balanced_sum(items))
    }

    fn term(&mut self) -> Result<Expr> {
        let mut lhs = self.unary()?;
        let mut factors = 1;
        loop {
            let t = self.peek().tok.clone();
            let (is_div, explicit) = match t {
                Tok::Star => (false, true),
                Tok::Slash => (true, true),
                Tok::Num(_) | Tok::Name(_) | Tok::LParen => (false, false),
                _ => return Ok(lhs),
            };
            if explicit {
                self.next();
            }
            factors += 1;
            if factors > MAX_FACTORS {
                return Err(Error::at(
                    ErrorKind::Limit,
                    self.peek().span,
                    format!("more than {MAX_FACTORS} factors in one product: group them in parentheses or shorten it"),
                ));
            }
            let rhs = self.unary()?;
            let span = (lhs.span.0, rhs.span.1);
            let node = if is_div {
                Node::Div(Box::new(lhs), Box::new(rhs))
            } else {
                Node::Mul(Box::new(lhs), Box::new(rhs))
            };
            lhs = Expr { node, span };
        }
    }

    fn unary(&mut self) -> Result<Expr> {
        let t = self.peek().clone();
        match t.tok {
            Tok::Minus | Tok::Plus => {
                self.next();
                self.enter(t.span)?;
                let inner = self.unary()?;
                self.depth -= 1;
                let span = (t.span.0, inner.span.1);
                if t.tok == Tok::Plus {
                    Ok(Expr {
                        node: inner.node,
                        span,
                    })
                } else {
                    Ok(Expr {
                        node: Node::Neg(Box::new(inner)),
                        span,
                    })
                }
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Expr> {
        let base = self.primary()?;
        if self.peek().tok == Tok::Caret {
            let caret = self.next();
            if self.peek().tok == Tok::End {
                return Err(Error::at(
                    ErrorKind::Syntax,
                    caret.span,
                    "'^' needs an exponent after it, such as s^2",
                ));
            }
            self.enter(caret.span)?;
            let exp = self.unary()?;
            self.depth -= 1;
            let span = (base.span.0, exp.span.1);
            return Ok(Expr {
                node: Node::Pow(Box::new(base), Box::new(exp)),
                span,
            });
        }
        Ok(base)
    }

    fn primary(&mut self) -> Result<Expr> {
        let t = self.next();
        match t.tok {
            Tok::Num(v) => Ok(Expr {
                node: Node::Num(v),
                span: t.span,
            }),
            Tok::Name(name) => {
                let is_variable = self.variables.contains(&name.as_str());
                if !is_variable && self.peek().tok == Tok::LParen {
                    let open = self.next();
                    let arg = self.group(open.span)?;
                    let span = (t.span.0, arg.1);
                    return Ok(Expr {
                        node: Node::Call(name, Box::new(arg.0)),
                        span,
                    });
                }
                Ok(Expr {
                    node: Node::Name(name),
                    span: t.span,
                })
            }
            Tok::LParen => {
                let (inner, end) = self.group(t.span)?;
                Ok(Expr {
                    node: inner.node,
                    span: (t.span.0, end),
                })
            }
            Tok::End => {
                let what = self.expected;
                let before = self.toks[..self.pos]
                    .iter()
                    .rev()
                    .nth(0)
                    .filter(|p| p.tok != Tok::End);
                let span = before.map(|p| p.span).unwrap_or(t.span);
                Err(Error::at(
                    ErrorKind::Syntax,
                    span,
                    format!("the expression ends too early: {what} should follow here"),
                ))
            }
            Tok::RParen => Err(Error::at(
                ErrorKind::Syntax,
                t.span,
                format!("expected {} before this ')'", self.expected),
            )),
            _ => Err(Error::at(
                ErrorKind::Syntax,
                t.span,
                format!("expected {} here, not an operator", self.expected),
            )),
        }
    }

    /// After an opening parenthesis: the inner expression and the end of the ')'.
    fn group(&mut self, open: (usize, usize)) -> Result<(Expr, usize)> {
        self.enter(open)?;
        if self.peek().tok == Tok::End {
            return Err(Error::at(
                ErrorKind::Syntax,
                open,
                "this '(' is never closed: add a ')'",
            ));
        }
        if self.peek().tok == Tok::RParen {
            let close = self.next();
            return Err(Error::at(
                ErrorKind::Syntax,
                (open.0, close.span.1),
                "empty parentheses: put an expression inside",
            ));
        }
        let inner = self.expr()?;
        self.depth -= 1;
        let close = self.peek().clone();
        if close.tok != Tok::RParen {
            if close.tok == Tok::End {
                return Err(Error::at(
                    ErrorKind::Syntax,
                    open,
                    "this '(' is never closed: add a ')'",
                ));
            }
            return Err(Error::at(
                ErrorKind::Syntax,
                close.span,
                "expected ')' or an operator here",
            ));
        }
        self.next();
        Ok((inner, close.span.1))
    }
}
