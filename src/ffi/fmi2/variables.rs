//! THE variable table of the FMU: every scalar variable once, with its value reference,
//! causality, unit, start and range. modelDescription.xml is generated from it
//! (description.rs), the instance's start values are read from it (instance.rs), and the GUID
//! is a hash of this file and of the generator (guid.rs), so none of them can drift apart.
//!
//! Flow quantities of the 2D core are per unit width; the FMU multiplies them by
//! `tube_width` so that a 1D network model gets m³/s and m³.

/// Base type of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
    Boolean,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Structural: set before initialisation, never after.
    Fixed,
    /// Integer outputs that change only at communication points.
    Discrete,
    Continuous,
}

/// One scalar variable.
#[derive(Clone, Copy, Debug)]
pub struct Variable {
    pub name: &'static str,
    pub vr: u32,
    pub ty: Type,
    pub causality: Causality,
    pub variability: Variability,
    pub unit: Option<&'static str>,
    /// Start value (parameters and inputs); booleans as 0 or 1.
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The value must be strictly positive (FMI's min is inclusive, so this is checked apart).
    pub positive: bool,
    pub description: &'static str,
}

/// Value references, one constant each, used by the table and by the get/set dispatch.
pub mod vr {
    pub const TUBE_LENGTH: u32 = 0;
    pub const TUBE_HEIGHT: u32 = 1;
    pub const TUBE_WIDTH: u32 = 2;
    pub const INCLINATION: u32 = 3;
    pub const PARTICLES_PER_HEIGHT: u32 = 4;
    pub const DENSITY: u32 = 5;
    pub const GRAVITY: u32 = 6;
    pub const SCHEME: u32 = 7;
    pub const SHIFTING: u32 = 8;
    pub const CFL: u32 = 9;
    pub const SOLVER_TOLERANCE: u32 = 10;
    pub const THREADS: u32 = 11;
    pub const CONTACT_CONE: u32 = 12;
    pub const VALVE_OPENING: u32 = 20;
    pub const OUTFLOW_RATE: u32 = 30;
    pub const FRONT_POSITION: u32 = 31;
    pub const FRONT_SPEED: u32 = 32;
    pub const FROUDE_NUMBER: u32 = 33;
    pub const FROUDE_NUMBER_DEPTH: u32 = 34;
    pub const CAVITY_DEPTH: u32 = 35;
    pub const LIQUID_VOLUME: u32 = 36;
    pub const CLOSED_END_PRESSURE: u32 = 37;
    pub const PARTICLE_COUNT: u32 = 38;
}

/// `scheme` values.
pub const SCHEME_PAPER: i32 = 0;
pub const SCHEME_CORRECTED: i32 = 1;

/// A structural parameter: no range and any sign until `range`, `at_least` or `positive` say so.
const fn param(name: &'static str, vr: u32, ty: Type, unit: Option<&'static str>, start: f64, description: &'static str) -> Variable {
    Variable {
        name,
        vr,
        ty,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        unit,
        start: Some(start),
        min: None,
        max: None,
        positive: false,
        description,
    }
}

impl Variable {
    /// FMI's (inclusive) min and max.
    const fn range(self, min: f64, max: f64) -> Variable {
        Variable { min: Some(min), max: Some(max), ..self }
    }

    const fn at_least(self, min: f64) -> Variable {
        Variable { min: Some(min), ..self }
    }

    /// Strictly positive, checked apart from FMI's inclusive min.
    const fn positive(self) -> Variable {
        Variable { positive: true, ..self }
    }
}

const fn output(name: &'static str, vr: u32, unit: Option<&'static str>, description: &'static str) -> Variable {
    Variable {
        name,
        vr,
        ty: Type::Real,
        causality: Causality::Output,
        variability: Variability::Continuous,
        unit,
        start: None,
        min: None,
        max: None,
        positive: false,
        description,
    }
}

/// The table, in the order of ModelVariables (index = position + 1).
pub const VARIABLES: &[Variable] = &[
    param("tube_length", vr::TUBE_LENGTH, Type::Real, Some("m"), 1.0,
        "Tube length L from the closed end (x = 0) to the outlet plane (x = L); at least 2 tube_height").positive(),
    param("tube_height", vr::TUBE_HEIGHT, Type::Real, Some("m"), 0.05,
        "Tube height d (the paper's d), bottom wall to top wall").positive(),
    param("tube_width", vr::TUBE_WIDTH, Type::Real, Some("m"), 1.0,
        "Width across the 2D plane: turns the flow per unit width into m3/s and m3").positive(),
    param("inclination", vr::INCLINATION, Type::Real, Some("deg"), 0.0,
        "Inclination from horizontal, open end lower (0 horizontal, 90 vertical)").range(0.0, 90.0),
    param("particles_per_height", vr::PARTICLES_PER_HEIGHT, Type::Integer, None, 20.0,
        "Resolution: particles across tube_height").at_least(4.0),
    param("density", vr::DENSITY, Type::Real, Some("kg/m3"), 1000.0,
        "Liquid density").positive(),
    param("gravity", vr::GRAVITY, Type::Real, Some("m/s2"), 9.81,
        "Gravitational acceleration").positive(),
    param("scheme", vr::SCHEME, Type::Integer, None, SCHEME_CORRECTED as f64,
        "ISPH scheme: 0 = the paper as published, 1 = corrected (default)").range(0.0, 1.0),
    param("shifting", vr::SHIFTING, Type::Boolean, None, 1.0,
        "Particle shifting stabiliser (Lind et al. 2012) on"),
    param("cfl", vr::CFL, Type::Real, None, 0.2,
        "Courant number of the time step, dt = cfl dx / max|u| (plus a gravity limit)").range(1e-4, 1.0),
    param("solver_tolerance", vr::SOLVER_TOLERANCE, Type::Real, None, 1e-6,
        "Relative residual the pressure Poisson solve must reach").range(1e-12, 1e-2),
    param("contact_cone", vr::CONTACT_CONE, Type::Boolean, None, 1.0,
        "Corrected scheme: the pressure cone of the corner where the cavity meets the top wall handled exactly (on: the nose within 2% of Benjamin at the default resolution)"),
    param("threads", vr::THREADS, Type::Integer, None, 0.0,
        "Worker threads (0 = all cores); results do not depend on it").range(0.0, 1024.0),
    Variable {
        name: "valve_opening",
        vr: vr::VALVE_OPENING,
        ty: Type::Real,
        causality: Causality::Input,
        variability: Variability::Continuous,
        unit: None,
        start: Some(1.0),
        min: Some(0.0),
        max: Some(1.0),
        positive: false,
        description: "Gate in the outlet plane, open from the bottom wall up to valve_opening * tube_height (0 closed, 1 fully open); an opening of about one particle row (tube_height / particles_per_height) may pass no liquid",
    },
    output("outflow_rate", vr::OUTFLOW_RATE, Some("m3/s"),
        "Volume flow rate through the outlet plane (core rate per unit width times tube_width)"),
    output("front_position", vr::FRONT_POSITION, Some("m"),
        "Cavity nose position, distance from the closed end (runs from tube_length toward 0)"),
    output("front_speed", vr::FRONT_SPEED, Some("m/s"),
        "Nose speed c = -d(front_position)/dt"),
    output("froude_number", vr::FROUDE_NUMBER, None,
        "Drift Froude number c / sqrt(gravity tube_height)"),
    output("froude_number_depth", vr::FROUDE_NUMBER_DEPTH, None,
        "The paper's depth-based Froude number, eq. (36) (eq. (40) re-derived when inclined)"),
    output("cavity_depth", vr::CAVITY_DEPTH, Some("m"),
        "Liquid depth under the cavity at a station behind the nose (0 before a cavity forms)"),
    output("liquid_volume", vr::LIQUID_VOLUME, Some("m3"),
        "Liquid volume inside the tube (core area times tube_width)"),
    output("closed_end_pressure", vr::CLOSED_END_PRESSURE, Some("Pa"),
        "Mean pressure on the closed end wall"),
    Variable {
        name: "particle_count",
        vr: vr::PARTICLE_COUNT,
        ty: Type::Integer,
        causality: Causality::Output,
        variability: Variability::Discrete,
        unit: None,
        start: None,
        min: None,
        max: None,
        positive: false,
        description: "Fluid particles currently simulated (falls as the tube drains)",
    },
];

/// A unit and its SI base-unit exponents (kg, m, s) and factor (for deg).
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    pub factor: Option<f64>,
}

pub const UNITS: &[Unit] = &[
    Unit { name: "m", kg: 0, m: 1, s: 0, rad: 0, factor: None },
    Unit { name: "m/s", kg: 0, m: 1, s: -1, rad: 0, factor: None },
    Unit { name: "m/s2", kg: 0, m: 1, s: -2, rad: 0, factor: None },
    Unit { name: "m3", kg: 0, m: 3, s: 0, rad: 0, factor: None },
    Unit { name: "m3/s", kg: 0, m: 3, s: -1, rad: 0, factor: None },
    Unit { name: "kg/m3", kg: 1, m: -3, s: 0, rad: 0, factor: None },
    Unit { name: "Pa", kg: 1, m: -1, s: -2, rad: 0, factor: None },
    Unit { name: "deg", kg: 0, m: 0, s: 0, rad: 1, factor: Some(0.017453292519943295) },
];

/// Log categories declared in the description, in this order (index = category bit).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusError", "Errors: invalid arguments, illegal call sequences, failed steps"),
    ("logStatusWarning", "Warnings"),
    ("logStatusDiscard", "Discarded steps (a diverging run) with the reason"),
    ("logProgress", "Progress: initialisation, each communication step, state save and restore"),
    ("logAll", "Everything"),
];

pub const MODEL_IDENTIFIER: &str = "pipe_isph";
pub const MODEL_NAME: &str = "pipe_isph";
pub const MODEL_DESCRIPTION: &str =
    "ISPH simulation of the emptying of a closed 2D tube after its end is opened (Benjamin's cavity, Fr = 1/2)";

/// DefaultExperiment: the nose reaches the closed end at about 2 (L/d) sqrt(d/g) = 2.9 s at
/// the defaults.
pub const DEFAULT_START_TIME: f64 = 0.0;
pub const DEFAULT_STOP_TIME: f64 = 3.0;
pub const DEFAULT_STEP_SIZE: f64 = 0.01;

/// The variable with this value reference.
pub fn by_vr(vr: u32) -> Option<&'static Variable> {
    VARIABLES.iter().find(|v| v.vr == vr)
}

/// The variable with this name.
pub fn by_name(name: &str) -> Option<&'static Variable> {
    VARIABLES.iter().find(|v| v.name == name)
}

/// 1-based index in ModelVariables.
pub fn index_of(vr: u32) -> Option<usize> {
    VARIABLES.iter().position(|v| v.vr == vr).map(|i| i + 1)
}
