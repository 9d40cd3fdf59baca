//! `modelDescription.xml` of a unit, from its variable table.

use std::fmt::Write;

use flexlink::scenario::Scenario;

use crate::variables::{Causality, Unit, Variable, variables};

/// Units used by the variables, as SI base-unit exponents (kg, m, s, rad, A).
const UNITS: [(&str, [i32; 5]); 14] = [
    ("rad", [0, 0, 0, 1, 0]),
    ("rad/s", [0, 0, -1, 1, 0]),
    ("1/s", [0, 0, -1, 0, 0]),
    ("m", [0, 1, 0, 0, 0]),
    ("s", [0, 0, 1, 0, 0]),
    ("kg", [1, 0, 0, 0, 0]),
    ("kg.m", [1, 1, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0, 0]),
    ("N.m", [1, 2, -2, 0, 0]),
    ("N/m", [1, 0, -2, 0, 0]),
    ("N.m2", [1, 3, -2, 0, 0]),
    ("N.m.s/rad", [1, 2, -1, -1, 0]),
    ("J", [1, 2, -2, 0, 0]),
    ("V", [1, 2, -3, 0, -1]),
];

/// Text for an XML attribute.
fn escape(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '&' => "&amp;".to_string(),
            '<' => "&lt;".to_string(),
            '>' => "&gt;".to_string(),
            '"' => "&quot;".to_string(),
            c if c.is_control() => " ".to_string(),
            c => c.to_string(),
        })
        .collect()
}

/// A GUID from the description's text (FNV-1a, two seeds): the same build and scenario
/// give the same GUID (reproducible files), any change gives another.
fn guid(text: &str) -> String {
    let fnv = |seed: u64| {
        text.bytes()
            .fold(seed, |h, b| (h ^ u64::from(b)).wrapping_mul(0x100000001b3))
    };
    let (a, b) = (fnv(0xcbf29ce484222325), fnv(0x84222325cbf29ce4));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

fn scalar(out: &mut String, v: &Variable, vr: usize) {
    let (causality, variability, initial) = match v.causality {
        Causality::Parameter => ("parameter", "fixed", Some("exact")),
        Causality::Input => ("input", "continuous", None),
        Causality::Output => ("output", "continuous", Some("calculated")),
    };
    let _ = write!(
        out,
        "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"",
        escape(&v.name),
        escape(&v.description)
    );
    if let Some(initial) = initial {
        let _ = write!(out, " initial=\"{initial}\"");
    }
    out.push_str(">\n      ");
    let start = match v.causality {
        Causality::Output => String::new(),
        _ if v.integer => format!(" start=\"{}\"", v.start as i64),
        _ => format!(" start=\"{:?}\"", v.start),
    };
    if v.integer {
        let _ = write!(out, "<Integer{start}/>");
    } else {
        let unit = v.unit.map(|u| format!(" unit=\"{u}\"")).unwrap_or_default();
        let _ = write!(out, "<Real{unit}{start}/>");
    }
    out.push_str("\n    </ScalarVariable>\n");
}

/// The model description of `unit` for `scenario` (whose TOML goes into the resources).
pub fn model_description(unit: Unit, scenario: &Scenario) -> String {
    let vars = variables(unit, scenario);
    let id = unit.model_identifier();
    let variable_step = match unit {
        Unit::Plant => "true",
        Unit::Controller => "false",
    };
    let what = match unit {
        Unit::Plant => {
            "the nonlinear flexible link (assumed modes, RK4): hub torque tau in, state out"
        }
        Unit::Controller => {
            "[estimator +] adaptive MPC [+ sliding mode], sampled every step_s: the rig's measurement in, the plant's input u out (depends directly on the inputs at the same communication point)"
        }
    };
    let mut body = String::new();
    body.push_str("  <UnitDefinitions>\n");
    for (name, [kg, m, s, rad, a]) in UNITS {
        let mut base = String::new();
        for (k, e) in [("kg", kg), ("m", m), ("s", s), ("A", a), ("rad", rad)] {
            if e != 0 {
                let _ = write!(base, " {k}=\"{e}\"");
            }
        }
        let _ = writeln!(body, "    <Unit name=\"{name}\"><BaseUnit{base}/></Unit>");
    }
    body.push_str("  </UnitDefinitions>\n");
    body.push_str("  <LogCategories>\n    <Category name=\"logStatusError\"/>\n    <Category name=\"logStatusWarning\"/>\n    <Category name=\"logAll\"/>\n  </LogCategories>\n");
    let _ = writeln!(
        body,
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"{:?}\" stepSize=\"{:?}\"/>",
        scenario.settings.duration_s, scenario.settings.step_s
    );
    body.push_str("  <ModelVariables>\n");
    for (vr, v) in vars.iter().enumerate() {
        scalar(&mut body, v, vr);
    }
    body.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let outputs: Vec<usize> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Output)
        .collect();
    // The controller's outputs depend directly on its inputs at the same instant (the
    // command for the measurement just set); the plant's only through its state.
    let inputs: Vec<String> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Input)
        .map(|i| (i + 1).to_string())
        .collect();
    let unknown = |i: usize| match unit {
        Unit::Controller => format!(
            "      <Unknown index=\"{}\" dependencies=\"{}\" dependenciesKind=\"{}\"/>",
            i + 1,
            inputs.join(" "),
            vec!["dependent"; inputs.len()].join(" ")
        ),
        Unit::Plant => format!("      <Unknown index=\"{}\"/>", i + 1),
    };
    for i in &outputs {
        let _ = writeln!(body, "{}", unknown(*i));
    }
    body.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in &outputs {
        let _ = writeln!(body, "{}", unknown(*i));
    }
    body.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    let head = |guid: &str| {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{id}\" guid=\"{guid}\" description=\"flexlink {}: {what}; scenario {}\" generationTool=\"flexlink {}\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n  <CoSimulation modelIdentifier=\"{id}\" canHandleVariableCommunicationStepSize=\"{variable_step}\" canInterpolateInputs=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\"/>\n",
            unit.name(),
            escape(&scenario.name),
            env!("CARGO_PKG_VERSION"),
        )
    };
    let unsigned = format!("{}{body}", head(""));
    format!("{}{body}", head(&guid(&unsigned)))
}

/// The GUID of `unit`'s model description for `scenario`: what `fmi2Instantiate` must be
/// given (it changes with the scenario and the build's version).
pub fn unit_guid(unit: Unit, scenario: &Scenario) -> String {
    let xml = model_description(unit, scenario);
    xml.split("guid=\"")
        .nth(1)
        .and_then(|rest| rest.split('"').next())
        .unwrap_or_default()
        .to_string()
}
