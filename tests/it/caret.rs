//! `Error::marked`: the caret line under any span of any text, never a panic.

use ftc_playground::error::{Error, ErrorKind, MARK_WIDTH};

fn mark(text: &str, span: (usize, usize)) -> (String, String) {
    let m = Error::at(ErrorKind::Syntax, span, "x")
        .marked(text)
        .unwrap_or_else(|| panic!("{text:?} {span:?}: no mark"));
    let (line, carets) = m.split_once('\n').expect("two lines");
    (line.to_string(), carets.to_string())
}

/// The characters of `line` under the carets (columns count characters).
fn under(line: &str, carets: &str) -> String {
    let pad = carets.chars().take_while(|&c| c == ' ').count();
    let width = carets.chars().filter(|&c| c == '^').count();
    assert_eq!(carets.chars().count(), pad + width, "{carets:?}");
    line.chars().skip(pad).take(width).collect()
}

check! {
    fn multibyte_characters_are_one_column_each() {
        // (text, span in bytes, the characters marked)
        let cases: &[(&str, (usize, usize), &str)] = &[
            ("é+s", (0, 2), "é"),
            ("1/(s−1", (4, 7), "−"),       // U+2212, three bytes
            ("(s+1)/(s✓2)", (8, 11), "✓"),
            ("s😀1", (1, 5), "😀"),         // four bytes
            ("ééé", (2, 4), "é"),
            ("ééé", (1, 3), "éé"),          // both ends inside characters: widened
            ("a✓b", (2, 2), "✓"),           // empty span inside a character
            ("😀", (1, 3), "😀"),
        ];
        for &(text, span, want) in cases {
            let (line, carets) = mark(text, span);
            assert_eq!(line, text);
            assert_eq!(under(&line, &carets), want, "{text:?} {span:?}");
        }
        let (_, carets) = mark("1/(s−1", (7, 8));
        assert_eq!(carets, "     ^");
    }
}

check! {
    fn every_span_of_a_multibyte_string_marks_what_it_overlaps() {
        let text = "é✓😀−a\u{301}b"; // ends with a combining accent: still chars
        let len = text.len();
        for a in 0..=len + 3 {
            for b in 0..=len + 3 {
                let (line, carets) = mark(text, (a, b));
                assert_eq!(line, text);
                let width = carets.matches('^').count();
                assert!(width >= 1, "({a}, {b})");
                let (lo, hi) = (a.min(b), a.max(b));
                if lo < hi && lo < len {
                    // Exactly the characters whose bytes meet [lo, hi).
                    let want: String = text
                        .char_indices()
                        .filter(|&(i, c)| i < hi && i + c.len_utf8() > lo)
                        .map(|(_, c)| c)
                        .collect();
                    assert_eq!(under(&line, &carets), want, "({a}, {b})");
                }
            }
        }
    }
}

check! {
    fn odd_spans_and_texts_never_panic() {
        for text in ["", "s", "é", "😀😀", "\t\n"] {
            for span in [(0, 0), (5, 1), (usize::MAX, usize::MAX), (0, usize::MAX), (usize::MAX, 0)] {
                let (_, carets) = mark(text, span);
                assert!(carets.contains('^'), "{text:?} {span:?}");
            }
        }
        // Past the end points just after the text, as "ends too early" does.
        assert_eq!(mark("1 +", (3, 9)).1, "   ^");
        assert_eq!(mark("", (0, 0)), (String::new(), "^".to_string()));
        // A tab or newline is shown as one space so the carets stay under their place.
        assert_eq!(mark("1\t+\n", (2, 3)), ("1 + ".to_string(), "  ^".to_string()));
        assert!(Error::new(ErrorKind::Syntax, "x").marked("s").is_none());
        // Shifting never overflows.
        let e = Error::at(ErrorKind::Syntax, (usize::MAX - 1, usize::MAX), "x").shifted(10);
        assert!(e.marked("s").is_some());
    }
}

check! {
    fn a_long_text_is_cut_to_a_window_around_the_span() {
        // 4003 bytes of two- and three-byte characters around an ASCII culprit.
        let filler = |n: usize| "é−".repeat(n);
        for (before, after) in [(0, 800), (400, 400), (800, 0)] {
            let text = &format!("{}BAD{}", filler(before), filler(after));
            assert!(text.len() >= 4000);
            let at = text.find("BAD").expect("culprit kept");
            let (line, carets) = mark(text, (at, at + 3));
            assert!(line.chars().count() <= MARK_WIDTH, "{line}");
            assert!(line.contains("BAD"), "{line}");
            assert_eq!(under(&line, &carets), "BAD", "{line}\n{carets}");
            assert_eq!(line.starts_with('…'), before > 0, "{line}");
            assert_eq!(line.ends_with('…'), after > 0, "{line}");
        }
        // Spans that start inside a character, and spans at the very ends.
        let text = "✓".repeat(1400); // 4200 bytes
        for span in [(0, 1), (1, 2), (2100, 2101), (4199, 4200), (4200, 4200), (4199, 9999)] {
            let (line, carets) = mark(&text, span);
            assert!(line.chars().count() <= MARK_WIDTH);
            let marked = under(&line, &carets);
            assert!(
                marked == "✓" || (span.0 >= text.len() && marked.is_empty()),
                "{span:?}: {marked:?}"
            );
        }
        // A span wider than the window shows its start, with carets to the cut.
        let text = format!("{}{}", "é".repeat(100), "😀".repeat(2000));
        let (line, carets) = mark(&text, (200, text.len()));
        assert!(line.ends_with('…'));
        let marked = under(&line, &carets);
        assert!(!marked.is_empty() && marked.chars().all(|c| c == '😀'), "{marked}");
        assert!(line.starts_with('…') && line.contains("é😀"), "{line}");
    }
}

check! {
    fn parse_errors_of_multibyte_text_mark_without_panic() {
        let texts = [
            "é", "s✓", "😀(s+1)", "1 − s", "1/(s−1", "(s+1)/(s✓2)", "s^é", "2😀s",
            "−", "1/(s+1)✓", "ééé(", "\u{301}",
        ];
        for t in texts {
            let long = format!("{}{t}{}", "s+".repeat(100), "+s".repeat(100));
            for text in [t.to_string(), long] {
                if let Err(e) = ftc_playground::tf::parse(&text) {
                    let m = e.marked(&text).expect("parse errors have a span");
                    assert!(m.contains('^'), "{text:?}: {m}");
                }
                if let Err(e) = ftc_playground::signal::parse(&text) {
                    if let Some(m) = e.marked(&text) {
                        assert!(m.contains('^'), "{text:?}: {m}");
                    }
                }
            }
        }
    }
}
