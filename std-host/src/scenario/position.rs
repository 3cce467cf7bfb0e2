//! Positions in a scenario's text: byte offsets to lines and columns, dotted key paths to
//! the spans of their keys and values, and diagnostics placed there.

use super::*;

/// 1-based (line, column) of byte `offset` in `src` (clamped to the text).
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let bytes = src.as_bytes();
    let off = offset.min(bytes.len());
    let line_start = bytes[..off]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let line = bytes[..off].iter().filter(|&&b| b == b'\n').count() + 1;
    let col = String::from_utf8_lossy(&bytes[line_start..off])
        .chars()
        .count()
        + 1;
    (line, col)
}

/// The text of 1-based line `line`, shortened to 120 characters.
pub(super) fn line_text(src: &str, line: usize) -> Option<String> {
    let l = src.lines().nth(line.checked_sub(1)?)?;
    let l = l.trim_end();
    if l.is_empty() {
        return None;
    }
    let mut s: String = l.chars().take(120).collect();
    if l.chars().count() > 120 {
        s.push('…');
    }
    Some(s)
}

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// Splits `a.b[2].c` into segments (keys with dots or brackets inside quotes are not
/// supported).
pub fn split_path(path: &str) -> Vec<Segment> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        let key_end = rest.find('[').unwrap_or(rest.len());
        if key_end > 0 {
            out.push(Segment::Key(rest[..key_end].to_string()));
        }
        rest = &rest[key_end..];
        while let Some(stripped) = rest.strip_prefix('[') {
            let close = stripped.find(']').unwrap_or(stripped.len());
            if let Ok(i) = stripped[..close].parse() {
                out.push(Segment::Index(i));
            }
            rest = stripped.get(close + 1..).unwrap_or("");
        }
    }
    out
}

/// Where a key path is in a document.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Located {
    /// The key's bytes (absent for array elements).
    pub key: Option<Range<usize>>,
    /// The value's bytes.
    pub value: Range<usize>,
}

/// The value at a key path and its key's span.
pub(super) fn lookup<'a, 'i>(
    doc: &'a Spanned<DeTable<'i>>,
    path: &str,
) -> Option<(Option<Range<usize>>, &'a Spanned<DeValue<'i>>)> {
    let mut key = None;
    let mut cur: Option<&'a Spanned<DeValue<'i>>> = None;
    for seg in split_path(path) {
        let table = match cur {
            None => Some(doc.get_ref()),
            Some(v) => v.get_ref().as_table(),
        };
        let next = match seg {
            Segment::Key(k) => {
                let (ks, v) = table?.iter().find(|(ks, _)| ks.get_ref() == &k)?;
                key = Some(ks.span());
                v
            }
            Segment::Index(n) => {
                key = None;
                cur?.get_ref().as_array()?.get(n)?
            }
        };
        cur = Some(next);
    }
    Some((key, cur?))
}

pub(super) fn value_at<'a, 'i>(
    doc: &'a Spanned<DeTable<'i>>,
    path: &str,
) -> Option<&'a Spanned<DeValue<'i>>> {
    lookup(doc, path).map(|(_, v)| v)
}

pub(super) fn locate_in(doc: &Spanned<DeTable<'_>>, path: &str) -> Option<Located> {
    let (key, v) = lookup(doc, path)?;
    Some(Located {
        key,
        value: v.span(),
    })
}

/// Looks a key path up in the TOML text `src`.
pub fn locate(src: &str, path: &str) -> Option<Located> {
    let doc = DeTable::parse(src).ok()?;
    locate_in(&doc, path)
}

/// Best guess of the key path at a byte offset, from the text alone (for syntax errors,
/// where there is no parsed document): the enclosing `[table]` header and the key on the line.
pub(super) fn path_at_offset(src: &str, offset: usize) -> String {
    let (line, _) = line_col(src, offset);
    let mut header = String::new();
    let mut on_line = None;
    for (i, l) in src.lines().enumerate() {
        let t = l.trim();
        let is_line = i + 1 == line;
        if let Some(h) = t.strip_prefix('[') {
            let h = h.trim_start_matches('[');
            if let Some(end) = h.find(']') {
                header = h[..end].trim().replace(' ', "");
                if is_line {
                    on_line = Some(header.clone());
                }
            } else if is_line {
                // An unclosed header: its name up to the first space.
                let name = h.split_whitespace().next().unwrap_or("");
                if !name.is_empty() {
                    on_line = Some(name.to_string());
                }
            }
        } else if is_line {
            if let Some(eq) = t.find('=') {
                let k = t[..eq].trim();
                let ok = !k.is_empty()
                    && k.chars()
                        .all(|c| c.is_alphanumeric() || "_-.\"' ".contains(c));
                if ok {
                    let k = k.replace(['"', '\'', ' '], "");
                    on_line = Some(if header.is_empty() {
                        k
                    } else {
                        format!("{header}.{k}")
                    });
                }
            }
        }
        if is_line {
            break;
        }
    }
    match on_line.filter(|p| !p.is_empty()) {
        Some(p) => p,
        None if !header.is_empty() => header,
        None => "(document)".into(),
    }
}

pub(super) fn diag_at(
    src: &str,
    file: &str,
    offset: usize,
    path: String,
    message: String,
) -> Diagnostic {
    let (line, column) = line_col(src, offset);
    Diagnostic {
        file: file.to_string(),
        line,
        column,
        path,
        message,
        snippet: line_text(src, line),
    }
}
