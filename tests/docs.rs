//! The documentation holds together: every relative link in README.md and
//! `docs/**/*.md` points to a file or folder of the repository (and, with a
//! `#fragment` into a markdown file, to one of its headings), and README.md
//! stays short enough to read in ten minutes.
//!
//! A link is `[text](target)` or `![alt](target)`, text over several lines
//! included; links inside code (fenced blocks and `inline spans`) are not
//! links. Targets with a scheme (`https:`, `mailto:`) are not checked.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// README.md's limit, in words as `wc -w` counts them.
const README_MAX_WORDS: usize = 4_800;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// README.md and every `.md` file under `docs/`, sorted.
fn markdown_files() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md")];
    let mut stack = vec![root().join("docs")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The text outside code: fenced blocks become empty lines, inline code
/// spans (which may cross line breaks) become a space.
fn prose(text: &str) -> String {
    let mut unfenced = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            unfenced.push_str(line);
        }
        unfenced.push('\n');
    }
    let mut out = String::new();
    let mut in_code = false;
    for c in unfenced.chars() {
        if c == '`' {
            in_code = !in_code;
            out.push(' ');
        } else if !in_code {
            out.push(c);
        } else if c == '\n' {
            out.push('\n');
        }
    }
    out
}

/// Every link target in `text` with the line it is on.
fn links(text: &str) -> Vec<(usize, String)> {
    let text = prose(text);
    let mut out = Vec::new();
    let mut rest = text.as_str();
    let mut offset = 0;
    while let Some(i) = rest.find("](") {
        let start = i + 2;
        let target: String = rest[start..]
            .chars()
            .take_while(|&c| c != ')' && !c.is_whitespace())
            .collect();
        let line = text[..offset + i].matches('\n').count() + 1;
        out.push((line, target));
        offset += start;
        rest = &rest[start..];
    }
    out
}

/// GitHub's anchor for a heading: lower case, spaces to hyphens, every
/// character other than letters, digits, `-` and `_` dropped.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a markdown file's headings (repeated headings get `-1`,
/// `-2`, ... as on GitHub).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let heading = line.trim_start_matches('#');
        if !heading.starts_with(' ') {
            continue;
        }
        let base = slug(heading);
        let mut s = base.clone();
        let mut n = 0;
        while out.contains(&s) {
            n += 1;
            s = format!("{base}-{n}");
        }
        out.insert(s);
    }
    out
}

/// Where a link in `file` points, or why it points nowhere.
fn check(file: &Path, target: &str) -> Result<(), String> {
    if target.is_empty() {
        return Err("empty link".into());
    }
    if target.contains("://") || target.starts_with("mailto:") {
        return Ok(());
    }
    let (path, fragment) = match target.split_once('#') {
        Some((p, f)) => (p, Some(f)),
        None => (target, None),
    };
    let dest = if path.is_empty() {
        file.to_path_buf()
    } else if let Some(abs) = path.strip_prefix('/') {
        root().join(abs)
    } else {
        file.parent().unwrap().join(path)
    };
    if !dest.exists() {
        return Err(format!("{} does not exist", dest.display()));
    }
    let dest = dest.canonicalize().unwrap();
    if !dest.starts_with(root().canonicalize().unwrap()) {
        return Err(format!("{} is outside the repository", dest.display()));
    }
    if let Some(f) = fragment
        && dest.extension().is_some_and(|x| x == "md")
    {
        let text = std::fs::read_to_string(&dest).unwrap();
        if !anchors(&text).contains(f) {
            return Err(format!(
                "{} has no heading with the anchor #{f}",
                dest.display()
            ));
        }
    }
    Ok(())
}

#[test]
fn every_relative_link_in_the_docs_points_to_a_file_of_the_repository() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for file in markdown_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, target) in links(&text) {
            checked += 1;
            if let Err(why) = check(&file, &target) {
                let rel = file.strip_prefix(root()).unwrap().display().to_string();
                broken.push(format!("{rel}:{line}: ({target}): {why}"));
            }
        }
    }
    assert!(
        checked > 50,
        "only {checked} links found: is the link parser broken?"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn readme_is_short() {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    let words = text.split_whitespace().count();
    assert!(
        words <= README_MAX_WORDS,
        "README.md has {words} words, more than {README_MAX_WORDS}: move reference material to docs/"
    );
}

#[test]
fn the_link_parser_finds_links_and_skips_code() {
    let text = "See [the\nworld](docs/world.md#the-screens) and ![fig](a.png).\n\
                `[not](a link)` and\n```\n[nor](this)\n```\n[last](#x)\n";
    let found: Vec<String> = links(text).into_iter().map(|(_, t)| t).collect();
    assert_eq!(found, ["docs/world.md#the-screens", "a.png", "#x"]);
    assert_eq!(
        slug(" Designing a world: `cgrail probe`"),
        "designing-a-world-cgrail-probe"
    );
    assert_eq!(
        slug(" The default world's probe"),
        "the-default-worlds-probe"
    );
    let a = anchors("# A\n## A\n```\n# B\n```\n#C\n");
    assert_eq!(a, BTreeSet::from(["a".to_string(), "a-1".to_string()]));
}
