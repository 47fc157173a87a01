//! The checked-in generated files are what the code generates: fmu/modelDescription.xml from
//! the variable table, include/pipe_isph.h from src/ffi/capi.rs by cbindgen. Run with
//! PIPE_ISPH_UPDATE=1 (or `cargo xtask fmu`, for the description) to rewrite them.

use std::path::Path;

fn compare_or_update(path: &str, generated: &str, how: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    if std::env::var_os("PIPE_ISPH_UPDATE").is_some() {
        std::fs::write(&path, generated).unwrap();
        return;
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(checked_in == generated, "{} is out of date: regenerate it with {how}", path.display());
}

#[test]
fn model_description_is_up_to_date() {
    compare_or_update(
        "fmu/modelDescription.xml",
        &pipe_isph::ffi::fmi2::model_description_xml(),
        "`cargo xtask fmu` or PIPE_ISPH_UPDATE=1 cargo test --release --test ffi_generated",
    );
}

/// include/pipe_isph.h as cbindgen generates it from src/ffi/capi.rs alone (the fmi2 functions
/// belong to the standard's header).
pub fn generate_header() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(root.join("src/ffi/capi.rs"))
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut out);
    String::from_utf8(out).unwrap()
}

#[test]
fn c_header_is_up_to_date() {
    compare_or_update("include/pipe_isph.h", &generate_header(), "PIPE_ISPH_UPDATE=1 cargo test --release --test ffi_generated");
}

#[test]
fn guid_in_description_is_the_compiled_guid() {
    let xml = pipe_isph::ffi::fmi2::model_description_xml();
    assert!(xml.contains(&format!("guid=\"{}\"", pipe_isph::ffi::fmi2::GUID)));
}

/// docs/fmu.md's table of variables says what the variable table says: every variable has a row
/// with its type, unit and start value, and no row names a variable that does not exist.
#[test]
fn fmu_doc_table_matches_the_variable_table() {
    use pipe_isph::ffi::fmi2::variables::{Type, VARIABLES};
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/fmu.md")).unwrap();
    let table = doc.split("### Variables").nth(1).expect("docs/fmu.md has a Variables section");
    let rows: Vec<Vec<&str>> = table
        .lines()
        .take_while(|l| l.starts_with('|') || l.trim().is_empty())
        .filter(|l| l.starts_with('|'))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .skip(2) // header and rule
        .collect();
    for row in &rows {
        assert!(VARIABLES.iter().any(|v| v.name == row[0]), "docs/fmu.md lists `{}`, which the FMU does not have", row[0]);
    }
    for v in VARIABLES {
        let row = rows.iter().find(|r| r[0] == v.name).unwrap_or_else(|| panic!("docs/fmu.md has no row for `{}`", v.name));
        let ty = match v.ty {
            Type::Real => "Real",
            Type::Integer => "Integer",
            Type::Boolean => "Boolean",
        };
        assert_eq!(row[2], ty, "type of `{}` in docs/fmu.md", v.name);
        assert_eq!(row[3], v.unit.unwrap_or(""), "unit of `{}` in docs/fmu.md", v.name);
        let start = match row[4] {
            "" => None,
            "true" => Some(1.0),
            "false" => Some(0.0),
            s => Some(s.parse::<f64>().unwrap_or_else(|_| panic!("start of `{}` in docs/fmu.md: {s:?}", v.name))),
        };
        assert_eq!(start, v.start, "start of `{}` in docs/fmu.md", v.name);
    }
}
