//! modelDescription.xml (FMI 2.0 Co-Simulation), generated from the variable table with serde
//! and quick-xml. fmu/modelDescription.xml is this output, checked in; a test fails when the two
//! differ (regenerate with `cargo xtask fmu`).

use super::guid::GUID;
use super::variables::{self as vars, Causality, Type, Variability, Variable};
use serde::Serialize;

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@guid")]
    guid: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'static str,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    event_indicators: u32,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions")]
    units: UnitDefinitions,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    variable_step: bool,
    #[serde(rename = "@canInterpolateInputs")]
    interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    asynchronous: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    get_set_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    serialize_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: bool,
}

#[derive(Serialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<UnitXml>,
}

#[derive(Serialize)]
struct UnitXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base: BaseUnit,
}

#[derive(Serialize)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i32>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i32>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i32>,
    #[serde(rename = "@rad", skip_serializing_if = "Option::is_none")]
    rad: Option<i32>,
    #[serde(rename = "@factor", skip_serializing_if = "Option::is_none")]
    factor: Option<String>,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<Category>,
}

#[derive(Serialize)]
struct Category {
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
    #[serde(rename = "@stepSize")]
    step: String,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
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
    #[serde(rename = "$value")]
    ty: TypeXml,
}

#[derive(Serialize)]
enum TypeXml {
    Real(RealXml),
    Integer(IntegerXml),
    Boolean(BooleanXml),
}

#[derive(Serialize)]
struct RealXml {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
}

#[derive(Serialize)]
struct IntegerXml {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<i64>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<i64>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<i64>,
}

#[derive(Serialize)]
struct BooleanXml {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<bool>,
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
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
}

/// A real number as XML prints it: shortest round-trip form.
fn real(v: f64) -> String {
    format!("{v:?}")
}

fn scalar(v: &Variable) -> ScalarVariable {
    let ty = match v.ty {
        Type::Real => TypeXml::Real(RealXml { unit: v.unit, start: v.start.map(real), min: v.min.map(real), max: v.max.map(real) }),
        Type::Integer => {
            TypeXml::Integer(IntegerXml { start: v.start.map(|s| s as i64), min: v.min.map(|s| s as i64), max: v.max.map(|s| s as i64) })
        }
        Type::Boolean => TypeXml::Boolean(BooleanXml { start: v.start.map(|s| s != 0.0) }),
    };
    ScalarVariable {
        name: v.name,
        vr: v.vr,
        description: v.description,
        causality: match v.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        },
        variability: match v.variability {
            Variability::Fixed => "fixed",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        },
        ty,
    }
}

fn model_description() -> ModelDescription {
    let outputs: Vec<Unknown> = vars::VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| Unknown { index: i + 1 })
        .collect();
    // FMI 2.0, 2.2.8: InitialUnknowns lists the outputs with initial = "approx" or
    // "calculated" (every output here: the default for outputs), calculated parameters (none)
    // and state derivatives (none in Co-Simulation without states exposed), ordered by index.
    let initial_unknowns: Vec<Unknown> = outputs.iter().map(|u| Unknown { index: u.index }).collect();
    ModelDescription {
        fmi_version: "2.0",
        model_name: vars::MODEL_NAME,
        guid: GUID,
        description: vars::MODEL_DESCRIPTION,
        version: env!("CARGO_PKG_VERSION"),
        generation_tool: "pipe_isph (src/ffi/fmi2/description.rs)",
        naming: "flat",
        event_indicators: 0,
        co_simulation: CoSimulation {
            model_identifier: vars::MODEL_IDENTIFIER,
            needs_execution_tool: false,
            variable_step: true,
            interpolate_inputs: false,
            max_output_derivative_order: 0,
            asynchronous: false,
            once_per_process: false,
            no_memory_functions: true,
            get_set_state: true,
            serialize_state: true,
            directional_derivative: false,
        },
        units: UnitDefinitions {
            units: vars::UNITS
                .iter()
                .map(|u| UnitXml {
                    name: u.name,
                    base: BaseUnit {
                        kg: (u.kg != 0).then_some(u.kg),
                        m: (u.m != 0).then_some(u.m),
                        s: (u.s != 0).then_some(u.s),
                        rad: (u.rad != 0).then_some(u.rad),
                        factor: u.factor.map(real),
                    },
                })
                .collect(),
        },
        log_categories: LogCategories {
            categories: vars::LOG_CATEGORIES.iter().map(|(name, description)| Category { name, description }).collect(),
        },
        default_experiment: DefaultExperiment {
            start: real(vars::DEFAULT_START_TIME),
            stop: real(vars::DEFAULT_STOP_TIME),
            step: real(vars::DEFAULT_STEP_SIZE),
        },
        model_variables: ModelVariables { variables: vars::VARIABLES.iter().map(scalar).collect() },
        model_structure: ModelStructure {
            outputs: Unknowns { unknowns: outputs },
            initial_unknowns: Unknowns { unknowns: initial_unknowns },
        },
    }
}

/// The complete modelDescription.xml text.
pub fn model_description_xml() -> String {
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::new(&mut body);
    ser.indent(' ', 2);
    model_description().serialize(ser).expect("the model description serialises");
    format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n")
}
