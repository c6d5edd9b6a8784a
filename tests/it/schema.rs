//! The JSON Schemas: the committed copies are what `schema` prints, every bundled file (and the
//! committed baseline scores.json) validates against its schema, and the schema and the loader
//! reject the same broken files.

use crate::common::{bundled, root, Files};
use inertia_score::config::{ProfileFile, SuiteFile, UnitFile};
use inertia_score::schema::{json, schema, SchemaKind};
use serde_json::Value;

fn validator(kind: SchemaKind) -> jsonschema::Validator {
    jsonschema::validator_for(&schema(kind)).unwrap_or_else(|e| panic!("{kind:?}: not a valid schema: {e}"))
}

/// A TOML file as the JSON value a schema validates.
fn toml_as_json(text: &str) -> Value {
    let v: toml::Value = toml::from_str(text).unwrap();
    serde_json::to_value(v).unwrap()
}

fn errors(v: &jsonschema::Validator, instance: &Value) -> Vec<String> {
    v.iter_errors(instance).map(|e| format!("{}: {e}", e.instance_path())).collect()
}

fn bundled_files(folder: &str) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(bundled(folder))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{folder}");
    files
}

#[test]
fn committed_schemas_are_what_the_command_prints() {
    for kind in SchemaKind::ALL {
        let path = bundled("schemas").join(kind.file_name());
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == json(kind),
            "{} is stale: regenerate it with `inertia-score schema {} > {}`",
            path.display(),
            kind.name(),
            path.display()
        );
    }
    let out = assert_cmd::Command::cargo_bin("inertia-score").unwrap().args(["schema", "profile"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(String::from_utf8(out.stdout).unwrap(), json(SchemaKind::Profile));
}

#[test]
fn every_bundled_file_names_and_meets_its_schema() {
    for (folder, kind, name) in [
        ("units", SchemaKind::Unit, "unit"),
        ("profiles", SchemaKind::Profile, "profile"),
        ("suites", SchemaKind::Suite, "suite"),
    ] {
        let v = validator(kind);
        for file in bundled_files(folder) {
            let text = std::fs::read_to_string(&file).unwrap();
            // The taplo directive, relative to the file, so an editor finds the committed schema.
            let directive = format!("#:schema ../schemas/{name}.json");
            assert_eq!(text.lines().next(), Some(directive.as_str()), "{}", file.display());
            let target = file.parent().unwrap().join(&directive["#:schema ".len()..]);
            assert!(target.is_file(), "{}", target.display());
            let e = errors(&v, &toml_as_json(&text));
            assert!(e.is_empty(), "{}: {e:?}", file.display());
        }
    }
    // The grid-code library: each code's profiles and its suite, two folders down.
    for code in std::fs::read_dir(bundled("grid-codes")).unwrap() {
        let code = code.unwrap().path();
        for file in bundled_files(&format!("grid-codes/{}", code.file_name().unwrap().to_string_lossy())) {
            let suite = file.file_name().is_some_and(|n| n == "suite.toml");
            let (kind, name) = if suite { (SchemaKind::Suite, "suite") } else { (SchemaKind::Profile, "profile") };
            let text = std::fs::read_to_string(&file).unwrap();
            let directive = format!("#:schema ../../schemas/{name}.json");
            assert_eq!(text.lines().next(), Some(directive.as_str()), "{}", file.display());
            let e = errors(&validator(kind), &toml_as_json(&text));
            assert!(e.is_empty(), "{}: {e:?}", file.display());
        }
    }
    // The scorecard schema holds the committed baseline.
    // (and one judged by a grid-code family, whose cases carry `family`).
    for suite in ["frades2-paper", "grid-codes-rte"] {
        let base = root().join(format!("reports/baseline/{suite}/scores.json"));
        let card: Value = serde_json::from_str(&std::fs::read_to_string(base).unwrap()).unwrap();
        let e = errors(&validator(SchemaKind::Scores), &card);
        assert!(e.is_empty(), "{suite}: {e:?}");
    }
}

/// Whether the loader of `kind` accepts `text` (written to a file and loaded as a user's file).
fn loader_accepts(kind: SchemaKind, text: &str) -> Result<(), String> {
    let tmp = Files::new();
    let p = tmp.write("f.toml", text);
    let r = match kind {
        SchemaKind::Unit => UnitFile::load(&p).map(|_| ()),
        SchemaKind::Profile => ProfileFile::load(&p).map(|_| ()),
        SchemaKind::Suite => SuiteFile::load(&p).map(|_| ()),
        SchemaKind::Scores => unreachable!(),
    };
    r.map_err(|e| e.to_string())
}

#[test]
fn schema_and_loader_reject_the_same_broken_files() {
    let read = |rel: &str| std::fs::read_to_string(bundled(rel)).unwrap();
    let unit = read("units/frades2-dfim-kd8.toml");
    let fixed = read("units/frades2-fixed-speed.toml");
    let ramp = read("profiles/rocof-2hz-1s.toml");
    let island = read("profiles/island-load-plus20.toml");
    let suite = read("suites/frades2-paper.toml");
    let edit = |text: &str, from: &str, to: &str| {
        assert!(text.contains(from), "`{from}`");
        text.replacen(from, to, 1)
    };
    let cases: Vec<(SchemaKind, &str, String)> = vec![
        // Unknown keys (typos) at the top, in a section, in a preset section.
        (SchemaKind::Unit, "unknown top-level key", edit(&unit, "tau_m_s = 7.9", "tau_m_s = 7.9\ntau_ms = 7.9")),
        (SchemaKind::Unit, "unknown key in [controller]", edit(&unit, "kd_s = 8.0", "kd_s = 8.0\nkd = 8.0")),
        (
            SchemaKind::Unit,
            "unknown key in [waterway]",
            edit(&unit, "preset = \"frades2\"  ", "head = 3\npreset = \"frades2\"  "),
        ),
        (SchemaKind::Unit, "unknown preset", edit(&unit, "preset = \"frades2\"  ", "preset = \"frades3\"  ")),
        // Wrong types.
        (SchemaKind::Unit, "a string for a number", edit(&unit, "tau_m_s = 7.9", "tau_m_s = \"7.9\"")),
        (SchemaKind::Unit, "an unknown technology", edit(&unit, "\"variable-speed\"", "\"variable\"")),
        (SchemaKind::Unit, "three speeds in a range", edit(&unit, "[350.0, 381.0]", "[350.0, 381.0, 390.0]")),
        // Missing keys.
        (SchemaKind::Unit, "no rated power", edit(&fixed, "rated_power_mw = 400.0", "")),
        // Out of range (the bounds are in the schema too).
        (SchemaKind::Unit, "tau_m_s = 1e308", edit(&fixed, "tau_m_s = 7.9", "tau_m_s = 1e308")),
        (SchemaKind::Unit, "x_d_pu = 1e-300", edit(&fixed, "x_d_pu = 1.0", "x_d_pu = 1e-300")),
        (
            SchemaKind::Profile,
            "unknown key in [grid]",
            edit(&ramp, "kind = \"infinite\"", "kind = \"infinite\"\nrocof = 2"),
        ),
        (
            SchemaKind::Profile,
            "an island key on an infinite grid",
            edit(&ramp, "kind = \"infinite\"", "kind = \"infinite\"\ndroop = 0.1"),
        ),
        (SchemaKind::Profile, "a point of three numbers", edit(&ramp, "[2.0, -2.0]", "[2.0, -2.0, 1.0]")),
        (SchemaKind::Profile, "a string in a point", edit(&ramp, "[2.0, -2.0]", "[2.0, \"a\"]")),
        (SchemaKind::Profile, "no kind", edit(&ramp, "kind = \"infinite\"", "")),
        (SchemaKind::Profile, "no duration", edit(&ramp, "duration_s = 20.0", "")),
        (SchemaKind::Profile, "no load step", edit(&island, "load_step_pu = 0.20", "")),
        (SchemaKind::Profile, "droop = 1e308", edit(&island, "droop = 0.10", "droop = 1e308")),
        (SchemaKind::Suite, "unknown key", edit(&suite, "title =", "titel = \"x\"\ntitle =")),
        (SchemaKind::Suite, "a number for the id", edit(&suite, "id = \"frades2-paper\"", "id = 3")),
        (
            SchemaKind::Suite,
            "no cases",
            suite.lines().take_while(|l| !l.starts_with("[[case]]")).collect::<Vec<_>>().join("\n"),
        ),
        (
            SchemaKind::Suite,
            "a tolerance of an unknown metric",
            format!("{suite}\n[tolerances]\ndp_ration = {{ abs = 0.1 }}\n"),
        ),
        (SchemaKind::Suite, "a step of 1 s", edit(&suite, "step_s = 0.001", "step_s = 1.0")),
    ];
    for kind in [SchemaKind::Unit, SchemaKind::Profile, SchemaKind::Suite] {
        let v = validator(kind);
        for (k, what, text) in cases.iter().filter(|c| c.0 == kind) {
            // Every case is valid TOML: what is tested is the schema's and the loader's judgement.
            let schema_errors = errors(&v, &toml_as_json(text));
            let loader = loader_accepts(*k, text);
            assert!(!schema_errors.is_empty(), "{kind:?}, {what}: the schema accepts it");
            assert!(loader.is_err(), "{kind:?}, {what}: the loader accepts it");
        }
        // And both accept the file as bundled.
        let good = match kind {
            SchemaKind::Unit => &unit,
            SchemaKind::Profile => &ramp,
            _ => &suite,
        };
        assert!(errors(&v, &toml_as_json(good)).is_empty());
        assert!(loader_accepts(kind, good).is_ok(), "{kind:?}");
    }
}
