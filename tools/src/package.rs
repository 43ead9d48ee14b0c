//! `package`: build the thin FMU crates (release) and pack `target/fmu/<id>.fmu` (product FMUs)
//! and `target/fmu-test/<id>.fmu` (test FMUs); with both product FMUs packed, also the SSP
//! archive `target/fmu/strategy_d.ssp` of `master/systems/strategy_d.ssd` ([`pack_strategy_d`]).
//!
//! An FMU is a zip with forward-slash paths: `modelDescription.xml` (written from the model's own
//! variable table, so its GUID is the one the library computes), `binaries/linux64/<id>.so`,
//! `binaries/win64/<id>.dll` and `resources/` with the model's data files.
//!
//! The binaries are built so that they load where engineers run their tools:
//! * linux64 for glibc 2.17 (Rust's own floor; RHEL/Rocky 8 has 2.28, Ubuntu 20.04 2.31), with
//!   `cargo zigbuild --target x86_64-unknown-linux-gnu.2.17` (zig links against that glibc's
//!   symbol versions); a host build would need the build machine's glibc (2.36 here);
//! * win64 cross-built for `x86_64-pc-windows-gnu` with mingw-w64's linker.
//!
//! `tools/setup.sh` installs both tool chains (cargo-zigbuild and ziglang with pip into the venv,
//! the Rust target with rustup, mingw-w64 with apt).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context, Result};
use model_description::export::{model_description, Model};
use model_description::ModelDescription;
use zip::write::SimpleFileOptions;

#[derive(clap::Args)]
pub struct Args {
    /// Pack only these FMUs (model identifiers); default: all.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Binaries to build and pack: linux64, win64 (default: both).
    #[arg(long, value_delimiter = ',', default_values = ["linux64", "win64"])]
    platforms: Vec<String>,
}

/// A platform of the FMI 2.0 `binaries/` folder and how this packer builds for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Platform {
    Linux64,
    Win64,
}

impl Platform {
    fn parse(name: &str) -> Result<Platform> {
        match name {
            "linux64" => Ok(Platform::Linux64),
            "win64" => Ok(Platform::Win64),
            other => bail!("--platforms: unknown platform {other:?} (known: linux64, win64)"),
        }
    }

    /// The folder under `binaries/`.
    fn dir(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
        }
    }

    /// The Rust target triple; `.2.17` is cargo-zigbuild's glibc version suffix.
    fn cargo_target(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu.2.17",
            Platform::Win64 => "x86_64-pc-windows-gnu",
        }
    }

    /// The folder under the cargo target dir (the triple without the glibc suffix).
    fn target_subdir(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64-unknown-linux-gnu",
            Platform::Win64 => "x86_64-pc-windows-gnu",
        }
    }

    /// The shared library's file name for `identifier`.
    fn library(self, identifier: &str) -> String {
        match self {
            Platform::Linux64 => format!("lib{identifier}.so"),
            Platform::Win64 => format!("{identifier}.dll"),
        }
    }

    /// Its name inside the FMU (FMI 2.0, 2.3: `<modelIdentifier>.so` / `.dll`).
    fn packed_name(self, identifier: &str) -> String {
        match self {
            Platform::Linux64 => format!("{identifier}.so"),
            Platform::Win64 => format!("{identifier}.dll"),
        }
    }

    /// The cargo command that builds `packages` for this platform.
    fn build_command(self, root: &Path, packages: &[&str]) -> Result<Command> {
        let mut cmd = match self {
            Platform::Linux64 => {
                let zigbuild = find_tool("cargo-zigbuild").context(
                    "cargo-zigbuild is not installed (needed for glibc 2.17 binaries): run tools/setup.sh, or pip install cargo-zigbuild ziglang",
                )?;
                let mut c = Command::new(&zigbuild);
                // cargo-zigbuild runs zig as `python3 -m ziglang` when no zig is on PATH: the
                // venv's python3 (beside cargo-zigbuild) has it.
                if let Some(bin) = zigbuild.parent() {
                    let path = std::env::var_os("PATH").unwrap_or_default();
                    let mut dirs = vec![bin.to_path_buf()];
                    dirs.extend(std::env::split_paths(&path));
                    c.env("PATH", std::env::join_paths(dirs)?);
                }
                c.arg("zigbuild");
                c
            }
            Platform::Win64 => {
                let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
                c.arg("build");
                if std::env::var_os("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER").is_none() {
                    if find_tool("x86_64-w64-mingw32-gcc").is_none() {
                        bail!("x86_64-w64-mingw32-gcc is not installed (needed for the win64 DLLs): run tools/setup.sh, or apt-get install gcc-mingw-w64-x86-64");
                    }
                    c.env(
                        "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER",
                        "x86_64-w64-mingw32-gcc",
                    );
                }
                c
            }
        };
        cmd.current_dir(root)
            .args(["--release", "--target", self.cargo_target()]);
        for p in packages {
            cmd.args(["-p", p]);
        }
        Ok(cmd)
    }
}

/// `name` on PATH, else in the project's venv (`RAILCOSIM_VENV` or `.venv/`), as tools/setup.sh
/// installs it.
fn find_tool(name: &str) -> Option<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).collect())
        .unwrap_or_default();
    if let Some(v) = std::env::var_os("RAILCOSIM_VENV") {
        dirs.push(PathBuf::from(v).join("bin"));
    }
    dirs.push(workspace_root().join(".venv").join("bin"));
    dirs.into_iter().map(|d| d.join(name)).find(|p| p.is_file())
}

/// One FMU the packer knows: its thin crate, where its resources live, and how to describe it.
struct FmuSpec {
    identifier: &'static str,
    /// The cargo package of the thin cdylib crate.
    package: &'static str,
    /// What goes into `resources/`: (source file or folder relative to the workspace root,
    /// destination relative to `resources/`, "" = `resources/` itself), so that each crate's
    /// data keeps the relative layout its files' paths expect.
    resources: &'static [(&'static str, &'static str)],
    /// Test-only FMUs go to `target/fmu-test/`.
    test_only: bool,
    describe: fn(Option<String>) -> Result<ModelDescription>,
}

fn describe<M: Model>(when: Option<String>) -> Result<ModelDescription> {
    model_description::<M>(when).map_err(|e| anyhow::anyhow!("{}: {e}", M::info().model_identifier))
}

/// Every FMU of the workspace. Add a line here when a new thin FMU crate appears.
fn fmus() -> Vec<FmuSpec> {
    vec![
        FmuSpec {
            identifier: "TrainLTD",
            package: "train-ltd-fmu",
            resources: &[("fmu-ltd/resources", "")],
            test_only: false,
            describe: describe::<fmu_ltd::TrainLtdModel>,
        },
        FmuSpec {
            identifier: "WagonGroup",
            package: "wagon-group-fmu",
            // The wagon file names its contact data as ../profiles and ../data.
            resources: &[
                ("fmu-wagons/resources/wagon.toml", "wagon/wagon.toml"),
                ("fmu-wagons/profiles", "profiles"),
                (
                    "fmu-wagons/data/kalker_coefficients.toml",
                    "data/kalker_coefficients.toml",
                ),
                (
                    "fmu-wagons/data/contact_material.toml",
                    "data/contact_material.toml",
                ),
                ("fmu-ltd/resources/train4.toml", "train4.toml"),
            ],
            test_only: false,
            describe: describe::<fmu_wagons::WagonGroupModel>,
        },
        FmuSpec {
            identifier: "Stepper",
            package: "stepper-fmu",
            resources: &[],
            test_only: true,
            describe: describe::<stepper::Stepper>,
        },
        FmuSpec {
            identifier: "Oscillator",
            package: "oscillator-fmu",
            resources: &[],
            test_only: true,
            describe: describe::<oscillator::Oscillator>,
        },
    ]
}

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tools/ has a parent")
        .to_path_buf()
}

/// The cargo target folder: `CARGO_TARGET_DIR` if set, else `<workspace>/target`.
pub fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => {
            let d = PathBuf::from(d);
            if d.is_absolute() {
                d
            } else {
                workspace_root().join(d)
            }
        }
        None => workspace_root().join("target"),
    }
}

pub fn run(args: Args) -> Result<()> {
    let root = workspace_root();
    let specs: Vec<FmuSpec> = fmus()
        .into_iter()
        .filter(|s| args.only.is_empty() || args.only.iter().any(|o| o == s.identifier))
        .collect();
    if specs.is_empty() {
        bail!("--only {:?} names no known FMU", args.only);
    }
    let platforms: Vec<Platform> = args
        .platforms
        .iter()
        .map(|p| Platform::parse(p))
        .collect::<Result<_>>()?;
    if platforms.is_empty() {
        bail!("--platforms names no platform");
    }
    let packages: Vec<&str> = specs.iter().map(|s| s.package).collect();
    for &p in &platforms {
        let started = std::time::Instant::now();
        let status = p
            .build_command(&root, &packages)?
            .status()
            .with_context(|| format!("running the {} build of the FMU crates", p.dir()))?;
        if !status.success() {
            bail!(
                "the {} build ({}) of the FMU crates failed ({status})",
                p.dir(),
                p.cargo_target()
            );
        }
        println!(
            "built {} binaries ({}) in {:.0} s",
            p.dir(),
            p.cargo_target(),
            started.elapsed().as_secs_f64()
        );
    }
    let target = target_dir();
    let when = humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string();
    for s in &specs {
        let libs: Vec<(Platform, PathBuf)> = platforms
            .iter()
            .map(|&p| {
                (
                    p,
                    target
                        .join(p.target_subdir())
                        .join("release")
                        .join(p.library(s.identifier)),
                )
            })
            .collect();
        let out_dir = target.join(if s.test_only { "fmu-test" } else { "fmu" });
        fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
        let out = out_dir.join(format!("{}.fmu", s.identifier));
        let md = (s.describe)(Some(when.clone()))?;
        pack(
            &md,
            &libs,
            &s.resources
                .iter()
                .map(|(src, dst)| (root.join(src), *dst))
                .collect::<Vec<_>>(),
            &out,
        )?;
        println!(
            "packed {} ({} variables, guid {}; {})",
            out.display(),
            md.model_variables.len(),
            md.guid,
            platforms
                .iter()
                .map(|p| p.dir())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let fmu_dir = target.join("fmu");
    let ssp = fmu_dir.join(STRATEGY_D_SSP);
    let both = STRATEGY_D_FMUS
        .iter()
        .all(|id| specs.iter().any(|s| s.identifier == *id));
    if both {
        pack_strategy_d(&root.join(STRATEGY_D_SSD), &fmu_dir, &ssp)?;
        println!(
            "packed {} (strategy_d.ssd with {})",
            ssp.display(),
            STRATEGY_D_FMUS.join(".fmu, ") + ".fmu"
        );
    } else if ssp.exists() {
        // It would hold an FMU older than the one just packed.
        fs::remove_file(&ssp).with_context(|| format!("removing {}", ssp.display()))?;
        println!(
            "removed {} (--only packed one of its FMUs; pack both to rebuild it)",
            ssp.display()
        );
    }
    Ok(())
}

/// The strategy-d system and where the packer writes it as an archive.
const STRATEGY_D_SSD: &str = "master/systems/strategy_d.ssd";
const STRATEGY_D_SSP: &str = "strategy_d.ssp";
const STRATEGY_D_FMUS: [&str; 2] = ["TrainLTD", "WagonGroup"];
/// Where the loose .ssd finds the FMUs, and where the archive holds them.
const LOOSE_SOURCE: &str = "source=\"../../target/fmu/";
const PACKED_SOURCE: &str = "source=\"resources/";

/// Writes `ssp`: an SSP 1.0 archive with `SystemStructure.ssd` (the .ssd with its component
/// sources pointing into the archive) and the packed FMUs of `fmu_dir` under `resources/`.
fn pack_strategy_d(ssd: &Path, fmu_dir: &Path, ssp: &Path) -> Result<()> {
    let text = fs::read_to_string(ssd).with_context(|| format!("reading {}", ssd.display()))?;
    let sources = text.matches(LOOSE_SOURCE).count();
    if sources != STRATEGY_D_FMUS.len() {
        bail!(
            "{}: expected {} component sources starting with {LOOSE_SOURCE}..., found {sources}",
            ssd.display(),
            STRATEGY_D_FMUS.len()
        );
    }
    let packed = text.replace(LOOSE_SOURCE, PACKED_SOURCE);
    let file = fs::File::create(ssp).with_context(|| format!("creating {}", ssp.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("SystemStructure.ssd", opts)?;
    zip.write_all(packed.as_bytes())?;
    zip.add_directory("resources/", opts)?;
    for id in STRATEGY_D_FMUS {
        let fmu = fmu_dir.join(format!("{id}.fmu"));
        // An FMU is already compressed: stored as it is.
        zip.start_file(
            format!("resources/{id}.fmu"),
            SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored),
        )?;
        zip.write_all(&fs::read(&fmu).with_context(|| format!("reading {}", fmu.display()))?)?;
    }
    zip.finish()?;
    Ok(())
}

fn pack(
    md: &ModelDescription,
    libs: &[(Platform, PathBuf)],
    resources: &[(PathBuf, &str)],
    out: &Path,
) -> Result<()> {
    let id = &md
        .co_simulation
        .as_ref()
        .context("no CoSimulation element")?
        .model_identifier;
    let file = fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("modelDescription.xml", opts)?;
    zip.write_all(model_description::xml::write(md).as_bytes())?;
    zip.add_directory("binaries/", opts)?;
    for (platform, lib) in libs {
        let bytes = fs::read(lib)
            .with_context(|| format!("reading the built library {}", lib.display()))?;
        let dir = format!("binaries/{}/", platform.dir());
        zip.add_directory(&dir, opts)?;
        zip.start_file(
            format!("{dir}{}", platform.packed_name(id)),
            opts.unix_permissions(0o755),
        )?;
        zip.write_all(&bytes)?;
    }
    zip.add_directory("resources/", opts)?;
    // Folder entries above each destination, each once, parents first.
    let mut added = std::collections::BTreeSet::new();
    for (src, dst) in resources {
        let zname = if dst.is_empty() {
            "resources".to_string()
        } else {
            format!("resources/{dst}")
        };
        let mut above: Vec<String> = Path::new(dst)
            .ancestors()
            .skip(1)
            .filter(|p| !p.as_os_str().is_empty())
            .map(|p| format!("resources/{}/", p.to_string_lossy()))
            .collect();
        above.reverse();
        for d in above {
            if added.insert(d.clone()) {
                zip.add_directory(d, opts)?;
            }
        }
        if src.is_dir() {
            if !dst.is_empty() && added.insert(format!("{zname}/")) {
                zip.add_directory(format!("{zname}/"), opts)?;
            }
            add_tree(&mut zip, src, &zname, opts)?;
        } else {
            zip.start_file(&zname, opts)?;
            zip.write_all(&fs::read(src).with_context(|| format!("reading {}", src.display()))?)?;
        }
    }
    zip.finish()?;
    Ok(())
}

/// Add every file under `dir` as `<prefix>/<relative path with forward slashes>`.
fn add_tree(
    zip: &mut zip::ZipWriter<fs::File>,
    dir: &Path,
    prefix: &str,
    opts: SimpleFileOptions,
) -> Result<()> {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .with_context(|| format!("reading resources folder {}", dir.display()))?
        .collect::<Result<_, _>>()?;
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let name = e.file_name().to_string_lossy().into_owned();
        let path = e.path();
        let zname = format!("{prefix}/{name}");
        if path.is_dir() {
            zip.add_directory(format!("{zname}/"), opts)?;
            add_tree(zip, &path, &zname, opts)?;
        } else {
            zip.start_file(&zname, opts)?;
            zip.write_all(
                &fs::read(&path).with_context(|| format!("reading {}", path.display()))?,
            )?;
        }
    }
    Ok(())
}
