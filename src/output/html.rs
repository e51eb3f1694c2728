//! A single self-contained HTML page: no network, no script, figures inline as `data:` URIs,
//! so that a report can be mailed, archived beside the data, or opened years later as it was.

use std::fmt::Write as _;
use std::path::Path;

use super::OutputError;

/// Text made safe for HTML content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A table: a header row and body rows, every cell escaped.
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::from("<table>\n<thead><tr>");
    for h in header {
        let _ = write!(s, "<th>{}</th>", escape(h));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for row in rows {
        s.push_str("<tr>");
        for cell in row {
            let _ = write!(s, "<td>{}</td>", escape(cell));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody>\n</table>\n");
    s
}

/// A PNG file as an inline figure with a caption.
pub fn figure(png: &Path, caption: &str) -> Result<String, OutputError> {
    let bytes = std::fs::read(png).map_err(|e| OutputError::new(png, e))?;
    Ok(format!(
        "<figure><img alt=\"{alt}\" src=\"data:image/png;base64,{data}\"><figcaption>{alt}\
         </figcaption></figure>\n",
        alt = escape(caption),
        data = base64(&bytes)
    ))
}

/// One section of a page: a heading and its (already escaped) HTML body.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Heading text.
    pub title: String,
    /// HTML body.
    pub body: String,
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;\
color:#222;line-height:1.4}h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;\
padding-bottom:.2em;margin-top:2em}table{border-collapse:collapse;margin:1em 0;font-size:.9em}\
th,td{border:1px solid #ccc;padding:.25em .5em;text-align:left;vertical-align:top;overflow-wrap:anywhere}\
th{background:#f2f2f2}td.pass{background:#e6f4e6}td.miss{background:#fbe3e3}\
figure{margin:1em 0}img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.9em;color:#555}\
code,pre{font-family:monospace;font-size:.9em}pre{background:#f7f7f7;padding:.6em;overflow-x:auto}";

/// Writes a complete page to `path` (through a temporary file, so that a reader never sees a
/// half-written page).
pub fn write_page(path: &Path, title: &str, sections: &[Section]) -> Result<(), OutputError> {
    let mut s = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n\
         <style>{STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n",
        t = escape(title)
    );
    s.push_str("<nav><ul>\n");
    for (k, sec) in sections.iter().enumerate() {
        let _ = writeln!(s, "<li><a href=\"#s{k}\">{}</a></li>", escape(&sec.title));
    }
    s.push_str("</ul></nav>\n");
    for (k, sec) in sections.iter().enumerate() {
        let _ = write!(
            s,
            "<section id=\"s{k}\">\n<h2>{}</h2>\n{}</section>\n",
            escape(&sec.title),
            sec.body
        );
    }
    s.push_str("</body>\n</html>\n");
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| OutputError::new(dir, e))?;
    }
    let tmp = path.with_extension("html.tmp");
    std::fs::write(&tmp, s).map_err(|e| OutputError::new(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| OutputError::new(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), coded, "{plain}");
        }
    }

    #[test]
    fn escape_leaves_no_markup() {
        assert_eq!(
            escape("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }
}
