//! The report as one self-contained HTML page: `index.html`, the
//! Markdown's headings, paragraphs and tables with the figures inline.

/// HTML text and attribute values: `& < > " '` escaped.
pub(super) fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// The page of a report: its Markdown `md` (headings, paragraphs and
/// tables; image links left out) as HTML, then each figure (name, SVG)
/// inline.
pub(super) fn page(md: &str, figs: &[(String, String)]) -> String {
    let mut html = String::from("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>wetcell report</title><style>body{font-family:sans-serif;max-width:1200px;margin:auto} table{border-collapse:collapse;font-size:13px} td,th{border:1px solid #aaa;padding:2px 5px} .fig{margin:1em 0}</style></head><body>\n");
    // The Markdown tables as HTML, minimal: one <pre> per section would lose
    // the tables, so convert the table lines.
    let mut in_table = false;
    for line in md.lines() {
        if line.starts_with("![") {
            continue;
        }
        if line.starts_with('|') {
            if line.starts_with("|---") {
                continue;
            }
            if !in_table {
                html.push_str("<table>\n");
                in_table = true;
            }
            let cells: Vec<&str> = line.trim_matches('|').split('|').collect();
            html.push_str("<tr>");
            for c in cells {
                html.push_str(&format!("<td>{}</td>", html_escape(c.trim())));
            }
            html.push_str("</tr>\n");
            continue;
        }
        if in_table {
            html.push_str("</table>\n");
            in_table = false;
        }
        if let Some(h) = line.strip_prefix("## ") {
            html.push_str(&format!("<h2>{}</h2>\n", html_escape(h)));
        } else if let Some(h) = line.strip_prefix("# ") {
            html.push_str(&format!("<h1>{}</h1>\n", html_escape(h)));
        } else if !line.trim().is_empty() {
            html.push_str(&format!("<p>{}</p>\n", html_escape(line)));
        }
    }
    if in_table {
        html.push_str("</table>\n");
    }
    for (name, svg) in figs {
        let body = svg.find("<svg").map(|k| &svg[k..]).unwrap_or(svg);
        html.push_str(&format!(
            "<div class=\"fig\" id=\"{}\">{body}</div>\n",
            html_escape(name)
        ));
    }
    html.push_str("</body></html>\n");
    html
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn html_escape_leaves_no_markup_in_text_or_attributes() {
        for hostile in [
            "<script>alert(1)</script>",
            "\" onmouseover=\"x",
            "' onload='x",
            "a & b; $(rm -rf ~) `id`",
            "../../etc/passwd\n<img src=x>",
            "nul\0byte",
        ] {
            let e = html_escape(hostile);
            assert!(!e.contains('<') && !e.contains('>'), "{e}");
            assert!(!e.contains('"') && !e.contains('\''), "{e}");
            // Every `&` starts an entity this function wrote.
            for (k, _) in e.match_indices('&') {
                let rest = &e[k..];
                assert!(
                    ["&amp;", "&lt;", "&gt;", "&quot;", "&#39;"]
                        .iter()
                        .any(|x| rest.starts_with(x)),
                    "{e}"
                );
            }
        }
    }
}
