//! What the declaration says a model's DOFs are.

/// The DOFs a declaration gives a role, by DOF index (`roles { ... }` in
/// `vehicle_model!`). Analyses that need to know which DOF is the car
/// body's bounce, lateral or roll (mode labels, the sway radius, the
/// lateral-roll pair of a sway instability) read these; a model without
/// roles gets neutral labels and a classification from the critical
/// Floquet vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Roles {
    /// Vertical translation of the main body.
    pub bounce: Option<usize>,
    /// Lateral translation of the main body.
    pub lateral: Option<usize>,
    /// Rotation of the main body about the longitudinal axis.
    pub roll: Option<usize>,
    /// Rotation of the main body about the lateral axis.
    pub pitch: Option<usize>,
    /// Rotation of the main body about the vertical axis.
    pub yaw: Option<usize>,
}

impl Roles {
    /// No DOF has a role.
    pub const NONE: Roles = Roles {
        bounce: None,
        lateral: None,
        roll: None,
        pitch: None,
        yaw: None,
    };

    /// Whether no DOF has a role.
    pub const fn is_empty(&self) -> bool {
        self.bounce.is_none()
            && self.lateral.is_none()
            && self.roll.is_none()
            && self.pitch.is_none()
            && self.yaw.is_none()
    }

    /// The lateral and roll DOFs, when both have a role.
    pub const fn sway_pair(&self) -> Option<(usize, usize)> {
        match (self.lateral, self.roll) {
            (Some(l), Some(r)) => Some((l, r)),
            _ => None,
        }
    }

    /// The role of DOF `dof`: `"bounce"`, `"lateral"`, `"roll"`, `"pitch"`
    /// or `"yaw"`.
    pub fn role_of(&self, dof: usize) -> Option<&'static str> {
        [
            (self.bounce, "bounce"),
            (self.lateral, "lateral"),
            (self.roll, "roll"),
            (self.pitch, "pitch"),
            (self.yaw, "yaw"),
        ]
        .into_iter()
        .find(|(i, _)| *i == Some(dof))
        .map(|(_, n)| n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roles_answer_by_index() {
        let r = Roles {
            bounce: Some(0),
            lateral: Some(1),
            roll: Some(2),
            ..Roles::NONE
        };
        assert!(!r.is_empty() && Roles::NONE.is_empty());
        assert_eq!(r.sway_pair(), Some((1, 2)));
        assert_eq!(r.role_of(2), Some("roll"));
        assert_eq!(r.role_of(3), None);
        assert_eq!(Roles::default(), Roles::NONE);
    }
}
