//! Project tasks.
//!
//! - `cargo xtask fmu`: build the library and pack target/fmu/pipe_isph.fmu
//!   (modelDescription.xml, binaries/linux64/pipe_isph.so, documentation/index.html); also
//!   rewrites the checked-in fmu/modelDescription.xml from the variable table.
//! - `cargo xtask test`: THE test command: cargo tests, the FMU, fmpy validate, fmutool -check,
//!   the fmi2 prototype check against the standard's header, the C and C++ examples (one of
//!   them a C master driving the unzipped FMU through dlopen), and the pytest suite.

use pipe_isph::ffi::fmi2::variables::{self as vars, Causality};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

type Res = Result<(), String>;

/// Run a command in the project root, streaming its output; fail on a nonzero exit.
fn run(cmd: &mut Command) -> Res {
    let shown = format!("{cmd:?}");
    println!("xtask: $ {shown}");
    let status = cmd.current_dir(root()).status().map_err(|e| format!("cannot start {shown}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{shown} failed ({status})"))
    }
}

/// Run a command and capture its output (also printed); fail on a nonzero exit.
fn run_capture(cmd: &mut Command) -> Result<String, String> {
    let shown = format!("{cmd:?}");
    println!("xtask: $ {shown}");
    let out = cmd.current_dir(root()).output().map_err(|e| format!("cannot start {shown}: {e}"))?;
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    print!("{text}");
    if out.status.success() {
        Ok(text)
    } else {
        Err(format!("{shown} failed ({})", out.status))
    }
}

fn write(path: &Path, text: &str) -> Res {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// documentation/index.html, from the variable table.
fn documentation_html() -> String {
    let mut rows = String::new();
    for v in vars::VARIABLES {
        let causality = match v.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        };
        let start = v.start.map(|s| format!("{s}")).unwrap_or_default();
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            causality,
            v.ty,
            v.unit.unwrap_or("-"),
            start,
            escape(v.description)
        ));
    }
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>pipe_isph FMU</title></head><body>\n\
         <h1>pipe_isph: FMI 2.0 Co-Simulation</h1>\n<p>{}</p>\n\
         <p>Incompressible SPH (projection method) of a closed 2D tube emptying after its end at x = tube_length \
         is opened at t = 0. The 2D flow is per unit width; <code>tube_width</code> turns it into m3/s and m3. \
         <code>valve_opening</code> is a gate in the outlet plane that a master may move at any communication point. \
         fmi2DoStep sub-steps with the CFL time step and lands exactly on tc + h; FMU states can be got, set and \
         serialized (rollback gives bit-identical results).</p>\n\
         <p>GUID {}. Default experiment: {} s to {} s, step {} s.</p>\n\
         <table border=\"1\"><tr><th>name</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>\n{}</table>\n\
         <p>Log categories: {}.</p>\n</body></html>\n",
        escape(vars::MODEL_DESCRIPTION),
        pipe_isph::ffi::fmi2::GUID,
        vars::DEFAULT_START_TIME,
        vars::DEFAULT_STOP_TIME,
        vars::DEFAULT_STEP_SIZE,
        rows,
        vars::LOG_CATEGORIES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
    )
}

fn fmu_path() -> PathBuf {
    root().join("target/fmu/pipe_isph.fmu")
}

/// cargo xtask fmu
fn fmu() -> Res {
    run(Command::new(cargo()).args(["build", "--release", "--lib", "-p", "pipe_isph"]))?;
    let description = pipe_isph::ffi::fmi2::model_description_xml();
    write(&root().join("fmu/modelDescription.xml"), &description)?;
    let so = root().join("target/release/libpipe_isph.so");
    let binary = std::fs::read(&so).map_err(|e| format!("{}: {e}", so.display()))?;
    let entries: [(&str, Vec<u8>, u32); 3] = [
        ("modelDescription.xml", description.into_bytes(), 0o644),
        ("binaries/linux64/pipe_isph.so", binary, 0o755),
        ("documentation/index.html", documentation_html().into_bytes(), 0o644),
    ];
    let out = fmu_path();
    std::fs::create_dir_all(out.parent().unwrap()).map_err(|e| e.to_string())?;
    pack(&out, &entries).map_err(|e| format!("{}: {e}", out.display()))?;
    println!("xtask: wrote {}", out.display());
    Ok(())
}

/// Write the FMU archive: forward-slash names, regular files only, a fixed date so the archive
/// is reproducible.
fn pack(out: &Path, entries: &[(&str, Vec<u8>, u32)]) -> Result<(), Box<dyn std::error::Error>> {
    use std::io::Write;
    let mut zip = zip::ZipWriter::new(std::fs::File::create(out)?);
    for (name, data, mode) in entries {
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(*mode);
        zip.start_file(*name, options)?;
        zip.write_all(data)?;
    }
    zip.finish()?;
    Ok(())
}

fn venv_python() -> PathBuf {
    root().join(".venv/bin/python")
}

fn ensure_venv() -> Res {
    if !venv_python().exists() {
        run(Command::new("python3").args(["-m", "venv", ".venv"]))?;
    }
    run(Command::new(venv_python()).args(["-m", "pip", "install", "-q", "-r", "tests/python/requirements.txt"]))
}

fn fmpy_header_dir() -> Result<PathBuf, String> {
    let out = Command::new(venv_python())
        .args(["-c", "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"])
        .output()
        .map_err(|e| e.to_string())?;
    let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    if dir.join("fmi2Functions.h").exists() {
        Ok(dir)
    } else {
        Err(format!("fmi2Functions.h not found in {}", dir.display()))
    }
}

fn validate() -> Res {
    let fmu = fmu_path();
    let text = run_capture(Command::new(root().join(".venv/bin/fmpy")).arg("validate").arg(&fmu))?;
    if !text.contains("No problems found") {
        return Err("fmpy validate reported problems".into());
    }
    Ok(())
}

fn fmutool_check() -> Res {
    let fmu = fmu_path();
    let text = run_capture(Command::new(root().join(".venv/bin/fmutool")).arg("-input").arg(&fmu).arg("-check"))?;
    // problems are reported on lines logged at WARNING, ERROR or CRITICAL level
    let bad: Vec<&str> = text
        .lines()
        .filter(|l| {
            let level = l.split('|').next().unwrap_or("").trim().to_ascii_uppercase();
            matches!(level.as_str(), "WARNING" | "ERROR" | "CRITICAL" | "FATAL")
        })
        .collect();
    if !bad.is_empty() {
        return Err(format!("fmutool -check reported: {}", bad.join(" | ")));
    }
    if !(text.contains("compliant with FMI-2.0") && text.contains("No semantic error")) {
        return Err("fmutool -check did not confirm conformity".into());
    }
    Ok(())
}

/// Unzip the FMU with Python's zipfile (a standard reader, not our writer).
fn unzip() -> Result<PathBuf, String> {
    let dir = root().join("target/fmu/unzipped");
    let _ = std::fs::remove_dir_all(&dir);
    run(Command::new(venv_python()).args(["-m", "zipfile", "-e"]).arg(fmu_path()).arg(&dir))?;
    Ok(dir)
}

/// Declarations of the exported fmi2 functions, by cbindgen from exports.rs, compiled against
/// the standard's fmi2Functions.h: a wrong type, order or count is a compile error.
fn prototype_check() -> Res {
    let include = fmpy_header_dir()?;
    let gen_dir = root().join("target/ffi-check");
    let config = cbindgen::Config {
        language: cbindgen::Language::C,
        no_includes: true,
        include_guard: Some("PIPE_ISPH_FMI2_EXPORTS_H".into()),
        header: Some("/* generated by cargo xtask test from src/ffi/fmi2/exports.rs */".into()),
        usize_is_size_t: true,
        ..Default::default()
    };
    let mut header = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(root().join("src/ffi/fmi2/exports.rs"))
        .generate()
        .map_err(|e| format!("cbindgen on exports.rs: {e}"))?
        .write(&mut header);
    let header = String::from_utf8(header).unwrap();
    write(&gen_dir.join("fmi2_exports.h"), &header)?;
    println!("xtask: generated {}", gen_dir.join("fmi2_exports.h").display());
    run(Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c", "-o"])
        .arg(gen_dir.join("fmi2_prototype_check.o"))
        .arg("-I")
        .arg(&include)
        .arg("-I")
        .arg(&gen_dir)
        .arg("examples/c/fmi2_prototype_check.c"))
}

fn examples(unzipped: &Path) -> Res {
    let include = fmpy_header_dir()?;
    let bin = root().join("target/examples-bin");
    std::fs::create_dir_all(&bin).map_err(|e| e.to_string())?;
    let lib = root().join("target/release");
    let rpath = format!("-Wl,-rpath,{}", lib.display());
    run(Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-Iinclude", "examples/c/simulate.c", "-o"])
        .arg(bin.join("simulate_c"))
        .arg("-L")
        .arg(&lib)
        .args(["-lpipe_isph", &rpath, "-lm"]))?;
    run(&mut Command::new(bin.join("simulate_c")))?;
    run(Command::new("c++")
        .args(["-std=c++17", "-Wall", "-Wextra", "-Werror", "-O2", "-Iinclude", "examples/cpp/simulate.cpp", "-o"])
        .arg(bin.join("simulate_cpp"))
        .arg("-L")
        .arg(&lib)
        .args(["-lpipe_isph", &rpath]))?;
    run(&mut Command::new(bin.join("simulate_cpp")))?;
    run(Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-I"])
        .arg(&include)
        .args(["examples/c/fmu_master.c", "-o"])
        .arg(bin.join("fmu_master"))
        .arg("-ldl"))?;
    run(Command::new(bin.join("fmu_master")).arg(unzipped))
}

fn pytest() -> Res {
    run(Command::new(venv_python())
        .args(["-m", "pytest", "-q", "tests/python"])
        .env("PIPE_ISPH_FMU", fmu_path())
        .env("PIPE_ISPH_FMU_DIR", root().join("target/fmu/unzipped")))
}

/// cargo xtask test: every step runs (a failure does not hide the later results); the exit
/// code is nonzero if any failed.
fn test() -> ExitCode {
    let started = Instant::now();
    let mut results: Vec<(&str, Res, Duration)> = Vec::new();
    let step = |name: &'static str, f: &mut dyn FnMut() -> Res, results: &mut Vec<(&str, Res, Duration)>| {
        let t = Instant::now();
        let r = f();
        let ok = r.is_ok();
        results.push((name, r, t.elapsed()));
        ok
    };
    step("cargo fmt --check (rustfmt.toml)", &mut || run(Command::new(cargo()).args(["fmt", "--all", "--check"])), &mut results);
    step("cargo test --release --workspace", &mut || run(Command::new(cargo()).args(["test", "--release", "--workspace"])), &mut results);
    let have_fmu = step("cargo xtask fmu", &mut fmu, &mut results);
    let have_venv = step("python venv (tests/python/requirements.txt)", &mut ensure_venv, &mut results);
    if have_venv {
        step("fmi2 prototypes vs fmi2Functions.h", &mut prototype_check, &mut results);
    }
    if have_fmu && have_venv {
        step("fmpy validate", &mut validate, &mut results);
        step("fmutool -check", &mut fmutool_check, &mut results);
        let mut dir = PathBuf::new();
        if step("unzip the FMU", &mut || unzip().map(|d| dir = d), &mut results) {
            step("C and C++ examples", &mut || examples(&dir), &mut results);
            step("pytest tests/python", &mut pytest, &mut results);
        }
    }
    println!("\nxtask: summary ({:.0} s)", started.elapsed().as_secs_f64());
    let mut failed = 0;
    for (name, r, took) in &results {
        match r {
            Ok(()) => println!("  PASS  {name} ({:.0} s)", took.as_secs_f64()),
            Err(e) => {
                failed += 1;
                println!("  FAIL  {name} ({:.0} s): {e}", took.as_secs_f64());
            }
        }
    }
    println!("xtask: {} passed, {} failed", results.len() - failed, failed);
    if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("fmu") => match fmu() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("xtask fmu: {e}");
                ExitCode::FAILURE
            }
        },
        Some("test") => test(),
        _ => {
            eprintln!("usage: cargo xtask fmu | cargo xtask test");
            ExitCode::from(2)
        }
    }
}
