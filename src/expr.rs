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
//!          | tf '(' list ',' list ')' | zpk '(' list ',' list ',' expr ')'
//! list    := '[' item* ']' | expr        items apart by commas or spaces, as MATLAB and numpy write them
//! ```
//!
//! `tf` and `zpk` (also `ct.tf`, `control.tf`) are read where `s` is a
//! variable, and become the tree of the polynomials they name, highest power
//! first as python-control orders coefficients.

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
    Comma,
    End,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    span: (usize, usize),
}

/// The functions that name a transfer function by its coefficients, with the
/// prefixes python-control's users write before them.
fn list_function(name: &str) -> Option<&'static str> {
    match name.strip_prefix("control.").or(name.strip_prefix("ct.")).unwrap_or(name) {
        "tf" => Some("tf"),
        "zpk" => Some("zpk"),
        _ => None,
    }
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

/// Long because it is one arm a kind of token.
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
                match crate::decimal::parse_f64(s) {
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
            // π is pi, as papers and slides write it.
            '\u{3c0}' => {
                out.push(Token { tok: Tok::Name("pi".into()), span: (i, i + w) });
                i += w;
            }
            'a'..='z' | 'A'..='Z' | '_' => {
                let start = i;
                let mut dotted = false;
                loop {
                    while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                        i += 1;
                    }
                    // `ct.tf`, `control.zpk`: one dot between two names, once.
                    if !dotted && b.get(i) == Some(&b'.') && b.get(i + 1).is_some_and(|c| c.is_ascii_alphabetic()) {
                        dotted = true;
                        i += 1;
                        continue;
                    }
                    break;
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
                out.push(single(Tok::Comma));
                i += w;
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

/// Where a divisor is followed by a factor with no operator between, as in
/// `1/(2s+1)(s+3)`: juxtaposition binds like `*`, so that reads as
/// (s+3)/(2s+1), which is seldom what was meant. Returns the divisor and the
/// factor after it, as spans (for a warning that suggests parentheses).
pub fn product_after_division(text: &str) -> Option<((usize, usize), (usize, usize))> {
    let toks = lex(text).ok()?;
    let group_end = |open: usize| -> Option<usize> {
        let mut depth = 0usize;
        for (j, t) in toks.iter().enumerate().skip(open) {
            match t.tok {
                Tok::LParen => depth += 1,
                Tok::RParen => {
                    depth -= 1;
                    if depth == 0 {
                        return Some(j);
                    }
                }
                Tok::End => return None,
                _ => {}
            }
        }
        None
    };
    for i in 0..toks.len() {
        if toks[i].tok != Tok::Slash {
            continue;
        }
        let Some(first) = toks.get(i + 1) else { continue };
        let last = match first.tok {
            Tok::LParen => group_end(i + 1)?,
            Tok::Num(_) => i + 1,
            Tok::Name(ref n) if n == "s" => i + 1,
            _ => continue,
        };
        let Some(next) = toks.get(last + 1) else { continue };
        let next_end = match next.tok {
            Tok::LParen => group_end(last + 1)?,
            Tok::Name(_) | Tok::Num(_) => last + 1,
            _ => continue,
        };
        return Some(((first.span.0, toks[last].span.1), (next.span.0, toks[next_end].span.1)));
    }
    None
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
    text: &'a str,
    /// Inside a coefficient list: no product by juxtaposition, and a sign
    /// after a blank and before a non-blank starts the next item (`[1 -3]`).
    in_list: bool,
}

/// Most coefficients in one list, past any degree a field accepts.
const MAX_LIST: usize = 100;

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
        text,
        in_list: false,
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
        Tok::Comma => Err(comma_error(t.span)),
        _ => Err(Error::at(
            ErrorKind::Syntax,
            t.span,
            "unexpected text here: an operator may be missing before it",
        )),
    }
}

fn comma_error(span: (usize, usize)) -> Error {
    Error::at(
        ErrorKind::Syntax,
        span,
        "a comma is not allowed here: write decimals with a point (0.5); coefficient \
         lists go inside tf([1, 3], [1, 3, 2]) or zpk([-3], [-1, -2], 1)",
    )
}

fn num(v: f64, span: (usize, usize)) -> Expr {
    Expr { node: Node::Num(v), span }
}

fn s_at(span: (usize, usize)) -> Expr {
    Expr { node: Node::Name("s".into()), span }
}

fn bin(node: fn(Box<Expr>, Box<Expr>) -> Node, a: Expr, b: Expr, span: (usize, usize)) -> Expr {
    Expr { node: node(Box::new(a), Box::new(b)), span }
}

/// c0 s^(n-1) + … + c(n-1), each term spanning its coefficient; 0 when empty.
fn polynomial(items: Vec<Expr>, span: (usize, usize)) -> Expr {
    if items.is_empty() {
        return num(0.0, span);
    }
    let n = items.len();
    let terms = items
        .into_iter()
        .enumerate()
        .map(|(i, c)| {
            let sp = c.span;
            let power = bin(Node::Pow, s_at(sp), num((n - 1 - i) as f64, sp), sp);
            bin(Node::Mul, c, power, sp)
        })
        .collect();
    balanced_sum(terms)
}

/// k (s − z0)(s − z1)… over (s − p0)(s − p1)…, as zpk names it. A root
/// written with j (or i), as python-control's and MATLAB's zpk take them,
/// must be a number and come with its conjugate: the pair a ± bj is the real
/// factor s² − 2a s + a² + b².
fn product_of_roots(roots: Vec<Expr>, span: (usize, usize)) -> Result<Expr> {
    let mut out = num(1.0, span);
    let mut unpaired: Vec<((f64, f64), (usize, usize))> = Vec::new();
    for r in roots {
        let sp = r.span;
        if !imaginary(&r) {
            out = bin(Node::Mul, out, bin(Node::Sub, s_at(sp), r, sp), sp);
            continue;
        }
        // A division by zero is not finite.
        let Some(nalgebra::Complex { re, im }) = complex_value(&r).filter(|z| z.re.is_finite() && z.im.is_finite()) else {
            return Err(Error::at(
                ErrorKind::Unsupported,
                sp,
                "a complex root is written with numbers, pi and j only, as -1+2j (no parameters, powers or functions): \
                 write the pair with a parameter as a real quadratic, (s+a)^2+b^2 for -a ± bj",
            ));
        };
        if im == 0.0 {
            out = bin(Node::Mul, out, bin(Node::Sub, s_at(sp), num(re, sp), sp), sp);
            continue;
        }
        let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (re.abs() + im.abs());
        match unpaired.iter().position(|&((a, b), _)| near(a, re) && near(-b, im)) {
            Some(k) => {
                let ((a, b), first) = unpaired.remove(k);
                // The pair's mean, so that two texts a hair apart still make a real factor.
                let (re, im) = ((re + a) / 2.0, (im.abs() + b.abs()) / 2.0);
                let both = (first.0.min(sp.0), first.1.max(sp.1));
                let (b, c) = (-2.0 * re, re * re + im * im);
                if !(b.is_finite() && c.is_finite()) {
                    return Err(Error::at(
                        ErrorKind::Math,
                        both,
                        "this pair's real factor s^2 - 2a s + a^2 + b^2 overflows double precision: use smaller numbers",
                    ));
                }
                let quadratic = polynomial(vec![num(1.0, both), num(b, both), num(c, both)], both);
                out = bin(Node::Mul, out, quadratic, both);
            }
            None => unpaired.push(((re, im), sp)),
        }
    }
    if let Some(&((re, im), sp)) = unpaired.first() {
        let z = |im: f64| format!("{}{}{}j", crate::decimal::num(re), if im < 0.0 { "-" } else { "+" }, crate::decimal::num(im.abs()));
        return Err(Error::at(
            ErrorKind::Unsupported,
            sp,
            format!(
                "the complex root {} has no conjugate {} in this list: a real system's complex roots come in pairs; add it",
                z(im),
                z(-im)
            ),
        ));
    }
    Ok(out)
}

/// Whether `e` names j or i, the imaginary unit of a zpk list.
fn imaginary(e: &Expr) -> bool {
    match &e.node {
        Node::Name(n) => n == "j" || n == "i",
        Node::Num(_) => false,
        Node::Neg(a) | Node::Call(_, a) => imaginary(a),
        Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) | Node::Pow(a, b) => imaginary(a) || imaginary(b),
    }
}

/// The complex value of a tree of numbers, pi and j (or i) joined by + − × ÷,
/// or None if it names anything else or raises to a power.
fn complex_value(e: &Expr) -> Option<nalgebra::Complex<f64>> {
    Some(match &e.node {
        Node::Num(v) => nalgebra::Complex::new(*v, 0.0),
        Node::Name(n) if n == "j" || n == "i" => nalgebra::Complex::i(),
        Node::Name(n) if n == "pi" => nalgebra::Complex::new(std::f64::consts::PI, 0.0),
        Node::Neg(a) => -complex_value(a)?,
        Node::Add(a, b) => complex_value(a)? + complex_value(b)?,
        Node::Sub(a, b) => complex_value(a)? - complex_value(b)?,
        Node::Mul(a, b) => complex_value(a)? * complex_value(b)?,
        Node::Div(a, b) => complex_value(a)? / complex_value(b)?,
        Node::Name(_) | Node::Call(..) | Node::Pow(..) => return None,
    })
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
            if self.in_list && self.starts_item() {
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
                // In a list a blank separates items; without one, `2pi` still multiplies.
                Tok::Num(_) | Tok::Name(_) | Tok::LParen if !self.in_list || !self.blank_before() => (false, false),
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
                let rational = self.variables.contains(&"s");
                if let (Some(f), true, Tok::LParen) = (list_function(&name), rational, &self.peek().tok) {
                    let open = self.next();
                    return self.list_call(f, t.span, open.span);
                }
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
            Tok::Comma if !self.in_list => Err(comma_error(t.span)),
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
        let in_list = std::mem::replace(&mut self.in_list, false);
        let inner = self.expr()?;
        self.in_list = in_list;
        self.depth -= 1;
        let close = self.peek().clone();
        if close.tok != Tok::RParen {
            if close.tok == Tok::Comma {
                return Err(comma_error(close.span));
            }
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
        // `(` closes with `)` and `[` with `]`: a mix is a typo that would read silently.
        let opened = self.text[open.0..].chars().next();
        let closed = self.text[close.span.0..].chars().next();
        if matches!((opened, closed), (Some('('), Some(']')) | (Some('['), Some(')'))) {
            let want = if opened == Some('(') { ')' } else { ']' };
            return Err(Error::at(
                ErrorKind::Syntax,
                close.span,
                format!("this closes a '{}' opened earlier: close it with '{want}'", opened.unwrap_or('(')),
            ));
        }
        Ok((inner, close.span.1))
    }

    /// Whether a blank stands just before the token ahead.
    fn blank_before(&self) -> bool {
        let a = self.peek().span.0;
        self.text[..a].chars().next_back().is_some_and(char::is_whitespace)
    }

    /// Whether the sign ahead begins a new list item: a blank before it and
    /// none after, as MATLAB reads `[1 -3]` (two items) and `[1 - 3]` (one).
    fn starts_item(&self) -> bool {
        let b = self.peek().span.1;
        self.blank_before() && !self.text[b..].chars().next().is_some_and(char::is_whitespace)
    }

    /// `tf(num, den)` or `zpk(zeros, poles, gain)` after its '(': the tree
    /// of the rational function they name.
    fn list_call(&mut self, f: &'static str, name: (usize, usize), open: (usize, usize)) -> Result<Expr> {
        self.enter(open)?;
        let (a, a_span) = self.list()?;
        self.expect_comma(f, open)?;
        let (b, b_span) = self.list()?;
        let node = if f == "tf" {
            if b.is_empty() {
                return Err(Error::at(ErrorKind::Syntax, b_span, "tf's denominator is empty: give its coefficients, highest power first"));
            }
            let (num_p, den_p) = (polynomial(a, a_span), polynomial(b, b_span));
            Node::Div(Box::new(num_p), Box::new(den_p))
        } else {
            self.expect_comma(f, open)?;
            let gain = self.expr()?;
            let zeros = product_of_roots(a, open)?;
            let poles = product_of_roots(b, open)?;
            let sp = gain.span;
            Node::Div(Box::new(bin(Node::Mul, gain, zeros, sp)), Box::new(poles))
        };
        let close = self.next();
        match close.tok {
            Tok::RParen => {}
            Tok::Comma => {
                return Err(Error::at(
                    ErrorKind::Syntax,
                    close.span,
                    format!("{f}(...) takes {} arguments here: remove this one", if f == "tf" { "two" } else { "three" }),
                ))
            }
            _ => return Err(Error::at(ErrorKind::Syntax, open, format!("this '(' of {f} is never closed: add a ')'"))),
        }
        self.depth -= 1;
        Ok(Expr { node, span: (name.0, close.span.1) })
    }

    fn expect_comma(&mut self, f: &str, open: (usize, usize)) -> Result<()> {
        let t = self.next();
        if t.tok == Tok::Comma {
            return Ok(());
        }
        let usage = if f == "tf" { "tf([1, 3], [1, 3, 2])" } else { "zpk([-3], [-1, -2], 1)" };
        Err(Error::at(ErrorKind::Syntax, if t.tok == Tok::End { open } else { t.span }, format!("{f} takes its arguments apart by commas, as in {usage}")))
    }

    /// A bracketed list of items (commas or blanks between them), or one
    /// expression standing for a list of one; with the list's span.
    fn list(&mut self) -> Result<(Vec<Expr>, (usize, usize))> {
        let open = self.peek().clone();
        let bracket = open.tok == Tok::LParen && self.text[open.span.0..].starts_with('[');
        if !bracket {
            let e = self.expr()?;
            let sp = e.span;
            return Ok((vec![e], sp));
        }
        self.next();
        self.enter(open.span)?;
        let in_list = std::mem::replace(&mut self.in_list, true);
        let mut items = Vec::new();
        let close = loop {
            match self.peek().tok {
                Tok::RParen if self.text[self.peek().span.0..].starts_with(']') => break self.next(),
                Tok::RParen => return Err(Error::at(ErrorKind::Syntax, open.span, "this '[' is never closed: add a ']'")),
                Tok::Comma if !items.is_empty() => {
                    let comma = self.next();
                    if self.peek().tok == Tok::Comma {
                        return Err(Error::at(
                            ErrorKind::Syntax,
                            (comma.span.0, self.peek().span.1),
                            "two commas in a row: a coefficient is missing between them",
                        ));
                    }
                }
                Tok::End => return Err(Error::at(ErrorKind::Syntax, open.span, "this '[' is never closed: add a ']'")),
                _ => {
                    if items.len() == MAX_LIST {
                        return Err(Error::at(ErrorKind::Limit, self.peek().span, format!("more than {MAX_LIST} coefficients in one list")));
                    }
                    items.push(self.expr()?);
                }
            }
        };
        self.in_list = in_list;
        self.depth -= 1;
        Ok((items, (open.span.0, close.span.1)))
    }

}
