//! An `.fmu` archive unpacked to a temporary folder (removed when dropped), its
//! modelDescription, and its loaded Co-Simulation library.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use model_description::{BaseType, ModelDescription, ScalarVariable};

use crate::fmi::{
    CallError, Instance, InstantiateArgs, Library, LoadError, VarKind, VariableNames,
};

/// Errors while opening an FMU.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    #[error("{path}: {message}")]
    Archive { path: String, message: String },
    #[error("{path}: {message}")]
    Description { path: String, message: String },
    #[error(transparent)]
    Load(#[from] LoadError),
    #[error(transparent)]
    Call(#[from] CallError),
}

/// An unpacked FMU with its model description; the library is loaded on demand.
pub struct Fmu {
    /// The `.fmu` file as given.
    pub path: PathBuf,
    /// The file name, for messages.
    pub file_name: String,
    pub description: Arc<ModelDescription>,
    /// `modelIdentifier` of the Co-Simulation implementation.
    pub model_identifier: String,
    /// The unpacked folder (removed with this value).
    dir: tempfile::TempDir,
    library: Option<Arc<Library>>,
}

/// Reads `modelDescription.xml` text with the FMI layer's reader.
pub fn parse_model_description(xml: &str) -> Result<ModelDescription, String> {
    model_description::xml::read(xml).map_err(|e| e.to_string())
}

impl Fmu {
    /// Unpacks `path` (a `.fmu` zip archive) and reads its modelDescription; checks that it is an
    /// FMI 2.0 FMU with a Co-Simulation implementation.
    pub fn open(path: &Path) -> Result<Fmu, FmuError> {
        let shown = path.display().to_string();
        let archive_err = |message: String| FmuError::Archive {
            path: shown.clone(),
            message,
        };
        let file =
            std::fs::File::open(path).map_err(|e| archive_err(format!("cannot open: {e}")))?;
        let mut zip = zip::ZipArchive::new(file)
            .map_err(|e| archive_err(format!("not a zip archive (an FMU is one): {e}")))?;
        let dir = tempfile::Builder::new()
            .prefix("railcosim-fmu-")
            .tempdir()
            .map_err(|e| archive_err(format!("cannot create a temporary folder: {e}")))?;
        zip.extract(dir.path())
            .map_err(|e| archive_err(format!("cannot unpack: {e}")))?;
        let md_path = dir.path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md_path).map_err(|e| {
            archive_err(format!(
                "no readable modelDescription.xml at the archive root: {e}"
            ))
        })?;
        let description =
            parse_model_description(&xml).map_err(|message| FmuError::Description {
                path: shown.clone(),
                message,
            })?;
        if description.fmi_version != "2.0" {
            return Err(FmuError::Description {
                path: shown,
                message: format!(
                    "modelDescription.xml: fmiVersion is {:?}; this master runs FMI 2.0 FMUs",
                    description.fmi_version
                ),
            });
        }
        let Some(cs) = &description.co_simulation else {
            return Err(FmuError::Description {
                path: shown,
                message: "modelDescription.xml: no CoSimulation element: this master runs Co-Simulation FMUs only".into(),
            });
        };
        let model_identifier = cs.model_identifier.clone();
        let file_name = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| shown.clone());
        Ok(Fmu {
            path: path.to_path_buf(),
            file_name,
            description: Arc::new(description),
            model_identifier,
            dir,
            library: None,
        })
    }

    /// The unpacked folder.
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }

    /// `binaries/linux64/<modelIdentifier>.so`.
    pub fn library_path(&self) -> PathBuf {
        self.dir
            .path()
            .join("binaries")
            .join(platform_folder())
            .join(format!(
                "{}{}",
                self.model_identifier,
                std::env::consts::DLL_SUFFIX
            ))
    }

    /// The `file:` URI of the unpacked `resources/` folder (with a trailing slash).
    pub fn resource_uri(&self) -> String {
        file_uri(&self.dir.path().join("resources"))
    }

    /// Loads the shared library (once) and probes its 34 functions.
    pub fn library(&mut self) -> Result<Arc<Library>, FmuError> {
        if let Some(lib) = &self.library {
            return Ok(lib.clone());
        }
        let path = self.library_path();
        if !path.is_file() {
            let folder = self.dir.path().join("binaries");
            let found: Vec<String> = std::fs::read_dir(&folder)
                .map(|rd| {
                    rd.filter_map(|e| e.ok())
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default();
            return Err(FmuError::Archive {
                path: self.path.display().to_string(),
                message: format!(
                    "no binaries/{}/{}{} (binaries/ holds: {})",
                    platform_folder(),
                    self.model_identifier,
                    std::env::consts::DLL_SUFFIX,
                    if found.is_empty() {
                        "nothing".to_string()
                    } else {
                        found.join(", ")
                    }
                ),
            });
        }
        let lib = Arc::new(Library::load(&path, &self.file_name)?);
        self.library = Some(lib.clone());
        Ok(lib)
    }

    /// `fmi2Instantiate` with the GUID and the resource URI; `debug_logging` switches the FMU's
    /// debug logging on (all categories).
    pub fn instantiate(
        &mut self,
        instance_name: &str,
        debug_logging: bool,
    ) -> Result<Instance, FmuError> {
        let lib = self.library()?;
        let names: Arc<dyn VariableNames> = Arc::new(NameTable::new(&self.description));
        let uri = self.resource_uri();
        let inst = Instance::instantiate(
            lib,
            names,
            &InstantiateArgs {
                instance_name,
                fmu: &self.file_name,
                guid: &self.description.guid,
                resource_uri: &uri,
                logging_on: debug_logging,
            },
        )?;
        Ok(inst)
    }

    /// The variable called `name`, or an error naming the FMU and the closest names.
    pub fn variable(&self, name: &str) -> Result<&ScalarVariable, String> {
        self.description.variable(name).ok_or_else(|| {
            let near: Vec<&str> = self
                .description
                .model_variables
                .iter()
                .map(|v| v.name.as_str())
                .filter(|n| n.contains(name) || name.contains(*n))
                .take(5)
                .collect();
            if near.is_empty() {
                format!("{} has no variable \"{name}\"", self.file_name)
            } else {
                format!(
                    "{} has no variable \"{name}\" (similar: {})",
                    self.file_name,
                    near.join(", ")
                )
            }
        })
    }
}

/// `linux64` on this platform (the FMI 2.0 platform folder names).
pub fn platform_folder() -> &'static str {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => "linux64",
        ("linux", _) => "linux32",
        ("windows", "x86_64") => "win64",
        ("windows", _) => "win32",
        ("macos", _) => "darwin64",
        _ => "linux64",
    }
}

/// The `file:` URI of an absolute folder (see [`model_description::uri::folder_uri`]).
pub fn file_uri(path: &Path) -> String {
    model_description::uri::folder_uri(path)
}

/// The kind of FMI function a variable travels through.
pub fn var_kind(base: BaseType) -> VarKind {
    match base {
        BaseType::Real => VarKind::Real,
        BaseType::Integer | BaseType::Enumeration => VarKind::Integer,
        BaseType::Boolean => VarKind::Boolean,
        BaseType::String => VarKind::String,
    }
}

/// Value reference to name, per kind (aliases: the first name in the file).
struct NameTable {
    names: HashMap<(VarKind, u32), String>,
}

impl NameTable {
    fn new(md: &ModelDescription) -> NameTable {
        let mut names = HashMap::new();
        for v in &md.model_variables {
            names
                .entry((var_kind(v.kind.base_type()), v.value_reference))
                .or_insert_with(|| v.name.clone());
        }
        NameTable { names }
    }
}

impl VariableNames for NameTable {
    fn name_of(&self, kind: VarKind, vr: u32) -> String {
        self.names
            .get(&(kind, vr))
            .cloned()
            .unwrap_or_else(|| format!("{kind:?} value reference {vr}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_is_absolute_and_encoded() {
        let uri = file_uri(Path::new("/tmp/a b/resources"));
        assert_eq!(uri, "file:///tmp/a%20b/resources/");
    }
}
