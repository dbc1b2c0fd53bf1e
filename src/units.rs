//! SI base-unit decompositions for `<UnitDefinitions>` (FMI 2.0 §2.2.2). Units not listed here
//! are declared by name only, which the standard allows.

/// Exponents (kg, m, s, A, K, mol, cd, rad), factor, offset.
pub type BaseUnit = ([i32; 8], f64, f64);

/// The decomposition of a unit name, if known.
pub fn base_unit(name: &str) -> Option<BaseUnit> {
    let e = |kg, m, s, k, rad| [kg, m, s, 0, k, 0, 0, rad];
    Some(match name {
        "Pa" => (e(1, -1, -2, 0, 0), 1.0, 0.0),
        "bar" => (e(1, -1, -2, 0, 0), 1e5, 0.0),
        "K" => (e(0, 0, 0, 1, 0), 1.0, 0.0),
        "s" => (e(0, 0, 1, 0, 0), 1.0, 0.0),
        "kg/s" => (e(1, 0, -1, 0, 0), 1.0, 0.0),
        "kg" => (e(1, 0, 0, 0, 0), 1.0, 0.0),
        "rad/s" => (e(0, 0, -1, 0, 1), 1.0, 0.0),
        "rpm" => (e(0, 0, -1, 0, 1), std::f64::consts::PI / 30.0, 0.0),
        "N.m" => (e(1, 2, -2, 0, 0), 1.0, 0.0),
        "W" => (e(1, 2, -3, 0, 0), 1.0, 0.0),
        "J/kg" => (e(0, 2, -2, 0, 0), 1.0, 0.0),
        "J/(kg.K)" => (e(0, 2, -2, -1, 0), 1.0, 0.0),
        "W/(m2.K)" => (e(1, 0, -3, -1, 0), 1.0, 0.0),
        "m" => (e(0, 1, 0, 0, 0), 1.0, 0.0),
        "m2" => (e(0, 2, 0, 0, 0), 1.0, 0.0),
        "m3" => (e(0, 3, 0, 0, 0), 1.0, 0.0),
        "kg.m2" => (e(1, 2, 0, 0, 0), 1.0, 0.0),
        "1/s" => (e(0, 0, -1, 0, 0), 1.0, 0.0),
        "%" => (e(0, 0, 0, 0, 0), 0.01, 0.0),
        "Pa/s" => (e(1, -1, -3, 0, 0), 1.0, 0.0),
        _ => return None,
    })
}

/// The display unit offered for a unit (FMI 2.0 §2.2.2 `<DisplayUnit>`: name, factor, offset,
/// with display value = factor·value + offset), if any: bar for pressures, °C (`degC`) for
/// temperatures, g/s for mass flows, rpm for angular speeds. Every Real variable with such a
/// unit gets it as its `displayUnit`.
pub fn display_unit(unit: &str) -> Option<(&'static str, f64, f64)> {
    Some(match unit {
        "Pa" => ("bar", 1e-5, 0.0),
        "K" => ("degC", 1.0, -273.15),
        "kg/s" => ("g/s", 1e3, 0.0),
        "rad/s" => ("rpm", 30.0 / std::f64::consts::PI, 0.0),
        _ => return None,
    })
}
