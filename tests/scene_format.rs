//! `docs/scene-format.md` against the scene parser: every key the parser
//! accepts is in the page, the page names no key the parser lacks, and every
//! default the page writes as a TOML value is the parser's own default.
//! Needs no device.
//!
//! The parser's keys come from its errors: the schema denies unknown fields,
//! so a scene with an unknown key in a table is refused with a message that
//! lists every key that table accepts ("unknown field `x`, expected one of
//! `a`, `b`, ..."). The page's keys come from its convention: each table has
//! a `## ` section whose heading names the table in backticks, and in it one
//! Markdown table whose header starts `| key |`, one row a key, the key in
//! backticks in the first column and the default in the third.

use std::collections::BTreeSet;
use std::path::Path;

use shadelab::Scene;

const DOC: &str = "docs/scene-format.md";
const UNKNOWN: &str = "zzz_not_a_key";

/// One table of the scene file: the heading the page gives it, and scene
/// text with `KEY` where a `key = value` line goes.
struct Table {
    heading: &'static str,
    template: &'static str,
}

const TABLES: &[Table] = &[
    Table {
        heading: "the top level",
        template: "KEY\n",
    },
    Table {
        heading: "[output]",
        template: "[output]\nKEY\n",
    },
    Table {
        heading: "[camera]",
        template: "[camera]\nKEY\n",
    },
    Table {
        heading: "[lighting]",
        template: "[lighting]\nKEY\n",
    },
    Table {
        heading: "[[light]]",
        template: "[[light]]\nKEY\n",
    },
    Table {
        heading: "[[object]]",
        template: "[[object]]\nKEY\n",
    },
    // A named material and an inline one take the same keys: one section.
    Table {
        heading: "[materials.NAME]",
        template: "[[object]]\nmaterial = \"probe\"\n[materials.probe]\nKEY\n",
    },
    Table {
        heading: "[materials.NAME]",
        template: "[[object]]\nmaterial = { KEY }\n",
    },
    Table {
        heading: "[environment]",
        template: "[environment]\nKEY\n",
    },
];

impl Table {
    /// The scene with `line` where a key goes ("" for none).
    fn with(&self, line: &str) -> String {
        self.template.replace("KEY", line)
    }
}

/// Keys whose being given is itself recorded (an image size set in the file,
/// a shadow map size or filter that `quality = "auto"` then leaves alone, an
/// object that names a material and so does not take a mesh file's own):
/// their defaults are checked to parse, not to leave the scene unchanged.
const GIVEN_IS_RECORDED: &[(&str, &str)] = &[
    ("[output]", "width"),
    ("[output]", "height"),
    ("[lighting]", "shadow_map"),
    ("[lighting]", "shadow_filter"),
    ("[[object]]", "material"),
];

fn parse(text: &str) -> shadelab::Result<Scene> {
    Scene::parse(Path::new("probe.toml"), text)
}

/// The keys the parser accepts in `table`.
fn parser_keys(table: &Table) -> BTreeSet<String> {
    let text = table.with(&format!("{UNKNOWN} = 1"));
    let message = match parse(&text) {
        Ok(_) => panic!("an unknown key was accepted:\n{text}"),
        Err(e) => e.to_string(),
    };
    let marker = format!("unknown field `{UNKNOWN}`");
    let rest = message
        .split_once(&marker)
        .unwrap_or_else(|| panic!("not an unknown-key error for\n{text}\n{message}"))
        .1;
    if rest.contains("there are no fields") {
        return BTreeSet::new();
    }
    let listed = rest
        .split_once("expected")
        .unwrap_or_else(|| panic!("no key list in: {message}"))
        .1;
    // Backticked names: `a`, `a` or `b`, one of `a`, `b`, ...
    let keys: BTreeSet<String> = listed
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_owned)
        .collect();
    assert!(!keys.is_empty(), "no keys read from: {message}");
    keys
}

/// One key row of the page: the key and its default cell.
struct Row {
    key: String,
    default: String,
    line: usize,
}

/// The page's sections: heading (its first backticked name, or its text
/// when it has none, lower-cased) and the rows of its key table.
fn doc_sections(doc: &str) -> Vec<(String, usize, Vec<Row>)> {
    let mut sections: Vec<(String, usize, Vec<Row>)> = Vec::new();
    let mut in_key_table = false;
    for (i, line) in doc.lines().enumerate() {
        let line_no = i + 1;
        if let Some(heading) = line.strip_prefix("## ") {
            let name = match heading.split('`').nth(1) {
                Some(name) => name.to_owned(),
                None => heading.trim().to_lowercase(),
            };
            sections.push((name, line_no, Vec::new()));
            in_key_table = false;
            continue;
        }
        if line.starts_with("| key |") {
            let section = sections
                .last()
                .unwrap_or_else(|| panic!("{DOC}:{line_no}: a key table before any section"));
            assert!(
                section.2.is_empty(),
                "{DOC}:{line_no}: a second key table in section {:?}",
                section.0
            );
            in_key_table = true;
            continue;
        }
        if !line.starts_with('|') {
            in_key_table = false;
            continue;
        }
        if !in_key_table || line.starts_with("|---") {
            continue;
        }
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        let key = cells[0]
            .strip_prefix('`')
            .and_then(|k| k.strip_suffix('`'))
            .unwrap_or_else(|| {
                panic!(
                    "{DOC}:{line_no}: a key table's first column is the key in backticks: {}",
                    cells[0]
                )
            });
        assert!(
            cells.len() >= 5,
            "{DOC}:{line_no}: a key row has key, type, default, accepted and meaning"
        );
        let section = sections.last_mut().expect("checked at the table's header");
        section.2.push(Row {
            key: key.to_owned(),
            default: cells[2].to_owned(),
            line: line_no,
        });
    }
    sections
}

fn doc() -> String {
    std::fs::read_to_string(DOC).unwrap_or_else(|e| panic!("{DOC}: {e}"))
}

#[test]
fn every_key_the_parser_accepts_is_documented_and_no_other() {
    let doc = doc();
    let sections = doc_sections(&doc);
    let mut problems = Vec::new();
    for table in TABLES {
        let Some((_, _, rows)) = sections.iter().find(|(name, ..)| name == table.heading) else {
            problems.push(format!(
                "no section for {} (a `## ` heading naming it)",
                table.heading
            ));
            continue;
        };
        let documented: BTreeSet<String> = rows.iter().map(|r| r.key.clone()).collect();
        assert_eq!(
            documented.len(),
            rows.len(),
            "{DOC}: a key listed twice under {}",
            table.heading
        );
        let accepted = parser_keys(table);
        for key in accepted.difference(&documented) {
            problems.push(format!(
                "{}: the parser accepts `{key}`; the page does not list it",
                table.heading
            ));
        }
        for key in documented.difference(&accepted) {
            problems.push(format!(
                "{}: the page lists `{key}`; the parser does not accept it",
                table.heading
            ));
        }
    }
    // A section with a key table that is none of the parser's tables names
    // keys that do not exist.
    for (name, line, rows) in &sections {
        if !rows.is_empty() && !TABLES.iter().any(|t| t.heading == name) {
            problems.push(format!(
                "{DOC}:{line}: section {name:?} lists keys but is no table of the scene file"
            ));
        }
    }
    assert!(problems.is_empty(), "{DOC}:\n{}", problems.join("\n"));
}

#[test]
fn every_table_the_top_level_accepts_has_its_section() {
    let doc = doc();
    let sections = doc_sections(&doc);
    for key in parser_keys(&TABLES[0]) {
        assert!(
            sections
                .iter()
                .any(|(name, ..)| name.trim_matches(['[', ']']).split('.').next() == Some(&key)),
            "{DOC}: the top-level key `{key}` has no section of its own"
        );
    }
}

/// A default the page writes as a TOML value (the cell starts with it, in
/// backticks) parses, and, unless giving the key is recorded, leaves the
/// scene as it is without the key.
#[test]
fn the_documented_defaults_are_the_parsers() {
    let doc = doc();
    let sections = doc_sections(&doc);
    let mut checked = 0;
    let mut problems = Vec::new();
    for table in TABLES {
        let Some((_, _, rows)) = sections.iter().find(|(name, ..)| name == table.heading) else {
            continue; // the first test reports it
        };
        let base = table.with("");
        let without = parse(&base).unwrap_or_else(|e| panic!("{base:?}: {e}"));
        for row in rows {
            let Some(value) = row
                .default
                .strip_prefix('`')
                .and_then(|v| v.split_once('`'))
                .map(|(v, _)| v)
            else {
                continue;
            };
            let text = table.with(&format!("{} = {value}", row.key));
            checked += 1;
            match parse(&text) {
                Err(e) => problems.push(format!(
                    "{DOC}:{}: {} `{} = {value}` is refused: {e}",
                    row.line, table.heading, row.key
                )),
                Ok(with) => {
                    let recorded = GIVEN_IS_RECORDED.contains(&(table.heading, row.key.as_str()));
                    if !recorded && with != without {
                        problems.push(format!(
                            "{DOC}:{}: {} `{} = {value}` is not the default: the scene changes",
                            row.line, table.heading, row.key
                        ));
                    }
                }
            }
        }
    }
    assert!(
        checked >= 40,
        "only {checked} defaults checked: are they in backticks?"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The page's complete example (its first ```toml block) is a valid scene.
#[test]
fn the_pages_example_scene_parses() {
    let doc = doc();
    let example = doc
        .split_once("```toml\n")
        .and_then(|(_, rest)| rest.split_once("```"))
        .map(|(block, _)| block)
        .unwrap_or_else(|| panic!("{DOC} has no ```toml block"));
    let scene = parse(example).unwrap_or_else(|e| panic!("{DOC}'s example: {e}"));
    assert!(!scene.objects.is_empty() && !scene.lights.is_empty());
}
