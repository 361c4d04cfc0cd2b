//! Random scene documents (mutations of real scenes: lines deleted, duplicated, swapped, keys
//! renamed, values replaced by random numbers — NaN, infinities, huge, negative — strings,
//! arrays and tables, random text inserted) never panic the loader: each either loads and
//! renders a few pixels with no NaN or infinite sample, or fails with an error that names the
//! file, line and column. Fixed seed and case count: the same documents on every run.

#[path = "support/scene_check.rs"]
mod scene_check;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use scene_check::{Outcome, check_scene};
use std::path::Path;

const BASES: &[&str] = &[
    include_str!("../scenes/default.toml"),
    include_str!("../fuzz/seeds/scene/every_key.toml"),
];

#[derive(Clone, Debug)]
enum Mutation {
    Delete(usize),
    Duplicate(usize),
    Swap(usize, usize),
    SetValue(usize, String),
    Rename(usize, String),
    Insert(usize, String),
    Retable(usize),
    /// Every number of a value replaced by one of these, in turn: mostly valid documents.
    Perturb(usize, Vec<f64>),
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("+inf".to_string()),
        Just("-inf".to_string()),
        Just("1e39".to_string()),
        Just("1e308".to_string()),
        Just("-1".to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("4294967296".to_string()),
        Just("99999999999999999999".to_string()),
        Just("9223372036854775807".to_string()),
        Just("-9223372036854775808".to_string()),
        Just("0x7fffffff".to_string()),
        Just("1e-45".to_string()),
        any::<i64>().prop_map(|i| i.to_string()),
        any::<u8>().prop_map(|i| i.to_string()),
        (-1e6f64..1e6).prop_map(|f| format!("{f:?}")),
        any::<f64>()
            .prop_filter("TOML spells them nan/inf", |f| f.is_finite())
            .prop_map(|f| format!("{f:e}")),
    ]
}

fn value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        4 => number(),
        1 => "[a-z_ é]{0,8}".prop_map(|s| format!("{s:?}")),
        1 => any::<bool>().prop_map(|b| b.to_string()),
        1 => Just("1979-05-27T07:32:00Z".to_string()),
        1 => Just("{ a = 1 }".to_string()),
    ];
    leaf.prop_recursive(3, 12, 4, |inner| {
        prop::collection::vec(inner, 0..5).prop_map(|items| format!("[{}]", items.join(", ")))
    })
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let idx = any::<usize>();
    prop_oneof![
        1 => idx.prop_map(Mutation::Delete),
        1 => idx.prop_map(Mutation::Duplicate),
        1 => (idx, idx).prop_map(|(a, b)| Mutation::Swap(a, b)),
        4 => (idx, value()).prop_map(|(i, v)| Mutation::SetValue(i, v)),
        1 => (idx, "[a-z_]{1,10}").prop_map(|(i, k)| Mutation::Rename(i, k)),
        1 => (idx, "[\\[\\]=\"',{}.a-z0-9 \n#-]{0,12}").prop_map(|(i, t)| Mutation::Insert(i, t)),
        1 => idx.prop_map(Mutation::Retable),
        6 => (idx, prop::collection::vec(0.05f64..3.0, 1..4)).prop_map(|(i, v)| Mutation::Perturb(i, v)),
    ]
}

fn apply(base: &str, mutations: &[Mutation]) -> String {
    let mut lines: Vec<String> = base.lines().map(str::to_string).collect();
    for m in mutations {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        // Lines that assign a value (`key = value`), for the key and value mutations.
        let assignments: Vec<usize> = (0..n).filter(|&i| lines[i].contains(" = ")).collect();
        match m {
            Mutation::Delete(i) => {
                lines.remove(i % n);
            }
            Mutation::Duplicate(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Mutation::Swap(a, b) => lines.swap(a % n, b % n),
            Mutation::SetValue(i, v) if !assignments.is_empty() => {
                let at = assignments[i % assignments.len()];
                let key = lines[at].split(" = ").next().unwrap_or("").to_string();
                lines[at] = format!("{key} = {v}");
            }
            Mutation::Rename(i, k) if !assignments.is_empty() => {
                let at = assignments[i % assignments.len()];
                let rest = lines[at].split_once(" = ").map(|x| x.1.to_string());
                lines[at] = format!("{k} = {}", rest.unwrap_or_default());
            }
            Mutation::Insert(i, t) => {
                let l = &mut lines[i % n];
                let mut at = (i / n.max(1)) % (l.len() + 1);
                while !l.is_char_boundary(at) {
                    at -= 1;
                }
                l.insert_str(at, t);
            }
            Mutation::Retable(i) => {
                let headers: Vec<usize> = (0..n).filter(|&j| lines[j].starts_with('[')).collect();
                if let Some(&at) = headers.get(i % headers.len().max(1)) {
                    let l = &lines[at];
                    lines[at] = if l.starts_with("[[") {
                        l.replacen("[[", "[", 1).replacen("]]", "]", 1)
                    } else {
                        l.replacen('[', "[[", 1).replacen(']', "]]", 1)
                    };
                }
            }
            Mutation::Perturb(i, values) if !assignments.is_empty() => {
                let at = assignments[i % assignments.len()];
                let (key, rhs) = lines[at].split_once(" = ").unwrap_or(("", ""));
                let mut k = 0;
                let rhs: Vec<String> = rhs
                    .split_inclusive([',', '[', ']', ' '])
                    .map(|tok| {
                        let t = tok.trim_end_matches([',', '[', ']', ' ']);
                        if t.parse::<f64>().is_ok() && !t.is_empty() {
                            k += 1;
                            tok.replacen(t, &format!("{:?}", values[(k - 1) % values.len()]), 1)
                        } else {
                            tok.to_string()
                        }
                    })
                    .collect();
                lines[at] = format!("{key} = {}", rhs.concat());
            }
            _ => {}
        }
    }
    lines.join("\n") + "\n"
}

/// Loads `text`; `Ok(true)` when it loaded and rendered, `Ok(false)` when it failed properly.
fn check(text: &str) -> Result<bool, TestCaseError> {
    match check_scene(text, Path::new("prop.toml")) {
        Ok(outcome) => Ok(outcome == Outcome::Rendered),
        Err(why) => Err(TestCaseError::fail(why)),
    }
}

#[test]
fn mutated_scenes_load_or_fail_with_a_location() {
    let config = Config {
        cases: 600,
        failure_persistence: None,
        ..Config::default()
    };
    let seed: [u8; 32] = *b"illum scene mutations, seed 0001";
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed));
    let strategy = (0..BASES.len(), prop::collection::vec(mutation(), 1..4));
    let counts = std::cell::Cell::new((0u32, 0u32));
    runner
        .run(&strategy, |(base, mutations)| {
            let text = apply(BASES[base], &mutations);
            let ok = check(&text)?;
            let (l, f) = counts.get();
            counts.set(if ok { (l + 1, f) } else { (l, f + 1) });
            Ok(())
        })
        .unwrap();
    let (loaded, failed) = counts.get();
    eprintln!("{loaded} documents loaded and rendered, {failed} refused with a location");
    // Both outcomes must be exercised, or the mutations are too tame or too wild.
    assert!(
        loaded >= 60 && failed >= 60,
        "loaded {loaded}, failed {failed}"
    );
}

#[test]
fn the_unmutated_bases_load() {
    for base in BASES {
        check(base).unwrap();
        assert!(illum_scene::load_str(base, Path::new("base.toml")).is_ok());
    }
}
