//! Where in its source a scene error lies: `file:line:column` for a key written in the scene
//! file, `--set KEY=VALUE` for one given on the command line, and a "did you mean" for a
//! near-miss key. Used by [`super::from_str`] to place every error it returns.

/// Line and column (1-based) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The dotted path of a key as serde_path_to_error writes it (`grains.list[2].x`) split into
/// plain components, array indices kept apart: `["grains", "list", "[2]", "x"]`.
fn components(path: &str) -> Vec<String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        while let Some(open) = rest.find('[') {
            if open > 0 {
                out.push(rest[..open].to_string());
            }
            let close = rest[open..].find(']').map_or(rest.len(), |c| open + c + 1);
            out.push(rest[open..close].to_string());
            rest = &rest[close..];
        }
        if !rest.is_empty() {
            out.push(rest.to_string());
        }
    }
    out
}

fn unquote(k: &str) -> String {
    k.trim().trim_matches('"').trim_matches('\'').to_string()
}

/// Line and column of the key `path` in the TOML `text`, or of the nearest enclosing table or
/// key written there when the key itself is not (a value that came from a default or a
/// sub-key of an inline table). A plain line scanner: tables, arrays of tables, dotted keys
/// and one level of inline tables, which is every form the scene files use.
pub fn find_key(text: &str, path: &str) -> Option<(usize, usize)> {
    let want = components(path);
    let mut table: Vec<String> = Vec::new();
    let mut arrays: std::collections::BTreeMap<String, usize> = Default::default();
    let mut best: Option<(usize, (usize, usize))> = None;
    let mut consider = |have: &[String], line: usize, col: usize| {
        let n = have.iter().zip(&want).take_while(|(a, b)| a == b).count();
        if n == have.len() && n > 0 && best.is_none_or(|(m, _)| n > m) {
            best = Some((n, (line, col)));
        }
    };
    for (k, raw_line) in text.lines().enumerate() {
        let line = k + 1;
        let trimmed = raw_line.trim_start();
        let indent = raw_line.len() - trimmed.len();
        let col0 = raw_line[..indent].chars().count() + 1;
        let code = trimmed.split('#').next().unwrap_or("").trim_end();
        if let Some(h) = code.strip_prefix("[[").and_then(|h| h.strip_suffix("]]")) {
            let name = h.trim().to_string();
            let index = arrays.entry(name.clone()).or_insert(0);
            table = name.split('.').map(unquote).collect();
            table.push(format!("[{index}]"));
            *index += 1;
            consider(&table, line, col0);
        } else if let Some(h) = code.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
            table = h.split('.').map(unquote).collect();
            consider(&table, line, col0);
        } else if let Some((key, value)) = code.split_once('=') {
            let mut full = table.clone();
            full.extend(key.split('.').map(unquote));
            consider(&full, line, col0);
            // One level of inline table: `grain_grain = { restitution = 0.3, friction = 1.2 }`.
            if let (true, Some(brace)) = (value.trim_start().starts_with('{'), raw_line.find('{')) {
                let mut pos = brace + 1;
                for item in raw_line[brace + 1..].split(',') {
                    if let Some((k2, _)) = item.split_once('=') {
                        let mut sub = full.clone();
                        sub.push(unquote(k2));
                        let lead = item.len() - item.trim_start().len();
                        consider(&sub, line, raw_line[..pos + lead].chars().count() + 1);
                    }
                    pos += item.len() + 1;
                }
            }
        }
    }
    best.map(|(_, at)| at)
}

/// The `--set` item that sets `path` or a table above it, if any (the last one wins, as when
/// they are applied).
pub fn find_override<'a>(overrides: &'a [String], path: &str) -> Option<&'a str> {
    let want = components(path);
    overrides.iter().rev().map(String::as_str).find(|o| {
        let key = o.split_once('=').map_or(*o, |(k, _)| k).trim();
        // The override sets the key, a table above it, or a key below it (an unknown table
        // `--set trverse.v0=1` is reported at `trverse`).
        components(key).iter().zip(&want).all(|(a, b)| a == b)
    })
}

/// Edit distance between two short keys (Levenshtein).
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// The dotted name of the table whose body holds `line` (1-based), or "" for the root.
pub fn table_at(text: &str, line: usize) -> String {
    let mut table = String::new();
    for l in text.lines().take(line.saturating_sub(1)) {
        let code = l.trim().split('#').next().unwrap_or("").trim();
        if let Some(h) = code.strip_prefix("[[").and_then(|h| h.strip_suffix("]]")) {
            table = h.trim().to_string();
        } else if let Some(h) = code.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
            table = h.trim().to_string();
        }
    }
    table
}

/// For a serde "unknown field `x`, expected one of `a`, `b`" (or "unknown variant") message:
/// the allowed name nearest to the unknown one, if it is a plausible typo.
pub fn suggestion(message: &str) -> Option<String> {
    let quoted: Vec<&str> = message.split('`').skip(1).step_by(2).collect();
    let (unknown, allowed) = quoted.split_first()?;
    let (d, best) = allowed
        .iter()
        .map(|a| (distance(unknown, a), *a))
        .min_by_key(|(d, _)| *d)?;
    (d <= 2.max(unknown.chars().count() / 3) && d > 0).then(|| best.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "version = 1\n\n[pack]\nphi = 0.7   # target\n\n[contact]\ngrain_grain = { restitution = 0.3, friction = 1.2 }\n\n[[grains.list]]\nx = 0.0\n[[grains.list]]\nx = 0.1\n";

    #[test]
    fn keys_are_found_with_line_and_column() {
        assert_eq!(find_key(TEXT, "pack.phi"), Some((4, 1)));
        assert_eq!(find_key(TEXT, "pack"), Some((3, 1)));
        assert_eq!(
            find_key(TEXT, "pack.phii"),
            Some((3, 1)),
            "falls back to the table"
        );
        assert_eq!(
            find_key(TEXT, "contact.grain_grain.friction"),
            Some((7, 36))
        );
        assert_eq!(find_key(TEXT, "grains.list[1].x"), Some((12, 1)));
        assert_eq!(find_key(TEXT, "basal.scale"), None);
        assert_eq!(line_col(TEXT, TEXT.find("phi").unwrap()), (4, 1));
    }

    #[test]
    fn overrides_and_suggestions() {
        let o = vec!["pack.phi=0.8".to_string(), "basal.scale=2".to_string()];
        assert_eq!(find_override(&o, "pack.phi"), Some("pack.phi=0.8"));
        assert_eq!(find_override(&o, "pack.dt"), None);
        let m = "unknown field `phii`, expected one of `compression`, `phi`, `phi_initial`";
        assert_eq!(suggestion(m).as_deref(), Some("phi"));
        assert_eq!(suggestion("unknown field `zzzzzz`, expected `phi`"), None);
    }
}
