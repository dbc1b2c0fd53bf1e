//! The isolated fault class, declared once as the FMU Enumeration `Diagnosis` (items, their
//! descriptions and the Integer mirror's description follow from this declaration,
//! `docs/fmi-design.md#declaring-variables`), and the candidate sets of the structural isolation
//! stage (docs/diagnosis.md#isolation-logic).

use fmi2::FmiEnum;
use serde::{Deserialize, Serialize};

fmi2::enumeration! {
    /// The isolated fault (FMU Enumeration output `diagnosis`; its Integer mirror
    /// `diagnosis_code` is [`FmiEnum::code`], 1 NONE … 10 UNKNOWN).
    #[allow(non_camel_case_types, clippy::upper_case_acronyms)]
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
    pub enum Class: "Diagnosis" {
        #[default]
        NONE = "NONE", "No fault detected";
        EGR_FLOW = "EGR_FLOW", "Multiplicative EGR flow fault";
        VGT_FLOW = "VGT_FLOW", "Multiplicative VGT flow fault";
        EGR_LEAK = "EGR_LEAK", "Additive EGR leak";
        EGR_STUCK = "EGR_STUCK", "EGR valve stuck";
        VGT_STUCK = "VGT_STUCK", "VGT stuck";
        SENSOR_P_IM = "SENSOR_P_IM", "Bias of the p_im sensor";
        SENSOR_P_EM = "SENSOR_P_EM", "Bias of the p_em sensor";
        SENSOR_W_C = "SENSOR_W_C", "Bias of the W_c sensor";
        UNKNOWN = "UNKNOWN", "A fault is detected but not (yet) isolated";
    }
}

impl Class {
    /// Position in [`Class::ALL`] (0 NONE … 9 UNKNOWN; the FMI value is one more).
    pub fn index(self) -> usize {
        (self.code() as usize).saturating_sub(1)
    }

    /// The bit of this class in a candidate set.
    pub fn bit(self) -> u16 {
        1 << self.index()
    }

    /// Whether this names one fault (not NONE or UNKNOWN).
    pub fn is_specific(self) -> bool {
        !matches!(self, Class::NONE | Class::UNKNOWN)
    }

    /// Whether this is a sensor fault.
    pub fn is_sensor(self) -> bool {
        matches!(self, Class::SENSOR_P_IM | Class::SENSOR_P_EM | Class::SENSOR_W_C)
    }
}

/// Candidate sets (bit i = [`Class::index`] i) of the structural isolation stage.
pub(crate) const EGR_PATH: u16 = (1 << 1) | (1 << 3) | (1 << 4);
pub(crate) const VGT_PATH: u16 = (1 << 2) | (1 << 5);
pub(crate) const ALL_FAULTS: u16 = 0b01_1111_1110;
pub(crate) const SENSORS: u16 = (1 << 6) | (1 << 7) | (1 << 8);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_names_and_candidate_sets() {
        let names = [
            "NONE",
            "EGR_FLOW",
            "VGT_FLOW",
            "EGR_LEAK",
            "EGR_STUCK",
            "VGT_STUCK",
            "SENSOR_P_IM",
            "SENSOR_P_EM",
            "SENSOR_W_C",
            "UNKNOWN",
        ];
        for (i, c) in Class::ALL.iter().enumerate() {
            assert_eq!(c.index(), i);
            assert_eq!(c.code(), i as i32 + 1);
            assert_eq!(c.name(), names[i]);
            assert_eq!(Class::ITEMS[i].0, names[i]);
        }
        let set = |cs: &[Class]| cs.iter().fold(0u16, |m, c| m | c.bit());
        assert_eq!(EGR_PATH, set(&[Class::EGR_FLOW, Class::EGR_LEAK, Class::EGR_STUCK]));
        assert_eq!(VGT_PATH, set(&[Class::VGT_FLOW, Class::VGT_STUCK]));
        assert_eq!(SENSORS, set(&[Class::SENSOR_P_IM, Class::SENSOR_P_EM, Class::SENSOR_W_C]));
        assert_eq!(ALL_FAULTS, set(&Class::ALL.iter().copied().filter(|c| c.is_specific()).collect::<Vec<_>>()));
        assert!(Class::from_code(11, "diagnosis").is_err());
    }
}
