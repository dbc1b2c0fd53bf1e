//! `cargo xtask fmu [--platform P]...`: cross-builds the FMU cdylibs in release mode for every
//! platform (default) or the ones named (`linux64`, `win64`, `darwin64`), writes the generated
//! `modelDescription/<Id>.xml` and packages `fmus/<Id>.fmu` (modelDescription.xml,
//! `binaries/<platform>/<Id>.<so|dll|dylib>`, `documentation/index.html`) with fixed timestamps
//! and permissions, so the same sources give the same bytes. `cargo xtask check` fails when a
//! committed modelDescription file differs from what the sources generate.
//!
//! Platforms (all built on Linux x86-64):
//! * `linux64`: `x86_64-unknown-linux-gnu` linked by cargo-zigbuild against glibc 2.17, so the
//!   binary loads on any glibc ≥ 2.17 (RHEL 7+, Ubuntu 14.04+, Debian 8+);
//! * `win64`: `x86_64-pc-windows-gnu`, linked by mingw-w64 (`x86_64-w64-mingw32-gcc`) without a
//!   link timestamp;
//! * `darwin64`: `x86_64-apple-darwin` and `aarch64-apple-darwin` linked by cargo-zigbuild (zig
//!   ships the libSystem stubs, no macOS SDK needed) and merged by xtask into one universal Mach-O.
//!
//! cargo-zigbuild and zig (PyPI packages `cargo-zigbuild`, `ziglang`) are looked up on `PATH` and
//! in `.venv-cross/bin` (what `scripts/install_cross.sh` installs).

mod doc;
mod reference;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use reference::Experiment;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// One FMU of the workspace.
struct Fmu {
    /// modelIdentifier (binary name).
    id: &'static str,
    /// Cargo package of the cdylib.
    package: &'static str,
    /// Crate name of the cdylib (`lib<name>.so`, `<name>.dll`, `lib<name>.dylib`).
    lib_name: &'static str,
    xml: fn() -> Result<String, String>,
    /// The reference experiment (FMI-LS-REF).
    experiment: fn() -> Result<Experiment, String>,
    /// documentation/index.html, with the figure of the experiment.
    doc: fn(&Experiment) -> Result<String, String>,
}

const FMUS: &[Fmu] = &[
    Fmu {
        id: "DieselAirPath",
        package: "airpath-fmu",
        lib_name: "airpath_fmu",
        xml: fmi2::model_description::<airpath::fmu::DieselAirPath>,
        experiment: reference::plant_vgt_step,
        doc: |e| {
            doc::page::<airpath::fmu::DieselAirPath>(
                include_str!("../doc/DieselAirPath.md"),
                e,
                &[
                    ("compressor flow [kg/s]", &["W_c"]),
                    ("manifold pressures [Pa]", &["p_im", "p_em"]),
                    ("VGT command and position [%]", &["u_vgt", "u_vgt_act"]),
                    ("oxygen/fuel ratio [-]", &["lambda_O"]),
                ],
            )
        },
    },
    Fmu {
        id: "AirPathFTC",
        package: "ftc-fmu",
        lib_name: "ftc_fmu",
        xml: fmi2::model_description::<ftc::fmu::AirPathFTC>,
        experiment: reference::controller_closed_loop,
        doc: |e| {
            doc::page::<ftc::fmu::AirPathFTC>(
                include_str!("../doc/AirPathFTC.md"),
                e,
                &[
                    ("actuator commands [%]", &["u_egr", "u_vgt"]),
                    ("compressor flow, measured [kg/s]", &["W_c"]),
                    ("EGR fault estimate (+0.10 injected at 4 s) [-]", &["Delta_hat_egr", "Delta_hat_vgt"]),
                    ("EGR fault flag", &["fault_egr"]),
                ],
            )
        },
    },
];

/// A platform of the FMI 2.0 `binaries/` folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Platform {
    Linux64,
    Win64,
    Darwin64,
}

const PLATFORMS: [Platform; 3] = [Platform::Linux64, Platform::Win64, Platform::Darwin64];

impl Platform {
    fn parse(s: &str) -> Result<Self, String> {
        PLATFORMS
            .into_iter()
            .find(|p| p.dir() == s)
            .ok_or_else(|| format!("unknown platform '{s}' (linux64, win64, darwin64)"))
    }

    /// Folder name under `binaries/` (FMI 2.0 §2.3).
    fn dir(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Darwin64 => "darwin64",
        }
    }

    /// The target given to cargo (zigbuild reads the glibc version from it).
    fn cargo_target(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu.2.17",
            Platform::Win64 => "x86_64-pc-windows-gnu",
            Platform::Darwin64 => "x86_64-apple-darwin",
        }
    }

    /// The folder under the target directory where cargo puts the library.
    fn out_dir(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu",
            Platform::Win64 => "x86_64-pc-windows-gnu",
            Platform::Darwin64 => "x86_64-apple-darwin",
        }
    }

    fn lib_file(self, crate_name: &str) -> String {
        match self {
            Platform::Linux64 => format!("lib{crate_name}.so"),
            Platform::Win64 => format!("{crate_name}.dll"),
            Platform::Darwin64 => format!("lib{crate_name}.dylib"),
        }
    }

    fn fmu_file(self, id: &str) -> String {
        match self {
            Platform::Linux64 => format!("binaries/linux64/{id}.so"),
            Platform::Win64 => format!("binaries/win64/{id}.dll"),
            Platform::Darwin64 => format!("binaries/darwin64/{id}.dylib"),
        }
    }

    /// Built with `cargo zigbuild` (linux64, darwin64) or plain `cargo build` with mingw-w64 (win64).
    fn zigbuild(self) -> bool {
        self != Platform::Win64
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("workspace root")
}

/// `PATH` with `.venv-cross/bin` (cargo-zigbuild, and the Python that runs zig) in front.
fn tool_path(root: &Path) -> std::ffi::OsString {
    let mut dirs = vec![root.join(".venv-cross/bin")];
    dirs.extend(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()));
    std::env::join_paths(dirs).unwrap_or_default()
}

fn have(cmd: &str, path: &std::ffi::OsStr) -> bool {
    std::env::split_paths(path).any(|d| d.join(cmd).is_file())
}

/// Builds the cdylibs of every FMU for `platform` in release mode into `target/fmu-build`, with
/// the workspace and cargo-home paths remapped so that the binaries do not depend on where the
/// sources are checked out (byte-reproducible packaging). Returns the folder of the libraries.
fn build(root: &Path, platform: Platform) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let base = std::env::var("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|_| root.join("target"));
    let target = base.join("fmu-build");
    let cargo_home = std::env::var("CARGO_HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(std::env::var("HOME").unwrap_or_default()).join(".cargo"));
    let mut flags = vec![
        format!("--remap-path-prefix={}=/build", root.display()),
        format!("--remap-path-prefix={}=/cargo", cargo_home.display()),
    ];
    let path = tool_path(root);
    let install_hint =
        "run `bash scripts/install_cross.sh` (or build one platform: `cargo xtask fmu --platform linux64`)";
    if platform.zigbuild() && !have("cargo-zigbuild", &path) {
        return Err(format!("cargo-zigbuild is not installed: {install_hint}"));
    }
    if platform == Platform::Win64 {
        if !have("x86_64-w64-mingw32-gcc", &path) {
            return Err(format!("x86_64-w64-mingw32-gcc (mingw-w64) is not installed: {install_hint}"));
        }
        // GNU ld writes the link time into the PE header unless told not to; the COFF symbol
        // table (not needed to load or call the DLL) is left out.
        flags.push("-Clink-arg=-Wl,--no-insert-timestamp".into());
        flags.push("-Cstrip=symbols".into());
    }
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root)
        .env("PATH", &path)
        .env("CARGO_ENCODED_RUSTFLAGS", flags.join("\x1f"))
        .env("CARGO_TARGET_DIR", &target)
        .env("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER", "x86_64-w64-mingw32-gcc")
        .args([if platform.zigbuild() { "zigbuild" } else { "build" }, "--release", "--quiet"])
        .args(["--target", platform.cargo_target()]);
    if platform == Platform::Darwin64 {
        // both architectures; xtask merges them into one universal file (see `universal`)
        cmd.args(["--target", "aarch64-apple-darwin"]);
    }
    for f in FMUS {
        cmd.args(["-p", f.package]);
    }
    let status = cmd.status().map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err(format!("cargo build of the FMU libraries for {} failed", platform.dir()));
    }
    Ok(target.join(platform.out_dir()).join("release"))
}

fn package(root: &Path, built: &[(Platform, PathBuf)], f: &Fmu) -> Result<PathBuf, String> {
    let xml = (f.xml)()?;
    let exp = (f.experiment)()?;
    let doc = (f.doc)(&exp)?;
    std::fs::create_dir_all(root.join("modelDescription")).map_err(|e| e.to_string())?;
    std::fs::write(root.join("modelDescription").join(format!("{}.xml", f.id)), &xml).map_err(|e| e.to_string())?;
    let mut entries: Vec<(String, Vec<u8>)> = vec![("modelDescription.xml".into(), xml.into_bytes())];
    for (platform, dir) in built {
        let lib = dir.join(platform.lib_file(f.lib_name));
        let mut bytes = std::fs::read(&lib).map_err(|e| format!("{}: {e}", lib.display()))?;
        if *platform == Platform::Darwin64 {
            let arm = dir.join("../../aarch64-apple-darwin/release").join(platform.lib_file(f.lib_name));
            let arm = std::fs::read(&arm).map_err(|e| format!("{}: {e}", arm.display()))?;
            bytes = universal(&[&bytes, &arm])?;
        }
        entries.push((platform.fmu_file(f.id), bytes));
    }
    entries.push(("documentation/index.html".into(), doc.into_bytes()));
    entries.extend(reference::ls_ref_files(f.id, &exp));
    let out_dir = root.join("fmus");
    std::fs::create_dir_all(&out_dir).map_err(|e| e.to_string())?;
    let path = out_dir.join(format!("{}.fmu", f.id));
    let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = ZipWriter::new(file);
    let opts = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    for (name, data) in entries {
        zip.start_file(name.as_str(), opts).map_err(|e| e.to_string())?;
        zip.write_all(&data).map_err(|e| e.to_string())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(path)
}

/// A universal ("fat") Mach-O file of thin 64-bit Mach-O slices, as `lipo -create` writes it:
/// big-endian fat header and `fat_arch` entries, each slice at an offset aligned to 2^14 bytes
/// (arm64 pages) or 2^12 (x86_64). Done here rather than by cargo-zigbuild's `universal2`
/// target, which paired the slices of different libraries when building two cdylibs at once.
fn universal(slices: &[&[u8]]) -> Result<Vec<u8>, String> {
    let mut heads = Vec::new();
    for s in slices {
        if s.len() < 32 || s[..4] != [0xcf, 0xfa, 0xed, 0xfe] {
            return Err("not a thin 64-bit little-endian Mach-O file".into());
        }
        let cpu = u32::from_le_bytes([s[4], s[5], s[6], s[7]]);
        let sub = u32::from_le_bytes([s[8], s[9], s[10], s[11]]) & 0x00ff_ffff;
        let align: u32 = if cpu == 0x0100_000c { 14 } else { 12 };
        heads.push((cpu, sub, align));
    }
    let mut out = Vec::new();
    out.extend_from_slice(&0xcafe_babe_u32.to_be_bytes());
    out.extend_from_slice(&(slices.len() as u32).to_be_bytes());
    let mut offset = 8 + 20 * slices.len();
    let mut placed = Vec::new();
    for (s, (cpu, sub, align)) in slices.iter().zip(&heads) {
        let a = 1usize << align;
        offset = offset.div_ceil(a) * a;
        for x in [*cpu, *sub, u32::try_from(offset).map_err(|e| e.to_string())?, s.len() as u32, *align] {
            out.extend_from_slice(&x.to_be_bytes());
        }
        placed.push(offset);
        offset += s.len();
    }
    for (s, at) in slices.iter().zip(placed) {
        out.resize(at, 0);
        out.extend_from_slice(s);
    }
    Ok(out)
}

/// The platforms named by `--platform P` options (repeatable), or all of them.
fn platforms(args: &[String]) -> Result<Vec<Platform>, String> {
    let mut out = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--platform" => {
                let p = Platform::parse(it.next().ok_or("--platform needs a value")?)?;
                if !out.contains(&p) {
                    out.push(p);
                }
            }
            other => return Err(format!("unknown option '{other}'")),
        }
    }
    if out.is_empty() {
        out = PLATFORMS.to_vec();
    }
    // the order of the binaries inside the FMU does not depend on the order of the options
    out.sort_by_key(|p| PLATFORMS.iter().position(|q| q == p));
    Ok(out)
}

fn check(root: &Path) -> Result<(), String> {
    for f in FMUS {
        let want = (f.xml)()?;
        let path = root.join("modelDescription").join(format!("{}.xml", f.id));
        let have = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        if have != want {
            return Err(format!("{} is stale: run `cargo xtask fmu` and commit it", path.display()));
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let root = root();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("fmu") => platforms(&args[1..]).and_then(|list| {
            let mut built = Vec::new();
            for p in list {
                let t0 = std::time::Instant::now();
                built.push((p, build(&root, p)?));
                println!("built {} in {:.0} s", p.dir(), t0.elapsed().as_secs_f64());
            }
            for f in FMUS {
                let p = package(&root, &built, f)?;
                println!("wrote {}", p.display());
            }
            Ok(())
        }),
        Some("check") => check(&root).map(|()| println!("modelDescription/ is up to date")),
        _ => Err("usage: cargo xtask fmu [--platform linux64|win64|darwin64]... | cargo xtask check".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
