//! SSP 1.0 system descriptions: a loose `.ssd` file or an `.ssp` archive (`SystemStructure.ssd`
//! at its root, FMUs under `resources/`).
//!
//! What is read: one `ssd:System` of `ssd:Component`s (FMUs: `type` absent or
//! `application/x-fmu-sharedlibrary`, `source` relative to the .ssd), their typed
//! `ssd:Connector`s, inline `ssd:ParameterBindings` (`ssv:ParameterSet` values, optional
//! `prefix`), the `ssd:Connections` between components, the root `ssd:Enumerations`. Beyond the
//! schema this master requires every connector to be typed, enumeration connectors to name an
//! enumeration of the root `Enumerations`, connections to run from an output (or calculated
//! parameter) to an input of the same type, and each input to be fed once. Not supported (an
//! error names the element): nested systems, signal dictionaries, system-level connectors,
//! parameter mappings, external parameter files, connection transformations, Binary values.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use crate::xmltree::{self, Element};

pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

/// SSP connector kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConnectorKind {
    Input,
    Output,
    Parameter,
    CalculatedParameter,
    Inout,
}

impl ConnectorKind {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "input" => ConnectorKind::Input,
            "output" => ConnectorKind::Output,
            "parameter" => ConnectorKind::Parameter,
            "calculatedParameter" => ConnectorKind::CalculatedParameter,
            "inout" => ConnectorKind::Inout,
            _ => return None,
        })
    }
    pub fn as_str(self) -> &'static str {
        match self {
            ConnectorKind::Input => "input",
            ConnectorKind::Output => "output",
            ConnectorKind::Parameter => "parameter",
            ConnectorKind::CalculatedParameter => "calculatedParameter",
            ConnectorKind::Inout => "inout",
        }
    }
}

/// The type of a connector (`ssc:GTypeChoice`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConnectorType {
    Real,
    Integer,
    Boolean,
    String,
    /// The name of an enumeration of the root `ssd:Enumerations`.
    Enumeration(String),
}

impl std::fmt::Display for ConnectorType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ConnectorType::Real => f.write_str("Real"),
            ConnectorType::Integer => f.write_str("Integer"),
            ConnectorType::Boolean => f.write_str("Boolean"),
            ConnectorType::String => f.write_str("String"),
            ConnectorType::Enumeration(n) => write!(f, "Enumeration {n}"),
        }
    }
}

#[derive(Debug, Clone)]
pub struct Connector {
    pub name: String,
    pub kind: ConnectorKind,
    pub ty: ConnectorType,
    /// `ssc:Real/@unit`: the name of a unit of the root `ssd:Units`.
    pub unit: Option<String>,
    pub line: usize,
}

/// An SSP unit (`ssc:Unit` with its `ssc:BaseUnit`): value_SI = factor * value + offset, in the
/// SI base units with these exponents (kg, m, s, A, K, mol, cd, rad), as FMI 2.0's BaseUnit.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    pub name: String,
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

/// A parameter value of an `ssv:ParameterSet`.
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
    /// An enumeration item name.
    Enumeration(String),
}

#[derive(Debug, Clone)]
pub struct Parameter {
    /// The FMU variable name (the binding's prefix already applied).
    pub name: String,
    pub value: ParameterValue,
    pub line: usize,
}

#[derive(Debug, Clone)]
pub struct Component {
    pub name: String,
    /// `source` as written.
    pub source: String,
    /// `source` resolved against the .ssd's folder.
    pub path: PathBuf,
    pub connectors: Vec<Connector>,
    pub parameters: Vec<Parameter>,
    pub line: usize,
}

impl Component {
    pub fn connector(&self, name: &str) -> Option<&Connector> {
        self.connectors.iter().find(|c| c.name == name)
    }
}

#[derive(Debug, Clone)]
pub struct Connection {
    pub start_element: String,
    pub start_connector: String,
    pub end_element: String,
    pub end_connector: String,
    /// `suppressUnitConversion="true"`: the value passes unconverted.
    pub suppress_unit_conversion: bool,
    pub line: usize,
}

/// An SSP enumeration: name and items (name, value).
#[derive(Debug, Clone)]
pub struct Enumeration {
    pub name: String,
    pub items: Vec<(String, i32)>,
}

/// A validated system description.
#[derive(Debug)]
pub struct SystemDescription {
    /// `SystemStructureDescription/@name`.
    pub name: String,
    /// `System/@name`.
    pub system_name: String,
    /// In document order: the Gauss-Seidel order.
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub enumerations: Vec<Enumeration>,
    /// The root `ssd:Units`.
    pub units: Vec<Unit>,
    /// The .ssd file (inside the unpacked archive for an .ssp), for messages.
    pub file: PathBuf,
    /// The unpacked `.ssp` (removed with this value).
    _unpacked: Option<tempfile::TempDir>,
}

impl SystemDescription {
    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }

    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.units.iter().find(|u| u.name == name)
    }

    pub fn enumeration(&self, name: &str) -> Option<&Enumeration> {
        self.enumerations.iter().find(|e| e.name == name)
    }

    /// Opens a loose `.ssd` or an `.ssp` archive (recognised by its zip signature).
    pub fn open(path: &Path) -> Result<SystemDescription, String> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| format!("{shown}: cannot read: {e}"))?;
        if bytes.starts_with(b"PK\x03\x04") {
            let dir = tempfile::Builder::new()
                .prefix("railcosim-ssp-")
                .tempdir()
                .map_err(|e| format!("{shown}: cannot create a temporary folder: {e}"))?;
            let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
                .map_err(|e| format!("{shown}: not a valid zip archive: {e}"))?;
            zip.extract(dir.path())
                .map_err(|e| format!("{shown}: cannot unpack: {e}"))?;
            let ssd = dir.path().join("SystemStructure.ssd");
            let xml = std::fs::read_to_string(&ssd).map_err(|e| {
                format!("{shown}: no readable SystemStructure.ssd at the archive root: {e}")
            })?;
            let mut sys = parse(&xml, dir.path(), &format!("{shown}!SystemStructure.ssd"))?;
            sys.file = ssd;
            sys._unpacked = Some(dir);
            Ok(sys)
        } else {
            let xml = String::from_utf8(bytes).map_err(|_| format!("{shown}: not UTF-8 text"))?;
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            let base = if base.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                base
            };
            let mut sys = parse(&xml, &base, &shown)?;
            sys.file = path.to_path_buf();
            Ok(sys)
        }
    }
}

/// Parses and validates SSD text; component sources resolve against `base`; `shown` names the
/// file in messages.
pub fn parse(xml: &str, base: &Path, shown: &str) -> Result<SystemDescription, String> {
    let root = xmltree::parse(xml).map_err(|e| format!("{shown}: {e}"))?;
    let err = |el: &Element, msg: String| format!("{shown}: line {}: {}: {msg}", el.line, el.name);
    if root.ns != NS_SSD || root.name != "SystemStructureDescription" {
        return Err(err(&root, format!("the root must be SystemStructureDescription in namespace {NS_SSD} (SSP 1.0); found namespace {:?}", root.ns)));
    }
    let version = root
        .attr("version")
        .ok_or_else(|| err(&root, "attribute version is required".into()))?;
    if !version.starts_with("1.") || version.len() < 3 || !version.as_bytes()[2].is_ascii_digit() {
        return Err(err(
            &root,
            format!("version {version:?} is not an SSP 1.x version"),
        ));
    }
    let name = root
        .attr("name")
        .ok_or_else(|| err(&root, "attribute name is required".into()))?
        .to_string();

    let mut system_el = None;
    let mut enumerations = Vec::new();
    let mut units = Vec::new();
    for c in &root.children {
        match (c.ns.as_str(), c.name.as_str()) {
            (NS_SSD, "System") if system_el.is_none() => system_el = Some(c),
            (NS_SSD, "System") => return Err(err(c, "only one System is allowed".into())),
            (NS_SSD, "Enumerations") => {
                for e in &c.children {
                    enumerations.push(read_enumeration(e, &err)?);
                }
            }
            (NS_SSD, "Units") => {
                for u in &c.children {
                    let unit = read_unit(u, &err)?;
                    if units.iter().any(|x: &Unit| x.name == unit.name) {
                        return Err(err(u, format!("unit {:?} is defined twice", unit.name)));
                    }
                    units.push(unit);
                }
            }
            (NS_SSD, "DefaultExperiment") | (NS_SSC, "Annotations") | (NS_SSD, "Annotations") => {}
            _ => {
                return Err(err(
                    c,
                    "unexpected element in SystemStructureDescription".into(),
                ))
            }
        }
    }
    let system = system_el.ok_or_else(|| err(&root, "a System element is required".into()))?;
    let system_name = system
        .attr("name")
        .ok_or_else(|| err(system, "attribute name is required".into()))?
        .to_string();

    let mut components: Vec<Component> = Vec::new();
    let mut connections = Vec::new();
    for c in &system.children {
        match (c.ns.as_str(), c.name.as_str()) {
            (NS_SSD, "Connectors") if !c.children.is_empty() => {
                return Err(err(
                    c,
                    "system-level connectors are not supported (connect components directly)"
                        .into(),
                ))
            }
            (NS_SSD, "Connectors") => {}
            (NS_SSD, "ParameterBindings") => return Err(err(
                c,
                "system-level parameter bindings are not supported (bind them on the components)"
                    .into(),
            )),
            (NS_SSD, "Elements") => {
                for e in &c.children {
                    match (e.ns.as_str(), e.name.as_str()) {
                        (NS_SSD, "Component") => {
                            let comp = read_component(e, base, &err)?;
                            if components.iter().any(|k| k.name == comp.name) {
                                return Err(err(
                                    e,
                                    format!("a second component named {:?}", comp.name),
                                ));
                            }
                            components.push(comp);
                        }
                        (NS_SSD, "System") => {
                            return Err(err(e, "nested systems are not supported".into()))
                        }
                        (NS_SSD, "SignalDictionaryReference") => {
                            return Err(err(e, "signal dictionaries are not supported".into()))
                        }
                        _ => return Err(err(e, "unexpected element in Elements".into())),
                    }
                }
            }
            (NS_SSD, "Connections") => {
                for e in &c.children {
                    if e.ns != NS_SSD || e.name != "Connection" {
                        return Err(err(e, "unexpected element in Connections".into()));
                    }
                    connections.push(read_connection(e, &err)?);
                }
            }
            (NS_SSD, "SignalDictionaries") => {
                return Err(err(c, "signal dictionaries are not supported".into()))
            }
            (NS_SSD, "ElementGeometry")
            | (NS_SSD, "SystemGeometry")
            | (NS_SSD, "GraphicalElements")
            | (NS_SSC, "Annotations") => {}
            _ => return Err(err(c, "unexpected element in System".into())),
        }
    }
    if components.is_empty() {
        return Err(err(system, "the system has no components".into()));
    }

    let sys = SystemDescription {
        name,
        system_name,
        components,
        connections,
        enumerations,
        units,
        file: PathBuf::from(shown),
        _unpacked: None,
    };
    validate(&sys, xml_root_line(&root), shown)?;
    Ok(sys)
}

fn xml_root_line(root: &Element) -> usize {
    root.line
}

type ErrFn<'a> = dyn Fn(&Element, String) -> String + 'a;

fn required<'e>(el: &'e Element, k: &str, err: &ErrFn<'_>) -> Result<&'e str, String> {
    el.attr(k)
        .ok_or_else(|| err(el, format!("attribute {k} is required")))
}

fn read_unit(u: &Element, err: &ErrFn<'_>) -> Result<Unit, String> {
    if u.ns != NS_SSC || u.name != "Unit" {
        return Err(err(u, "Units holds ssc:Unit elements only".into()));
    }
    let name = required(u, "name", err)?.to_string();
    let base = u
        .children
        .iter()
        .find(|b| b.ns == NS_SSC && b.name == "BaseUnit")
        .ok_or_else(|| err(u, format!("unit {name:?} has no ssc:BaseUnit")))?;
    let mut exponents = [0i32; 8];
    for (i, k) in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]
        .iter()
        .enumerate()
    {
        if let Some(v) = base.attr(k) {
            exponents[i] = v
                .trim()
                .parse()
                .map_err(|_| err(base, format!("unit {name:?}: {k}={v:?} is not an integer")))?;
        }
    }
    let number = |k: &str, default: f64| -> Result<f64, String> {
        match base.attr(k) {
            None => Ok(default),
            Some(v) => parse_xs_double(v).filter(|x| x.is_finite()).ok_or_else(|| {
                err(
                    base,
                    format!("unit {name:?}: {k}={v:?} is not a finite number"),
                )
            }),
        }
    };
    let factor = number("factor", 1.0)?;
    if factor == 0.0 {
        return Err(err(base, format!("unit {name:?}: factor must not be 0")));
    }
    let offset = number("offset", 0.0)?;
    Ok(Unit {
        name,
        exponents,
        factor,
        offset,
    })
}

fn read_enumeration(e: &Element, err: &ErrFn<'_>) -> Result<Enumeration, String> {
    if e.ns != NS_SSC || e.name != "Enumeration" {
        return Err(err(
            e,
            "Enumerations holds ssc:Enumeration elements only".into(),
        ));
    }
    let name = required(e, "name", err)?.to_string();
    let mut items = Vec::new();
    for i in &e.children {
        match (i.ns.as_str(), i.name.as_str()) {
            (NS_SSC, "Item") => {
                let n = required(i, "name", err)?.to_string();
                let v = required(i, "value", err)?;
                let v = v
                    .trim()
                    .parse::<i32>()
                    .map_err(|_| err(i, format!("value {v:?} is not an xs:int")))?;
                items.push((n, v));
            }
            (NS_SSC, "Annotations") => {}
            _ => return Err(err(i, "unexpected element in Enumeration".into())),
        }
    }
    if items.is_empty() {
        return Err(err(e, "an Enumeration needs at least one Item".into()));
    }
    Ok(Enumeration { name, items })
}

fn resolve_source(source: &str, base: &Path) -> Result<PathBuf, String> {
    use model_description::uri;
    let p = if source.starts_with("file:") {
        uri::path_from_file_uri(source).map_err(|e| format!("source {source:?}: {e}"))?
    } else if source.contains("://") {
        return Err(format!(
            "source {source:?}: only relative paths and file: URIs are supported"
        ));
    } else {
        PathBuf::from(uri::decode_reference(source).map_err(|e| format!("source: {e}"))?)
    };
    Ok(if p.is_absolute() { p } else { base.join(p) })
}

fn read_component(e: &Element, base: &Path, err: &ErrFn<'_>) -> Result<Component, String> {
    let name = required(e, "name", err)?.to_string();
    if name.contains('.') {
        return Err(err(e, format!("component name {name:?} contains a '.', which would make COMPONENT.VARIABLE ambiguous")));
    }
    if let Some(t) = e.attr("type") {
        if t != "application/x-fmu-sharedlibrary" {
            return Err(err(
                e,
                format!("type {t:?}: only FMUs (application/x-fmu-sharedlibrary) are supported"),
            ));
        }
    }
    if let Some(i) = e.attr("implementation") {
        if i != "any" && i != "CoSimulation" {
            return Err(err(
                e,
                format!("implementation {i:?}: this master runs Co-Simulation FMUs"),
            ));
        }
    }
    let source = required(e, "source", err)?.to_string();
    let path = resolve_source(&source, base).map_err(|m| err(e, m))?;
    let mut connectors: Vec<Connector> = Vec::new();
    let mut parameters = Vec::new();
    for c in &e.children {
        match (c.ns.as_str(), c.name.as_str()) {
            (NS_SSD, "Connectors") => {
                for k in &c.children {
                    let conn = read_connector(k, err)?;
                    if connectors.iter().any(|x| x.name == conn.name) {
                        return Err(err(
                            k,
                            format!(
                                "a second connector named {:?} in component {name:?}",
                                conn.name
                            ),
                        ));
                    }
                    connectors.push(conn);
                }
            }
            (NS_SSD, "ParameterBindings") => {
                for b in &c.children {
                    read_binding(b, err, &mut parameters)?;
                }
            }
            (NS_SSD, "ElementGeometry") | (NS_SSC, "Annotations") => {}
            _ => return Err(err(c, "unexpected element in Component".into())),
        }
    }
    Ok(Component {
        name,
        source,
        path,
        connectors,
        parameters,
        line: e.line,
    })
}

fn read_connector(k: &Element, err: &ErrFn<'_>) -> Result<Connector, String> {
    if k.ns != NS_SSD || k.name != "Connector" {
        return Err(err(
            k,
            "Connectors holds ssd:Connector elements only".into(),
        ));
    }
    let name = required(k, "name", err)?.to_string();
    let kind_text = required(k, "kind", err)?;
    let kind = ConnectorKind::parse(kind_text)
        .ok_or_else(|| err(k, format!("kind {kind_text:?} is none of input, output, parameter, calculatedParameter, inout")))?;
    let mut ty = None;
    let mut unit = None;
    for t in &k.children {
        let this = match (t.ns.as_str(), t.name.as_str()) {
            (NS_SSC, "Real") => {
                unit = t.attr("unit").filter(|u| !u.is_empty()).map(str::to_string);
                ConnectorType::Real
            }
            (NS_SSC, "Integer") => ConnectorType::Integer,
            (NS_SSC, "Boolean") => ConnectorType::Boolean,
            (NS_SSC, "String") => ConnectorType::String,
            (NS_SSC, "Enumeration") => match t.attr("name") {
                Some(n) if !n.is_empty() => ConnectorType::Enumeration(n.to_string()),
                _ => {
                    return Err(err(
                        t,
                        format!(
                            "the Enumeration type of connector {name:?} must name its enumeration"
                        ),
                    ))
                }
            },
            (NS_SSC, "Binary") => {
                return Err(err(
                    t,
                    format!("connector {name:?}: Binary connectors are not supported"),
                ))
            }
            (NS_SSD, "ConnectorGeometry") | (NS_SSC, "Annotations") => continue,
            _ => return Err(err(t, "unexpected element in Connector".into())),
        };
        if ty.is_some() {
            return Err(err(t, format!("connector {name:?} has two types")));
        }
        ty = Some(this);
    }
    let ty = ty.ok_or_else(|| {
        err(k, format!("connector {name:?} has no type (ssc:Real, ssc:Integer, ssc:Boolean, ssc:String or ssc:Enumeration): this master requires typed connectors"))
    })?;
    Ok(Connector {
        name,
        kind,
        ty,
        unit,
        line: k.line,
    })
}

fn read_binding(b: &Element, err: &ErrFn<'_>, out: &mut Vec<Parameter>) -> Result<(), String> {
    if b.ns != NS_SSD || b.name != "ParameterBinding" {
        return Err(err(
            b,
            "ParameterBindings holds ssd:ParameterBinding elements only".into(),
        ));
    }
    if let Some(s) = b.attr("source") {
        return Err(err(b, format!("source {s:?}: external parameter files are not supported; give the values inline in ParameterValues")));
    }
    let prefix = b.attr("prefix").unwrap_or("");
    let mut any = false;
    for v in &b.children {
        match (v.ns.as_str(), v.name.as_str()) {
            (NS_SSD, "ParameterValues") => {
                for set in &v.children {
                    if set.ns != NS_SSV || set.name != "ParameterSet" {
                        return Err(err(
                            set,
                            "ParameterValues holds one ssv:ParameterSet".into(),
                        ));
                    }
                    required(set, "version", err)?;
                    required(set, "name", err)?;
                    for ps in &set.children {
                        match (ps.ns.as_str(), ps.name.as_str()) {
                            (NS_SSV, "Parameters") => {
                                for p in &ps.children {
                                    out.push(read_parameter(p, prefix, err)?);
                                }
                            }
                            (NS_SSC, "Annotations") | (NS_SSV, "Units") => {}
                            _ => return Err(err(ps, "unexpected element in ParameterSet".into())),
                        }
                    }
                    any = true;
                }
            }
            (NS_SSD, "ParameterMapping") => {
                return Err(err(v, "parameter mappings are not supported".into()))
            }
            (NS_SSC, "Annotations") => {}
            _ => return Err(err(v, "unexpected element in ParameterBinding".into())),
        }
    }
    if !any {
        return Err(err(
            b,
            "a ParameterBinding without source needs inline ParameterValues".into(),
        ));
    }
    Ok(())
}

fn read_parameter(p: &Element, prefix: &str, err: &ErrFn<'_>) -> Result<Parameter, String> {
    if p.ns != NS_SSV || p.name != "Parameter" {
        return Err(err(
            p,
            "Parameters holds ssv:Parameter elements only".into(),
        ));
    }
    let name = format!("{prefix}{}", required(p, "name", err)?);
    let mut value = None;
    for t in &p.children {
        let text = |t: &Element| required(t, "value", err).map(str::to_string);
        let v = match (t.ns.as_str(), t.name.as_str()) {
            (NS_SSV, "Real") => {
                let s = text(t)?;
                let v = parse_xs_double(&s).ok_or_else(|| {
                    err(
                        t,
                        format!("parameter {name:?}: value {s:?} is not an xs:double"),
                    )
                })?;
                if !v.is_finite() {
                    return Err(err(
                        t,
                        format!("parameter {name:?}: value {s:?} is not finite"),
                    ));
                }
                ParameterValue::Real(v)
            }
            (NS_SSV, "Integer") => {
                let s = text(t)?;
                ParameterValue::Integer(s.trim().parse().map_err(|_| {
                    err(
                        t,
                        format!("parameter {name:?}: value {s:?} is not an xs:int"),
                    )
                })?)
            }
            (NS_SSV, "Boolean") => {
                let s = text(t)?;
                ParameterValue::Boolean(crate::value::parse_bool(s.trim()).ok_or_else(|| {
                    err(
                        t,
                        format!("parameter {name:?}: value {s:?} is not an xs:boolean"),
                    )
                })?)
            }
            (NS_SSV, "String") => ParameterValue::String(text(t)?),
            (NS_SSV, "Enumeration") => ParameterValue::Enumeration(text(t)?),
            (NS_SSV, "Binary") => {
                return Err(err(
                    t,
                    format!("parameter {name:?}: Binary values are not supported"),
                ))
            }
            (NS_SSC, "Annotations") => continue,
            _ => return Err(err(t, "unexpected element in Parameter".into())),
        };
        if value.is_some() {
            return Err(err(t, format!("parameter {name:?} has two values")));
        }
        value = Some(v);
    }
    let value = value.ok_or_else(|| err(p, format!("parameter {name:?} has no value")))?;
    Ok(Parameter {
        name,
        value,
        line: p.line,
    })
}

/// xs:double: decimal or exponent notation, `INF`, `-INF`, `NaN`.
fn parse_xs_double(s: &str) -> Option<f64> {
    match s.trim() {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        t if t.eq_ignore_ascii_case("inf")
            || t.eq_ignore_ascii_case("nan")
            || t.eq_ignore_ascii_case("infinity") =>
        {
            None
        }
        t => t.parse().ok(),
    }
}

fn read_connection(e: &Element, err: &ErrFn<'_>) -> Result<Connection, String> {
    let start_element = e
        .attr("startElement")
        .ok_or_else(|| {
            err(
                e,
                "a connection without startElement (a system connector) is not supported".into(),
            )
        })?
        .to_string();
    let end_element = e
        .attr("endElement")
        .ok_or_else(|| {
            err(
                e,
                "a connection without endElement (a system connector) is not supported".into(),
            )
        })?
        .to_string();
    let start_connector = required(e, "startConnector", err)?.to_string();
    let end_connector = required(e, "endConnector", err)?.to_string();
    for c in &e.children {
        match (c.ns.as_str(), c.name.as_str()) {
            (NS_SSC, "LinearTransformation")
            | (NS_SSC, "BooleanMappingTransformation")
            | (NS_SSC, "IntegerMappingTransformation")
            | (NS_SSC, "EnumerationMappingTransformation") => {
                return Err(err(
                    c,
                    "connection transformations are not supported".into(),
                ))
            }
            (NS_SSD, "ConnectionGeometry") | (NS_SSC, "Annotations") => {}
            _ => return Err(err(c, "unexpected element in Connection".into())),
        }
    }
    let suppress_unit_conversion = match e.attr("suppressUnitConversion") {
        None | Some("false") | Some("0") => false,
        Some("true") | Some("1") => true,
        Some(v) => {
            return Err(err(
                e,
                format!("suppressUnitConversion={v:?} is not an xs:boolean"),
            ))
        }
    };
    Ok(Connection {
        start_element,
        start_connector,
        end_element,
        end_connector,
        suppress_unit_conversion,
        line: e.line,
    })
}

fn validate(sys: &SystemDescription, _root_line: usize, shown: &str) -> Result<(), String> {
    let at = |line: usize, msg: String| format!("{shown}: line {line}: {msg}");
    let mut names = HashSet::new();
    for e in &sys.enumerations {
        if !names.insert(e.name.as_str()) {
            return Err(format!("{shown}: a second enumeration named {:?}", e.name));
        }
    }
    for c in &sys.components {
        for k in &c.connectors {
            if let ConnectorType::Enumeration(n) = &k.ty {
                if sys.enumeration(n).is_none() {
                    return Err(at(k.line, format!("connector {}.{} names enumeration {n:?}, which the root Enumerations does not define", c.name, k.name)));
                }
            }
        }
    }
    let mut fed: HashMap<(&str, &str), usize> = HashMap::new();
    for conn in &sys.connections {
        let find = |el: &str, co: &str| -> Result<&Connector, String> {
            let comp = sys.component(el).ok_or_else(|| {
                at(
                    conn.line,
                    format!("connection names component {el:?}, which the system does not have"),
                )
            })?;
            comp.connector(co).ok_or_else(|| at(conn.line, format!("connection names connector {el}.{co}, which component {el:?} does not declare")))
        };
        let s = find(&conn.start_element, &conn.start_connector)?;
        let e = find(&conn.end_element, &conn.end_connector)?;
        if !matches!(
            s.kind,
            ConnectorKind::Output | ConnectorKind::CalculatedParameter | ConnectorKind::Inout
        ) {
            return Err(at(
                conn.line,
                format!(
                    "connection starts at {}.{}, a {} connector (an output is needed)",
                    conn.start_element,
                    conn.start_connector,
                    s.kind.as_str()
                ),
            ));
        }
        if !matches!(e.kind, ConnectorKind::Input | ConnectorKind::Inout) {
            return Err(at(
                conn.line,
                format!(
                    "connection ends at {}.{}, a {} connector (an input is needed)",
                    conn.end_element,
                    conn.end_connector,
                    e.kind.as_str()
                ),
            ));
        }
        if s.ty != e.ty {
            return Err(at(
                conn.line,
                format!(
                    "connection {}.{} ({}) -> {}.{} ({}): the types differ",
                    conn.start_element,
                    conn.start_connector,
                    s.ty,
                    conn.end_element,
                    conn.end_connector,
                    e.ty
                ),
            ));
        }
        if s.ty == ConnectorType::String {
            return Err(at(
                conn.line,
                "String connections are not supported".to_string(),
            ));
        }
        if let Some(prev) = fed.insert(
            (conn.end_element.as_str(), conn.end_connector.as_str()),
            conn.line,
        ) {
            return Err(at(
                conn.line,
                format!(
                    "input {}.{} is already fed by the connection on line {prev}",
                    conn.end_element, conn.end_connector
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn ssd(components: &str, connections: &str) -> String {
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="{NS_SSC}" xmlns:ssd="{NS_SSD}" xmlns:ssv="{NS_SSV}" version="1.0" name="t">
  <ssd:System name="s">
    <ssd:Elements>{components}</ssd:Elements>
    <ssd:Connections>{connections}</ssd:Connections>
  </ssd:System>
  <ssd:Enumerations>
    <ssc:Enumeration name="Mode"><ssc:Item name="decay" value="1"/><ssc:Item name="hold" value="2"/></ssc:Enumeration>
  </ssd:Enumerations>
</ssd:SystemStructureDescription>
"#
        )
    }

    fn comp(name: &str, connectors: &str, params: &str) -> String {
        format!(
            r#"
      <ssd:Component name="{name}" type="application/x-fmu-sharedlibrary" source="fmus/S.fmu">
        <ssd:Connectors>{connectors}</ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>"#
        )
    }

    const IO: &str = r#"<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector><ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector>"#;

    #[test]
    fn reads_components_connectors_parameters_connections() {
        let text = ssd(
            &(comp(
                "A",
                IO,
                r#"<ssv:Parameter name="k"><ssv:Real value="2.5"/></ssv:Parameter><ssv:Parameter name="mode"><ssv:Enumeration value="hold"/></ssv:Parameter>"#,
            ) + &comp(
                "B",
                IO,
                r#"<ssv:Parameter name="enabled"><ssv:Boolean value="false"/></ssv:Parameter>"#,
            )),
            r#"<ssd:Connection startElement="A" startConnector="x" endElement="B" endConnector="u"/>"#,
        );
        let s = parse(&text, Path::new("/base"), "t.ssd").unwrap();
        assert_eq!(s.name, "t");
        assert_eq!(s.components.len(), 2);
        assert_eq!(s.components[0].path, PathBuf::from("/base/fmus/S.fmu"));
        assert_eq!(
            s.components[0].parameters[0].value,
            ParameterValue::Real(2.5)
        );
        assert_eq!(
            s.components[0].parameters[1].value,
            ParameterValue::Enumeration("hold".into())
        );
        assert_eq!(
            s.components[1].parameters[0].value,
            ParameterValue::Boolean(false)
        );
        assert_eq!(s.connections[0].end_connector, "u");
        assert_eq!(
            s.enumeration("Mode").unwrap().items[1],
            ("hold".to_string(), 2)
        );
    }

    #[test]
    fn untyped_connector_is_refused_with_its_line() {
        let text = ssd(
            &comp("A", r#"<ssd:Connector name="u" kind="input"/>"#, ""),
            "",
        );
        let e = parse(&text, Path::new("."), "t.ssd").unwrap_err();
        assert!(
            e.contains("t.ssd: line 6") && e.contains("\"u\" has no type"),
            "{e}"
        );
    }

    #[test]
    fn enumeration_connectors_must_be_named_and_defined() {
        let text = ssd(
            &comp(
                "A",
                r#"<ssd:Connector name="m" kind="input"><ssc:Enumeration/></ssd:Connector>"#,
                "",
            ),
            "",
        );
        assert!(parse(&text, Path::new("."), "t.ssd")
            .unwrap_err()
            .contains("must name its enumeration"));
        let text = ssd(
            &comp(
                "A",
                r#"<ssd:Connector name="m" kind="input"><ssc:Enumeration name="Gear"/></ssd:Connector>"#,
                "",
            ),
            "",
        );
        assert!(parse(&text, Path::new("."), "t.ssd")
            .unwrap_err()
            .contains("\"Gear\""));
    }

    #[test]
    fn bad_connections_are_named() {
        let two = comp("A", IO, "") + &comp("B", IO, "");
        let cases = [
            (
                r#"<ssd:Connection startElement="A" startConnector="x" endElement="C" endConnector="u"/>"#,
                "component \"C\"",
            ),
            (
                r#"<ssd:Connection startElement="A" startConnector="y" endElement="B" endConnector="u"/>"#,
                "connector A.y",
            ),
            (
                r#"<ssd:Connection startElement="A" startConnector="u" endElement="B" endConnector="u"/>"#,
                "an output is needed",
            ),
            (
                r#"<ssd:Connection startElement="A" startConnector="x" endElement="B" endConnector="u"/><ssd:Connection startElement="B" startConnector="x" endElement="B" endConnector="u"/>"#,
                "already fed",
            ),
        ];
        for (conn, expect) in cases {
            let e = parse(&ssd(&two, conn), Path::new("."), "t.ssd").unwrap_err();
            assert!(e.contains(expect), "{e}");
        }
        let typed = comp(
            "A",
            r#"<ssd:Connector name="x" kind="output"><ssc:Integer/></ssd:Connector>"#,
            "",
        ) + &comp("B", IO, "");
        let e = parse(&ssd(&typed, r#"<ssd:Connection startElement="A" startConnector="x" endElement="B" endConnector="u"/>"#), Path::new("."), "t.ssd").unwrap_err();
        assert!(e.contains("types differ"), "{e}");
    }

    #[test]
    fn wrong_namespace_is_refused() {
        let text = ssd(&comp("A", IO, ""), "").replace(
            "SSP1/SystemStructureDescription",
            "SSP2/SystemStructureDescription",
        );
        assert!(parse(&text, Path::new("."), "t.ssd")
            .unwrap_err()
            .contains("SSP 1.0"));
    }
}
