//! `config/default.toml` against the section tables: the same keys, the same values, and each
//! key's range in its comment. Every key is in the file; none is left out on purpose.

use super::*;
use toml::{Table, Value};

const FILE: &str = include_str!("../../config/default.toml");

/// Each section's table, by its name in the file.
const SECTIONS: [(&str, &[keys::Key]); 10] = [
    ("vehicle", VehicleConfig::KEYS),
    ("mpc", MpcConfig::KEYS),
    ("cost", CostConfig::KEYS),
    ("perception", PerceptionConfig::KEYS),
    ("reference", ReferenceConfig::KEYS),
    ("lidar", LidarConfig::KEYS),
    ("link", LinkConfig::KEYS),
    ("sim", SimConfig::KEYS),
    ("safety", SafetyConfig::KEYS),
    ("log", LogConfig::KEYS),
];

fn file() -> Table {
    toml::from_str(FILE).expect("config/default.toml is TOML")
}

fn builtin() -> Table {
    Table::try_from(Config::default()).expect("the defaults serialize")
}

/// Equal as config values: `25` and `25.0` both set an f64 key to 25.
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Integer(i), Value::Float(f)) | (Value::Float(f), Value::Integer(i)) => {
            *i as f64 == *f
        }
        (Value::Array(a), Value::Array(b)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(a, b)| same(a, b))
        }
        _ => a == b,
    }
}

/// `section.key` for every key of a two-level table.
fn keys(t: &Table) -> Vec<(String, &Value)> {
    t.iter()
        .flat_map(|(section, keys)| {
            let keys = keys.as_table().expect("a section is a table");
            keys.iter().map(move |(k, v)| (format!("{section}.{k}"), v))
        })
        .collect()
}

fn lookup<'a>(t: &'a Table, path: &str) -> Option<&'a Value> {
    let (section, key) = path.split_once('.')?;
    t.get(section)?.as_table()?.get(key)
}

#[test]
fn every_key_in_the_file_has_the_builtin_default() {
    let (file, builtin) = (file(), builtin());
    let wrong: Vec<String> = keys(&file)
        .into_iter()
        .filter_map(|(path, v)| match lookup(&builtin, &path) {
            None => Some(format!("{path}: no such key")),
            Some(d) if !same(v, d) => Some(format!("{path} = {v} in the file, {d} built in")),
            Some(_) => None,
        })
        .collect();
    assert!(wrong.is_empty(), "config/default.toml: {wrong:#?}");
}

#[test]
fn every_builtin_key_is_in_the_file() {
    let (file, builtin) = (file(), builtin());
    let missing: Vec<String> = keys(&builtin)
        .into_iter()
        .filter(|(path, _)| lookup(&file, path).is_none())
        .map(|(path, v)| format!("{path} = {v}"))
        .collect();
    assert!(
        missing.is_empty(),
        "missing from config/default.toml: {missing:#?}"
    );
}

#[test]
fn the_tables_list_every_key_serde_knows() {
    let builtin = builtin();
    let tables: Vec<String> = SECTIONS
        .iter()
        .flat_map(|(s, keys)| keys.iter().map(move |k| format!("{s}.{}", k.name)))
        .collect();
    let serde: Vec<String> = keys(&builtin).into_iter().map(|(p, _)| p).collect();
    let (mut tables, mut serde) = (tables, serde);
    tables.sort();
    serde.sort();
    assert_eq!(tables, serde);
}

/// The comment after `key = value` on the key's line in `[section]`.
fn comment<'a>(text: &'a str, section: &str, key: &str) -> Option<&'a str> {
    let mut current = "";
    for line in text.lines().map(str::trim) {
        if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            current = name;
        } else if current == section && line.split('=').next().map(str::trim) == Some(key) {
            return line.split_once('#').map(|(_, c)| c.trim());
        }
    }
    None
}

#[test]
fn each_range_is_written_in_its_comment() {
    let mut wrong = Vec::new();
    for (section, keys) in SECTIONS {
        for k in keys.iter().filter(|k| !k.range.text.is_empty()) {
            let c = comment(FILE, section, k.name).unwrap_or("");
            if !c.contains(k.range.text) {
                wrong.push(format!(
                    "{section}.{}: `{}` not in \"{c}\"",
                    k.name, k.range.text
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "config/default.toml: {wrong:#?}");
}
