//! The variable table a model declares. [`VariableTable::add`] refuses every declaration that
//! FMI 2.0 forbids (section 2.2.7 of the standard), so what the writer emits is legal by
//! construction. The same table serves the getters and setters of the export layer.

use std::collections::{BTreeSet, HashMap};

use crate::description::*;
use crate::units;

/// An illegal declaration, naming the variable and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("variable {name:?}: {message}")]
pub struct VariableTableError {
    pub name: String,
    pub message: String,
}

/// A start value of one of the five base types.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl From<f64> for Start {
    fn from(v: f64) -> Self {
        Start::Real(v)
    }
}
impl From<i32> for Start {
    fn from(v: i32) -> Self {
        Start::Integer(v)
    }
}
impl From<bool> for Start {
    fn from(v: bool) -> Self {
        Start::Boolean(v)
    }
}
impl From<&str> for Start {
    fn from(v: &str) -> Self {
        Start::String(v.to_string())
    }
}

/// One variable under construction: `Var::real(vr, "name").input().continuous().start(0.0)`.
#[derive(Debug, Clone)]
pub struct VarBuilder {
    vr: u32,
    name: String,
    base: BaseType,
    declared_type: Option<String>,
    description: Option<String>,
    causality: Causality,
    variability: Option<Variability>,
    initial: Option<Initial>,
    start: Option<Start>,
    unit: Option<String>,
    min: Option<f64>,
    max: Option<f64>,
    nominal: Option<f64>,
    no_dependencies: bool,
}

/// Constructors of [`VarBuilder`], one per base type.
pub struct Var;

impl Var {
    fn of(vr: u32, name: &str, base: BaseType) -> VarBuilder {
        VarBuilder {
            vr,
            name: name.to_string(),
            base,
            declared_type: None,
            description: None,
            causality: Causality::Local,
            variability: None,
            initial: None,
            start: None,
            unit: None,
            min: None,
            max: None,
            nominal: None,
            no_dependencies: false,
        }
    }
    pub fn real(vr: u32, name: &str) -> VarBuilder {
        Var::of(vr, name, BaseType::Real)
    }
    pub fn integer(vr: u32, name: &str) -> VarBuilder {
        Var::of(vr, name, BaseType::Integer)
    }
    pub fn boolean(vr: u32, name: &str) -> VarBuilder {
        Var::of(vr, name, BaseType::Boolean)
    }
    pub fn string(vr: u32, name: &str) -> VarBuilder {
        Var::of(vr, name, BaseType::String)
    }
    /// An Enumeration of the type `declared_type` (declared with [`VariableTable::enumeration`]).
    pub fn enumeration(vr: u32, name: &str, declared_type: &str) -> VarBuilder {
        let mut b = Var::of(vr, name, BaseType::Enumeration);
        b.declared_type = Some(declared_type.to_string());
        b
    }
}

impl VarBuilder {
    pub fn description(mut self, d: &str) -> Self {
        self.description = Some(d.to_string());
        self
    }
    pub fn parameter(mut self) -> Self {
        self.causality = Causality::Parameter;
        self
    }
    pub fn calculated_parameter(mut self) -> Self {
        self.causality = Causality::CalculatedParameter;
        self
    }
    pub fn input(mut self) -> Self {
        self.causality = Causality::Input;
        self
    }
    pub fn output(mut self) -> Self {
        self.causality = Causality::Output;
        self
    }
    pub fn local(mut self) -> Self {
        self.causality = Causality::Local;
        self
    }
    pub fn independent(mut self) -> Self {
        self.causality = Causality::Independent;
        self
    }
    pub fn variability(mut self, v: Variability) -> Self {
        self.variability = Some(v);
        self
    }
    pub fn constant(self) -> Self {
        self.variability(Variability::Constant)
    }
    pub fn fixed(self) -> Self {
        self.variability(Variability::Fixed)
    }
    pub fn tunable(self) -> Self {
        self.variability(Variability::Tunable)
    }
    pub fn discrete(self) -> Self {
        self.variability(Variability::Discrete)
    }
    pub fn continuous(self) -> Self {
        self.variability(Variability::Continuous)
    }
    pub fn initial(mut self, i: Initial) -> Self {
        self.initial = Some(i);
        self
    }
    pub fn start(mut self, s: impl Into<Start>) -> Self {
        self.start = Some(s.into());
        self
    }
    /// Unit of a Real (a name known to [`crate::units`]).
    pub fn unit(mut self, u: &str) -> Self {
        self.unit = Some(u.to_string());
        self
    }
    pub fn min(mut self, v: f64) -> Self {
        self.min = Some(v);
        self
    }
    pub fn max(mut self, v: f64) -> Self {
        self.max = Some(v);
        self
    }
    /// Nominal value of a Real (FMI 2.0: a typical magnitude, > 0, for scaling).
    pub fn nominal(mut self, v: f64) -> Self {
        self.nominal = Some(v);
        self
    }
    /// Declare `dependencies=""` for this output: it is computed at the end of `doStep` and does
    /// not depend directly on any input.
    pub fn no_dependencies(mut self) -> Self {
        self.no_dependencies = true;
        self
    }
}

/// A model's whole interface: enumeration types and variables, in declaration order.
#[derive(Debug, Clone, Default)]
pub struct VariableTable {
    types: Vec<SimpleType>,
    variables: Vec<ScalarVariable>,
    no_dependencies: Vec<bool>,
    by_vr: HashMap<u32, usize>,
    by_name: HashMap<String, usize>,
}

impl VariableTable {
    pub fn new() -> Self {
        Self::default()
    }

    /// Declare an Enumeration type with items `(name, value, description)`.
    pub fn enumeration(
        &mut self,
        name: &str,
        items: &[(&str, i32, &str)],
    ) -> Result<(), VariableTableError> {
        let err = |m: &str| VariableTableError {
            name: name.to_string(),
            message: m.to_string(),
        };
        if self.types.iter().any(|t| t.name == name) {
            return Err(err("enumeration type declared twice"));
        }
        if items.is_empty() {
            return Err(err("an enumeration needs at least one item"));
        }
        let mut names = BTreeSet::new();
        let mut values = BTreeSet::new();
        for (n, _, d) in items {
            for text in [n, d] {
                xml_text(text).map_err(|m| err(&format!("enumeration item {n:?}: {m}")))?;
            }
        }
        for (n, v, _) in items {
            if !names.insert(*n) || !values.insert(*v) {
                return Err(err(&format!("duplicate enumeration item {n:?} = {v}")));
            }
        }
        self.types.push(SimpleType {
            name: name.to_string(),
            description: None,
            kind: SimpleTypeKind::Enumeration {
                quantity: None,
                items: items
                    .iter()
                    .map(|(n, v, d)| EnumerationItem {
                        name: n.to_string(),
                        value: *v,
                        description: (!d.is_empty()).then(|| d.to_string()),
                    })
                    .collect(),
            },
        });
        Ok(())
    }

    /// Add a variable, checking every FMI 2.0 rule that concerns it.
    pub fn add(&mut self, b: VarBuilder) -> Result<u32, VariableTableError> {
        let err = |m: String| VariableTableError {
            name: b.name.clone(),
            message: m,
        };
        use BaseType as B;
        use Causality as C;
        use Variability as V;
        if b.name.is_empty() {
            return Err(err("empty name".into()));
        }
        if let Err(at) = structured_name(&b.name) {
            return Err(err(format!(
                "not a legal name under variableNamingConvention=\"structured\" (FMI 2.0, \
                 2.2.9): unexpected {} at byte {at}",
                b.name[at..]
                    .chars()
                    .next()
                    .map_or("end".to_string(), |c| format!("{c:?}"))
            )));
        }
        if let Some(d) = &b.description {
            xml_text(d).map_err(|m| err(format!("description: {m}")))?;
        }
        if let Some(Start::String(v)) = &b.start {
            xml_text(v).map_err(|m| err(format!("start value: {m}")))?;
        }
        if self.by_name.contains_key(&b.name) {
            return Err(err("declared twice".into()));
        }
        if let Some(&i) = self.by_vr.get(&b.vr) {
            return Err(err(format!(
                "value reference {} already used by {:?}",
                b.vr, self.variables[i].name
            )));
        }
        let variability = b.variability.unwrap_or(match (b.causality, b.base) {
            (C::Parameter | C::CalculatedParameter, _) => V::Fixed,
            (_, B::Real) => V::Continuous,
            _ => V::Discrete,
        });
        // Causality x variability (FMI 2.0, table in 2.2.7).
        let legal = match b.causality {
            C::Parameter | C::CalculatedParameter => matches!(variability, V::Fixed | V::Tunable),
            C::Input => matches!(variability, V::Discrete | V::Continuous),
            C::Output => matches!(variability, V::Constant | V::Discrete | V::Continuous),
            C::Local => true,
            C::Independent => variability == V::Continuous,
        };
        if !legal {
            return Err(err(format!(
                "causality {} with variability {} is not allowed",
                b.causality.as_str(),
                variability.as_str()
            )));
        }
        if variability == V::Continuous && b.base != B::Real {
            return Err(err(format!(
                "a {} variable cannot be continuous (use discrete)",
                b.base
            )));
        }
        if b.causality == C::Independent && b.base != B::Real {
            return Err(err("the independent variable must be a Real".into()));
        }
        if b.causality == C::Independent {
            if let Some(v) = self
                .variables
                .iter()
                .find(|v| v.causality == C::Independent)
            {
                return Err(err(format!(
                    "at most one variable may be independent; {:?} already is",
                    v.name
                )));
            }
        }
        // Allowed `initial` for the pair.
        let allowed: &[Initial] = match (b.causality, variability) {
            (C::Input | C::Independent, _) => &[],
            (_, V::Constant) => &[Initial::Exact],
            (C::Parameter, _) => &[Initial::Exact],
            (C::CalculatedParameter, _) => &[Initial::Approx, Initial::Calculated],
            (C::Local, V::Fixed | V::Tunable) => &[Initial::Approx, Initial::Calculated],
            _ => &[Initial::Exact, Initial::Approx, Initial::Calculated],
        };
        if let Some(i) = b.initial {
            if !allowed.contains(&i) {
                return Err(err(format!(
                    "initial=\"{}\" is not allowed with causality {} and variability {}",
                    i.as_str(),
                    b.causality.as_str(),
                    variability.as_str()
                )));
            }
        }
        let initial = b
            .initial
            .or_else(|| default_initial(b.causality, variability));
        let start_required =
            b.causality == C::Input || matches!(initial, Some(Initial::Exact | Initial::Approx));
        match (&b.start, start_required) {
            (None, true) => return Err(err("a start value is required".into())),
            (Some(_), false) => {
                return Err(err(format!(
                    "a start value is not allowed (causality {}, initial {})",
                    b.causality.as_str(),
                    initial.map_or("none", |i| i.as_str())
                )))
            }
            _ => {}
        }
        if b.unit.is_some() && b.base != B::Real {
            return Err(err("only Real variables carry a unit".into()));
        }
        if let Some(u) = &b.unit {
            if units::base_unit(u).is_none() {
                return Err(err(format!(
                    "unit {u:?} is not defined (add it to units.rs)"
                )));
            }
        }
        if (b.min.is_some() || b.max.is_some()) && !matches!(b.base, B::Real | B::Integer) {
            return Err(err("min/max apply to Real and Integer variables".into()));
        }
        if let Some(v) = b.nominal {
            if b.base != B::Real {
                return Err(err("only Real variables carry a nominal value".into()));
            }
            if !(v.is_finite() && v > 0.0) {
                return Err(err(format!("nominal {v} must be finite and positive")));
            }
        }
        if let (Some(lo), Some(hi)) = (b.min, b.max) {
            if lo > hi {
                return Err(err(format!("min {lo} > max {hi}")));
            }
        }
        let kind = match (b.base, &b.start) {
            (B::Real, None) | (B::Real, Some(Start::Real(_))) => {
                let start = match b.start {
                    Some(Start::Real(v)) => Some(v),
                    _ => None,
                };
                if let Some(v) = start {
                    if !v.is_finite() {
                        return Err(err(format!("start value {v} is not finite")));
                    }
                    if b.min.is_some_and(|lo| v < lo) || b.max.is_some_and(|hi| v > hi) {
                        return Err(err(format!("start value {v} outside [min, max]")));
                    }
                }
                VariableType::Real {
                    declared_type: None,
                    unit: b.unit.clone(),
                    display_unit: None,
                    min: b.min,
                    max: b.max,
                    nominal: b.nominal,
                    derivative: None,
                    start,
                }
            }
            (B::Integer, None) | (B::Integer, Some(Start::Integer(_))) => {
                let bound = |k: &str, v: Option<f64>| -> Result<Option<i32>, VariableTableError> {
                    match v {
                        None => Ok(None),
                        Some(x)
                            if x.fract() == 0.0
                                && (i32::MIN as f64..=i32::MAX as f64).contains(&x) =>
                        {
                            Ok(Some(x as i32))
                        }
                        Some(x) => Err(err(format!("{k} {x} is not an Integer (xs:int)"))),
                    }
                };
                let (min, max) = (bound("min", b.min)?, bound("max", b.max)?);
                let start = match b.start {
                    Some(Start::Integer(v)) => Some(v),
                    _ => None,
                };
                if let Some(v) = start {
                    if min.is_some_and(|lo| v < lo) || max.is_some_and(|hi| v > hi) {
                        return Err(err(format!("start value {v} outside [min, max]")));
                    }
                }
                VariableType::Integer {
                    declared_type: None,
                    min,
                    max,
                    start,
                }
            }
            (B::Boolean, None) | (B::Boolean, Some(Start::Boolean(_))) => VariableType::Boolean {
                declared_type: None,
                start: match b.start {
                    Some(Start::Boolean(v)) => Some(v),
                    _ => None,
                },
            },
            (B::String, None) | (B::String, Some(Start::String(_))) => VariableType::String {
                declared_type: None,
                start: match &b.start {
                    Some(Start::String(v)) => Some(v.clone()),
                    _ => None,
                },
            },
            (B::Enumeration, None) | (B::Enumeration, Some(Start::Integer(_))) => {
                let dt = b.declared_type.clone().unwrap_or_default();
                let Some(items) =
                    self.types
                        .iter()
                        .find(|t| t.name == dt)
                        .and_then(|t| match &t.kind {
                            SimpleTypeKind::Enumeration { items, .. } => Some(items),
                            _ => None,
                        })
                else {
                    return Err(err(format!("enumeration type {dt:?} is not declared")));
                };
                let start = match b.start {
                    Some(Start::Integer(v)) => Some(v),
                    _ => None,
                };
                if let Some(v) = start {
                    if !items.iter().any(|i| i.value == v) {
                        return Err(err(format!("start {v} is not an item of {dt:?}")));
                    }
                }
                VariableType::Enumeration {
                    declared_type: dt,
                    min: None,
                    max: None,
                    start,
                }
            }
            (base, Some(s)) => {
                return Err(err(format!(
                    "start value {s:?} does not match the type {base}"
                )))
            }
        };
        if b.no_dependencies && b.causality != C::Output {
            return Err(err("only outputs declare dependencies".into()));
        }
        let index = self.variables.len();
        self.variables.push(ScalarVariable {
            name: b.name.clone(),
            value_reference: b.vr,
            description: b.description.clone(),
            causality: b.causality,
            variability,
            initial: b.initial,
            can_handle_multiple_set_per_time_instant: None,
            kind,
        });
        self.no_dependencies.push(b.no_dependencies);
        self.by_vr.insert(b.vr, index);
        self.by_name.insert(b.name, index);
        Ok(b.vr)
    }

    pub fn variables(&self) -> &[ScalarVariable] {
        &self.variables
    }

    pub fn types(&self) -> &[SimpleType] {
        &self.types
    }

    /// The variable with value reference `vr`.
    pub fn by_vr(&self, vr: u32) -> Option<&ScalarVariable> {
        self.by_vr.get(&vr).map(|&i| &self.variables[i])
    }

    /// The value reference of the variable `name`.
    pub fn vr_of(&self, name: &str) -> Option<u32> {
        self.by_name
            .get(name)
            .map(|&i| self.variables[i].value_reference)
    }

    /// The unit definitions for every unit used, in first-use order.
    pub fn unit_definitions(&self) -> Vec<Unit> {
        let mut seen = BTreeSet::new();
        let mut out = Vec::new();
        for v in &self.variables {
            if let Some(u) = v.kind.unit() {
                if seen.insert(u.to_string()) {
                    out.push(Unit {
                        name: u.to_string(),
                        base_unit: units::base_unit(u),
                        display_units: vec![],
                    });
                }
            }
        }
        out
    }

    /// `ModelStructure` as FMI 2.0 requires it for Co-Simulation: every output in `Outputs`;
    /// every output with initial approx/calculated and every calculatedParameter in
    /// `InitialUnknowns`; indices 1-based and ascending.
    pub fn model_structure(&self) -> ModelStructure {
        let mut s = ModelStructure::default();
        for (i, v) in self.variables.iter().enumerate() {
            let index = i + 1;
            if v.causality == Causality::Output {
                s.outputs.push(Unknown {
                    index,
                    dependencies: self.no_dependencies[i].then(Vec::new),
                    dependencies_kind: None,
                });
            }
            let unknown = match v.causality {
                Causality::Output => {
                    matches!(
                        v.effective_initial(),
                        Some(Initial::Approx | Initial::Calculated)
                    )
                }
                Causality::CalculatedParameter => true,
                _ => false,
            };
            if unknown {
                s.initial_unknowns.push(Unknown {
                    index,
                    dependencies: None,
                    dependencies_kind: None,
                });
            }
        }
        s
    }
}

/// Text the writer puts into an attribute must consist of XML 1.0 characters (tab, line feed,
/// carriage return and U+0020 on, without U+FFFE/U+FFFF): others cannot be written at all.
fn xml_text(s: &str) -> Result<(), String> {
    match s.chars().find(|&c| {
        (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{FFFE}' | '\u{FFFF}')
    }) {
        None => Ok(()),
        Some(c) => Err(format!(
            "the character U+{:04X} cannot be written to XML 1.0",
            c as u32
        )),
    }
}

/// Check `name` against the grammar of FMI 2.0, 2.2.9 (`variableNamingConvention =
/// "structured"`); `Err(byte offset)` of the first character that does not fit.
///
/// ```text
/// name         = identifier | "der(" identifier ["," unsignedInteger] ")"
/// identifier   = B-name [arrayIndices] {"." B-name [arrayIndices]}
/// B-name       = nondigit {digit | nondigit} | Q-name
/// Q-name       = "'" (Q-char | escape) {Q-char | escape} "'"
/// arrayIndices = "[" unsignedInteger {"," unsignedInteger} "]"
/// ```
pub fn structured_name(name: &str) -> Result<(), usize> {
    let s = name.as_bytes();
    let mut p = Parser { s, i: 0 };
    if s.starts_with(b"der(") {
        p.i = 4;
        p.identifier()?;
        if p.eat(b',') {
            p.unsigned()?;
        }
        p.expect(b')')?;
    } else {
        p.identifier()?;
    }
    if p.i == s.len() {
        Ok(())
    } else {
        Err(p.i)
    }
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }
    fn eat(&mut self, c: u8) -> bool {
        let hit = self.peek() == Some(c);
        self.i += hit as usize;
        hit
    }
    fn expect(&mut self, c: u8) -> Result<(), usize> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(self.i)
        }
    }
    fn identifier(&mut self) -> Result<(), usize> {
        loop {
            self.b_name()?;
            if self.peek() == Some(b'[') {
                self.i += 1;
                self.unsigned()?;
                while self.eat(b',') {
                    self.unsigned()?;
                }
                self.expect(b']')?;
            }
            if !self.eat(b'.') {
                return Ok(());
            }
        }
    }
    fn b_name(&mut self) -> Result<(), usize> {
        let nondigit = |c: u8| c == b'_' || c.is_ascii_alphabetic();
        match self.peek() {
            Some(c) if nondigit(c) => {
                while self
                    .peek()
                    .is_some_and(|c| nondigit(c) || c.is_ascii_digit())
                {
                    self.i += 1;
                }
                Ok(())
            }
            Some(b'\'') => {
                self.i += 1;
                let start = self.i;
                loop {
                    match self.peek() {
                        Some(b'\'') if self.i > start => {
                            self.i += 1;
                            return Ok(());
                        }
                        Some(b'\\') => {
                            self.i += 1;
                            match self.peek() {
                                Some(
                                    b'\'' | b'"' | b'?' | b'\\' | b'a' | b'b' | b'f' | b'n' | b'r'
                                    | b't' | b'v',
                                ) => self.i += 1,
                                _ => return Err(self.i),
                            }
                        }
                        Some(c)
                            if c.is_ascii_alphanumeric()
                                || b"_!#$%&()*+,-./:;<>=?@[]^{}|~ ".contains(&c) =>
                        {
                            self.i += 1
                        }
                        _ => return Err(self.i),
                    }
                }
            }
            _ => Err(self.i),
        }
    }
    fn unsigned(&mut self) -> Result<(), usize> {
        let start = self.i;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.i += 1;
        }
        if self.i > start {
            Ok(())
        } else {
            Err(self.i)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> VariableTable {
        let mut t = VariableTable::new();
        t.enumeration("Mode", &[("a", 1, "first"), ("b", 2, "")])
            .unwrap();
        t
    }

    #[test]
    fn legal_declarations_pass() {
        let mut t = table();
        t.add(Var::real(1, "x").input().start(0.0).unit("m"))
            .unwrap();
        t.add(Var::real(2, "y").output().no_dependencies()).unwrap();
        t.add(Var::integer(3, "n").calculated_parameter()).unwrap();
        t.add(Var::enumeration(4, "mode", "Mode").parameter().start(2))
            .unwrap();
        t.add(Var::string(5, "file").parameter().start("")).unwrap();
        t.add(Var::boolean(6, "on").parameter().start(false))
            .unwrap();
        let s = t.model_structure();
        assert_eq!(s.outputs.len(), 1);
        assert_eq!(s.outputs[0].index, 2);
        assert_eq!(s.outputs[0].dependencies, Some(vec![]));
        let iu: Vec<usize> = s.initial_unknowns.iter().map(|u| u.index).collect();
        assert_eq!(iu, vec![2, 3]);
        assert_eq!(t.vr_of("mode"), Some(4));
        assert_eq!(t.unit_definitions().len(), 1);
    }

    fn rejects(b: VarBuilder, needle: &str) {
        let mut t = table();
        t.add(Var::real(100, "taken").output()).unwrap();
        let e = t.add(b).expect_err("must be refused");
        assert!(e.message.contains(needle), "{e}");
    }

    #[test]
    fn illegal_declarations_are_refused() {
        rejects(Var::real(1, "x").input(), "start value is required");
        rejects(Var::real(1, "x").output().start(1.0), "not allowed");
        rejects(
            Var::real(1, "x").parameter().continuous().start(1.0),
            "variability",
        );
        rejects(Var::real(1, "x").input().fixed().start(1.0), "variability");
        rejects(
            Var::integer(1, "n").output().continuous(),
            "cannot be continuous",
        );
        rejects(
            Var::real(1, "x")
                .parameter()
                .initial(Initial::Calculated)
                .start(1.0),
            "initial",
        );
        rejects(
            Var::real(1, "x").input().initial(Initial::Exact).start(1.0),
            "initial",
        );
        rejects(Var::real(1, "x").output().unit("furlong"), "not defined");
        rejects(Var::real(100, "x").output(), "already used");
        rejects(Var::real(1, "taken").output(), "declared twice");
        rejects(
            Var::enumeration(1, "m", "Nope").parameter().start(1),
            "not declared",
        );
        rejects(
            Var::enumeration(1, "m", "Mode").parameter().start(7),
            "not an item",
        );
        rejects(Var::real(1, "x").parameter().start(1i32), "does not match");
        rejects(Var::real(1, "x").parameter().start(f64::NAN), "not finite");
        rejects(
            Var::real(1, "x").input().start(0.0).no_dependencies(),
            "only outputs",
        );
        rejects(
            Var::real(1, "x").calculated_parameter().start(1.0),
            "not allowed",
        );
        rejects(Var::string(1, "s").independent(), "not allowed");
    }
}
