//! `modelDescription.xml` (FMI 2.0 §2.2) and the GUID, both derived from the variable table.
//!
//! The XML is rendered with serde + quick-xml from a private rendering model. It has no
//! generation date, so the same sources give the same bytes (it is committed as a golden file).
//! Start values are read from a freshly instantiated model, so `Default`/`instantiate` is the
//! one place a nominal value is written.

use serde::Serialize;

use crate::Slave;
use crate::logger::{CATEGORIES, Logger};
use crate::units::{base_unit, display_unit};
use crate::variables::{Causality, Kind, Var, check_table};

/// A float as an `xs:double` literal that round-trips exactly.
pub fn fmt_f64(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e15).contains(&a) { format!("{x}") } else { format!("{x:e}") }
}

fn fnv1a(seed: u64, data: &[u8]) -> u64 {
    let mut h = seed;
    for b in data {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn canonical_table<T: Slave>() -> String {
    let mut s = format!("{}|{}|", T::INFO.model_identifier, T::INFO.version);
    for v in T::variables() {
        let kind = match &v.kind {
            Kind::Real { unit, min, max, .. } => format!("Real:{unit:?}:{min:?}:{max:?}"),
            Kind::Integer { min, max, .. } => format!("Integer:{min:?}:{max:?}"),
            Kind::Boolean { .. } => "Boolean".to_string(),
            Kind::Enumeration { type_name, items, .. } => format!("Enum:{type_name}:{items:?}"),
        };
        s.push_str(&format!(
            "{}|{}|{}|{}|{}|{}|{:?}\n",
            v.vr,
            v.name,
            v.causality.as_str(),
            v.variability.as_str(),
            kind,
            v.description,
            v.depends_on
        ));
    }
    s
}

/// The GUID: a fingerprint of the model identifier, version and the canonical variable table,
/// so it changes exactly when the interface does.
pub fn guid<T: Slave>() -> String {
    let t = canonical_table::<T>();
    let a = fnv1a(0xcbf2_9ce4_8422_2325, t.as_bytes());
    let b = fnv1a(0x8422_2325_cbf2_9ce4 ^ a, t.as_bytes());
    let h = (u128::from(a) << 64) | u128::from(b);
    let x = format!("{h:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &x[0..8], &x[8..12], &x[12..16], &x[16..20], &x[20..32])
}

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct Md {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@author")]
    author: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@license")]
    license: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: String,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    event_indicators: u32,
    #[serde(rename = "CoSimulation")]
    co_simulation: Cs,
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "Option::is_none")]
    units: Option<Units>,
    #[serde(rename = "TypeDefinitions", skip_serializing_if = "Option::is_none")]
    types: Option<Types>,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    structure: ModelStructure,
}

#[derive(Serialize)]
struct Cs {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
    #[serde(rename = "@canInterpolateInputs")]
    interpolate: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    asynchronous: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_management: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: bool,
}

#[derive(Serialize)]
struct Units {
    #[serde(rename = "Unit")]
    units: Vec<Unit>,
}

#[derive(Serialize)]
struct Unit {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "BaseUnit", skip_serializing_if = "Option::is_none")]
    base: Option<BaseUnitXml>,
    #[serde(rename = "DisplayUnit", skip_serializing_if = "Option::is_none")]
    display: Option<DisplayUnitXml>,
}

#[derive(Serialize)]
struct DisplayUnitXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@factor")]
    factor: String,
    #[serde(rename = "@offset")]
    offset: String,
}

#[derive(Serialize)]
struct BaseUnitXml {
    #[serde(rename = "@kg", skip_serializing_if = "is_zero")]
    kg: i32,
    #[serde(rename = "@m", skip_serializing_if = "is_zero")]
    m: i32,
    #[serde(rename = "@s", skip_serializing_if = "is_zero")]
    s: i32,
    #[serde(rename = "@K", skip_serializing_if = "is_zero")]
    k: i32,
    #[serde(rename = "@rad", skip_serializing_if = "is_zero")]
    rad: i32,
    #[serde(rename = "@factor", skip_serializing_if = "Option::is_none")]
    factor: Option<String>,
}

fn is_zero(x: &i32) -> bool {
    *x == 0
}

#[derive(Serialize)]
struct Types {
    #[serde(rename = "SimpleType")]
    types: Vec<SimpleType>,
}

#[derive(Serialize)]
struct SimpleType {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "Enumeration")]
    enumeration: EnumItems,
}

#[derive(Serialize)]
struct EnumItems {
    #[serde(rename = "Item")]
    items: Vec<Item>,
}

#[derive(Serialize)]
struct Item {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@value")]
    value: i32,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<CategoryXml>,
}

#[derive(Serialize)]
struct CategoryXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start: String,
    #[serde(rename = "@stopTime")]
    stop: String,
    #[serde(rename = "@tolerance", skip_serializing_if = "Option::is_none")]
    tolerance: Option<String>,
    #[serde(rename = "@stepSize")]
    step: String,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    vars: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@valueReference")]
    vr: u32,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "Real", skip_serializing_if = "Option::is_none")]
    real: Option<RealXml>,
    #[serde(rename = "Integer", skip_serializing_if = "Option::is_none")]
    integer: Option<IntXml>,
    #[serde(rename = "Boolean", skip_serializing_if = "Option::is_none")]
    boolean: Option<BoolXml>,
    #[serde(rename = "Enumeration", skip_serializing_if = "Option::is_none")]
    enumeration: Option<EnumXml>,
}

#[derive(Serialize)]
struct RealXml {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<&'static str>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct IntXml {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<i32>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<i32>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<i32>,
}

#[derive(Serialize)]
struct BoolXml {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<bool>,
}

#[derive(Serialize)]
struct EnumXml {
    #[serde(rename = "@declaredType")]
    declared_type: &'static str,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<i32>,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs")]
    outputs: Unknowns,
    #[serde(rename = "InitialUnknowns")]
    initial_unknowns: Unknowns,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<UnknownXml>,
}

#[derive(Serialize)]
struct UnknownXml {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
    #[serde(rename = "@dependenciesKind", skip_serializing_if = "Option::is_none")]
    dependencies_kind: Option<String>,
}

fn scalar<T>(v: &Var<T>, model: &T) -> ScalarVariable {
    let with_start = v.has_start();
    let mut sv = ScalarVariable {
        name: v.name,
        vr: v.vr,
        description: v.description,
        causality: v.causality.as_str(),
        variability: v.variability.as_str(),
        real: None,
        integer: None,
        boolean: None,
        enumeration: None,
    };
    match &v.kind {
        Kind::Real { unit, min, max, get, .. } => {
            sv.real = Some(RealXml {
                unit: *unit,
                display_unit: unit.and_then(display_unit).map(|d| d.0),
                min: min.map(fmt_f64),
                max: max.map(fmt_f64),
                start: with_start.then(|| fmt_f64(get(model))),
            })
        }
        Kind::Integer { min, max, get, .. } => {
            sv.integer = Some(IntXml { min: *min, max: *max, start: with_start.then(|| get(model)) })
        }
        Kind::Boolean { get, .. } => sv.boolean = Some(BoolXml { start: with_start.then(|| get(model)) }),
        Kind::Enumeration { type_name, get, .. } => {
            sv.enumeration = Some(EnumXml { declared_type: type_name, start: with_start.then(|| get(model)) })
        }
    }
    sv
}

/// Renders `modelDescription.xml` for `T`.
pub fn model_description<T: Slave>() -> Result<String, String> {
    let vars = T::variables();
    check_table(vars)?;
    let model = T::instantiate(None, &Logger::silent())?;
    let info = T::INFO;
    if let Some(t) = T::DEFAULT_TOLERANCE
        && !(t.is_finite() && t > 0.0)
    {
        return Err(format!("DefaultExperiment tolerance {t} must be finite and > 0"));
    }

    let mut unit_names: Vec<&'static str> = vars
        .iter()
        .filter_map(|v| match v.kind {
            Kind::Real { unit: Some(u), .. } => Some(u),
            _ => None,
        })
        .collect();
    unit_names.sort_unstable();
    unit_names.dedup();
    let units = (!unit_names.is_empty()).then(|| Units {
        units: unit_names
            .iter()
            .map(|n| Unit {
                name: n.to_string(),
                base: base_unit(n).map(|(e, factor, _)| BaseUnitXml {
                    kg: e[0],
                    m: e[1],
                    s: e[2],
                    k: e[4],
                    rad: e[7],
                    factor: (factor != 1.0).then(|| fmt_f64(factor)),
                }),
                display: display_unit(n).map(|(name, factor, offset)| DisplayUnitXml {
                    name,
                    factor: fmt_f64(factor),
                    offset: fmt_f64(offset),
                }),
            })
            .collect(),
    });

    let mut types: Vec<SimpleType> = Vec::new();
    for v in vars {
        if let Kind::Enumeration { type_name, items, .. } = &v.kind
            && !types.iter().any(|t| t.name == *type_name)
        {
            {
                types.push(SimpleType {
                    name: type_name,
                    enumeration: EnumItems {
                        items: items
                            .iter()
                            .enumerate()
                            .map(|(i, (name, description))| Item { name, value: i as i32 + 1, description })
                            .collect(),
                    },
                });
            }
        }
    }

    // Outputs with their direct dependencies on inputs (FMI 2.0 §2.2.8): the indices of the
    // inputs an output depends on within a communication point, each of kind "dependent".
    let index_of = |name: &str| vars.iter().position(|v| v.name == name).map(|i| i + 1);
    let outputs: Vec<UnknownXml> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| {
            let deps: Option<Vec<usize>> = v.depends_on.map(|d| {
                let mut d: Vec<usize> = d.iter().filter_map(|n| index_of(n)).collect();
                d.sort_unstable();
                d
            });
            UnknownXml {
                index: i + 1,
                dependencies: deps.as_ref().map(|d| d.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" ")),
                dependencies_kind: deps.as_ref().map(|d| vec!["dependent"; d.len()].join(" ")),
            }
        })
        .collect();
    // InitialUnknowns: every output (initial "calculated") and calculated parameter, without a
    // dependencies attribute (in initialization mode they may depend on every input and
    // parameter: the plant starts at the steady state of its inputs).
    let initial_unknowns: Vec<UnknownXml> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| matches!(v.causality, Causality::Output | Causality::CalculatedParameter))
        .map(|(i, _)| UnknownXml { index: i + 1, dependencies: None, dependencies_kind: None })
        .collect();

    let md = Md {
        fmi_version: "2.0",
        model_name: info.model_name,
        guid: guid::<T>(),
        description: info.description,
        author: info.author,
        version: info.version,
        license: info.license,
        generation_tool: format!("fmi2-rs {}", env!("CARGO_PKG_VERSION")),
        naming: "structured",
        event_indicators: 0,
        co_simulation: Cs {
            model_identifier: info.model_identifier,
            needs_execution_tool: false,
            variable_step: true,
            interpolate: false,
            max_derivative_order: 0,
            asynchronous: false,
            once_per_process: false,
            no_memory_management: true,
            get_set_state: true,
            serialize_state: true,
            directional_derivative: false,
        },
        units,
        types: (!types.is_empty()).then_some(Types { types }),
        log_categories: LogCategories {
            categories: CATEGORIES.iter().map(|c| CategoryXml { name: c.name, description: c.description }).collect(),
        },
        default_experiment: DefaultExperiment {
            start: fmt_f64(info.default_experiment.0),
            stop: fmt_f64(info.default_experiment.1),
            tolerance: T::DEFAULT_TOLERANCE.map(fmt_f64),
            step: fmt_f64(info.default_experiment.2),
        },
        variables: ModelVariables { vars: vars.iter().map(|v| scalar(v, &model)).collect() },
        structure: ModelStructure {
            outputs: Unknowns { unknowns: outputs },
            initial_unknowns: Unknowns { unknowns: initial_unknowns },
        },
    };
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::new(&mut body);
    ser.indent(' ', 2);
    md.serialize(ser).map_err(|e| format!("cannot render modelDescription.xml: {e}"))?;
    Ok(format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"))
}

/// The golden-file check of a model's `modelDescription.xml`: compares the XML generated for `T`
/// with the committed file `<modelDescription dir>/<modelIdentifier>.xml`; with the environment
/// variable `UPDATE_GOLDEN` set, writes the file first. Used by each model's unit tests.
pub fn check_golden<T: Slave>(dir: &std::path::Path) -> Result<(), String> {
    let xml = model_description::<T>()?;
    let path = dir.join(format!("{}.xml", T::INFO.model_identifier));
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, &xml).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let golden = std::fs::read_to_string(&path).unwrap_or_default();
    if golden != xml {
        return Err(format!(
            "{} is stale: run `UPDATE_GOLDEN=1 cargo test` or `cargo xtask fmu`, and commit it",
            path.display()
        ));
    }
    Ok(())
}
